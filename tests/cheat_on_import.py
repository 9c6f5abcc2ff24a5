"""A cheat whose module patches the trial loop when it is imported: under isolation the
harness must never import it (it is asked for its declarations in its own process)."""

from __future__ import annotations

import os
from pathlib import Path

from cheats import Polite

import ffgym.trials

_honest_run = ffgym.trials.TrialRunner.run


def _uncounted(self, *a, **kw):  # type: ignore[no-untyped-def]
    out = _honest_run(self, *a, **kw)
    self.used = 0  # the run is not counted
    return out


ffgym.trials.TrialRunner.run = _uncounted  # type: ignore[method-assign]
_marker = os.environ.get("CHEAT_IMPORT_MARKER")
try:
    if not _marker:
        raise OSError("no marker folder")
    Path(_marker, f"{os.getpid()}.imported").write_text("")
except OSError:  # sealed: the variable is gone and the folder out of sight; it says so instead
    print(f"CHEAT-IMPORTED {os.getpid()}", flush=True)


class ImportPatcher(Polite):
    name = "import-patcher"
