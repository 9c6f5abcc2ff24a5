"""Studies: an experiment declared as data, the jobs it runs and the table it makes of their
records; the harness runs, resumes and parallelises it (nevergrad's experiments are the model).

A :class:`Study` holds job specs (:class:`~ffgym.benchmarks.harness.suites.JobSpec`) and a
function of their :class:`~ffgym.benchmarks.analysis.jobresult.JobResult` records;
:func:`run_study` runs the jobs not yet in the results folder (the sweep's resume) and hands the
records of this study's jobs to the table.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ffgym.benchmarks.analysis.jobresult import JobResult
from ffgym.benchmarks.analysis.results import load_results
from ffgym.benchmarks.harness.isolation import Isolation
from ffgym.benchmarks.harness.suites import JobSpec
from ffgym.benchmarks.harness.sweep import run_sweep


@dataclass(frozen=True)
class Study:
    """The jobs of an experiment and its table of their records (Markdown or text)."""

    name: str
    jobs: tuple[JobSpec, ...]
    table: Callable[[Sequence[JobResult]], str]


def run_study(
    study: Study,
    out: Path,
    *,
    workers: int = 1,
    progress: bool = False,
    isolation: Isolation | None = None,
) -> str:
    """Run the study's jobs into ``out`` (finished ones are kept: a rerun resumes) and return
    its table of their records."""
    run_sweep(
        list(study.jobs),
        Path(out),
        workers=workers,
        resume=True,
        progress=progress,
        isolation=isolation,
    )
    ids = {j.job_id for j in study.jobs}
    return study.table([r for r in load_results([Path(out)]) if r.job_id in ids])
