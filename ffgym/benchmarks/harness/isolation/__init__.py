"""A job's tuner in its own process: the benchmark holds against a tuner that looks around,
patches, hangs or crashes.

With isolation (``ffgym bench --isolate``; the default for every tuner that is not one of
ffgym's registered tuners and for every job under a private plant salt) the harness drives an
:class:`IsolatedTuner`, a proxy :class:`~ffgym.tuning.Tuner`: the harness's
:class:`~ffgym.trials.TrialRunner` keeps the plant, the salt, the budget and the result files,
and the tuner's code runs only in a child process (:mod:`.child`) that receives over a socket
what the contract gives a tuner and sends back trials, best parameters and feedforwards as JSON
and plain arrays (:mod:`.wire`). What the child gets, how it is limited and contained:
:mod:`.config`; the threat model: ``docs/benchmark-rules.md``.
"""

from ffgym.benchmarks.harness.isolation.config import (
    DEFAULT_JOB_TIMEOUT_S,
    DEFAULT_MEMORY_MB,
    DEFAULT_TIMEOUT_S,
    Isolation,
    namespace_prefix,
)
from ffgym.benchmarks.harness.isolation.process import TunerProcessError
from ffgym.benchmarks.harness.isolation.proxy import (
    IsolatedTuner,
    isolated_class,
    start_tuner,
)

__all__ = [
    "DEFAULT_JOB_TIMEOUT_S",
    "DEFAULT_MEMORY_MB",
    "DEFAULT_TIMEOUT_S",
    "IsolatedTuner",
    "Isolation",
    "TunerProcessError",
    "isolated_class",
    "namespace_prefix",
    "start_tuner",
]
