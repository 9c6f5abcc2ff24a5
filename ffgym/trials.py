"""The one trial loop: every plant run a tuner causes goes through :class:`TrialRunner`.

The benchmark harness, the ``ffgym reproduce`` commands and the environments run trials with the
pieces of this module, so the rules hold everywhere the same way:

* :func:`execute`: checks the signals against the interface and the published limits
  (:func:`~ffgym.feedforward.check_signals`) and runs them on a cell's plant; a violation is a
  :class:`Refusal` (one line naming signal, joint and sample), never a silent run;
* :func:`measured_run`: the :class:`~ffgym.record.MeasuredRun` a user would log of a run (no true
  motion);
* :func:`fault_score`: the one score of a faulted, refused or non-finite run,
  :data:`FAULT_SCORE`;
* the seeds of a job come from :mod:`ffgym.seeds` (re-exported here);
* :class:`TrialRunner`: owns the cells of a job (its plant), hands the tuner a
  :class:`~ffgym.tuning.TuningContext` (views, no cell), enforces the budget and the
  task allow-list, logs every trial, and evaluates feedforwards with fresh noise.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ffgym.cell import RobotCell
from ffgym.errors import ConfigError
from ffgym.feedforward import Limits, check_signals
from ffgym.metrics import all_metrics, objective, source
from ffgym.parametrizations import Parametrization, for_cell
from ffgym.record import FeedforwardSignals, MeasuredRun, RunRecord
from ffgym.seeds import PUBLIC_SALT, SALT_ENV, Seeds, plant_salt, salt_id
from ffgym.tracker import TrackerSpec, track
from ffgym.tuning import TaskView, Trial, Tuner, TuningContext

#: objective units (mrad / mm): a faulted, refused or non-finite run scores far worse than any
#: real one. The environments' reward of such a run is ``-FAULT_SCORE``.
FAULT_SCORE = 1e3

# --------------------------------------------------------------------------- one run


@dataclass(frozen=True)
class Refusal:
    """A trial the controller does not accept: the one-line reason."""

    reason: str


def execute(cell: RobotCell, ff: FeedforwardSignals, seed: int) -> RunRecord | Refusal:
    """Check ``ff`` against the cell's interface and limits, then run it on the cell's plant."""
    why = check_signals(
        cell.interface,
        cell.reference,
        Limits.published(cell.nominal, cell.controller),
        ff,
    )
    if why is not None:
        return Refusal(why)
    return cell.run(ff, seed=seed)


def measured_run(
    rec: RunRecord, cell: RobotCell, tracker: TrackerSpec | None = None, seed: int = 0
) -> MeasuredRun:
    """What a user logs of ``rec``: commands, encoders, motor torques, fault, and where a
    ``tracker`` is granted its TCP measurement (noise from ``seed``, the run's seed)."""
    return MeasuredRun(
        reference=rec.reference,
        feedforward=rec.feedforward,
        controller=rec.controller,
        interface=rec.interface,
        q_meas=rec.q_meas,
        qd_meas=rec.qd_meas,
        tau_motor_cmd=rec.tau_motor_cmd,
        tau_motor_meas=rec.tau_motor_meas,
        tau_joint_meas=rec.tau_joint_meas,
        tcp_encoder=cell.nominal.fk_positions(rec.q_meas),
        fault=rec.fault,
        fault_time=rec.fault_time,
        tracker=None if tracker is None else track(rec, tracker, seed),
    )


def refused_measurement(cell: RobotCell, ff: FeedforwardSignals | None, why: str) -> MeasuredRun:
    """The measurement of a refused trial: no samples, ``fault = "refused: ..."``."""
    ref = cell.reference
    n = ref.n_joints
    empty = np.zeros((0, n))
    try:
        sig = ff if ff is not None else cell.signals("standard")
    except ValueError:
        sig = cell.signals("standard")
    return MeasuredRun(
        reference=ref,
        feedforward=sig,
        controller=cell.controller.name,
        interface=cell.interface,
        q_meas=empty,
        qd_meas=empty,
        tau_motor_cmd=empty,
        tau_motor_meas=empty,
        tau_joint_meas=empty,
        tcp_encoder=np.zeros((0, 3)),
        fault=f"refused: {why}",
        fault_time=0.0,
    )


def fault_score(rec: RunRecord | MeasuredRun, fn: Callable[[Any], float]) -> float:
    """The objective of ``rec`` or :data:`FAULT_SCORE` if it faulted, was refused or is not
    finite."""
    if rec.fault is not None:
        return FAULT_SCORE
    s = float(fn(rec))
    return s if np.isfinite(s) else FAULT_SCORE


def metrics_row(rec: RunRecord | MeasuredRun, keys: tuple[str, ...]) -> dict[str, Any]:
    """Scalar metrics ``keys``, the per-joint RMSE, the tail metrics and ``fault`` of a record."""
    m = all_metrics(rec)
    row: dict[str, Any] = {k: float(m[k]) for k in keys}
    row["joint_rmse_mrad"] = [float(v) for v in m["joint_rmse_mrad"]]
    row["settle_residual_mm"] = float(m["settle_residual_mm"])
    row["settling_time_s"] = float(m["settling_time_s"])
    row["fault"] = m["fault"]
    return row


def refused_row(keys: tuple[str, ...], why: str) -> dict[str, Any]:
    row: dict[str, Any] = {k: float("nan") for k in keys}
    row["fault"] = f"refused: {why}"
    return row


# --------------------------------------------------------------------------- the loop


@dataclass
class TrialRunner:
    """Runs the trials of one tuning job and nothing else.

    ``cell_for(task)`` builds the cell of a task (the job's plant draw; called once per task),
    ``task``: the training task, ``trial_tasks``: the other tasks trials may run on,
    ``budget``: plant runs, ``objective``: the job's objective (computed from measurements),
    ``seeds``: the job's seed scheme, ``parametrization``: the job's parametrisation name (None:
    the tuner declared it needs none), ``metrics``: the scalar metrics logged per trial,
    ``offset``: seed index of the first trial (several tuners of one campaign, e.g. the
    reproduce commands, draw fresh noise for every run), ``tracker``: the external TCP
    measurement the job grants (None: encoders only; the tuner's Cartesian scores then come
    from the encoders' forward kinematics).
    """

    cell_for: Callable[[str], RobotCell]
    task: str
    budget: int
    objective: str
    seeds: Seeds
    trial_tasks: tuple[str, ...] = ()
    parametrization: str | None = None
    metrics: tuple[str, ...] = ("rmse",)
    offset: int = 0  # index of the first trial's noise seed (campaigns of several tuners)
    keep_records: bool = False  # keep the plant's full records (plots of the reproduce commands)
    tracker: TrackerSpec | None = None
    log: list[dict[str, Any]] = field(default_factory=list)
    used: int = 0
    refused: int = 0

    def __post_init__(self) -> None:
        self._cells: dict[str, RobotCell] = {}
        self.records: list[RunRecord | None] = []  # with keep_records: per trial, None if refused
        self._last: RunRecord | None = None  # the last trial's true record (the oracle's truth)
        self._score = objective(self.objective)
        self._param: Parametrization | None = None
        self.ctx: TuningContext | None = None

    def cell(self, task: str) -> RobotCell:
        if task not in self._cells:
            self._cells[task] = self.cell_for(task)
        return self._cells[task]

    def view(self, task: str) -> TaskView:
        return TaskView.of(self.cell(task))

    def context(self, tuner_seed: int | None = None) -> TuningContext:
        """The tuner's context: views of the training task and the declared trial tasks."""
        cell = self.cell(self.task)
        if self.parametrization is not None:
            self._param = for_cell(self.parametrization, cell)
        self.ctx = TuningContext(
            view=TaskView.of(cell),
            parametrization=self._param,
            objective=self.objective,
            budget=self.budget,
            seed=self.seeds.job_seed if tuner_seed is None else int(tuner_seed),
            objective_source="encoder" if self.tracker is None else "tracker",
            trial_tasks=tuple(self.trial_tasks),
            runs_used=self.used,
            views={t: self.view(t) for t in self.trial_tasks if t != self.task},
        )
        return self.ctx

    def _signals(self, trial: Trial, cell: RobotCell) -> tuple[FeedforwardSignals, bool]:
        if trial.signals is not None:
            return trial.signals, False
        if self._param is None:
            raise ConfigError("the tuner asked for params but the job has no parametrisation")
        p = self._param if cell.task.name == self.task else for_cell(self._param.name, cell)
        params, clipped = p.clip(trial.params)  # type: ignore[arg-type]
        return p.decode(params), clipped

    def run(self, trial: Trial) -> tuple[MeasuredRun, float]:
        """Execute one trial (counted, logged) and return what the tuner is told."""
        if self.used >= self.budget:
            raise ConfigError(f"the budget of {self.budget} plant runs is used up")
        task = trial.task or self.task
        index = self.used
        seed = self.seeds.trial(self.offset + index)
        self.used += 1
        t0 = time.perf_counter()
        why: str | None = None
        sig: FeedforwardSignals | None = None
        clipped = False
        if task != self.task and task not in self.trial_tasks:
            allowed = ", ".join(self.trial_tasks) or "none"
            why = (
                f"task {task!r} is not a trial task of this job (training task {self.task!r}, "
                f"identification tasks: {allowed})"
            )
            cell = self.cell(self.task)
        else:
            cell = self.cell(task)
            try:
                sig, clipped = self._signals(trial, cell)
            except ValueError as e:  # non-finite or mis-shaped params / signals
                why = str(e)
        rec: RunRecord | Refusal | None = None
        if why is None:
            assert sig is not None
            rec = execute(cell, sig, seed)
            if isinstance(rec, Refusal):
                why = rec.reason
        # a private salt's noise seeds stay in this process: the log records null
        logged_seed = seed if self.seeds.salt == PUBLIC_SALT else None
        row: dict[str, Any] = {
            "trial": index,
            "purpose": trial.purpose,
            "task": task,
            "seed": logged_seed,
        }
        if why is not None or not isinstance(rec, RunRecord):
            self.refused += 1
            meas = refused_measurement(cell, sig, why or "refused")
            score = FAULT_SCORE
            row.update(score=score, clipped=bool(clipped), **refused_row(self.metrics, why or ""))
        else:
            meas = measured_run(rec, cell, self.tracker, seed)
            score = fault_score(meas, self._score) if task == self.task else float("nan")
            row.update(score=score, clipped=bool(clipped), **metrics_row(rec, self.metrics))
            row["measured"] = {k: float(v) for k, v in _scalars(meas, self.metrics).items()}
        row["wall_s"] = time.perf_counter() - t0
        self.log.append(row)
        if self.keep_records:
            self.records.append(rec if isinstance(rec, RunRecord) else None)
        self._last = rec if isinstance(rec, RunRecord) else None
        return meas, score

    def drive(
        self,
        tuner: Tuner,
        ctx: TuningContext | None = None,
        truth: Callable[[RunRecord | None], None] | None = None,
    ) -> Tuner:
        """``setup`` the tuner and ask/tell until the budget is used or it is done.

        ``truth``: called with each trial's true record (None: refused) before the tuner is
        told its measurement. Only the oracle reference (not a tuner: it sees what no user
        has, :mod:`ffgym.benchmarks.experiments.oracle`) is driven with it."""
        ctx = ctx or self.ctx or self.context()
        tuner.setup(ctx)
        while self.used < self.budget and not tuner.done():
            ctx.runs_used = self.used
            trial = tuner.ask()
            meas, score = self.run(trial)
            ctx.runs_used = self.used
            if truth is not None:
                truth(self._last)
            tuner.tell(trial, meas, score)
        return tuner

    def evaluate(
        self, cell: RobotCell, ff: FeedforwardSignals | str, seed: int
    ) -> RunRecord | Refusal:
        return evaluate(cell, ff, seed)


def evaluate(cell: RobotCell, ff: FeedforwardSignals | str, seed: int) -> RunRecord | Refusal:
    """An evaluation run (not a trial: the benchmark's own, with fresh noise) of a fixed
    controller (``ff`` a name) or a tuner's feedforward, checked like a trial."""
    sig = cell.signals(ff) if isinstance(ff, str) else ff
    return execute(cell, sig, seed)


def _scalars(meas: MeasuredRun, keys: tuple[str, ...]) -> dict[str, float]:
    m = all_metrics(meas)
    return {k: m[k] for k in keys}


__all__ = [
    "FAULT_SCORE",
    "PUBLIC_SALT",
    "SALT_ENV",
    "Refusal",
    "Seeds",
    "TrialRunner",
    "evaluate",
    "execute",
    "fault_score",
    "measured_run",
    "metrics_row",
    "plant_salt",
    "salt_id",
    "source",
]
