"""Tasks: Cartesian paths, their speed profiles, the joint references they give, the named paper
tasks and task files.

- :mod:`~ffgym.tasks.geometry`: line, arc and spline segments, :class:`CartesianPath`, the TCP
  :class:`Orientation` along a path, sampled paths from CSV files;
- :mod:`~ffgym.tasks.profile`: the jerk-limited speed profile (:func:`plan_motion`);
- :mod:`~ffgym.tasks.task`: :class:`Task` and its joint reference (IK on the nominal model);
- :mod:`~ffgym.tasks.catalogue`: the named tasks (:data:`TASKS`, :func:`get_task`);
- :mod:`~ffgym.tasks.taskfile`: task files (TOML) and the task tables of suite files.

Suite files (training entries, tuners, objectives) are read one layer up, by the harness
(:mod:`ffgym.benchmarks.harness.suitefile`).
"""

from ffgym.tasks.catalogue import PERIODIC_MEASURE, PERIODS, TASKS, get_task
from ffgym.tasks.geometry import (
    Arc,
    CartesianPath,
    Line,
    Orientation,
    Segment,
    Spline,
    Vec,
    chain,
    circle,
    line,
    polyline,
    read_path_csv,
    spline,
)
from ffgym.tasks.profile import Motion, plan_motion
from ffgym.tasks.task import PathKind, Plane, Task, custom_task, measure_error
from ffgym.tasks.taskfile import PATH_KINDS, build_task, load_task_file, task_definition
from ffgym.tasks.validate import read_toml

__all__ = [
    "PATH_KINDS",
    "PERIODIC_MEASURE",
    "PERIODS",
    "TASKS",
    "Arc",
    "Line",
    "Motion",
    "Orientation",
    "CartesianPath",
    "PathKind",
    "Plane",
    "Segment",
    "Spline",
    "Task",
    "Vec",
    "build_task",
    "chain",
    "circle",
    "custom_task",
    "get_task",
    "line",
    "load_task_file",
    "measure_error",
    "plan_motion",
    "polyline",
    "read_path_csv",
    "read_toml",
    "spline",
    "task_definition",
]
