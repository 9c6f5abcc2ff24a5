"""The RL training env: the path set trained on (never a held-out path of the generalization
suite), the wrappers (low-dimensional action, relative reward) and the factory that rebuilds the
env from the model's metadata."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym
import numpy as np

from ffgym.baselines.rl.common import ActionMap
from ffgym.benchmarks.harness import GENERALIZATION_HELDOUT
from ffgym.config import DEFAULT_ROBOT
from ffgym.errors import ConfigError
from ffgym.tasks import Task, circle, custom_task, get_task, line, polyline

if TYPE_CHECKING:
    from ffgym.envs.path_tuning import PathTuningEnv

#: held-out paths of the ``generalization`` suite: never trained on (checked in :func:`training_tasks`)
HELDOUT = GENERALIZATION_HELDOUT

_SLOW = dict(accel=3.0, jerk=30.0)  # the third paper's (COMRADE) moderate profile
_LANGE = dict(accel=8.0, jerk=80.0, lateral_accel=12.0)  # the second paper's profile


def _train_set() -> list[Task]:
    """Custom lines/circles/polylines of varied size, speed, plane and controller (the three
    papers' controllers: siasun 4 ms, krc1 12 ms, comrade 6.7 ms), plus ``lange-path2``, the
    suite's own training path. Placements near the named tasks (reachable, no singularity),
    sizes and speeds different from every held-out path."""
    c = custom_task
    return [
        c(
            line((1.0, -0.4, 0.6), (1.0, 0.4, 0.6)),
            1.2,
            "rl-line-h80-1.2",
            kind="line",
            size=0.8,
            plane="horizontal",
        ),
        c(
            line((0.95, -0.5, 0.55), (0.95, 0.5, 0.55)),
            0.8,
            "rl-line-h100-0.8",
            kind="line",
            size=1.0,
            plane="horizontal",
            controller="comrade",
            **_SLOW,
        ),
        c(
            line((1.0, 0.1, 0.45), (1.0, 0.1, 0.85)),
            0.6,
            "rl-line-v40-0.6",
            kind="line",
            size=0.4,
            plane="vertical",
            controller="krc1",
            **_LANGE,
        ),
        c(
            line((0.85, -0.3, 0.5), (1.15, 0.3, 0.7)),
            1.0,
            "rl-line-d70-1.0",
            kind="line",
            size=float(np.linalg.norm([0.3, 0.6, 0.2])),
            plane="other",
        ),
        c(
            circle((0.95, 0.0, 0.65), 0.15),
            1.0,
            "rl-circle-h30-1.0",
            kind="circle",
            size=0.3,
            plane="horizontal",
        ),
        c(
            circle((0.9, 0.05, 0.6), 0.12),
            0.9,
            "rl-circle-h24-0.9",
            kind="circle",
            size=0.24,
            plane="horizontal",
            controller="krc1",
            **_LANGE,
        ),
        c(
            circle((1.0, 0.0, 0.75), 0.12, (1, 0, 0)),
            0.9,
            "rl-circle-v24-0.9",
            kind="circle",
            size=0.24,
            plane="vertical",
        ),
        c(
            circle((1.0, 0.0, 0.6), 0.15),
            0.45,
            "rl-circle-h30-0.45",
            kind="circle",
            size=0.3,
            plane="horizontal",
            controller="comrade",
            **_SLOW,
        ),
        c(
            circle((1.05, 0.0, 0.8), 0.18, (1, 0, 0)),
            0.4,
            "rl-circle-v36-0.4",
            kind="circle",
            size=0.36,
            plane="vertical",
            controller="comrade",
            **_SLOW,
        ),
        c(
            circle((1.0, 0.1, 0.75), 0.1, (1, 0, 0)),
            1.0,
            "rl-circle-v20-1.0",
            kind="circle",
            size=0.2,
            plane="vertical",
            controller="krc1",
            **_LANGE,
        ),
        c(
            polyline(
                [(0.9, -0.1, 0.6), (0.9, 0.1, 0.6), (1.1, 0.1, 0.6), (1.1, -0.1, 0.6)], blend=0.02
            ),
            0.8,
            "rl-poly-h20-0.8",
            kind="polyline",
            size=0.2,
            plane="horizontal",
            controller="krc1",
            **_LANGE,
        ),
        get_task("lange-path2"),
    ]


#: named training sets (``--tasks`` also takes a comma-separated list of task names)
TASK_SETS: dict[str, Callable[[], list[Task]]] = {
    "train-set": _train_set,
    "lange-path2": lambda: [get_task("lange-path2")],
}


def training_tasks(spec: str | list[str]) -> list[Task]:
    """Tasks from a set name (``train-set``) or a list/comma-separated string of names
    (named tasks or names of the ``train-set`` tasks). Held-out paths are refused."""
    names = spec.split(",") if isinstance(spec, str) else list(spec)
    names = [n.strip() for n in names if n.strip()]
    if not names:
        raise ConfigError("--tasks is empty")
    custom = {t.name: t for t in _train_set()}
    out: list[Task] = []
    for n in names:
        if n in HELDOUT:
            raise ConfigError(
                f"task {n!r} is a held-out path of the generalization suite; "
                "train on other paths (e.g. --tasks train-set)"
            )
        if n in TASK_SETS:
            out += TASK_SETS[n]()
        elif n in custom:
            out.append(custom[n])
        else:
            out.append(get_task(n))  # TaskError names the known tasks
    return out


class LowDimAction(gym.ActionWrapper):
    """Expose :class:`ActionMap`'s ``k``-dim action instead of the env's full normalised box."""

    def __init__(self, env: gym.Env, amap: ActionMap) -> None:
        super().__init__(env)
        self.amap = amap
        self.names: list[str] = list(cast("PathTuningEnv", env.unwrapped).param_names)
        k = amap.indices(self.names).size
        self.action_space = gym.spaces.Box(-1.0, 1.0, (k,), np.float32)

    def action(self, action: np.ndarray) -> np.ndarray:
        return self.amap.to_normalized(action, self.names).astype(np.float32)


class RelativeReward(gym.Wrapper):
    """Reward ``1 - objective / objective_standard(task)``, clipped to ``[-floor, 1]``.

    Tasks differ by a factor 10 in joint RMSE; the relative improvement makes them count alike
    (0 = the standard controller, 1 = zero error). The standard value of each task is measured
    once at construction (one plant run per task, counted in :attr:`reference_runs`) from the
    same source as the env's reward (:meth:`~ffgym.envs.path_tuning.PathTuningEnv.objective_of`:
    the measurements on the v1 envs, the true motion on v0); a faulted run gets ``-floor``. The
    env's own reward stays in ``info["raw_reward"]``."""

    def __init__(self, env: gym.Env, floor: float = 3.0) -> None:
        super().__init__(env)
        base = cast("PathTuningEnv", env.unwrapped)
        self.floor = float(floor)
        self.standard: dict[str, float] = {}
        seed = 12345
        for slot in base.slots:
            rec = slot.cell.run("standard", seed=seed)
            self.standard[slot.cell.task.name] = base.objective_of(rec, slot.cell, seed)
        self.reference_runs = len(base.slots)
        self._task = base.task_names[0]

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._task = info["task"]
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, raw, term, trunc, info = self.env.step(action)
        info["raw_reward"] = float(raw)
        if info.get("faulted"):
            r = -self.floor
        else:
            r = 1.0 - float(info["objective_value"]) / self.standard[self._task]
        return obs, float(np.clip(r, -self.floor, 1.0)), term, trunc, info


@dataclass
class EnvConfig:
    """Everything needed to rebuild the training env (stored in the model's metadata)."""

    env_id: str = "ffgym/PathTuning-v1"
    tasks: list[str] = field(default_factory=lambda: ["train-set"])
    interface: str = "velocity"
    objective: str = "rmse"
    scenario: str = "default"
    robot: str = DEFAULT_ROBOT  # shipped robot name or URDF path (models without it: ffr14)
    action_map: dict[str, Any] = field(default_factory=lambda: ActionMap().to_dict())
    # e.g. n_trials for the ILC env, reward_source="true" (v1 default: the measurements)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    relative_reward: bool = True

    @property
    def is_ilc(self) -> bool:
        return "ILC" in self.env_id


def make_env(cfg: EnvConfig, tasks: list[Task] | None = None) -> gym.Env:
    """The wrapped training env: ffgym env -> LowDimAction -> RelativeReward."""
    import ffgym  # noqa: F401  (registers the ids)

    amap = ActionMap.from_dict(cfg.action_map)
    env = gym.make(
        cfg.env_id,
        task=tasks if tasks is not None else training_tasks(cfg.tasks),
        parametrization=amap.parametrization,
        interface=cfg.interface,
        objective=cfg.objective,
        scenario=cfg.scenario,
        robot=cfg.robot,
        **cfg.env_kwargs,
    )
    env = LowDimAction(env, amap)
    if cfg.relative_reward:
        env = RelativeReward(env)
    return env
