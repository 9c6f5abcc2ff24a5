"""One path execution per episode, a feedforward parameter vector as the action."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from ffgym.cell import RobotCell
from ffgym.config import Interface, RobotSpec, Scenario
from ffgym.envs.common import (
    TaskSlot,
    check_action,
    descriptor,
    descriptor_high,
    descriptor_names,
    make_slots,
    plant_version,
    run_info,
    task_files,
    task_list,
)
from ffgym.errors import ConfigError
from ffgym.metrics import all_metrics, source
from ffgym.metrics import objective as objective_fn
from ffgym.record import MeasuredRun, RunRecord
from ffgym.tasks import Task
from ffgym.tracker import TrackerSpec
from ffgym.trials import FAULT_SCORE, Refusal, execute, fault_score, measured_run

_BLANK = (480, 640, 3)

#: where the reward comes from: the measurements (the harness's score of a trial) or the truth
REWARD_SOURCES = ("measured", "true")
#: the env versions, each id's own number (``-v0`` ... ``-v3``): see the class docstring's
#: version history (v0 has its own reward and ``info``; v1-v3 share theirs and differ in paths)
VERSIONS = (0, 1, 2, 3)


class PathTuningEnv(gym.Env):
    """Tune the feedforward of an industrial robot for one execution of a Cartesian path.

    Ids: ``ffgym/PathTuning-v3`` (any task; default ``linear``), ``ffgym/LinearPath-v3``
    (``task="linear"``, ``parametrization="vff-poly"``), ``ffgym/CircularPath-v3``
    (``task="circle"``, ``parametrization="vff-poly"``), and their ``-v2``, ``-v1`` and ``-v0``
    versions
    (see *Version history*).
    Variants are keyword arguments, never copied classes.

    **Episode.** ``reset`` picks the task (uniformly from ``task`` with the env's ``np_random``
    when it is a list, or ``options={"task": name}``) and returns its descriptor. ``step(action)``
    decodes the action into feedforward signals, executes the whole path once on the simulated
    plant (MuJoCo robot + cascaded servo, fresh measurement noise) and ends the episode:
    ``terminated=True``, ``truncated=False``. Every step is one trial on the "real" robot.

    **Action** ``Box(-1, 1, (dim,), float32)``: the parametrisation's normalised parameter
    vector (:meth:`ffgym.parametrizations.Parametrization.denormalize`, piecewise linear per
    entry, 0 = the standard controller, -1/+1 = the physical ``low``/``high``). Names and
    physical units: ``env.unwrapped.param_names``; e.g. ``vff-poly`` has 24 entries
    (u0 1/s, u1 -, u2 s, u3 s^2 per joint). Out-of-range entries are clipped and
    ``info["action_clipped"]`` is True; NaN/inf entries raise ``ValueError`` naming them.

    **Observation** ``Box(0, high, (12 + 2 n,), float32)`` for an ``n``-axis robot (24 on the
    6-axis ones), the task descriptor (what a user knows before running; constant within an
    episode):

    =====  ===========================  =======  ==============================
    index  name                         unit     note
    =====  ===========================  =======  ==============================
    0-3    kind_{line,circle,poly...}   \\-      one-hot: line, circle, polyline, composite
    4-6    plane_{horizontal,...}       \\-      one-hot: horizontal, vertical, other
    7      size_m                       m        length / diameter / extent
    8      speed_m_s                    m/s      programmed path speed
    9      payload_kg                   kg       nominal payload (datasheet)
    10     duration_s                   s        run length incl. lead and tail
    11     ipo_dt_s                     s        controller interpolation cycle
    12-    peak_qd_j1..n                rad/s    max abs desired joint speed
    12+n-  peak_qdd_j1..n               rad/s^2  max abs desired joint accel.
    =====  ===========================  =======  ==============================

    ``high`` = :func:`ffgym.envs.common.descriptor_high`; names in ``env.unwrapped.observation_names``.

    **Reward** ``-objective`` of the run, computed from ``reward_source``:

    * ``"measured"`` (v1 default): the objective of what a user logs of the run
      (:func:`ffgym.trials.measured_run`: encoder positions and their nominal forward
      kinematics, or the laser tracker's TCP samples where ``tracker`` grants one), through
      :func:`ffgym.trials.fault_score`: the score the benchmark harness tells a tuner for the
      same trial;
    * ``"true"`` (v0): the objective of the plant's true link motion (what the leaderboard
      ranks by, and what no user can measure).

    ``objective``: ``rmse`` (mrad, RMS over joints of the joint RMSE), ``max_path_error`` (mm)
    or any scalar metric name of :mod:`ffgym.metrics`. If the controller stops the run
    (following-error or speed fault, as a real controller does) the reward is ``-FAULT_SCORE``
    (= -1000, finite) and ``info["fault"]`` says why; likewise for a non-finite objective.
    Signals the controller does not accept (out of the published limits,
    :func:`ffgym.trials.execute`) are not run: same reward, ``info["fault"]`` starts with
    ``refused:``, ``info["refused"]`` True.

    **Info** (v1) ``metrics``: every metric of :func:`ffgym.metrics.all_metrics` of the true
    motion (``joint_rmse_mrad``, ``joint_max_mrad``, ``cart_mean_mm``, ... ``rmse``,
    ``max_path_error``, ``fault``); ``measured_metrics``: the same names of the measured run;
    ``measured_source`` (``encoder`` or ``tracker``: :func:`ffgym.metrics.source`);
    ``reward_source``; ``objective_value`` (the objective of the reward source, before the
    fault penalty); ``fault``, ``faulted``, ``fault_time`` (s or None), ``refused``; ``params``
    (decoded physical parameters, float64), ``action_clipped``, ``noise_seed`` (the plant seed
    of this run: ``RobotCell.run(signals, seed=info["noise_seed"])`` reproduces it), ``task``;
    with ``record=True`` also ``record`` (the :class:`~ffgym.record.RunRecord`) and
    ``measurement`` (the :class:`~ffgym.record.MeasuredRun`). A refused run has ``metrics`` and
    ``measured_metrics`` None. (v0: the true metrics flat in ``info``, no measured ones.)

    **Arguments** ``task`` (name, :class:`~ffgym.tasks.Task`, or a list of them),
    ``task_file`` (a task file or a list of them, :func:`ffgym.tasks.load_task_file`; used
    instead of ``task``, and its robot unless ``robot`` is given), ``parametrization``
    (``bspline`` default; ``vff-poly``, ``tff-gain``, ``fir``, ``precomp``, ``sequence``),
    ``parametrization_kwargs`` (dict for its constructor), ``interface`` (override the task's
    controller interface), ``objective`` (``rmse``), ``reward_source`` (``measured``; v0:
    ``true`` only), ``tracker`` (False: encoders only; True or a
    :class:`~ffgym.tracker.TrackerSpec`: the measured Cartesian metrics come from a laser
    tracker, as in suites with ``tracker = true``), ``scenario`` (``default``), ``robot``
    (None: each task's own robot, ``Task.robot``; a shipped robot name or a URDF path),
    ``record`` (False), ``render_mode`` (None
    or ``"rgb_array"``: error curves and XY path of the last run via
    :func:`ffgym.plots.run_rgb_array`), ``version`` (the id's number; default 1: the reward and ``info`` of v1-v3).

    **Noise** each step draws a fresh plant noise seed from ``np_random``: envs reset with the
    same seed and stepped with the same actions are bit-for-bit identical; consecutive trials
    get different noise, as on a real robot. The tracker's noise is drawn from the same seed.

    **Version history** v0: first release; reward of the true motion, true metrics flat in
    ``info``. v1: reward of the measurements by default (``reward_source``), ``info`` carries
    both metric sets (``metrics``, ``measured_metrics``), ``tracker``; ``task_file`` (accepted
    by both versions). v2: v1 on the first paper's paths with the path profile of its Table 4
    (12.5 m/s^2, 125 m/s^3); the v0 and v1 ids keep the earlier profile (``linear-a10``,
    ``circle-a10``: 10 m/s^2, 100 m/s^3), so their results stay what they were. v3: v2 on
    those paths as calibrated to the paper's starting points (``linear``: the tool orientation;
    both: 16 m/s^2, 160 m/s^3; ``circle``: its speed and place); the v2 ids keep the earlier
    definitions (``linear-v2``, ``circle-v2``). Each id passes its own number as ``version``; the
    reward and ``info`` are v0's for 0 and v1's for 1-3 (the versions differ in their paths).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}
    action_space: gym.spaces.Box
    observation_space: gym.spaces.Box

    def __init__(
        self,
        task: str | Task | list[str | Task] = "linear",
        *,
        task_file: str | Path | Sequence[str | Path] | None = None,
        parametrization: str = "bspline",
        parametrization_kwargs: dict[str, Any] | None = None,
        interface: Interface | None = None,
        objective: str = "rmse",
        reward_source: str | None = None,
        tracker: bool | TrackerSpec = False,
        scenario: str | Scenario = "default",
        robot: str | RobotSpec | None = None,
        record: bool = False,
        render_mode: str | None = None,
        version: int = 1,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode {render_mode!r} not supported; use 'rgb_array' or None")
        if version not in VERSIONS:
            raise ConfigError(f"version must be one of {VERSIONS}, got {version!r}")
        self.version = int(version)
        self.reward_source = reward_source or ("true" if self.version == 0 else "measured")
        if self.reward_source not in REWARD_SOURCES:
            raise ConfigError(
                f"reward_source must be one of {', '.join(REWARD_SOURCES)}, "
                f"got {self.reward_source!r}"
            )
        if self.version == 0 and (self.reward_source != "true" or tracker):
            raise ConfigError(
                "the -v0 envs reward the true motion only; use the -v1 ids for "
                "reward_source='measured' or a tracker"
            )
        self.tracker: TrackerSpec | None = (
            tracker if isinstance(tracker, TrackerSpec) else (TrackerSpec() if tracker else None)
        )
        self.render_mode = render_mode
        self.objective_name = objective
        self._objective = objective_fn(objective)
        self.record = bool(record)
        tasks = task_list(task)
        if task_file is not None:  # replaces task (the registered ids set one)
            tasks, file_robot = task_files(task_file)
            robot = robot or file_robot
        self.slots: list[TaskSlot] = make_slots(
            tasks, scenario, interface, parametrization, parametrization_kwargs, robot
        )
        self.parametrization_name = parametrization
        p = self.slots[0].param
        self.param_names: list[str] = list(p.names)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (p.dim,), np.float32)
        self.observation_space = self._make_observation_space()
        self._slot = self.slots[0]
        self._last: RunRecord | None = None

    @property
    def plant_version(self) -> dict[str, str]:
        """The plant family this env runs (:func:`ffgym.envs.common.plant_version`)."""
        cell = self.slots[0].cell
        return plant_version(cell.scenario, cell.robot)

    # ------------------------------------------------------------------ spaces
    def _make_observation_space(self) -> gym.spaces.Box:
        high = descriptor_high(self.slots[0].cell.robot.n).astype(np.float32)
        return gym.spaces.Box(0.0, high, (len(high),), np.float32)

    @property
    def observation_names(self) -> tuple[str, ...]:
        return descriptor_names(self.slots[0].cell.robot.n)

    @property
    def task_names(self) -> list[str]:
        return [s.cell.task.name for s in self.slots]

    def observe(self, descriptor: np.ndarray) -> np.ndarray:
        """The observation of a task descriptor (:func:`ffgym.envs.common.descriptor`)."""
        return np.asarray(descriptor, np.float32).copy()

    def _obs(self) -> np.ndarray:
        return self.observe(self._slot.descriptor)

    def observation(self) -> np.ndarray:
        """The observation of the current task and state, as ``reset``/``step`` return it."""
        return self._obs()

    def use_cell(self, cell: RobotCell) -> None:
        """Observe ``cell`` for the current task from now on (until the next ``reset``).

        For callers that run the plant themselves (the RL tuner in the harness): their cell may
        differ from the env's own rebuild of the task (e.g. scaled servo gains), and the
        observation has to describe the cell that is actually run."""
        self._slot = dataclasses.replace(self._slot, cell=cell, descriptor=descriptor(cell))

    # ------------------------------------------------------------------ API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        name = (options or {}).get("task")
        if name is not None:
            if name not in self.task_names:
                raise ConfigError(
                    f"task {name!r} is not one of this env's tasks: {', '.join(self.task_names)}"
                )
            self._slot = self.slots[self.task_names.index(name)]
        elif len(self.slots) > 1:
            self._slot = self.slots[int(self.np_random.integers(len(self.slots)))]
        else:
            self._slot = self.slots[0]
        self._last = None
        return self._obs(), {"task": self._slot.cell.task.name}

    def measure(self, rec: RunRecord, cell: RobotCell, seed: int) -> MeasuredRun:
        """What a user logs of ``rec`` (:func:`ffgym.trials.measured_run`, the harness's), with
        this env's tracker; ``seed``: the run's noise seed."""
        return measured_run(rec, cell, self.tracker, seed)

    def objective_of(self, rec: RunRecord, cell: RobotCell, seed: int) -> float:
        """The objective of a run as the reward takes it (``reward_source``), before the fault
        penalty; ``seed``: the run's noise seed (the tracker's noise comes from it)."""
        r = rec if self.reward_source == "true" else self.measure(rec, cell, seed)
        return float(self._objective(r))

    def _value(self, metrics: dict[str, Any], rec: RunRecord | MeasuredRun) -> float:
        # all_metrics already holds rmse / max_path_error / scalar metrics: do not recompute
        name = self.objective_name
        return float(metrics[name] if name in metrics else self._objective(rec))

    def _run(self, action: Any) -> tuple[RunRecord | None, float, dict[str, Any]]:
        """Execute the path once (:func:`ffgym.trials.execute`: the harness's rules); returns
        the record (None if the controller refused the signals), the reward and the info."""
        slot = self._slot
        u, clipped = check_action(action, slot.param.dim, self.param_names)
        params = slot.param.denormalize(u)
        seed = int(self.np_random.integers(2**31 - 1))
        out = execute(slot.cell, slot.param.decode(params), seed)
        common = {
            "params": params,
            "action_clipped": clipped,
            "noise_seed": seed,
            "task": slot.cell.task.name,
        }
        if isinstance(out, Refusal):
            info: dict[str, Any] = {
                "fault": f"refused: {out.reason}",
                "faulted": True,
                "refused": True,
                "fault_time": 0.0,
                "objective_value": None,
                **common,
            }
            if self.version >= 1:
                info.update(self._v1_keys(None, None, None))
            self._last = None
            return None, -FAULT_SCORE, info
        rec = out
        if self.version == 0:
            info = run_info(rec)
            info["refused"] = False
            value = self._value(info, rec)
            scored: RunRecord | MeasuredRun = rec
        else:
            meas = self.measure(rec, slot.cell, seed)
            true_m, meas_m = all_metrics(rec), all_metrics(meas)
            scored, m = (meas, meas_m) if self.reward_source == "measured" else (rec, true_m)
            value = self._value(m, scored)
            info = {
                "fault": rec.fault,
                "faulted": rec.fault is not None,
                "refused": False,
                "fault_time": rec.fault_time,
                **self._v1_keys(true_m, meas_m, meas),
            }
            if self.record:
                info["measurement"] = meas
        info["objective_value"] = value
        info.update(common)
        if self.record:
            info["record"] = rec
        self._last = rec
        # the harness's score of a trial: FAULT_SCORE if faulted or not finite
        return rec, -fault_score(scored, lambda _: value), info

    def _v1_keys(
        self,
        true_m: dict[str, Any] | None,
        meas_m: dict[str, Any] | None,
        meas: MeasuredRun | None,
    ) -> dict[str, Any]:
        if meas is None:  # refused: nothing measured; what would have been
            src = "encoder" if self.tracker is None else "tracker"
        else:
            src = source(meas)
        return {
            "metrics": true_m,
            "measured_metrics": meas_m,
            "measured_source": src,
            "reward_source": self.reward_source,
        }

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        _, reward, info = self._run(action)
        return self._obs(), reward, True, False, info

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        if self._last is None:  # nothing executed yet: a blank canvas of the usual size
            return np.full(_BLANK, 255, np.uint8)
        from ffgym.plots import run_rgb_array

        return run_rgb_array(self._last)


__all__ = ["PathTuningEnv"]
