"""Tables of the tuners beyond the papers, generated from benchmark results.

``python -m ffgym.benchmarks.tuner_tables moonshot DIR [DIR ...] [--moonshot twin-ilc]``
    For each task of the ``paper`` suite: the best paper method (lowest mean final error on its
    paper's objective metric, fresh-noise evaluation on the training task), its final error and
    runs; the moonshot's runs to reach that error (median over seeds of the first trial whose
    metric is at or below it; ``-`` if never), its final error at the budget and the ratio.
    ``DIR``: results folders of ``ffgym bench --suite paper`` holding both tuners' jobs.

``python -m ffgym.benchmarks.tuner_tables heldout --out DIR [--tuners zero-shot,twin-ilc]``
    Runs (resumable) and tabulates the held-out paths of the ``generalization`` suite: the gain
    of each tuner's ``feedforward()`` on every held-out path after tuning on ``lange-path2``
    (0 runs on the held-out path), and after ``--runs`` runs on that path itself (each held-out
    path as a training task, velocity interface, same objective). SAC's committed held-out gain
    is the comparison the leaderboard states.

Bad arguments: one line, exit code 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, cast

import numpy as np

from ffgym.benchmarks import results as res
from ffgym.benchmarks.jobresult import Evaluation, JobResult, as_results
from ffgym.benchmarks.suitefile import PAPER_OBJECTIVE, get_suite
from ffgym.benchmarks.suites import Suite, SuiteEntry, TunerChoice, expand
from ffgym.benchmarks.tables import objective_metric
from ffgym.errors import FFGymError

PAPER_METHODS = (
    "xgboost-ilc",
    "pre-compensation",
    "lange-universal",
    "lange-adapted",
    "lange-commands",
)


_Jobs = Iterable[JobResult | Mapping[str, Any]]  # job results, or their JSON


def _ok(jobs: _Jobs) -> list[JobResult]:
    return [j for j in as_results(jobs) if j.ok]


def _final(job: JobResult, metric: str) -> float:
    """The tuned result's metric; inf when the tuned run faulted or was refused (no metric), as
    the statistics count a failed run."""
    v = job.evals[0].tuned[metric]
    return float("inf") if v is None else float(v)


def _imp(e: Evaluation, metric: str) -> float:
    # None (a standard error of zero) is a TypeError here, as it was in np.mean before
    return float(cast(float, e.improvement_pct[metric]))


def runs_to_reach(job: JobResult, metric: str, target: float) -> float:
    """1-based index (among all the job's runs) of the first training-task trial whose metric
    is <= target (inf: never)."""
    for t in job.trials:
        if t.task != job.job.task:
            continue
        if t.fault is None and float(t.metrics[metric]) <= target:
            return float(t.trial + 1)
    return float("inf")


def moonshot_rows(jobs: _Jobs, moonshot: str) -> list[dict[str, Any]]:
    ok = [j for j in _ok(jobs) if j.job.suite == "paper"]  # not paper-tracker (a tracker)
    rows = []
    for task, obj in PAPER_OBJECTIVE.items():
        metric = objective_metric(obj)
        mine = [j for j in ok if j.job.task == task and j.job.tuner == moonshot]
        paper = {
            m: [j for j in ok if j.job.task == task and j.job.tuner == m] for m in PAPER_METHODS
        }
        paper = {m: js for m, js in paper.items() if js}
        if not mine or not paper:
            continue
        best = min(paper, key=lambda m: np.mean([_final(j, metric) for j in paper[m]]))
        target = float(np.mean([_final(j, metric) for j in paper[best]]))
        reach = [runs_to_reach(j, metric, target) for j in mine]
        final = float(np.mean([_final(j, metric) for j in mine]))
        rows.append(
            {
                "task": task,
                "metric": metric,
                "paper": best,
                "paper_final": target,
                "paper_runs": float(np.mean([j.n_runs for j in paper[best]])),
                "reach": float(np.median(reach)),
                "reach_max": float(np.max(reach)),
                "final": final,
                "budget": int(mine[0].job.budget),
                "ratio": target / final if final > 0 else float("inf"),
                "seeds": len(mine),
            }
        )
    return rows


def moonshot_markdown(rows: list[dict[str, Any]], moonshot: str) -> str:
    out = [
        f"| task | metric | best paper method | its final error | its runs | "
        f"{moonshot}: runs to reach it (median / worst seed) | {moonshot}: final error at "
        "budget | ratio | seeds |",
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def r(x: float) -> str:
        return "-" if not np.isfinite(x) else f"{x:.0f}"

    for w in rows:
        unit = "mrad" if w["metric"] == "rmse" else "mm"
        out.append(
            f"| {w['task']} | {w['metric']} | {w['paper']} | {w['paper_final']:.4f} {unit} | "
            f"{w['paper_runs']:.0f} | {r(w['reach'])} / {r(w['reach_max'])} | "
            f"{w['final']:.4f} {unit} ({w['budget']} runs) | {w['ratio']:.1f}x | {w['seeds']} |"
        )
    return "\n".join(out)


def heldout_specs(tuners: list[str], seeds: int, runs: int) -> tuple[list, list]:
    """(generalization jobs, held-out-path tuning jobs)."""
    gen = get_suite("generalization")
    entry = gen.entries[0]
    names: list[str | TunerChoice] = list(tuners)
    a = expand(gen, tuners=names, seeds=seeds, budget=runs)
    own = Suite(
        "heldout-tune",
        "each held-out path of the generalization suite as its own training task",
        tuple(
            SuiteEntry(c.task, entry.objective, interface=entry.interface) for c in entry.heldout
        ),
        tuners=tuple(tuners),
        seeds=seeds,
        budget=runs,
    )
    return a, expand(own, tuners=names, seeds=seeds, budget=runs)


def heldout_markdown(jobs: _Jobs, tuners: list[str], runs: int) -> str:
    ok = _ok(jobs)
    metric = "path_max_mm"
    conds: list[str] = []
    for j in ok:
        for e in j.evals[1:]:
            if e.condition not in conds:
                conds.append(e.condition)
    head = "| tuner | " + " | ".join(conds) + " | mean |"
    out = [
        f"Held-out paths, {metric} improvement % against the standard controller, mean over "
        "seeds. Row `0 runs`: tuned on lange-path2, evaluated on the held-out path; row "
        f"`{runs} runs`: {runs} runs on the held-out path itself.",
        "",
        head,
        "|---" * (len(conds) + 2) + "|",
    ]
    for t in tuners:
        gen = [j for j in ok if j.job.tuner == t and j.job.suite == "generalization"]
        own = [j for j in ok if j.job.tuner == t and j.job.suite == "heldout-tune"]
        zero = [
            [_imp(e, metric) for j in gen for e in j.evals[1:] if e.condition == c] for c in conds
        ]
        tuned = [[_imp(j.evals[0], metric) for j in own if j.job.task == c] for c in conds]
        for label, vals in (("0 runs", zero), (f"{runs} runs", tuned)):
            per = [float(np.mean(v)) if v else float("nan") for v in vals]
            cells = " | ".join("-" if np.isnan(x) else f"{x:.1f}" for x in per)
            mean = float(np.nanmean(per)) if np.any(np.isfinite(per)) else float("nan")
            out.append(f"| {t} ({label}) | {cells} | {mean:.1f} |")
    train = {
        t: [
            _imp(j.evals[0], metric)
            for j in ok
            if j.job.tuner == t and j.job.suite == "generalization"
        ]
        for t in tuners
    }
    out.append("")
    out.append(
        "Training-task (lange-path2) gain: "
        + ", ".join(f"{t} {np.mean(v):.1f} %" for t, v in train.items() if v)
    )
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ffgym.benchmarks.tuner_tables")
    sub = ap.add_subparsers(dest="cmd", required=True)
    m = sub.add_parser("moonshot", help="moonshot vs best paper method per paper task")
    m.add_argument("dirs", nargs="+", type=Path)
    m.add_argument("--moonshot", default="twin-ilc")
    h = sub.add_parser("heldout", help="held-out paths: gain at 0 runs and after --runs runs")
    h.add_argument("--out", type=Path, required=True)
    h.add_argument("--tuners", default="zero-shot,twin-ilc")
    h.add_argument("--seeds", type=int, default=2)
    h.add_argument("--runs", type=int, default=3)
    h.add_argument("--workers", type=int, default=1)
    a = ap.parse_args(argv)
    try:
        if a.cmd == "moonshot":
            rows = moonshot_rows(res.load_results(a.dirs), a.moonshot)
            if not rows:
                raise FFGymError(
                    f"no paper task has jobs of both {a.moonshot} and a paper method in "
                    + ", ".join(map(str, a.dirs))
                )
            print(moonshot_markdown(rows, a.moonshot))
            return 0
        from ffgym.benchmarks.harness import run_sweep

        tuners = [t for t in a.tuners.split(",") if t]
        gen, own = heldout_specs(tuners, a.seeds, a.runs)
        run_sweep(gen + own, a.out, workers=a.workers, resume=True, progress=False)
        print(heldout_markdown(res.load_results([a.out]), tuners, a.runs))
        return 0
    except FFGymError as e:
        print(f"ffgym: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
