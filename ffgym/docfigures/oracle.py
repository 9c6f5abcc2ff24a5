"""Blocks on the oracle reference (README, docs/tuners.md): each tuner's final error over the
oracle's on the paper tasks, from the committed jobs of ``leaderboard/results/paper*``
(``ffgym experiment oracle --out leaderboard/results/paper-oracle``, leaderboard/regenerate.sh).
A ratio is over the seeds the tuner and the oracle both ran (the same plants and noise)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ffgym.docfigures.common import Repo, value_range
from ffgym.docfigures.leaderboard import HEADLINE_METHODS

if TYPE_CHECKING:
    from ffgym.benchmarks.analysis.jobresult import JobResult
    from ffgym.benchmarks.analysis.reference import Floor

TUNERS = ("flex-ilc", "twin-ilc")


def _paper(repo: Repo) -> tuple[list[JobResult], Floor]:
    """The paper suite's tuner jobs and the oracle's floor."""
    from ffgym.benchmarks.analysis import reference
    from ffgym.benchmarks.analysis import results as res

    dirs = sorted(p for p in repo.leaderboard.glob("paper*") if p.is_dir())
    jobs = [j for j in res.load_results(dirs) if j.ok and j.job.suite == "paper"]
    tuners, refs = reference.split(jobs)
    return tuners, reference.Floor.of(refs)


def _ratio(jobs: list[JobResult], floor: Floor, task: str, tuner: str) -> float | None:
    from ffgym.benchmarks.analysis.tables import objective_metric

    js = [j for j in jobs if j.job.task == task and j.job.tuner == tuner]
    if not js:
        return None
    j0 = js[0].job
    budget = max(j.job.budget for j in js)
    om = objective_metric(j0.objective)
    errs = []
    for j in js:
        e = j.evaluation("train")
        v = None if j.job.budget != budget or e is None else e.tuned.get(om)
        if v is not None:
            errs.append((j.job.seed, float(v)))
    return floor.ratio((j0.suite, j0.robot, task, budget, "train"), errs)


def _best_paper(jobs: list[JobResult], floor: Floor, task: str) -> tuple[str, float | None]:
    got = [
        (m, r) for m in HEADLINE_METHODS[task] if (r := _ratio(jobs, floor, task, m)) is not None
    ]
    return min(got, key=lambda mr: mr[1]) if got else ("-", None)


def _x(r: float | None) -> str:
    return "-" if r is None else f"{r:.1f}x"


def oracle_table_block(repo: Repo) -> str:
    """Per paper task: the oracle's final error at the suite's budget and each tuner's over it
    (a paper method that ran more runs over the oracle with as many)."""
    from ffgym.benchmarks.analysis.tables import UNITS, objective_metric

    jobs, floor = _paper(repo)
    head = ["task", "oracle error", "seeds", *(f"`{t}` / oracle" for t in TUNERS)]
    head += ["best paper method / oracle (at its budget)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for task in HEADLINE_METHODS:
        keys = [k for k in floor.errors if k[2] == task and k[4] == "train"]
        if not keys:
            lines.append(f"| {task} | - | 0 | " + " | ".join("-" for _ in TUNERS) + " | - |")
            continue
        key = min(keys, key=lambda k: k[3])  # the suite's budget (a paper method's may be more)
        om = objective_metric(next(j.job.objective for j in jobs if j.job.task == task))
        err = floor.error(key)
        m, r = _best_paper(jobs, floor, task)
        lines.append(
            f"| {task} | {err:.4f} {UNITS.get(om, '')} | {len(floor.errors[key])} | "
            + " | ".join(_x(_ratio(jobs, floor, task, t)) for t in TUNERS)
            + f" | {m} {_x(r)} |"
        )
    return "\n".join(lines)


def oracle_summary_block(repo: Repo) -> str:
    """One sentence: how far each tuner and the paper methods end from the oracle."""
    jobs, floor = _paper(repo)
    if not floor:
        return "No committed oracle jobs (`ffgym experiment oracle`)."
    tasks = [t for t in HEADLINE_METHODS if any(k[2] == t for k in floor.errors)]
    parts = []
    for t in TUNERS:
        rs = [r for task in tasks if (r := _ratio(jobs, floor, task, t)) is not None]
        if rs:
            parts.append(f"`{t}` {value_range(rs, '{:.1f}')}x")
    best = [r for task in tasks if (r := _best_paper(jobs, floor, task)[1]) is not None]
    if best:
        parts.append(f"the best paper method {value_range(best, '{:.0f}')}x")
    seeds = sorted({len(v) for v in floor.errors.values()})
    n = "-".join(str(s) for s in (seeds[0], seeds[-1])) if len(seeds) > 1 else str(seeds[0])
    return (
        f"On the {len(tasks)} paper tasks ({n} seeds, committed "
        "`leaderboard/results/paper-oracle*`), final error over the oracle's on the seeds both "
        "ran (the same plants and noise): " + ", ".join(parts) + "."
    )
