"""Statistics of benchmark results (DESIGN 8), numpy/scipy only.

- :func:`improvement_pct`: 100 (standard - tuned) / standard, the papers' way (positive = better).
- :func:`iqm` and :func:`stratified_bootstrap_ci`: interquartile mean with a 95 % percentile
  bootstrap, resampling seeds with replacement *within* each task (stratum), as rliable
  (Agarwal et al., NeurIPS 2021) does for runs x tasks score matrices. With one seed per task
  there is nothing to resample: the interval's bounds are NaN and it prints ``[n/a]``.
- :func:`trials_to_target`, :func:`ecdf`, :func:`expected_running_time`: when a job first reaches
  a target, and COCO's ERT = all runs of all jobs (successful jobs: runs until the target;
  unsuccessful: every run they used) / number of successful jobs (inf if none succeeded).
- :func:`probability_of_improvement`: P(X > Y) between two tuners per task (Mann-Whitney
  U / (n m), ties count half), averaged over tasks, with a stratified-bootstrap CI.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats as sps

Matrix = np.ndarray  # (n_seeds, n_tasks); NaN where a seed is missing for a task


def improvement_pct(tuned: float | np.ndarray, standard: float | np.ndarray) -> np.ndarray:
    """Error reduction against the standard controller, %: 100 (standard - tuned) / standard."""
    t, s = np.asarray(tuned, dtype=float), np.asarray(standard, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(s > 0, 100.0 * (s - t) / s, np.nan)


def iqm(x: np.ndarray) -> float:
    """Interquartile mean: mean of the middle 50 % (scipy's 25 % trimmed mean), NaNs dropped."""
    v = np.asarray(x, dtype=float).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return float("nan")
    return float(sps.trim_mean(v, 0.25))


@dataclass(frozen=True)
class Interval:
    point: float
    low: float
    high: float

    @property
    def has_ci(self) -> bool:
        """False when there was nothing to resample (one seed): the bounds are NaN."""
        return bool(np.isfinite(self.low) and np.isfinite(self.high))

    def fmt(self, digits: int = 1) -> str:
        if not np.isfinite(self.point):
            return "n/a"
        return f"{self.point:.{digits}f} {self.fmt_ci(digits)}"

    def fmt_ci(self, digits: int = 1) -> str:
        """``[low, high]``, or ``[n/a]`` without a CI (one seed)."""
        if not self.has_ci:
            return "[n/a]"
        return f"[{self.low:.{digits}f}, {self.high:.{digits}f}]"


def _as_matrix(scores: np.ndarray | Sequence[float]) -> Matrix:
    m = np.asarray(scores, dtype=float)
    return m[:, None] if m.ndim == 1 else m


def stratified_bootstrap_ci(
    scores: np.ndarray,
    statistic: Callable[[np.ndarray], float] = iqm,
    reps: int = 2000,
    confidence: float = 0.95,
    seed: int = 0,
) -> Interval:
    """Point estimate and percentile CI of ``statistic`` over a (seeds x tasks) matrix,
    resampling the seeds of each task independently. With one seed per task there is no CI:
    its bounds are NaN (printed ``[n/a]``), not the point repeated."""
    m = _as_matrix(scores)
    point = statistic(m)
    cols = [m[np.isfinite(m[:, j]), j] for j in range(m.shape[1])]
    cols = [c for c in cols if c.size]
    if not cols or max(c.size for c in cols) < 2:
        return Interval(point, float("nan"), float("nan"))
    rng = np.random.default_rng(seed)
    boots = np.empty(reps)
    for r in range(reps):
        boots[r] = statistic(np.concatenate([c[rng.integers(0, c.size, c.size)] for c in cols]))
    a = (1 - confidence) / 2
    lo, hi = np.quantile(boots, [a, 1 - a])
    return Interval(point, float(lo), float(hi))


def trials_to_target(scores: Sequence[float | None], target: float) -> int | None:
    """1-based index of the first run whose score is <= target (lower is better), else None;
    a None score (null in a job file) never reaches it."""
    for i, s in enumerate(scores):
        if s is not None and np.isfinite(s) and s <= target:
            return i + 1
    return None


def ecdf(hits: Sequence[int | None], budget: int) -> tuple[np.ndarray, np.ndarray]:
    """Fraction of jobs that reached the target within k runs, k = 0..budget."""
    k = np.arange(budget + 1)
    h = np.array([np.inf if x is None else x for x in hits], dtype=float)
    if h.size == 0:
        return k, np.zeros_like(k, dtype=float)
    return k, (h[None, :] <= k[:, None]).mean(axis=1)


def expected_running_time(hits: Sequence[int | None], runs_used: Sequence[int]) -> float:
    """COCO's ERT: (runs until the target, summed over successful jobs, plus all runs of the
    unsuccessful ones) / number of successful jobs; inf when no job reached the target."""
    if len(hits) != len(runs_used):
        raise ValueError("hits and runs_used differ in length")
    total = sum(h if h is not None else n for h, n in zip(hits, runs_used))
    n_ok = sum(h is not None for h in hits)
    return float(total / n_ok) if n_ok else float("inf")


def _poi(x: Matrix, y: Matrix) -> float:
    vals = []
    for j in range(x.shape[1]):
        a, b = x[:, j][np.isfinite(x[:, j])], y[:, j][np.isfinite(y[:, j])]
        if a.size and b.size:
            gt = (a[:, None] > b[None, :]).mean()
            eq = (a[:, None] == b[None, :]).mean()
            vals.append(gt + 0.5 * eq)
    return float(np.mean(vals)) if vals else float("nan")


def probability_of_improvement(
    x: np.ndarray, y: np.ndarray, reps: int = 2000, confidence: float = 0.95, seed: int = 0
) -> Interval:
    """P(X > Y): probability that tuner X's score beats tuner Y's on a random task (higher score
    is better: pass improvements in %), per-task Mann-Whitney, with a stratified bootstrap."""
    mx, my = _as_matrix(x), _as_matrix(y)
    if mx.shape[1] != my.shape[1]:
        raise ValueError("x and y need the same tasks (columns)")
    point = _poi(mx, my)
    if not np.isfinite(point):  # no task in common: nothing to compare
        return Interval(point, float("nan"), float("nan"))
    if max(_max_seeds(mx), _max_seeds(my)) < 2:  # one seed a side: nothing to resample
        return Interval(point, float("nan"), float("nan"))
    rng = np.random.default_rng(seed)
    boots = np.empty(reps)
    for r in range(reps):
        bx = np.stack([_resample(mx[:, j], rng, mx.shape[0]) for j in range(mx.shape[1])], axis=1)
        by = np.stack([_resample(my[:, j], rng, my.shape[0]) for j in range(my.shape[1])], axis=1)
        boots[r] = _poi(bx, by)
    a = (1 - confidence) / 2
    lo, hi = np.nanquantile(boots, [a, 1 - a])
    return Interval(point, float(lo), float(hi))


def _max_seeds(m: Matrix) -> int:
    return int(np.isfinite(m).sum(axis=0).max()) if m.size else 0


def _resample(col: np.ndarray, rng: np.random.Generator, n: int) -> np.ndarray:
    c = col[np.isfinite(col)]
    if c.size == 0:
        return np.full(n, np.nan)
    out = np.full(n, np.nan)
    out[: c.size] = c[rng.integers(0, c.size, c.size)]
    return out


def best_so_far(scores: Sequence[float | None]) -> np.ndarray:
    """Running minimum of a job's trial scores (convergence curves; None and non-finite: inf)."""
    s = np.array([np.inf if (v is None or not np.isfinite(v)) else v for v in scores], dtype=float)
    return np.minimum.accumulate(s) if s.size else s
