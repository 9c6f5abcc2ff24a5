"""Gymnasium environments of ffgym (registered when ``ffgym`` is imported).

==========================  ===================================  =====================================
id                          class                                defaults
==========================  ===================================  =====================================
``ffgym/LinearPath-v3``     :class:`PathTuningEnv`               task ``linear``, ``vff-poly``
``ffgym/CircularPath-v3``   :class:`PathTuningEnv`               task ``circle``, ``vff-poly``
``ffgym/PathTuning-v3``     :class:`PathTuningEnv`               any task or list, ``bspline``
``ffgym/PathTuningILC-v3``  :class:`PathTuningILCEnv`            K = 5 trials per episode, ``bspline``
==========================  ===================================  =====================================

v1, v2 and v3 reward the measured objective (``reward_source="true"`` on request); v3 runs the
first paper's paths as calibrated to the paper's starting points, v2 in their earlier definition
(CHANGELOG.md) (``linear-v2``, ``circle-v2``: their Table-4 path profile), v1 and v0 on the earlier
profile (``linear-a10``, ``circle-a10``); every earlier id is still registered and behaves as
released (v0: reward of the true motion): see the classes' version history.
"""

from __future__ import annotations

from typing import Any

from ffgym.envs.registration import ENV_IDS, ENV_SPECS, LATEST_IDS, register_envs

_LAZY = {
    "PathTuningEnv": "ffgym.envs.path_tuning",
    "PathTuningILCEnv": "ffgym.envs.ilc",
    "FAULT_SCORE": "ffgym.trials",
    "plant_version": "ffgym.envs.common",
    "plant_mismatch": "ffgym.envs.common",
    "StalePlantWarning": "ffgym.envs.common",
    "measure_env_overhead": "ffgym.envs.perf",
}


def __getattr__(name: str) -> Any:
    # env classes load MuJoCo/Pinocchio; import them only when used
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'ffgym.envs' has no attribute {name!r}")


__all__ = [
    "ENV_IDS",
    "ENV_SPECS",
    "FAULT_SCORE",
    "LATEST_IDS",
    "PathTuningEnv",
    "PathTuningILCEnv",
    "StalePlantWarning",
    "measure_env_overhead",
    "plant_mismatch",
    "plant_version",
    "register_envs",
]
