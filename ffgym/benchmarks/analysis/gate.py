"""The benchmark-CI gate: committed numbers (:func:`write_check`) and the check of a new sweep
against them (:func:`gate`, :func:`check`; ``ffgym bench --check FILE``).

A check file (schema ``ffgym.bench.check/1``) holds one entry per (suite, robot, task,
evaluation condition, tuner, budget): the mean tuned objective over the job seeds, the number of
seeds and a relative tolerance. The gate **fails closed**: an entry passes only when every one
of its jobs is in the run and finished, every evaluation on its condition ran cleanly (not
refused, not faulted, applicable) with a finite value, and the mean is within the tolerance.
Everything else is one failing line naming the entry and why:

* ``MISSING``: no job of the entry is in the run, or fewer seeds than committed (allowed only
  with ``allow_missing``, ``--allow-missing``: a partial check; the entries present are
  compared, over the seeds present);
* ``JOB-FAILED``: a job of the entry ended with ``status: error``;
* ``REFUSED`` / ``FAULTED``: an evaluation of the tuned feedforward was refused by the
  controller or stopped by a fault (a stopped run has *smaller* metrics: never a pass);
* ``NOT-APPLICABLE``: the tuner no longer serves the condition (``status: n/a``);
* ``NO-EVALUATION``: a finished job has no evaluation on the entry's condition;
* ``NOT-FINITE``: a value (or the committed value) is NaN, infinite or null;
* ``REGRESSION``: the mean exceeds the committed value by more than the tolerance.

:func:`write_check` writes entries only for what the gate would pass on the same jobs: a group
with a failed job, or an evaluation that is refused, faulted, not applicable or not finite, gets
no entry (e.g. the ``none`` controller on the position interface, refused by design).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ffgym.benchmarks.analysis.jobresult import Evaluation, JobResult, as_results
from ffgym.benchmarks.analysis.results import CHECK_SCHEMA, read_json, write_json
from ffgym.benchmarks.analysis.tables import objective_metric
from ffgym.config import DEFAULT_ROBOT, robot_label
from ffgym.errors import ConfigError, ResultsError

_Jobs = Iterable[JobResult]
#: (suite, robot, task, tuner, budget): the jobs of one entry, over seeds
_GroupKey = tuple[str, str, str, str, int]
#: (suite, robot, task, condition, tuner, budget, metric): one entry
_EntryKey = tuple[str, str, str, str, str, int, str]

#: the kinds of failing line, in the order one entry is examined
KINDS = (
    "JOB-FAILED",
    "NO-EVALUATION",
    "NOT-APPLICABLE",
    "REFUSED",
    "FAULTED",
    "NOT-FINITE",
    "MISSING",
    "REGRESSION",
)


@dataclass(frozen=True)
class Failure:
    """One failing entry: its ``kind`` (one of :data:`KINDS`), the entry, and why."""

    kind: str
    entry: str  # "cma-es on linear/train (smoke, ffr14, budget 6)"
    why: str

    @property
    def line(self) -> str:
        return f"{self.kind} {self.entry}: {self.why}"


@dataclass(frozen=True)
class CheckOutcome:
    """The gate's verdict on a run: ``entries`` in the check file, ``compared`` (entries whose
    jobs are in the run), ``failures`` (one per failing entry), ``missing`` (entries absent
    from the run that ``allow_missing`` let pass)."""

    entries: int
    compared: int
    failures: tuple[Failure, ...]
    missing: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.failures

    def summary(self, path: Path | str) -> str:
        """One line: what was compared and what failed, by kind."""
        text = f"check {path}: {self.compared} of {self.entries} entries compared"
        if self.missing:
            text += f" ({len(self.missing)} missing, allowed by --allow-missing)"
        text += f", {len(self.failures)} failed"
        if self.failures:
            counts = {k: sum(f.kind == k for f in self.failures) for k in KINDS}
            text += ": " + ", ".join(f"{n} {k.lower()}" for k, n in counts.items() if n)
        return text


def _group_key(j: JobResult) -> _GroupKey:
    s = j.job
    return (s.suite, s.robot, s.task, s.tuner, s.budget)


def _problem(e: Evaluation | None, metric: str) -> tuple[str, str] | None:
    """(kind, why) if an evaluation cannot be gated on, else None."""
    if e is None:
        return "NO-EVALUATION", "no evaluation on this condition"
    if not e.applicable:
        return "NOT-APPLICABLE", f"the condition is not applicable ({e.reason})"
    fault = e.fault
    if fault is not None:
        if str(fault).startswith("refused:"):
            return "REFUSED", f"the evaluation was {fault}"
        return "FAULTED", f"the evaluation faulted: {fault}"
    v = e.tuned.get(metric)
    if v is None or not np.isfinite(float(v)):
        return "NOT-FINITE", f"{metric} = {v}"
    return None


def _by_group(jobs: list[JobResult]) -> dict[_GroupKey, list[JobResult]]:
    g: dict[_GroupKey, list[JobResult]] = defaultdict(list)
    for j in jobs:
        g[_group_key(j)].append(j)
    return g


def _clean_means(jobs: list[JobResult]) -> dict[_EntryKey, tuple[float, int]]:
    """Entry -> (mean tuned objective, seeds), for the groups the gate would pass as they are."""
    out: dict[_EntryKey, tuple[float, int]] = {}
    for (suite, robot, task, tuner, budget), js in _by_group(jobs).items():
        if not all(j.ok for j in js):
            continue
        om = objective_metric(js[0].job.objective)
        for cond in dict.fromkeys(e.condition for j in js for e in j.evals):
            evs = [j.evaluation(cond) for j in js]
            if any(_problem(e, om) for e in evs):
                continue
            vals = [float(e.tuned[om]) for e in evs if e is not None]
            out[(suite, robot, task, cond, tuner, budget, om)] = (float(np.mean(vals)), len(vals))
    return out


def _tuners(jobs: _Jobs) -> list[JobResult]:
    """The tuners' jobs: the oracle reference's are no benchmark entry (never gated)."""
    return [j for j in as_results(jobs) if not j.reference]


def write_check(jobs: _Jobs, path: Path, tolerance_pct: float) -> int:
    """Commit the current numbers: mean tuned objective per (suite, robot, task, condition,
    tuner, budget) with a relative tolerance, for every group the gate passes as it is (see
    the module docstring). Returns the number of entries."""
    if not (np.isfinite(tolerance_pct) and tolerance_pct >= 0):
        raise ConfigError(f"--tolerance must be a percentage >= 0, got {tolerance_pct}")
    entries = [
        {
            "suite": k[0],
            "robot": k[1],
            "task": k[2],
            "condition": k[3],
            "tuner": k[4],
            "budget": k[5],
            "metric": k[6],
            "value": v,
            "seeds": n,
            "tolerance_pct": tolerance_pct,
        }
        for k, (v, n) in sorted(_clean_means(_tuners(jobs)).items())
    ]
    write_json(path, {"schema": CHECK_SCHEMA, "entries": entries})
    return len(entries)


_Entries = list[tuple[_EntryKey, float, float, int | None, str]]


def read_check(path: Path) -> _Entries:
    """The entries of a check file (read before a sweep: :func:`gate` takes them)."""
    return _entries(path)


def _entries(path: Path) -> _Entries:
    d = read_json(path)
    if not isinstance(d, dict) or d.get("schema") != CHECK_SCHEMA or "entries" not in d:
        raise ResultsError(f"check file {path} is not of schema {CHECK_SCHEMA}")
    out = []
    for e in d["entries"]:
        try:
            key: _EntryKey = (
                e["suite"],
                e.get("robot", DEFAULT_ROBOT),  # check files older than the robot field: ffr14
                e["task"],
                e["condition"],
                e["tuner"],
                int(e["budget"]),
                e["metric"],
            )
            ref, tol = float(e["value"]), float(e["tolerance_pct"])
            seeds = None if e.get("seeds") is None else int(e["seeds"])
        except (KeyError, TypeError, ValueError, AttributeError):
            raise ResultsError(f"check file {path}: malformed entry {e!r}") from None
        if not (np.isfinite(tol) and tol >= 0):
            raise ResultsError(f"check file {path}: tolerance_pct {tol} of entry {e!r}")
        name = f"{key[4]} on {key[2]}/{key[3]} ({key[0]}, {robot_label(key[1])}, budget {key[5]})"
        out.append((key, ref, tol, seeds, name))
    return out


def _verdict(
    key: _EntryKey,
    ref: float,
    tol: float,
    seeds: int | None,
    js: list[JobResult],
    allow_missing: bool,
) -> tuple[str, str] | None:
    """(kind, why) of a failing entry whose jobs are ``js`` (not empty), else None."""
    cond, metric = key[3], key[6]
    failed = [j for j in js if not j.ok]
    if failed:
        return "JOB-FAILED", (
            f"{len(failed)} of {len(js)} job(s) failed, e.g. {failed[0].job_id}: {failed[0].error}"
        )
    vals = []
    for j in js:
        e = j.evaluation(cond)
        p = _problem(e, metric)
        if p is not None:
            return p[0], f"{p[1]} (job {j.job_id})"
        assert e is not None
        vals.append(float(e.tuned[metric]))
    if not np.isfinite(ref):
        return "NOT-FINITE", f"the committed {metric} is {ref}"
    if seeds is not None and len(js) < seeds and not allow_missing:
        return "MISSING", f"{len(js)} of the {seeds} committed seeds are in this run"
    new = float(np.mean(vals))
    limit = ref * (1 + tol / 100.0)
    if not np.isfinite(new):
        return "NOT-FINITE", f"{metric} mean = {new}"
    if new > limit:
        return "REGRESSION", (
            f"{metric} = {new:.4f}, committed {ref:.4f} + {tol:g} % = {limit:.4f}"
        )
    return None


def gate(
    jobs: _Jobs, path: Path, allow_missing: bool = False, entries: _Entries | None = None
) -> CheckOutcome:
    """Check ``jobs`` against the committed numbers in ``path`` (all metrics: lower is better;
    ``entries``: those of :func:`read_check`, read before the sweep). Fails closed, one
    :class:`Failure` per failing entry (module docstring). A check file none of whose entries
    is in the run is a :class:`~ffgym.errors.ConfigError` (the wrong file)."""
    entries = _entries(path) if entries is None else entries
    groups = _by_group(_tuners(jobs))
    failures: list[Failure] = []
    missing: list[str] = []
    compared = 0
    for key, ref, tol, seeds, name in entries:
        js = groups.get((key[0], key[1], key[2], key[4], key[5]), [])
        if not js:
            if allow_missing:
                missing.append(name)
            else:
                failures.append(Failure("MISSING", name, "no job of this entry is in the run"))
            continue
        compared += 1
        v = _verdict(key, ref, tol, seeds, js, allow_missing)
        if v is not None:
            failures.append(Failure(v[0], name, v[1]))
    if compared == 0:
        raise ConfigError(
            f"check file {path} has no entry for the jobs of this sweep "
            "(suite, robot, task, tuner and budget must match)"
        )
    return CheckOutcome(len(entries), compared, tuple(failures), tuple(missing))


def check(jobs: _Jobs, path: Path, allow_missing: bool = False) -> tuple[list[str], int]:
    """:func:`gate` as (one line per failing entry, number of entries compared)."""
    out = gate(jobs, path, allow_missing)
    return [f.line for f in out.failures], out.compared
