"""Pieces shared by the ffgym environments: task cells, the task descriptor, action checks,
the plant version a trained model records and the check of it against a job's."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Sequence as SequenceABC
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ffgym.cell import RobotCell
from ffgym.config import CONTROLLERS, Interface, RobotSpec, Scenario, get_scenario, load_robot
from ffgym.errors import ConfigError
from ffgym.metrics import all_metrics
from ffgym.parametrizations import Parametrization, for_cell
from ffgym.provenance import engine_version
from ffgym.record import MeasuredRun, RunRecord
from ffgym.tasks import Task, load_task_file
from ffgym.trials import FAULT_SCORE, fault_score

if TYPE_CHECKING:
    from ffgym.tuning import TaskView

KINDS = ("line", "circle", "polyline", "composite")
PLANES = ("horizontal", "vertical", "other")


def task_list(task: str | Task | SequenceABC[str | Task]) -> list[str | Task]:
    if isinstance(task, (str, Task)):
        return [task]
    tasks = list(task)
    if not tasks:
        raise ConfigError("task list is empty")
    return tasks


def task_files(
    files: str | Path | SequenceABC[str | Path],
) -> tuple[list[str | Task], str | None]:
    """The tasks of one task file or a list of them (:func:`ffgym.tasks.load_task_file`) and
    the robot they name (None: none does); files naming different robots are refused."""
    paths = [files] if isinstance(files, (str, Path)) else list(files)
    if not paths:
        raise ConfigError("task_file list is empty")
    tasks: list[str | Task] = []
    robots: set[str] = set()
    for f in paths:
        task, robot = load_task_file(f)
        tasks.append(task)
        if robot is not None:
            robots.add(str(robot))
    if len(robots) > 1:
        raise ConfigError(
            f"the task files name different robots ({', '.join(sorted(robots))}); pass robot=..."
        )
    return tasks, (robots.pop() if robots else None)


@dataclass(frozen=True)
class TaskSlot:
    """One task of an env: its cell, parametrisation and descriptor observation."""

    cell: RobotCell
    param: Parametrization
    descriptor: np.ndarray


def descriptor_names(n_joints: int = 6) -> tuple[str, ...]:
    """Names of the task descriptor entries of an ``n_joints``-axis robot (12 + 2 n)."""
    return (
        *(f"kind_{k}" for k in KINDS),
        *(f"plane_{p}" for p in PLANES),
        "size_m",
        "speed_m_s",
        "payload_kg",
        "duration_s",
        "ipo_dt_s",
        *(f"peak_qd_j{j + 1}_rad_s" for j in range(n_joints)),
        *(f"peak_qdd_j{j + 1}_rad_s2" for j in range(n_joints)),
    )


def descriptor_high(n_joints: int = 6) -> np.ndarray:
    """Upper bounds of the descriptor entries (lower bound 0); values are clipped into the box."""
    return np.array(
        [1.0] * 7 + [5.0, 5.0, 100.0, 120.0, 0.1] + [20.0] * n_joints + [500.0] * n_joints
    )


#: the descriptor of a 6-axis robot (24 entries; the committed RL models were trained on it)
DESCRIPTOR_NAMES: tuple[str, ...] = descriptor_names(6)
DESCRIPTOR_HIGH = descriptor_high(6)


def descriptor(cell: RobotCell | TaskView) -> np.ndarray:
    """Task descriptor (see :func:`descriptor_names`): what a user knows before running (of a
    cell, or of the :class:`~ffgym.tuning.TaskView` a tuner gets: the same numbers)."""
    t, ref = cell.task, cell.reference
    kind = np.array([t.kind == k for k in KINDS], float)
    plane = np.array([t.plane == p for p in PLANES], float)
    n = ref.n_joints
    x = np.concatenate(
        [
            kind,
            plane,
            [
                t.size,
                t.speed,
                cell.nominal.robot.payload.mass,
                float(ref.t[-1]),
                cell.controller.ipo_dt,
            ],
            np.max(np.abs(ref.qd), axis=0),
            np.max(np.abs(ref.qdd), axis=0),
        ]
    )
    return np.clip(x, 0.0, descriptor_high(n)).astype(np.float32)


def make_slots(
    tasks: list[str | Task],
    scenario: str | Scenario,
    interface: Interface | None,
    parametrization: str,
    parametrization_kwargs: dict[str, Any] | None,
    robot: str | RobotSpec | None,
) -> list[TaskSlot]:
    slots = []
    for t in tasks:
        cell = RobotCell.make(t, scenario=scenario, interface=interface, robot=robot)
        p = for_cell(parametrization, cell, **(parametrization_kwargs or {}))
        slots.append(TaskSlot(cell=cell, param=p, descriptor=descriptor(cell)))
    axes = {s.cell.robot.n for s in slots}
    if len(axes) > 1:
        raise ConfigError("the tasks run on robots with different numbers of axes")
    ifaces = {s.cell.interface for s in slots}
    if len(ifaces) > 1:
        raise ConfigError(
            f"the tasks run on different controller interfaces ({', '.join(sorted(ifaces))}); "
            "pass interface=... so one action means the same on every task"
        )
    dims = {s.param.dim for s in slots}
    if len(dims) > 1:
        raise ConfigError(
            f"parametrization {parametrization!r} has a different size on each task "
            f"({sorted(dims)}); use one of fixed size (bspline, fir, precomp, vff-poly, "
            "tff-gain) for several tasks"
        )
    return slots


def check_action(action: Any, dim: int, names: list[str]) -> tuple[np.ndarray, bool]:
    """Normalised action -> float64 vector clipped to [-1, 1] and whether it was clipped.

    Raises ``ValueError`` naming non-finite entries (index and parameter name).
    """
    a = np.asarray(action, dtype=float).reshape(-1)
    if a.shape != (dim,):
        raise ValueError(f"action must have {dim} entries, got {a.size}")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        which = ", ".join(f"{i} ({names[i]}) = {a[i]}" for i in bad[:8])
        more = f" and {bad.size - 8} more" if bad.size > 8 else ""
        raise ValueError(f"action has non-finite entries: {which}{more}")
    c = np.clip(a, -1.0, 1.0)
    return c, bool(np.any(c != a))


def run_info(rec: RunRecord | MeasuredRun) -> dict[str, Any]:
    """Every metric of :func:`ffgym.metrics.all_metrics` plus fault flags."""
    info: dict[str, Any] = all_metrics(rec)
    info["fault_time"] = rec.fault_time
    info["faulted"] = rec.fault is not None
    return info


def finite_reward(rec: RunRecord | MeasuredRun | None, value: float) -> float:
    """-objective, or ``-FAULT_SCORE`` (:data:`ffgym.trials.FAULT_SCORE`, the harness's score of
    such a run) if the run faulted, was refused (``rec`` None) or is not finite: minus
    :func:`ffgym.trials.fault_score`, the harness's score of a trial."""
    if rec is None:
        return -FAULT_SCORE
    return -fault_score(rec, lambda _: value)


# --------------------------------------------------------------------------- plant version


def plant_version(scenario: str | Scenario, robot: str | RobotSpec) -> dict[str, str]:
    """Which plant family a model is trained on: ``{"scenario": name, "robot": name, "hash":
    sha256, "engine": MuJoCo's version}``. The hash covers every field of the :class:`~ffgym.config.Scenario` (its
    definition, not only its name: ``default`` has changed between releases), the robot's drive
    data, payload, pose and mount, its URDF's bytes, and every named controller configuration
    (:data:`~ffgym.config.CONTROLLERS`: the tasks' servos, a model's training paths run on
    several). ``engine``: the physics engine's version, which moves every plant number (a model
    trained on another engine is stale). Not covered: the plant's code (the model's
    ``meta.json`` records the ffgym version beside it)."""
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    rb = load_robot(robot) if isinstance(robot, str) else robot
    definition = {
        "scenario": dataclasses.asdict(sc),
        "drives": dataclasses.asdict(rb.drives),
        "payload": dataclasses.asdict(rb.payload),
        "home": rb.home,
        "tool_rotation": rb.tool_rotation,
        "mount": rb.mount,
        "rated_speed": rb.rated_speed,
        "tcp_frame": rb.tcp_frame,
        "controllers": {k: dataclasses.asdict(c) for k, c in sorted(CONTROLLERS.items())},
    }
    h = hashlib.sha256(json.dumps(definition, sort_keys=True, default=str).encode())
    h.update(Path(rb.urdf).read_bytes())
    return {
        "scenario": sc.name,
        "robot": rb.name,
        "hash": h.hexdigest(),
        "engine": engine_version(),
    }


class StalePlantWarning(UserWarning):
    """A learned model (an RL policy, the zero-shot network) trained on another plant than the
    job's: see :func:`plant_mismatch`."""


def plant_mismatch(
    recorded: object, scenario: str, robot: str | RobotSpec, retrain: str
) -> str | None:
    """Why the plant a model was trained on (``recorded``: the :func:`plant_version` its file
    holds) is not today's ``scenario`` on ``robot``, or None if it is the same. ``retrain``:
    the command the message names."""
    try:
        now = plant_version(scenario, robot)
    except ConfigError:  # the scenario name is gone
        name = robot if isinstance(robot, str) else robot.name
        now = {"scenario": scenario, "robot": name, "hash": "unknown scenario"}
    if not isinstance(recorded, dict) or "hash" not in recorded:
        return (
            f"the model records no plant version; today's is {now['scenario']} on "
            f"{now['robot']} ({now['hash'][:12]})"
        )
    engine = recorded.get("engine")  # files from before 0.6 record none: not compared
    if recorded.get("hash") == now["hash"] and engine in (None, now.get("engine")):
        return None
    if recorded.get("hash") == now["hash"]:
        return (
            f"trained on MuJoCo {engine}, this process runs {now.get('engine')}: the plant's "
            f"numbers differ between engines; retrain it ({retrain})"
        )
    return (
        f"trained on plant {recorded.get('scenario')} on {recorded.get('robot', 'ffr14')} "
        f"({str(recorded.get('hash'))[:12]}), today's is {now['scenario']} on {now['robot']} "
        f"({now['hash'][:12]}): retrain it ({retrain})"
    )
