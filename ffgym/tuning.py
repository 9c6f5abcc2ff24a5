"""The tuner contract: what a tuner gets, what it may ask for, what it is told.

Write a tuner as a subclass of :class:`Tuner` and run it with
``ffgym bench --tuners package.module:Class``. The benchmark calls, in this order::

    tuner = Class(**settings)          # the job's settings as keywords (none: Class())
    tuner.setup(ctx)                   # ctx: TuningContext, once
    while ctx.runs_used < ctx.budget and not tuner.done():
        trial = tuner.ask()            # Trial: params of the parametrisation, or raw signals
        tuner.tell(trial, meas, score) # meas: MeasuredRun, score: objective of meas (lower = better)
    tuner.best()                       # final parameter vector (physical units)
    tuner.feedforward(view)            # the tuned signals for every evaluated task (TaskView)

``settings`` are the job's (``--tuner-arg NAME.KEY=VALUE``, a suite file's ``args``); the
harness builds every tuner of a sweep once before its first job, so a setting the class does not
take, or a value its ``__init__`` rejects with a ValueError or TypeError, stops the sweep there
with one line.

**What a tuner sees** (a user of the real robot has the same):

* :class:`TaskView` of the training task (``ctx.view``) and, in ``feedforward(view)``, of every
  evaluated task (training, held out, perturbed plant): the task (geometry, speed profile,
  description), its reference, the interface, the controller's published settings (rates,
  gains, fault limits), the signal limits (:class:`~ffgym.feedforward.Limits`: peak torque,
  joint speed, joint range) and the nominal model built from identified parameters only, with
  the gears' datasheet stiffness and damping and their tolerance on an elastic robot;
* ``ctx.budget`` and ``ctx.runs_used`` (plant runs, identification and excitation included);
* per trial, a :class:`~ffgym.record.MeasuredRun`: commands as applied, encoder positions and
  speeds, motor torque commands and measured motor torques, the fault, and an external TCP
  measurement only in suites that grant one. The score is the job's objective computed from
  that measurement (``ctx.objective_source`` says from what: encoder FK or tracker).

**What a tuner never gets**: a :class:`~ffgym.cell.RobotCell`, the plant, the scenario, true
parameters, true motion, noise or plant seeds. The plant a job is scored on is a hidden draw of
its scenario's family (``docs/benchmark-rules.md``). ``ctx.seed`` is for the tuner's own random
choices only.

**What a tuner may run**: only trials it asks for, each counted against the budget and logged.
A trial runs on the training task (``Trial.task`` None) or on one of the identification /
excitation tasks the suite declares (``ctx.trial_tasks``; their views: ``ctx.task_view(name)``).
Each interface accepts only its own signals within the published limits
(:func:`~ffgym.feedforward.check_signals`): ``position`` q_c only (the controller derives its
own velocity feedforward, :func:`~ffgym.feedforward.position_vff`), ``velocity`` q_c and v_ff,
``torque+velocity`` all three. A trial that breaks a rule is refused: it costs one run of the
budget, is logged with its reason, and the tuner is told a ``MeasuredRun`` without samples whose
``fault`` starts with ``refused:``. The evaluated feedforward is checked the same way (a refused
evaluation counts as a faulted one).

**Declared contract** (class attributes, read by the harness as declared, never guessed):

* ``name``: the registry name;
* ``parametrization``: default parametrisation name (the job may override it);
* ``needs_parametrization``: False if the tuner asks only raw-signal trials and builds its own
  signals (the harness then does not require ``ctx.parametrization``);
* ``train_runs``: plant runs spent before the job (offline training, e.g. an RL policy), or
  None; reported beside the job's own runs;
* ``description``: one line for ``ffgym tuners`` (default: the docstring's first line);
* ``interfaces``: the interfaces it can tune (empty: any the parametrisation fits); a job on
  another interface is refused before the sweep starts;
* ``needs_trial_tasks``: tasks it runs trials on besides the training task (e.g. a universal
  training path); a job whose suite declares none of them is refused before the sweep starts;
* ``serves_heldout_tasks``: False if ``feedforward(view)`` exists only for the training task
  (learned commands of one path); its held-out conditions on other tasks are then recorded as
  not applicable, and the job keeps its other results;
* ``extra``: the optional dependency group it needs (``pip install "ffgym[EXTRA]"``), or None.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ffgym.config import ControllerConfig, GearDatasheet, Interface
from ffgym.errors import ConfigError
from ffgym.feedforward import Limits, fixed_feedforward
from ffgym.nominal import NominalModel
from ffgym.parametrizations import Parametrization, for_cell
from ffgym.record import FeedforwardSignals, MeasuredRun, Reference
from ffgym.tasks import Task

if TYPE_CHECKING:
    from ffgym.cell import RobotCell


@dataclass(frozen=True)
class Trial:
    """One plant run a tuner asks for.

    ``params``: a parameter vector of the tuner's parametrisation (physical units), or
    ``signals``: raw feedforward signals (excitation, learned commands), exactly one of them.
    ``task``: ``None`` for the training task, or the name of a task the suite declares for
    identification / excitation (``ctx.trial_tasks``). ``purpose`` is logged: ``tune``,
    ``identify`` or ``excite``.
    """

    params: np.ndarray | None = None
    signals: FeedforwardSignals | None = None
    task: str | None = None
    purpose: str = "tune"
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if (self.params is None) == (self.signals is None):
            raise ValueError("a Trial carries exactly one of params or signals")


@dataclass(frozen=True, eq=False)
class TaskView:
    """What a user has for one task on the robot: no plant, no true value.

    ``task`` (geometry, speed profile, description), ``reference`` (its joint trajectory on the
    servo grid, IK on the nominal model), ``interface`` and ``controller`` (the controller's
    published settings: rates, servo gains, fault limits), ``limits`` (peak torque, joint speed,
    joint range of the signals), ``nominal`` (the model built from identified parameters),
    ``robot`` (the robot's name), ``gears`` (elastic gears: their datasheet stiffness and
    damping per joint with the catalogue's tolerance, :class:`~ffgym.config.GearDatasheet`;
    None: rigid gears; the same as ``nominal.gears``).
    """

    task: Task
    reference: Reference
    interface: Interface
    controller: ControllerConfig
    limits: Limits
    nominal: NominalModel
    robot: str
    gears: GearDatasheet | None = None

    @classmethod
    def of(cls, cell: RobotCell) -> TaskView:
        """The view of a cell (built by the benchmark; a tuner never holds the cell)."""
        return cls(
            task=cell.task,
            reference=cell.reference,
            interface=cell.interface,
            controller=cell.controller,
            limits=Limits.published(cell.nominal, cell.controller),
            nominal=cell.nominal,
            robot=cell.robot.name,
            gears=cell.nominal.gears,
        )

    def signals(self, mode: str) -> FeedforwardSignals:
        """A fixed controller's signals on this task: ``none``, ``standard``, ``model``."""
        return fixed_feedforward(mode, self.interface, self.reference, self.nominal)


@dataclass
class TuningContext:
    """Everything a tuner may know (see the module docstring). Built by the benchmark."""

    view: TaskView  # the training task
    parametrization: Parametrization | None
    objective: str
    budget: int  # plant runs, identification runs included
    seed: int  # for the tuner's own random choices
    objective_source: str = "encoder"  # what the score is computed from: encoder / tracker
    trial_tasks: tuple[str, ...] = ()  # other tasks trials may run on (identification)
    runs_used: int = 0  # updated by the benchmark before every ask()
    views: dict[str, TaskView] = field(default_factory=dict, repr=False)

    @property
    def task(self) -> Task:
        return self.view.task

    @property
    def reference(self) -> Reference:
        return self.view.reference

    @property
    def nominal(self) -> NominalModel:
        return self.view.nominal

    @property
    def interface(self) -> Interface:
        return self.view.interface

    @property
    def controller(self) -> ControllerConfig:
        return self.view.controller

    def task_view(self, task: str | None) -> TaskView:
        """The view of the training task (None or its name) or of a declared trial task."""
        if task is None or task == self.view.task.name:
            return self.view
        if task not in self.views:
            allowed = ", ".join(self.trial_tasks) or "none"
            raise ConfigError(
                f"task {task!r} is not a trial task of this job (declared: {allowed}); "
                "trials run only on the training task and the suite's identification tasks"
            )
        return self.views[task]

    def parametrization_for(
        self, view: TaskView, base: FeedforwardSignals | None = None
    ) -> Parametrization:
        if self.parametrization is None:
            raise ConfigError("this job has no parametrisation (the tuner declared none)")
        return for_cell(self.parametrization.name, view, base)


class Tuner(ABC):
    """Base class of every tuner: the contract is in the module docstring."""

    name: ClassVar[str] = ""
    parametrization: str = "vff-poly"  # default parametrisation; the job may override it
    needs_parametrization: ClassVar[bool] = True
    train_runs: int | None = None  # plant runs of offline training (None: none)
    description: ClassVar[str] = ""  # one line for `ffgym tuners` (default: docstring)
    interfaces: ClassVar[tuple[str, ...]] = ()  # interfaces it can tune; empty: any
    needs_trial_tasks: ClassVar[tuple[str, ...]] = ()  # trial tasks besides the training task
    serves_heldout_tasks: ClassVar[bool] = True  # feedforward(view) for tasks not trained on
    extra: ClassVar[str | None] = None  # optional dependency group (pip install ffgym[extra])
    # a paper's method: which paper (a key of ffgym.papers.PAPERS; None: not a paper's method)
    # and whether it is our variant of the method rather than the method as printed
    paper: ClassVar[str | None] = None
    our_variant: ClassVar[bool] = False

    def setup(self, ctx: TuningContext) -> None:
        """Called once before the first ``ask``."""
        self.ctx = ctx
        self.rng = np.random.default_rng(ctx.seed)

    @abstractmethod
    def ask(self) -> Trial:
        """The next run to execute."""

    @abstractmethod
    def tell(self, trial: Trial, record: MeasuredRun, score: float) -> None:
        """Result of the trial last asked for: the measurements, and the objective computed from
        them (lower is better; a faulted or refused run scores
        :data:`ffgym.trials.FAULT_SCORE`)."""

    @abstractmethod
    def best(self) -> np.ndarray:
        """Best parameter vector found so far (physical units of the parametrisation)."""

    def done(self) -> bool:
        """True when the tuner has converged and wants no more runs (budget may remain)."""
        return False

    def feedforward(self, view: TaskView) -> FeedforwardSignals:
        """The tuned feedforward for any evaluated task (training or held out)."""
        return self.ctx.parametrization_for(view).decode(self.best())
