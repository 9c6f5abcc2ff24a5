"""Harness tuners that wrap a trained stable-baselines3 policy (``ppo``, ``sac``, ``td3``).

Two kinds of model, told apart by the env they were trained on (``meta.json``):

* **universal** (``ffgym/PathTuning-v1`` or ``-v2``, or ``-v0`` for older models): the policy maps a task descriptor (what a user knows
  before running: path kind, size, speed, peak joint speeds, interpolation cycle ...) to a
  feedforward. The tuner spends **no** plant runs on the job's task (``done()`` is True at
  once); ``feedforward(view)`` asks the policy for each evaluated task, held-out paths included
  (zero-shot transfer).
* **update law** (``ffgym/PathTuningILC-v1`` / ``-v2`` / ``-v0``): the policy maps (descriptor, previous trial's
  errors, previous action) to the next action. On the job's task it runs up to K trials
  (``n_trials`` of training) through the harness, each counted, and keeps the best; on other
  tasks (held out, no trials allowed there) it gives its first-trial action. Its error features
  come from the measured run the harness tells (encoder positions only).

Budget accounting: training episodes are plant runs too. ``train_runs`` (from the model's
``meta.json``: env steps + the standard runs of the relative reward) is an attribute of the
tuner; the harness writes it into the job result beside ``n_runs`` (runs to tune), so a row
reads "runs to train + runs to tune".

The action is mapped by the model's :class:`~ffgym.baselines.rl.common.ActionMap` onto the job's
parametrisation (``vff-poly`` by default), so ``best()`` is a vector of that parametrisation in
physical units, like every other tuner's.

Plant version: a model is trained on one plant family (``meta.json`` ``plant_version``:
:func:`ffgym.envs.common.plant_version` of its scenario and robot). A tuner never learns the
job's scenario (the rules), so the job's plant version as the tuner can know it is today's
definition of the model's scenario on the job's robot: if that differs from the recorded one
(the scenario or the robot data changed since training, or the job runs another robot) or the
model records none, ``setup`` warns (:class:`StalePlantWarning`) and keeps the note in
``plant_note`` and in every trial's ``info``.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ffgym.baselines.rl.common import MODEL_FILE, VECNORM_FILE, ActionMap, read_meta
from ffgym.config import DEFAULT_ROBOT, RobotSpec, load_robot
from ffgym.envs.common import StalePlantWarning, descriptor
from ffgym.envs.common import plant_mismatch as common_plant_mismatch
from ffgym.envs.ilc import PathTuningILCEnv
from ffgym.envs.path_tuning import PathTuningEnv
from ffgym.errors import ConfigError
from ffgym.parametrizations import for_cell
from ffgym.record import FeedforwardSignals, MeasuredRun
from ffgym.tuning import TaskView, Trial, Tuner, TuningContext

MODELS_DIR = Path(__file__).parent / "models"


def _datasheet_robot(view: TaskView, trained_on: str) -> RobotSpec | None:
    """The job's robot as its files say (the view's nominal model holds identified values):
    the model's robot reference if it names the same robot, else the view's robot by name."""
    for ref in (trained_on, view.robot):
        try:
            rb = load_robot(ref)
        except (ConfigError, OSError):
            continue
        if rb.name == view.robot:
            return rb
    return None


def plant_mismatch(meta: dict[str, Any], view: TaskView) -> str | None:
    """Why the plant a model was trained on (``meta["plant_version"]``) is not the job's as
    far as a tuner can know it (today's definition of the model's scenario on the job's
    robot), or None if it is the same."""
    env = meta["env"]
    robot = _datasheet_robot(view, str(env.get("robot", DEFAULT_ROBOT)))
    if robot is None:
        return f"robot {view.robot!r} cannot be loaded by name: its plant version is unknown"
    scenario = str(env.get("scenario", "default"))
    return common_plant_mismatch(meta.get("plant_version"), scenario, robot, "ffgym train")


class _Policy:
    """A saved model + its observation normalisation, as a function obs -> action."""

    def __init__(self, folder: Path, algo: str) -> None:
        import torch
        from stable_baselines3 import PPO, SAC, TD3
        from stable_baselines3.common.base_class import BaseAlgorithm

        torch.set_num_threads(1)
        self.folder = Path(folder)
        self.meta = read_meta(self.folder)
        if self.meta["algo"] != algo:
            raise ConfigError(f"{folder} holds a {self.meta['algo']} model, not {algo}")
        algos: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC, "td3": TD3}
        cls = algos[algo]
        self.model = cls.load(self.folder / MODEL_FILE, device="cpu")
        self.obs_rms: Any = None
        self.clip_obs = 10.0
        self.epsilon = 1e-8
        vn = self.folder / VECNORM_FILE
        if self.meta.get("normalize") and vn.exists():
            import pickle

            with open(vn, "rb") as f:
                v = pickle.load(f)
            self.obs_rms, self.clip_obs, self.epsilon = v.obs_rms, v.clip_obs, v.epsilon

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x = np.asarray(obs, dtype=np.float64)
        if self.obs_rms is not None:  # VecNormalize.normalize_obs, without an env
            x = np.clip(
                (x - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon),
                -self.clip_obs,
                self.clip_obs,
            )
        a, _ = self.model.predict(x.astype(np.float32), deterministic=True)
        return np.asarray(a, dtype=float).reshape(-1)


class RLTuner(Tuner):
    """Base of the SB3 policy tuners; subclasses set ``name``/``algo``.

    ``model``: a folder written by ``ffgym train`` (``model.zip`` + ``meta.json``), or a name
    under ``baselines/rl/models/``. Default: the committed model of the algorithm trained with
    the job's seed, ``ALGO-pathtuning-s{seed}`` (``-s0`` if that seed was not trained)."""

    algo: str = ""
    extra = "rl"
    parametrization = "vff-poly"
    _ilc_default: bool = False  # default to the committed update-law models (the -ilc tuners)

    def __init__(self, model: str | Path | None = None) -> None:
        self.model_arg = model
        self.train_runs: int | None = None  # known once a model is loaded (setup)
        self.plant_note: str | None = None  # set in setup if the model's plant is not the job's
        if model is not None:  # fail at construction on a wrong path, not mid-sweep
            self._load(self._resolve(model))

    def _default_model(self, seed: int) -> str:
        """``ALGO-pathtuning-s{seed}`` if committed (an independent training run per job seed,
        so CIs over job seeds include training variance), else ``-s0``."""
        kind = "pathtuningilc" if self._ilc_default else "pathtuning"
        name = f"{self.algo}-{kind}-s{seed}"
        return name if (MODELS_DIR / name / MODEL_FILE).exists() else f"{self.algo}-{kind}-s0"

    def _resolve(self, model: str | Path) -> Path:
        p = Path(model)
        d = p if p.is_dir() else MODELS_DIR / str(model)
        if not (d / MODEL_FILE).exists():
            raise ConfigError(
                f"{self.name}: no trained model at {d} (expected {MODEL_FILE}); "
                f"train one with `ffgym train {self.algo} --out DIR`"
            )
        return d

    def _load(self, folder: Path) -> None:
        self.model_dir = folder
        self.policy = _Policy(folder, self.algo)
        meta = self.policy.meta
        self.env_cfg: dict[str, Any] = meta["env"]
        self.amap = ActionMap.from_dict(self.env_cfg["action_map"])
        self.parametrization = self.amap.parametrization
        self.train_runs = int(meta["train_runs"])  # counted in the job result
        self.is_ilc = "ILC" in self.env_cfg["env_id"]
        self.n_trials = (
            int(self.env_cfg.get("env_kwargs", {}).get("n_trials", 5)) if self.is_ilc else 0
        )

    # ------------------------------------------------------------------ observations
    def _obs_builder(self, view: TaskView) -> PathTuningEnv:
        """An env of the training env's kind on the job's task, built on the public default
        scenario (a digital twin: the harness's plant is hidden). Used only for its observation
        code (:meth:`observe`, :meth:`error_features`); it never runs."""
        import gymnasium as gym

        from ffgym.envs.registration import register_envs

        register_envs()  # the ids (import ffgym would do it too, and pull in the API)

        env = gym.make(
            self.env_cfg["env_id"],
            task=view.task,
            parametrization=self.amap.parametrization,
            interface=view.interface,
            objective=self.env_cfg["objective"],
            robot=view.nominal.robot,
            **self.env_cfg.get("env_kwargs", {}),
        ).unwrapped
        assert isinstance(env, PathTuningEnv)
        env.reset(seed=0)
        want = self.policy.model.observation_space.shape
        assert want is not None  # a Box space
        if env.observation_space.shape != want:
            raise ConfigError(
                f"{self.name}: the model observes {want[0]} values (trained on robot "
                f"{self.env_cfg.get('robot', 'ffr14')!r}), robot {view.robot!r} gives "
                f"{env.observation_space.shape[0]}: train a model on it (ffgym train --robot)"
            )
        return env

    def _obs(self, view: TaskView) -> np.ndarray:
        """First-trial observation of ``view`` (the view's descriptor: gains etc. as given)."""
        return self._env.observe(descriptor(view))  # ILC env: no trial yet, error block zero

    def _params(self, view: TaskView, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Policy action -> (normalised u, physical params) of the parametrisation on ``view``."""
        p = for_cell(self.amap.parametrization, view)
        u = self.amap.to_normalized(action, list(p.names))
        return u, p.denormalize(u)

    def _first_action(self, view: TaskView) -> np.ndarray:
        return self.policy(self._obs(view))

    # ------------------------------------------------------------------ ask / tell
    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        if self.model_arg is None:
            self._load(self._resolve(self._default_model(int(ctx.seed))))
        if (
            ctx.parametrization is not None
            and ctx.parametrization.name != self.amap.parametrization
        ):
            raise ConfigError(
                f"{self.name}: the model acts on {self.amap.parametrization!r}, the job "
                f"uses {ctx.parametrization.name!r}; drop --parametrization"
            )
        why = plant_mismatch(self.policy.meta, ctx.view)
        self.plant_note = (
            None if why is None else f"{self.name}: model {self.model_dir.name}: {why}"
        )
        if self.plant_note is not None:
            warnings.warn(self.plant_note, StalePlantWarning, stacklevel=2)
        self._env = self._obs_builder(ctx.view)
        self._descriptor = descriptor(ctx.view)
        self._action = self._first_action(ctx.view)
        self._best_action = self._action.copy()
        self._best_score = np.inf
        self._told = 0

    def done(self) -> bool:
        return not self.is_ilc or self._told >= self.n_trials

    def ask(self) -> Trial:
        u, params = self._params(self.ctx.view, self._action)
        info: dict[str, Any] = {"u": u.tolist(), "action": self._action.tolist()}
        if self.plant_note is not None:
            info["plant_note"] = self.plant_note
        return Trial(params=params, info=info)

    def tell(self, trial: Trial, record: MeasuredRun, score: float) -> None:
        a = np.asarray(trial.info["action"], dtype=float)
        self._told += 1
        if score < self._best_score:
            self._best_score, self._best_action = float(score), a.copy()
        env = self._env  # the ILC env's own feature code: previous errors, trial count, action
        assert isinstance(env, PathTuningILCEnv), "only update-law models run trials"
        prev = np.clip(self.amap.to_normalized(a, env.param_names), -1, 1).astype(np.float32)
        err = env.error_features(None if record.refused else record)
        self._action = self.policy(env.observe(self._descriptor, self._told, err, prev))

    def best(self) -> np.ndarray:
        return self._params(self.ctx.view, self._best_action)[1]

    def feedforward(self, view: TaskView) -> FeedforwardSignals:
        same = view.task == self.ctx.task and view.controller == self.ctx.controller
        action = self._best_action if same else self._first_action(view)
        u, params = self._params(view, action)
        return for_cell(self.amap.parametrization, view).decode(params)


class PPOTuner(RLTuner):
    """PPO policy (universal by default; pass ``model=`` for an ILC-trained one)."""

    name = "ppo"
    algo = "ppo"


class SACTuner(RLTuner):
    """SAC policy (universal by default; pass ``model=`` for an ILC-trained one)."""

    name = "sac"
    algo = "sac"


class TD3Tuner(RLTuner):
    """TD3 policy (universal by default; pass ``model=`` for an ILC-trained one)."""

    name = "td3"
    algo = "td3"


class _ILC(RLTuner):
    """Default to the committed update-law models of the algorithm."""

    _ilc_default = True


class PPOILCTuner(_ILC, PPOTuner):
    name = "ppo-ilc"


class SACILCTuner(_ILC, SACTuner):
    name = "sac-ilc"


class TD3ILCTuner(_ILC, TD3Tuner):
    name = "td3-ilc"


__all__ = [
    "PPOILCTuner",
    "PPOTuner",
    "RLTuner",
    "SACILCTuner",
    "SACTuner",
    "StalePlantWarning",
    "TD3ILCTuner",
    "TD3Tuner",
    "plant_mismatch",
]
