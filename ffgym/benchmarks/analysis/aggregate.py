"""A suite's statistics across its training tasks, as data: per tuner the IQM improvement over
tasks x seeds, COCO's ERT and the solved counts per target, and P(X > Y) between tuners.

The improvements are of the true motion on fresh evaluation noise (the leaderboard's); ERT and
"solved" are on the measured motion throughout: a job reaches the target -f when one of its
training runs' encoder-measured objective is (1 - f) x the standard controller's
encoder-measured evaluation or below (:func:`~ffgym.benchmarks.analysis.tables.trials_to_target`).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ffgym.benchmarks.analysis import stats, tables
from ffgym.benchmarks.analysis.jobresult import JobResult
from ffgym.benchmarks.analysis.stats import Interval
from ffgym.benchmarks.analysis.tables import objective_metric, tuner_key

TARGETS = (0.02, 0.05, 0.10)  # error reduction against the standard controller, measured


@dataclass(frozen=True)
class TunerStats:
    tuner: str
    imp: Interval  # IQM over tasks x seeds of the objective improvement %
    ert: tuple[float, ...]  # per target, plant runs (inf: no job reached it)
    solved: tuple[tuple[int, int], ...]  # per target: (jobs that reached it, jobs)


@dataclass(frozen=True)
class SuiteStats:
    tasks: tuple[str, ...]
    tuners: tuple[TunerStats, ...]
    poi: tuple[tuple[str, str, Interval], ...]  # (X, Y, P(X > Y)) averaged over tasks


def _matrix(ok: Sequence[JobResult], tuner: str, tasks: Sequence[str]) -> np.ndarray:
    cols = []
    for task in tasks:
        js = [j for j in ok if j.job.tuner == tuner and j.job.task == task]
        cols.append(
            tables.values(js, "train", objective_metric(js[0].job.objective), "imp")
            if js
            else np.array([np.nan])
        )
    n = max(len(c) for c in cols)
    return np.stack([np.pad(c, (0, n - len(c)), constant_values=np.nan) for c in cols], axis=1)


def suite_stats(jobs: Sequence[JobResult], suite: str, robot: str | None = None) -> SuiteStats:
    """The statistics of ``suite`` (of the jobs trained on ``robot`` if given)."""
    ok = [
        j
        for j in tables.ok(jobs)
        if j.job.suite == suite and (robot is None or j.job.robot == robot) and not j.reference
    ]
    tasks = sorted({j.job.task for j in ok})
    tuners = sorted({j.job.tuner for j in ok}, key=tuner_key)
    mats = {t: _matrix(ok, t, tasks) for t in tuners}
    rows = []
    for t in tuners:
        tj = [j for j in ok if j.job.tuner == t]
        erts, solved = [], []
        for f in TARGETS:
            hits = [tables.trials_to_target(j, f) for j in tj]
            erts.append(stats.expected_running_time(hits, [j.n_runs for j in tj]))
            solved.append((sum(h is not None for h in hits), len(hits)))
        rows.append(
            TunerStats(t, stats.stratified_bootstrap_ci(mats[t]), tuple(erts), tuple(solved))
        )
    runners = [t for t in tuners if any(j.trials for j in ok if j.job.tuner == t)]
    refs = runners + [t for t in ("standard",) if t in tuners and t not in runners]
    pairs = [(a, b) for a, b in itertools.permutations(refs, 2) if a in runners]
    poi = tuple((a, b, stats.probability_of_improvement(mats[a], mats[b])) for a, b in pairs)
    return SuiteStats(tuple(tasks), tuple(rows), poi)


def ert_text(x: float) -> str:
    return "inf" if not np.isfinite(x) else f"{x:.1f}"
