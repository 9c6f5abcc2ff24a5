"""The oracle: the leaderboard's reference row (not a tuner; no real user can run it).

``python -m ffgym.benchmarks.experiments.oracle --out DIR [--suite paper] [--tasks a,b]
[--seeds N] [--budget N] [--workers N]`` (or ``ffgym experiment oracle ...``)

The oracle is ``flex-ilc``'s norm-optimal ILC (its start, its elastic twin, its lifted two-mass
model, the same update and safeguard) told the *true* link error of each of its plant runs
instead of its estimate from encoders and motor torques; it ranks its runs by the objective of
the true links too and uses the whole budget (``patience=0``). What it leaves is the run-to-run
non-repeatability (disturbance, friction drift, payload variation, noise) that no feedforward
can learn: the physical floor of the job. It runs the suite's jobs (same job seeds, plant draws,
trial and evaluation noise, budget; the job id names the tuner ``oracle``) through the
harness's one job loop (:func:`ffgym.benchmarks.harness.run_job` with ``reference``), whose
trial loop hands it each run's true record (:meth:`ffgym.trials.TrialRunner.drive`'s
``truth``). Its job files record ``"reference": true``; the report shows them as a reference
row beside each ranking and each tuner's error over the oracle's, and never ranks them.

Why here and not a tuner: it reads the plant's truth, which the benchmark's rules keep from
every tuner. It is not in the tuner registry (``ffgym bench --tuners oracle`` is refused), and
given to ``ffgym bench`` by its class path it refuses to learn (nobody hands it the truth).
``tools/flex_floor.py`` uses the same class for its ``oracle ILC`` line.

Bad arguments: one line, exit code 2.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ffgym.baselines.ilc.flex_ilc import FlexILC
from ffgym.benchmarks import harness
from ffgym.benchmarks.analysis import results as res
from ffgym.benchmarks.analysis.reference import REFERENCE, REFERENCE_LABEL
from ffgym.benchmarks.analysis.tables import UNITS, objective_metric
from ffgym.errors import ConfigError, FFGymError
from ffgym.record import MeasuredRun, RunRecord

NOT_A_TUNER = (
    "oracle is the leaderboard's reference, not a tuner: it learns on the true link error, "
    "which no user has; only `ffgym experiment oracle` hands it the truth"
)


class Oracle(FlexILC):
    """``flex-ilc`` learning on the true link error of each run (module doc). ``patience``
    default 0: the whole budget; the other settings as :class:`FlexILC`."""

    name = REFERENCE
    description = REFERENCE_LABEL

    def __init__(self, patience: int = 0, **settings: Any) -> None:
        super().__init__(patience=patience, **settings)
        self._seen = False  # the truth of the run about to be told was handed over
        self._truth: RunRecord | None = None

    def see(self, truth: RunRecord | None) -> None:
        """The true record of the run the tuner is told next (None: the run was refused)."""
        self._seen = True
        self._truth = truth

    def link_estimate(self, rec: MeasuredRun) -> np.ndarray:
        if not self._seen:
            raise ConfigError(NOT_A_TUNER)
        if self._truth is None:  # a refused run: nothing is learnt from it
            return np.asarray(rec.q_meas)
        return np.asarray(self._truth.q)

    def tell(self, trial: Any, record: MeasuredRun, score: float) -> None:
        if not self._seen:
            raise ConfigError(NOT_A_TUNER)
        try:
            super().tell(trial, record, score)
        finally:
            self._seen, self._truth = False, None


def oracle_jobs(
    suite: str, tasks: list[str] | None, seeds: int | None, budget: int | None
) -> list[harness.JobSpec]:
    """The suite's jobs with the oracle in place of a tuner: the same seeds (plant draws,
    noise) and budget as any tuner's job of that suite; the settings of the suite's
    ``flex-ilc`` where its file gives any. Ordered seed by seed."""
    s = harness.get_suite(suite)
    args = dict(s.tuner_settings["flex-ilc"].args) if "flex-ilc" in s.tuner_settings else {}
    choice = harness.TunerChoice(REFERENCE, f"{__name__}:Oracle", tuple(sorted(args.items())))
    jobs = harness.expand(s, tuners=[choice], seeds=seeds, budget=budget, tasks=tasks)
    return sorted(jobs, key=lambda j: j.seed)  # seed by seed: a stopped run covers every task


def summary(jobs: Sequence[Any]) -> list[str]:
    """Per task: the oracle's mean true error on its training task's objective metric."""
    rows: dict[str, list[float]] = {}
    metric: dict[str, str] = {}
    for j in jobs:
        e = j.evaluation("train") if j.ok else None
        om = objective_metric(j.job.objective)
        metric[j.job.task] = om
        v = None if e is None else e.tuned.get(om)
        rows.setdefault(j.job.task, []).append(np.nan if v is None else float(v))
    lines = ["| task | metric | oracle error | seeds |", "|---|---|---|---|"]
    for t, v in rows.items():
        unit = UNITS.get(metric[t], "")
        lines.append(f"| {t} | {metric[t]} ({unit}) | {np.nanmean(v):.4f} | {len(v)} |")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="ffgym experiment oracle", description=__doc__.splitlines()[0]
    )
    ap.add_argument("--out", type=Path, required=True, help="results folder (resumable)")
    ap.add_argument("--suite", default="paper")
    ap.add_argument("--tasks", default=None, help="comma-separated training tasks (default all)")
    ap.add_argument("--seeds", type=int, default=None, help="job seeds (default the suite's)")
    ap.add_argument("--budget", type=int, default=None, help="plant runs (default the suite's)")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    try:
        tasks = [t for t in a.tasks.split(",") if t] if a.tasks else None
        jobs = oracle_jobs(a.suite, tasks, a.seeds, a.budget)
        t0 = time.perf_counter()
        out = harness.run_sweep(
            jobs, a.out, workers=a.workers, resume=True, progress=not a.quiet, reference=Oracle
        )
        wall = time.perf_counter() - t0
        print("\n".join(summary(res.load_results([a.out]))))
        print(f"\n{out.ran} job(s) run in {wall:.0f} s, {out.skipped} finished before")
        if out.failed:
            print(f"failed: {', '.join(out.failed)}", file=sys.stderr)
            return 1
        return 0
    except FFGymError as e:
        print(f"ffgym: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
