"""A harness nothing a tuner does can patch: everything imported before the first tuner runs.

:func:`preload` imports, before a sweep starts any tuner process, every module the harness
imports later (the plant's compiled kernel and what numba loads with it, pandas for the
tables, tqdm, the gate): a module a tuner could rewrite is read before the tuner exists. The
job files' digests are :mod:`ffgym.benchmarks.analysis.manifest`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

#: modules the harness imports after its first tuner has started, unless imported before
LATE = (
    "numba",
    "numba.core.caching",
    "numba.core.serialize",
    "numba.np.ufunc",
    "pandas",
    "tqdm",
    "ffgym.plant.kernel",
    "ffgym.benchmarks.analysis.gate",
    "ffgym.benchmarks.analysis.tables",
    "ffgym.benchmarks.analysis.results",
)


def preload(plant_run: Callable[[], object] | None = None) -> None:
    """Import what the harness needs later (:data:`LATE`) and make one plant run
    (``plant_run``: numba loads the compiled kernel and its modules at the first), so no tuner
    can have written any of it first."""
    for name in LATE:
        importlib.import_module(name)
    if plant_run is not None:
        plant_run()
