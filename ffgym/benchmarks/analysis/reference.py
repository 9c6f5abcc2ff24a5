"""The oracle reference row of the report and the page: what no tuner can beat, never ranked.

The oracle (:mod:`ffgym.benchmarks.experiments.oracle`) is ``flex-ilc``'s ILC learning on the
*true* link error, on the same plants and noise as a suite's jobs: its final error is the job's
physical floor (the run-to-run non-repeatability). Its job files record ``"reference": true``.
:func:`split` takes them out of the results before anything is ranked; :class:`Floor` holds
their errors, and gives each tuner's cell its ``error / oracle error`` over the seeds both ran
(the same plant draws and noise) at the same budget.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from ffgym.benchmarks.analysis import tables
from ffgym.benchmarks.analysis.jobresult import JobResult

REFERENCE = "oracle"
REFERENCE_LABEL = "oracle (reference: sees the true link error; no real user can run it)"
#: what the reference row is, under the matrix of the report and the page
ORACLE_TEXT = (
    f"The last row, *{REFERENCE_LABEL}*, is no tuner and is never ranked: "
    "flex-ilc's norm-optimal ILC told the true link error of each of its runs (no user has "
    "it), on the same plants, noise and budget as the tuners' jobs. What it leaves is the "
    "run-to-run non-repeatability no feedforward can learn: the task's physical floor. "
    "`N× oracle` under a cell: the tuner's final error over the oracle's, on the seeds both "
    "ran (the same plant draws and noise)."
)

#: (suite, robot trained on, training task, budget, condition)
Key = tuple[str, str, str, int, str]


def split(jobs: Iterable[JobResult]) -> tuple[list[JobResult], list[JobResult]]:
    """(the tuners' jobs, the reference's jobs)."""
    tuners: list[JobResult] = []
    refs: list[JobResult] = []
    for j in jobs:
        (refs if j.reference else tuners).append(j)
    return tuners, refs


@dataclass(frozen=True)
class Floor:
    """The reference's true error on each condition's objective metric, per job seed."""

    errors: Mapping[Key, Mapping[int, float]]

    @classmethod
    def of(cls, refs: Iterable[JobResult]) -> Floor:
        errs: dict[Key, dict[int, float]] = defaultdict(dict)
        for j in tables.ok(refs):
            om = tables.objective_metric(j.job.objective)
            for e in j.evals:
                v = e.tuned.get(om) if e.applicable and not e.fault else None
                if v is not None and np.isfinite(v):
                    key = (j.job.suite, j.job.robot, j.job.task, j.job.budget, e.condition)
                    errs[key][j.job.seed] = float(v)
        return cls(dict(errs))

    def __bool__(self) -> bool:
        return bool(self.errors)

    def error(self, key: Key) -> float | None:
        """The reference's mean error over its seeds (None: it did not run ``key``)."""
        e = self.errors.get(key)
        return float(np.mean(list(e.values()))) if e else None

    def budget(self, suite: str, robot: str, task: str, condition: str) -> int | None:
        """The largest budget the reference ran the condition with (a matrix cell's)."""
        got = [
            k[3] for k in self.errors if (k[0], k[1], k[2], k[4]) == (suite, robot, task, condition)
        ]
        return max(got) if got else None

    def ratio(self, key: Key, errors: Iterable[tuple[int, float]]) -> float | None:
        """A tuner's mean error over its mean over the seeds both ran, ``errors`` the tuner's
        (seed, error) pairs; None where they share no seed."""
        ref = self.errors.get(key, {})
        pairs = [(v, ref[s]) for s, v in errors if s in ref and np.isfinite(v)]
        if not pairs:
            return None
        den = float(np.mean([o for _, o in pairs]))
        return float(np.mean([v for v, _ in pairs])) / den if den > 0 else None


def ratio_text(r: float | None) -> str:
    """``3.1× oracle``, or "" without a reference number."""
    return "" if r is None else f"{r:.1f}× oracle"
