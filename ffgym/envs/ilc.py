"""K trials of one path per episode, observing the previous trial's errors (ILC as RL)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from ffgym.envs.common import descriptor_high, descriptor_names
from ffgym.envs.path_tuning import PathTuningEnv
from ffgym.errors import ConfigError
from ffgym.record import MeasuredRun, RunRecord
from ffgym.tasks import Task

#: bound of the error entries of the observation (mrad); larger errors are clipped
ERROR_CLIP_MRAD = 1000.0


class PathTuningILCEnv(PathTuningEnv):
    """Learn an update law: ``n_trials`` executions of the same path per episode.

    Ids ``ffgym/PathTuningILC-v3``, ``-v2``, ``-v1`` and ``-v0``. Same action, reward (per
    trial; ``reward_source``: measured by default in v1-v3, true in v0), info, arguments and noise
    rules as :class:`~ffgym.envs.path_tuning.PathTuningEnv` (see there), plus ``n_trials`` (K,
    default 5) and ``n_profile`` (P, default 16 samples per joint of the error profile);
    ``info["trial"]`` counts the trials of the episode.

    **Episode.** ``reset`` picks the task and returns the descriptor with the error block
    zeroed (no trial yet). Each ``step`` is one trial; the episode ends
    (``terminated=True``) after K trials or at the first faulted trial.

    **Observation** ``Box(float32)`` of ``24 + 1 + 3 n + n P + dim`` entries
    (n joints, dim = action size), in this order:

    ==============================  =========  ==========================================
    block                           unit       content
    ==============================  =========  ==========================================
    descriptor (24)                 mixed      as in ``PathTuningEnv``
    trial fraction (1)              \\-        trials done / K
    prev. joint RMSE (n)            mrad       RMSE of the measured error q_d - q_meas over
                                               the programmed motion
    prev. joint max (n)             mrad       max of the same
    prev. mean error (n)            mrad       mean of the measured error q_d - q_meas
    prev. error profile (n P)       mrad       measured error q_d - q_meas, averaged over
                                               P equal time bins, joint-major
    prev. action (dim)              \\-        the previous (clipped) normalised action
    ==============================  =========  ==========================================

    Error entries are clipped to +-1000 mrad. Every error entry uses measured positions only
    (what a tuner may see: :meth:`error_features` works on a RunRecord and on the
    :class:`~ffgym.record.MeasuredRun` the harness gives a tuner alike); after a faulted trial
    the bins past the fault hold 0, after a refused one every entry is +1000.
    :meth:`observe` assembles an observation from its parts (what the ``ppo``/``sac``/``td3``
    tuners do in the harness).

    **Version history** v0: first release; the RMSE and max entries were of the true motion
    over the whole run before the benchmark rules (measured, over the motion, since); reward
    of the true motion. v1: reward of the measurements by default and both metric sets in
    ``info``, as :class:`~ffgym.envs.path_tuning.PathTuningEnv` v1; the observation is
    unchanged (it was measured already). v2: v1 with the default task on its Table-4 path
    profile (``linear-v2``; v0/v1: ``linear-a10``), as PathTuningEnv v2. v3: the default task
    ``linear`` as calibrated to the paper's starting points, as PathTuningEnv v3.
    """

    def __init__(
        self,
        task: str | Task | list[str | Task] = "linear",
        *,
        n_trials: int = 5,
        n_profile: int = 16,
        **kwargs: Any,
    ) -> None:
        if int(n_trials) < 1 or int(n_profile) < 1:
            raise ConfigError(f"n_trials and n_profile must be >= 1, got {n_trials}, {n_profile}")
        self.n_trials = int(n_trials)
        self.n_profile = int(n_profile)
        self._n_joints = 0
        super().__init__(task, **kwargs)
        self._trial = 0
        self._err = np.zeros(self._err_size, np.float32)
        self._prev_action = np.zeros(self.slots[0].param.dim, np.float32)

    @property
    def _err_size(self) -> int:
        n = self.slots[0].cell.reference.n_joints
        return 3 * n + n * self.n_profile

    def _make_observation_space(self) -> gym.spaces.Box:
        dim = self.slots[0].param.dim
        n = self.slots[0].cell.reference.n_joints
        d_high = descriptor_high(n)
        low = np.concatenate(
            [
                np.zeros(len(d_high) + 1),
                np.full(self._err_size, -ERROR_CLIP_MRAD),
                -np.ones(dim),
            ]
        ).astype(np.float32)
        low[len(d_high) + 1 : len(d_high) + 1 + 2 * n] = 0.0  # rmse, max >= 0
        high = np.concatenate(
            [d_high, [1.0], np.full(self._err_size, ERROR_CLIP_MRAD), np.ones(dim)]
        ).astype(np.float32)
        return gym.spaces.Box(low, high, dtype=np.float32)

    @property
    def observation_names(self) -> tuple[str, ...]:
        n = self.slots[0].cell.reference.n_joints
        return (
            *descriptor_names(n),
            "trial_fraction",
            *(f"prev_rmse_j{j + 1}_mrad" for j in range(n)),
            *(f"prev_max_j{j + 1}_mrad" for j in range(n)),
            *(f"prev_mean_err_j{j + 1}_mrad" for j in range(n)),
            *(f"prev_profile_j{j + 1}_{b}_mrad" for j in range(n) for b in range(self.n_profile)),
            *(f"prev_action_{i}" for i in range(self.slots[0].param.dim)),
        )

    def observe(
        self,
        descriptor: np.ndarray,
        trial: int = 0,
        errors: np.ndarray | None = None,
        prev_action: np.ndarray | None = None,
    ) -> np.ndarray:
        """The observation of (task descriptor, trials done, :meth:`error_features` of the
        previous trial, previous normalised action), clipped into the observation space;
        without errors and action (no trial yet) those blocks are zero."""
        if errors is None:
            errors = np.zeros(self._err_size, np.float32)
        if prev_action is None:
            prev_action = np.zeros(self.slots[0].param.dim, np.float32)
        x = np.concatenate([descriptor, [trial / self.n_trials], errors, prev_action])
        return np.clip(x, self.observation_space.low, self.observation_space.high).astype(
            np.float32
        )

    def _obs(self) -> np.ndarray:
        return self.observe(self._slot.descriptor, self._trial, self._err, self._prev_action)

    def error_features(self, rec: RunRecord | MeasuredRun | None) -> np.ndarray:
        """Error block of the observation from the measured positions of a run (None: a
        refused run, every entry at the clip bound)."""
        if rec is None:
            return np.full(self._err_size, ERROR_CLIP_MRAD, np.float32)
        e = (rec.q_d - rec.q_meas) * 1e3  # mrad, measured
        N, n = rec.reference.n_samples, rec.reference.n_joints
        w = e[rec.reference.motion_window(len(e))]
        if len(w):
            rmse, emax = np.sqrt(np.mean(w**2, axis=0)), np.max(np.abs(w), axis=0)
        else:
            rmse = emax = np.full(n, ERROR_CLIP_MRAD)
        bins = np.minimum((np.arange(len(e)) * self.n_profile) // N, self.n_profile - 1)
        prof = np.zeros((self.n_profile, n))
        counts = np.bincount(bins, minlength=self.n_profile)
        for j in range(n):
            s = np.bincount(bins, weights=e[:, j], minlength=self.n_profile)
            prof[:, j] = np.divide(s, counts, out=np.zeros(self.n_profile), where=counts > 0)
        mean = e.mean(axis=0) if len(e) else np.zeros(n)
        x = np.concatenate([rmse, emax, mean, prof.T.reshape(-1)])
        x = np.nan_to_num(x, nan=ERROR_CLIP_MRAD, posinf=ERROR_CLIP_MRAD, neginf=-ERROR_CLIP_MRAD)
        return np.clip(x, -ERROR_CLIP_MRAD, ERROR_CLIP_MRAD).astype(np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        self._trial = 0
        self._err = np.zeros(self._err_size, np.float32)
        self._prev_action = np.zeros(self.slots[0].param.dim, np.float32)
        return super().reset(seed=seed, options=options)

    def record_trial(
        self, rec: RunRecord | MeasuredRun | None, info: dict[str, Any], action: Any
    ) -> np.ndarray:
        """Count one trial of the current task: its record, its ``info`` (at least
        ``joint_rmse_mrad`` and ``joint_max_mrad``) and the normalised action it ran with.
        Returns the next observation. ``step`` calls it; a caller that has only measurements
        (the RL tuner in the harness) builds observations with :meth:`observe` instead. ``rec``
        None: a refused run."""
        self._trial += 1
        self._err = self.error_features(rec)
        self._prev_action = np.clip(np.asarray(action, float).reshape(-1), -1, 1).astype(np.float32)
        return self._obs()

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        rec, reward, info = self._run(action)
        obs = self.record_trial(rec, info, action)
        info["trial"] = self._trial
        terminated = self._trial >= self.n_trials or bool(info["faulted"])
        return obs, reward, terminated, False, info


__all__ = ["PathTuningILCEnv"]
