"""Env ids and their defaults: the one place ids are declared (no heavy imports here)."""

from __future__ import annotations

_PATH = "ffgym.envs.path_tuning:PathTuningEnv"
_ILC = "ffgym.envs.ilc:PathTuningILCEnv"

#: env id -> (entry point, default kwargs). Variants are keyword arguments, not copied classes.
#: ``version`` is the id's own number (the class docstrings' version history): the ``-v0`` ids keep
#: the reward of the true motion and their flat ``info``; ``-v2`` is ``-v1`` on the first paper's
#: paths with their Table-4 path profile; ``-v3`` is ``-v2`` on those paths as calibrated to the
#: paper's starting points (the line's tool orientation, the circle's speed and place).
ENV_SPECS: dict[str, tuple[str, dict[str, object]]] = {
    # v0/v1 keep the first paper's paths on their earlier profile (``linear-a10``, ``circle-a10``)
    "ffgym/LinearPath-v0": (
        _PATH,
        {"task": "linear-a10", "parametrization": "vff-poly", "version": 0},
    ),
    "ffgym/CircularPath-v0": (
        _PATH,
        {"task": "circle-a10", "parametrization": "vff-poly", "version": 0},
    ),
    "ffgym/PathTuning-v0": (_PATH, {"task": "linear-a10", "version": 0}),
    "ffgym/PathTuningILC-v0": (_ILC, {"task": "linear-a10", "version": 0}),
    "ffgym/LinearPath-v1": (
        _PATH,
        {"task": "linear-a10", "parametrization": "vff-poly", "version": 1},
    ),
    "ffgym/CircularPath-v1": (
        _PATH,
        {"task": "circle-a10", "parametrization": "vff-poly", "version": 1},
    ),
    "ffgym/PathTuning-v1": (_PATH, {"task": "linear-a10", "version": 1}),
    "ffgym/PathTuningILC-v1": (_ILC, {"task": "linear-a10", "version": 1}),
    # v2: the v1 envs on the first paper's paths with their Table-4 profile
    # defined them (``linear-v2``, ``circle-v2``)
    "ffgym/LinearPath-v2": (
        _PATH,
        {"task": "linear-v2", "parametrization": "vff-poly", "version": 2},
    ),
    "ffgym/CircularPath-v2": (
        _PATH,
        {"task": "circle-v2", "parametrization": "vff-poly", "version": 2},
    ),
    "ffgym/PathTuning-v2": (_PATH, {"task": "linear-v2", "version": 2}),
    "ffgym/PathTuningILC-v2": (_ILC, {"task": "linear-v2", "version": 2}),
    # v3: the v2 envs on the first paper's paths as calibrated to the paper's starting points
    # (``linear``, ``circle``)
    "ffgym/LinearPath-v3": (_PATH, {"task": "linear", "parametrization": "vff-poly", "version": 3}),
    "ffgym/CircularPath-v3": (
        _PATH,
        {"task": "circle", "parametrization": "vff-poly", "version": 3},
    ),
    "ffgym/PathTuning-v3": (_PATH, {"task": "linear", "version": 3}),
    "ffgym/PathTuningILC-v3": (_ILC, {"task": "linear", "version": 3}),
}
ENV_IDS: tuple[str, ...] = tuple(ENV_SPECS)
#: the newest version of every id
LATEST_IDS: tuple[str, ...] = tuple(i for i in ENV_IDS if i.endswith("-v3"))


def register_envs() -> None:
    """Register every id of :data:`ENV_SPECS` with Gymnasium (idempotent).

    No ``max_episode_steps``: the envs end their episodes themselves (after one trial, or
    after K trials for the ILC env), so no TimeLimit wrapper marks them truncated.
    """
    import gymnasium

    for env_id, (entry, kwargs) in ENV_SPECS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry, kwargs=dict(kwargs))
