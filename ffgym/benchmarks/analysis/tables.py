"""What the Markdown report (:mod:`~ffgym.benchmarks.analysis.report`) and the leaderboard page
(:mod:`~ffgym.benchmarks.analysis.webpage`) share: the metric of each objective and the units, the order
of tuners in tables, grouping job results and reading their evaluations, and the measured
training scores that trials-to-target statistics compare with the standard controller."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable

import numpy as np

from ffgym.benchmarks.analysis import stats
from ffgym.benchmarks.analysis.jobresult import JobResult

OBJECTIVE_METRIC = {"rmse": "rmse", "max_path_error": "path_max_mm"}
UNITS = {
    "rmse": "mrad",
    "cart_mean_mm": "mm",
    "cart_max_mm": "mm",
    "cart_rms_mm": "mm",
    "path_rms_mm": "mm",
    "path_max_mm": "mm",
    "tracking_rms_mm": "mm",
    "contour_max_mm": "mm",
}
TUNER_ORDER = ("none", "standard", "random-search", "cma-es")


def objective_metric(objective: str) -> str:
    """The metric a job's objective is reported in (the objective's own name for most)."""
    return OBJECTIVE_METRIC.get(objective, objective)


def tuner_key(name: str) -> tuple[int, str]:
    """Sort key of tuners in tables: the reference tuners first, then by name."""
    return (TUNER_ORDER.index(name) if name in TUNER_ORDER else len(TUNER_ORDER), name)


def ok(jobs: Iterable[JobResult]) -> list[JobResult]:
    return [j for j in jobs if j.ok]


def group(jobs: Iterable[JobResult], *keys: str) -> dict[tuple, list[JobResult]]:
    """Jobs by the values of fields of their spec (e.g. ``"suite", "tuner"``)."""
    g: dict[tuple, list[JobResult]] = defaultdict(list)
    for j in jobs:
        g[tuple(getattr(j.job, k) for k in keys)].append(j)
    return g


def values(jobs: Iterable[JobResult], condition: str, metric: str, what: str) -> np.ndarray:
    """One value per job of its evaluation on ``condition``: ``what`` = ``imp`` (improvement %),
    ``tuned`` or ``standard``; NaN where the job has no such evaluation or the value is null."""
    out = []
    for j in jobs:
        e = j.evaluation(condition)
        if e is None:
            v = None
        else:
            v = {"imp": e.improvement_pct, "tuned": e.tuned, "standard": e.standard}[what][metric]
        out.append(np.nan if v is None else float(v))
    return np.array(out, dtype=float)


# ----------------------------------------------------------------- trials-to-target, measured
# ERT, "solved", the ECDF and the convergence curves compare a job's plant runs with the standard
# controller on one measurement: the encoder-measured objective of each training run (what the
# tuner was told) against the standard controller's encoder-measured evaluation on the training
# task. Legacy files (tuners told the true motion, no measured metrics) compare true with true.


def training_scores(job: JobResult) -> list[float | None]:
    """Per plant run of ``job``, in order: the measured objective metric of a run on the
    training task; None for a run on another task (identification), a refused run or a
    non-finite value."""
    om = objective_metric(job.job.objective)
    out: list[float | None] = []
    for t in job.trials:
        if t.task != job.job.task:
            v = None
        elif job.is_legacy and t.measured is None:
            v = t.score
        else:
            v = None if t.measured is None else t.measured.get(om)
        out.append(None if v is None or not np.isfinite(v) else float(v))
    return out


def standard_measured(job: JobResult) -> float | None:
    """The standard controller's evaluation on the training task, measured like
    :func:`training_scores` (None: no such evaluation or no measured metrics)."""
    e = job.evaluation("train")
    if e is None:
        return None
    om = objective_metric(job.job.objective)
    if e.measured is not None:
        v = e.measured.standard.get(om)
    elif job.is_legacy:
        v = e.standard.get(om)
    else:
        v = None
    return None if v is None or not np.isfinite(v) else float(v)


def trials_to_target(job: JobResult, frac: float) -> int | None:
    """1-based plant run at which ``job`` first scored ``frac`` below the standard controller
    (both measured, :func:`training_scores`); None if it never did."""
    std = standard_measured(job)
    if std is None:
        return None
    return stats.trials_to_target(training_scores(job), (1 - frac) * std)
