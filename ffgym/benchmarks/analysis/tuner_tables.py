"""The tables of the tuners beyond the papers, from job results: the moonshot against the best
paper method per paper task (:func:`moonshot_rows`), and the held-out paths' gains at 0 runs and
after a few runs on the path itself (:func:`heldout_markdown`). The experiment that runs the
jobs is :mod:`ffgym.benchmarks.experiments.tuner_tables`."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any, cast

import numpy as np

from ffgym.baselines.registry import PAPER_METHODS as REGISTERED_PAPER_METHODS
from ffgym.benchmarks.analysis.jobresult import Evaluation, JobResult, as_results
from ffgym.benchmarks.analysis.tables import objective_metric

#: the paper methods as printed (our variants are not the papers' methods)
PAPER_METHODS = tuple(n for n, (_, variant) in REGISTERED_PAPER_METHODS.items() if not variant)


_Jobs = Iterable[JobResult]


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


def moonshot_rows(
    jobs: _Jobs, moonshot: str, objectives: Mapping[str, str]
) -> list[dict[str, Any]]:
    """Per paper task (``objectives``: task -> its objective, in table order) the moonshot's
    runs to reach the best paper method's final error, and both final errors."""
    ok = [j for j in _ok(jobs) if j.job.suite == "paper"]  # not paper-tracker (a tracker)
    rows = []
    for task, obj in objectives.items():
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
