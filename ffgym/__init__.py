"""ffgym: a Gymnasium environment and benchmark for learning feedforward control of robots.

Importing the package registers the Gymnasium ids ``ffgym/LinearPath-v3``,
``ffgym/CircularPath-v3``, ``ffgym/PathTuning-v3`` and ``ffgym/PathTuningILC-v3`` and their
``-v2``, ``-v1`` and ``-v0`` versions (:mod:`ffgym.envs`). The Python API (:mod:`ffgym.api`: ``ffgym.Problem``, ``ffgym.bench``,
``ffgym.BudgetExhausted``) is imported on first use, so ``import ffgym`` stays light.
"""

from importlib.metadata import PackageNotFoundError, version
from typing import Any

from ffgym.envs.registration import register_envs as _register_envs

try:  # the one version source is pyproject.toml, read back from the installed metadata
    __version__ = version("ffgym")
except PackageNotFoundError:  # a source tree on sys.path that was never installed
    __version__ = "0+unknown"

_register_envs()

_API = ("Problem", "bench", "BudgetExhausted")


def __getattr__(name: str) -> Any:
    # the API pulls in the harness: load it when it is first asked for, not on import ffgym
    if name in _API:
        import importlib

        return getattr(importlib.import_module("ffgym.api"), name)
    raise AttributeError(f"module 'ffgym' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_API])
