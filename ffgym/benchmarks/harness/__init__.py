"""The harness: runs jobs and writes their records (the job spec, suites, suite files, the
sweep, studies, isolation). Experiments and the commands use the names exported here."""

from ffgym.benchmarks.harness.isolation import Isolation
from ffgym.benchmarks.harness.jobs import job_seeds, make_cell, validate
from ffgym.benchmarks.harness.study import Study, run_study
from ffgym.benchmarks.harness.suitefile import (
    GENERALIZATION_HELDOUT,
    PAPER_OBJECTIVE,
    SUITES,
    get_suite,
    load_suite_file,
)
from ffgym.benchmarks.harness.suites import (
    SUMMARY_METRICS,
    Condition,
    JobSpec,
    Suite,
    SuiteEntry,
    TunerChoice,
    expand,
    tuner_args,
)
from ffgym.benchmarks.harness.sweep import (
    FAULT_IMPROVEMENT,
    FAULT_SCORE,
    TRIAL_METRICS,
    SweepOutcome,
    evaluation,
    run_job,
    run_sweep,
)

__all__ = [
    "FAULT_IMPROVEMENT",
    "FAULT_SCORE",
    "GENERALIZATION_HELDOUT",
    "PAPER_OBJECTIVE",
    "SUITES",
    "SUMMARY_METRICS",
    "TRIAL_METRICS",
    "Condition",
    "Isolation",
    "JobSpec",
    "Suite",
    "Study",
    "SuiteEntry",
    "SweepOutcome",
    "TunerChoice",
    "evaluation",
    "expand",
    "get_suite",
    "job_seeds",
    "load_suite_file",
    "make_cell",
    "run_job",
    "run_study",
    "run_sweep",
    "tuner_args",
    "validate",
]
