"""Results on disk: one JSON file per finished job, written atomically, and derived CSV tables.

Layout of a results directory ``DIR``::

    DIR/sweep.json          what was asked (suite, tuners, seeds, budget) and the job ids
    DIR/jobs/<job_id>.json  one finished job (schema ``ffgym.bench.job/2``, below)
    DIR/trials.csv          per-trial table of all jobs (derived; rewritten after a sweep)
    DIR/summary.csv         per-job x evaluation-condition table (derived)

A job file is written to a temporary name in the same folder and renamed with ``os.replace``,
so a killed sweep leaves either the complete file or none; temporary names start with ``.`` and
are never read. A job file that exists but does not parse or lacks fields is an error naming the
file (:class:`~ffgym.errors.ResultsError`), never skipped. In memory a job file is a
:class:`~ffgym.benchmarks.analysis.jobresult.JobResult` (:func:`load_results`), the one
reader, and :func:`write_job` writes one.

Job file (``ffgym.bench.job/2``): the fields of
:class:`~ffgym.benchmarks.analysis.jobresult.JobResult` and of the records it holds, in their
order (the record is the schema; docs/harness.md lists it, generated from the record).

Metric units: mrad for ``rmse`` and ``joint_rmse_mrad``, mm for the ``*_mm`` metrics, s for
``wall_s`` and ``settling_time_s``. Everything except the ``wall_s`` columns is bit-identical
when a job is rerun with the same plant salt. Files of the legacy schema
``ffgym.bench.job/1`` (before the benchmark rules) still load; ``JobResult.is_legacy`` tells them
apart and reports mark them for regeneration.
"""

from __future__ import annotations

import json
import math
import os
import secrets
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from ffgym.benchmarks.analysis.jobresult import (
    JOB_SCHEMA,
    LEGACY_JOB_SCHEMAS,
    JobResult,
    as_results,
    read_json,
)
from ffgym.benchmarks.analysis.manifest import verify
from ffgym.errors import ConfigError, ResultsError

__all__ = [
    "CHECK_SCHEMA",
    "JOB_SCHEMA",
    "LEGACY_JOB_SCHEMAS",
    "SWEEP_SCHEMA",
    "JobResult",
    "ResultsError",
    "as_results",
    "atomic_write_text",
    "finished_ids",
    "job_path",
    "load_results",
    "read_json",
    "summary_table",
    "trials_table",
    "write_job",
    "write_json",
    "write_tables",
]

SWEEP_SCHEMA = "ffgym.bench.sweep/1"
CHECK_SCHEMA = "ffgym.bench.check/1"


def _clean(obj: Any) -> Any:
    """JSON-safe: NaN/inf become null (JSON has no NaN), numpy scalars become Python ones."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def writable_folder(folder: Path | str, what: str) -> Path:
    """``folder`` as a Path if it is a folder or does not exist yet; a ConfigError (one line)
    if it names a file, before anything is run or written (the file is left as it is)."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ConfigError(f"{what} {folder} is a file, not a folder: name a new or existing folder")
    return folder


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so that readers see the old file or the whole new one.

    The file gets the permissions of any new file of the user (0666 less the umask, e.g. 0644
    under umask 022), not the 0600 of :func:`tempfile.mkstemp`: a shared results folder stays
    readable."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:
        tmp = str(path.parent / f".{path.name}.{secrets.token_hex(6)}.tmp")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            break
        except FileExistsError:  # pragma: no cover - 48 random bits collided
            continue
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_json(path: Path, obj: Any) -> None:
    atomic_write_text(path, json.dumps(_clean(obj), indent=1, allow_nan=False) + "\n")


def job_path(out: Path, job_id: str) -> Path:
    return Path(out) / "jobs" / f"{job_id}.json"


def job_text(result: JobResult) -> str:
    """The text of a job file: the record's keys in the record's order."""
    return json.dumps(_clean(result.to_json()), indent=1, allow_nan=False) + "\n"


def write_job(
    out: Path, result: JobResult, before: Callable[[Path, str], None] | None = None
) -> Path:
    """Write one job file (:func:`job_text`); ``before(path, text)`` is called first (the
    sweep's manifest records the file's digest before the file exists)."""
    text = job_text(result)
    p = job_path(out, result.job_id)
    if before is not None:
        before(p, text)
    atomic_write_text(p, text)
    return p


def finished_ids(out: Path) -> set[str]:
    """Job ids with a file in ``out/jobs`` (each is parsed: a corrupt file is an error). Jobs
    of a legacy schema, and jobs that ran on an earlier definition of one of their tasks or
    of their controllers (:attr:`JobResult.changed_definitions`), are not finished: a resume
    reruns (and overwrites) them."""
    folder = Path(out) / "jobs"
    if not folder.is_dir():
        return set()
    verify(out)
    jobs = [JobResult.load(p) for p in sorted(folder.glob("[!.]*.json"))]
    return {j.job_id for j in jobs if not j.is_legacy and not j.changed_definitions}


def load_results(dirs: Iterable[Path]) -> list[JobResult]:
    """All job results of one or more results directories, by job id (merged; a job id present
    in two directories with different numbers is an error, identical copies count once)."""
    seen: dict[str, tuple[Path, JobResult]] = {}
    any_dir = False
    for d in dirs:
        d = Path(d)
        if not d.is_dir():
            raise ResultsError(f"results directory {d} does not exist")
        any_dir = True
        folder = d / "jobs"
        files = sorted(folder.glob("[!.]*.json")) if folder.is_dir() else []
        if not files:
            raise ResultsError(
                f"results directory {d} has no job results (expected {folder}/*.json)"
            )
        verify(d)  # a job file changed since the sweep wrote it is refused
        for p in files:
            job = JobResult.load(p)
            if job.job_id in seen:
                prev_path, prev = seen[job.job_id]
                if _numbers(prev.to_json()) != _numbers(job.to_json()):
                    raise ResultsError(
                        f"job {job.job_id} is in {prev_path} and {p} with different numbers"
                    )
                continue
            seen[job.job_id] = (p, job)
    if not any_dir:
        raise ResultsError("no results directory given")
    return [j for _, j in sorted(seen.values(), key=lambda pj: pj[1].job_id)]


def _numbers(job: Mapping[str, Any]) -> Any:
    """A job without its wall times and versions (what must be identical between reruns)."""
    j = {k: v for k, v in job.items() if k not in ("wall_s", "stack")}
    j["trials"] = [{k: v for k, v in t.items() if k != "wall_s"} for t in job["trials"]]
    return j


# --------------------------------------------------------------------------- tables

_JOB_COLS = ("job_id", "suite", "robot", "task", "tuner", "seed", "budget", "objective")
_Jobs = Iterable[JobResult]


def summary_table(jobs: _Jobs) -> pd.DataFrame:
    """One row per job and evaluation condition: tuned and standard metrics, improvement %."""
    rows = []
    for j in as_results(jobs):
        base: dict[str, Any] = {k: getattr(j.job, k) for k in _JOB_COLS}
        base.update(
            parametrization=j.parametrization,
            status=j.status,
            error=j.error,
            n_runs=j.n_runs,
            best_trial_score=min((t.score for t in j.trials if t.score is not None), default=None),
        )
        if not j.ok:
            rows.append(base)
            continue
        for e in j.evals:
            r = dict(base)
            r.update(
                condition=e.condition,
                eval_task=e.task,
                eval_robot=e.robot,
                split=e.split,
                eval_seed=e.seed,
                fault=e.fault,
            )
            for m, v in e.tuned.items():
                if m != "fault":
                    r[m] = v
            for m, v in e.standard.items():
                if m != "fault":
                    r[f"std_{m}"] = v
            for m, v in e.improvement_pct.items():
                r[f"imp_{m}"] = v
            for m, v in (e.measured.tuned if e.measured else {}).items():
                if m not in ("fault", "joint_rmse_mrad"):
                    r[f"meas_{m}"] = v
            rows.append(r)
    return pd.DataFrame(rows)


def trials_table(jobs: _Jobs) -> pd.DataFrame:
    """One row per plant run: job columns, the run's own task (``run_task``), score, metrics."""
    rows = []
    for j in as_results(jobs):
        for t in j.trials:
            r: dict[str, Any] = {k: getattr(j.job, k) for k in _JOB_COLS}
            r["parametrization"] = j.parametrization
            r["run_task"] = t.task
            r.update(
                {
                    k: v
                    for k, v in t.to_json().items()
                    if k not in ("task", "joint_rmse_mrad", "measured")
                }
            )
            for k, v in (t.measured or {}).items():
                r[f"meas_{k}"] = v
            for i, v in enumerate(t.metrics.get("joint_rmse_mrad") or []):
                r[f"joint{i + 1}_rmse_mrad"] = v
            rows.append(r)
    return pd.DataFrame(rows)


def write_tables(out: Path, jobs: _Jobs) -> None:
    """Rewrite ``trials.csv`` and ``summary.csv`` of ``out`` from its job files (atomically)."""
    results = as_results(jobs)
    atomic_write_text(Path(out) / "trials.csv", trials_table(results).to_csv(index=False))
    atomic_write_text(Path(out) / "summary.csv", summary_table(results).to_csv(index=False))
