"""Held-out summary of generalisation results: joint-RMSE improvement per tuner.

``python -m ffgym.benchmarks.experiments.rl.summary DIR [DIR ...]`` reads harness job files and prints, per tuner,
the improvement of ``rmse`` (joint RMSE, mrad) against the standard controller on the held-out
paths: IQM over (seeds x held-out paths) with a 95 % stratified-bootstrap CI (seeds resampled
within each path), the per-path means, and the runs budget (runs to train + runs to tune).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ffgym.benchmarks.analysis import results as res
from ffgym.benchmarks.analysis import stats
from ffgym.benchmarks.analysis.jobresult import JobResult


def _num(v: float | None) -> float:
    return np.nan if v is None else v  # null in the file: not finite


def heldout_matrix(jobs: list[JobResult], metric: str = "rmse") -> tuple[np.ndarray, list[str]]:
    """(seeds x held-out conditions) matrix of improvement %, and the condition names."""
    conds = sorted({e.condition for j in jobs for e in j.evals if e.split == "heldout"})
    seeds = sorted({j.job.seed for j in jobs})
    m = np.full((len(seeds), len(conds)), np.nan)
    for j in jobs:
        for e in j.evals:
            if e.split == "heldout":
                v = e.improvement_pct[metric]
                m[seeds.index(j.job.seed), conds.index(e.condition)] = np.nan if v is None else v
    return m, conds


def summarize(dirs: Sequence[Path], metric: str = "rmse") -> list[str]:
    jobs = [j for j in res.load_results([Path(d) for d in dirs]) if j.ok]
    lines = []
    tuners = sorted({j.job.tuner for j in jobs})
    head = None
    for t in tuners:
        tj = [j for j in jobs if j.job.tuner == t]
        m, conds = heldout_matrix(tj, metric)
        if head is None:
            head = (
                f"| tuner | seeds | runs (train+tune) | held-out {metric} improvement % IQM [95 % CI] | "
                + " | ".join(conds)
                + " | train (lange-path2) |"
            )
            lines += [head, "|" + "---|" * (5 + len(conds))]
        ci = stats.stratified_bootstrap_ci(m)
        train = [_num(e.improvement_pct[metric]) for j in tj for e in j.evals if e.split == "train"]
        runs = f"{np.mean([j.n_runs for j in tj]):.0f}"
        if tj[0].train_runs is not None:
            runs = f"{np.mean([j.train_runs or 0 for j in tj]):.0f}+{runs}"
        per = " | ".join(f"{np.nanmean(m[:, k]):.1f}" for k in range(len(conds)))
        lines.append(f"| {t} | {len(tj)} | {runs} | {ci.fmt(1)} | {per} | {np.mean(train):.1f} |")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if not args:
        print(
            "usage: python -m ffgym.benchmarks.experiments.rl.summary DIR [DIR ...]",
            file=sys.stderr,
        )
        return 2
    print("\n".join(summarize([Path(a) for a in args])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
