"""What a number was made with: the interpreter, the platform and the numerical stack.

Every result ffgym writes (job files, ``docs/results`` JSON, perf output, a trained model's
``meta.json``) records :func:`stack_versions`. The plant's numbers depend on the physics engine
and, at the last few digits, on the builds of numpy/scipy/numba; :data:`LOCKED` is the stack of
``requirements/lock.txt``, the one the committed results were made with (a test keeps the two
equal). Building a plant on another stack warns once per process, in one line
(:func:`check_stack`): its numbers may differ from the committed ones by more than the
tolerance policy of docs/testing.md.
"""

from __future__ import annotations

import platform
import sys
import warnings
from importlib import metadata
from typing import Any

#: the numerical stack behind every plant number: record key -> distribution name
STACK: dict[str, str] = {
    "numpy": "numpy",
    "scipy": "scipy",
    "mujoco": "mujoco-core",
    "pin": "pin",
    "numba": "numba",
}
#: recorded where they are used (imported in the process): record key -> distribution names
OPTIONAL: dict[str, tuple[str, ...]] = {
    "xgboost": ("xgboost-cpu", "xgboost"),
    "torch": ("torch",),
    "stable-baselines3": ("stable-baselines3",),
}
_MODULE = {"xgboost": "xgboost", "torch": "torch", "stable-baselines3": "stable_baselines3"}

#: the stack of requirements/lock.txt (tests/test_provenance.py checks it against the lock)
LOCKED: dict[str, str] = {
    "numpy": "2.4.6",
    "scipy": "1.17.1",
    "mujoco": "4.1.0",
    "pin": "4.1.0",
    "numba": "0.68.1",
}


class StackDriftWarning(UserWarning):
    """The physics engine or the numerical stack is not the one of the committed results."""


def _version(*dists: str) -> str | None:
    for d in dists:
        try:
            return metadata.version(d)
        except metadata.PackageNotFoundError:
            continue
    return None


def engine_version() -> str:
    """The physics engine's version (``mujoco.__version__``): part of every plant version."""
    import mujoco

    return str(mujoco.__version__)


def stack_versions() -> dict[str, str]:
    """python, platform and the numerical stack's versions; xgboost, torch and
    stable-baselines3 where this process has imported them."""
    out = {
        "python": platform.python_version(),
        "platform": platform.platform(),
    }
    for key, dist in STACK.items():
        out[key] = _version(dist) or "missing"
    out["mujoco"] = engine_version()  # the module's own word (a source build has no dist)
    for key, dists in OPTIONAL.items():
        if _MODULE[key] in sys.modules:
            out[key] = _version(*dists) or "unknown"
    return out


def with_stack(result: dict[str, Any]) -> dict[str, Any]:
    """``result`` with ``"stack": stack_versions()``: what every written result carries."""
    return {**result, "stack": stack_versions()}


def drift(now: dict[str, str] | None = None) -> dict[str, tuple[str, str]]:
    """The stack's packages whose version is not :data:`LOCKED`'s: key -> (now, locked)."""
    now = stack_versions() if now is None else now
    return {k: (now.get(k, "missing"), v) for k, v in LOCKED.items() if now.get(k) != v}


def drift_message(moved: dict[str, tuple[str, str]]) -> str:
    """One line naming what moved."""
    what = ", ".join(f"{k} {a} (locked {b})" for k, (a, b) in moved.items())
    return (
        f"ffgym: this numerical stack differs from the one of the committed results: {what}; "
        "plant numbers may differ from the leaderboard's (install with -c requirements/lock.txt; "
        "docs/testing.md, 'Tolerance policy')"
    )


_checked = False


def check_stack() -> None:
    """Warn once per process (:class:`StackDriftWarning`, one line) if the stack drifted."""
    global _checked
    if _checked:
        return
    _checked = True
    moved = drift()
    if moved:
        warnings.warn(drift_message(moved), StackDriftWarning, stacklevel=3)


def one_line_warnings() -> None:
    """Print every warning as one line ``Category: message`` (the command line's format)."""

    def fmt(message, category, filename, lineno, line=None):  # type: ignore[no-untyped-def]
        return f"{category.__name__}: {str(message).splitlines()[0] if str(message) else ''}\n"

    warnings.formatwarning = fmt
