"""Deprecated, moved to :mod:`ffgym.tasks`; removed in 0.4.

Task files are read by :mod:`ffgym.tasks.taskfile`, suite files by
:mod:`ffgym.benchmarks.harness.suitefile`; both are re-exported here unchanged for code that still
imports ``ffgym.taskfile``.
"""

from __future__ import annotations

import warnings

from ffgym.benchmarks.harness.suitefile import GAIN_SCALES, load_suite_file
from ffgym.tasks.taskfile import PATH_KINDS, build_task, load_task_file, task_definition
from ffgym.tasks.validate import read_toml

__all__ = [
    "GAIN_SCALES",
    "PATH_KINDS",
    "build_task",
    "load_suite_file",
    "load_task_file",
    "read_toml",
    "task_definition",
]

warnings.warn(
    "ffgym.taskfile is deprecated, moved to ffgym.tasks (task files) and "
    "ffgym.benchmarks.harness.suitefile (suite files); removed in 0.4",
    DeprecationWarning,
    stacklevel=2,
)
