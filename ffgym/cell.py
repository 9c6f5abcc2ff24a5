"""A robot cell: one task on one plant, with the nominal model a user has next to it.

This is the object the CLI, the environments and the harness share: it builds (and caches) the
reference, the plant and the nominal model, and executes feedforward signals. Tuners never get a
cell: the benchmark hands them a :class:`~ffgym.tuning.TaskView` (see
:mod:`ffgym.trials`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

from ffgym.config import (
    ControllerConfig,
    Interface,
    RobotSpec,
    Scenario,
    exact_seconds,
    get_scenario,
    load_robot,
)
from ffgym.feedforward import fixed_feedforward
from ffgym.nominal import NominalModel
from ffgym.plant import Plant
from ffgym.record import FeedforwardSignals, Reference, RunRecord
from ffgym.tasks import Task, get_task


@lru_cache(maxsize=32)
def _plant(
    robot: RobotSpec, scenario: Scenario, controller: ControllerConfig, plant_seed: int | None
) -> Plant:
    # the servo is tuned on the cell's own nominal model, not on a second copy of it
    return Plant(robot, scenario, controller, plant_seed, _nominal(robot, scenario, plant_seed))


@lru_cache(maxsize=32)
def _nominal(robot: RobotSpec, scenario: Scenario, plant_seed: int | None) -> NominalModel:
    return NominalModel.for_scenario(robot, scenario, plant_seed)


@lru_cache(maxsize=32)
def _reference(
    task: Task,
    robot: RobotSpec,
    scenario: Scenario,
    controller: ControllerConfig,
    plant_seed: int | None,
) -> Reference:
    # a sweep runs every tuner on each (task, draw): one IK along the path for all of them
    # (references are immutable; the key is everything Task.reference reads)
    return task.reference(_nominal(robot, scenario, plant_seed), controller)


@dataclass
class RobotCell:
    """One task on one robot cell: the task, the plant scenario, the controller configuration
    (rates, gains, interface) and the robot, on one plant draw of the scenario's family.

    Build it with :meth:`make`; it builds its reference (IK of the path on the servo grid), its
    nominal model (what a user identified) and its plant (the true robot) on first use and
    keeps them (plants and nominal models are cached per robot, scenario and draw). Executing
    feedforward signals (:meth:`run`) is one plant run; the harness counts them, a cell does
    not. Tuners never hold a cell: they get a :class:`~ffgym.tuning.TaskView`.
    """

    task: Task
    scenario: Scenario
    controller: ControllerConfig
    robot: RobotSpec
    plant_seed: int | None = None  # which draw of the scenario's family; None: reference draw

    @classmethod
    def make(
        cls,
        task: Task | str,
        scenario: Scenario | str = "default",
        interface: Interface | None = None,
        robot: RobotSpec | str | None = None,
        plant_seed: int | None = None,
        **controller_overrides: object,
    ) -> RobotCell:
        """A cell of ``task`` (a :class:`~ffgym.tasks.Task` or a named task) on ``scenario`` and
        ``robot`` (names or objects), with the task's controller configuration;
        ``interface`` overrides its interface, ``controller_overrides`` other fields of
        :class:`~ffgym.config.ControllerConfig` (e.g. ``servo_dt``); ``plant_seed``: which
        draw of the scenario's plant family (None: its reference draw). Bad names raise a
        one-line :class:`~ffgym.errors.ConfigError`."""
        t = get_task(task) if isinstance(task, str) else task
        sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
        if robot is None:  # the robot the task is written for (``Task.robot``)
            robot = t.robot
        rb = load_robot(robot) if isinstance(robot, str) else robot
        cfg = t.controller_config()
        changes = dict(controller_overrides)
        if sc.physics_substeps and "physics_dt" not in changes:
            changes["physics_dt"] = exact_seconds(cfg.servo_dt / sc.physics_substeps)
        if interface is not None:
            changes["interface"] = interface
        if changes:
            cfg = cfg.replace(**changes)
        return cls(task=t, scenario=sc, controller=cfg, robot=rb, plant_seed=plant_seed)

    @property
    def interface(self) -> Interface:
        """The signals the controller accepts: ``position``, ``velocity``, ``torque+velocity``."""
        return self.controller.interface

    @property
    def nominal(self) -> NominalModel:
        """The nominal model a user has (identified parameters of this draw; Pinocchio)."""
        return _nominal(self.robot, self.scenario, self.plant_seed)

    @property
    def plant(self) -> Plant:
        """The true plant of this draw (MuJoCo and the servo kernel; its servo tuned on the
        nominal model)."""
        return _plant(self.robot, self.scenario, self.controller, self.plant_seed)

    @cached_property
    def reference(self) -> Reference:
        """The task's reference on this cell's controller grid, built once per task, robot,
        scenario, controller and draw in a process (IK along the path costs ~0.1-0.4 s;
        references are immutable)."""
        try:
            return _reference(
                self.task, self.robot, self.scenario, self.controller, self.plant_seed
            )
        except TypeError:  # a task with unhashable fields (a user's own): built for this cell
            return self.task.reference(self.nominal, self.controller)

    def signals(self, mode: str) -> FeedforwardSignals:
        """The signals of a fixed feedforward mode on this cell: ``none``, ``standard`` (unity
        velocity feedforward, the factory default) or ``model`` (nominal inverse dynamics)."""
        return fixed_feedforward(mode, self.interface, self.reference, self.nominal)

    def run(self, ff: FeedforwardSignals | str = "standard", seed: int = 0) -> RunRecord:
        """Execute the path once with ``ff`` (signals, or a mode of :meth:`signals`) and noise
        ``seed``: the :class:`~ffgym.record.RunRecord` (commands, measured and true motion,
        torques, fault). Unchecked: the trial loop (:mod:`ffgym.trials`) checks signals against
        the interface and its limits first."""
        sig = self.signals(ff) if isinstance(ff, str) else ff
        return self.plant.run(self.reference, sig, seed)
