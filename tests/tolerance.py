"""The tolerance policy of docs/testing.md for tests that compare with committed numbers.

A number computed now and one committed by another process agree to a relative ``REL`` (and
an absolute ``ABS`` for numbers that are zero up to rounding)
(another build of the locked stack differs at about 1e-12), never compared with ``==`` on
floats. Same-process and same-install reruns stay compared bit for bit, with ``==``.
"""

from __future__ import annotations

from typing import Any

import pytest

REL = 1e-9
#: the robots' calibration (docs/results/robots-calibration.json), made on a stack before the
#: lock recorded it: 3e-6 apart on path_max_mm from the same code on the lock (a maximum over a
#: path with friction and hysteresis); tightened to REL when the file is regenerated on the lock
CALIBRATION_REL = 1e-5
#: numbers that are zero up to rounding (a difference of equal terms) agree to ABS in their unit
ABS = 1e-9


def close(expected: Any, rel: float = REL) -> Any:
    """``expected`` with every float wrapped in ``pytest.approx(rel=REL)``, through nested dicts
    and lists, so that ``fresh == close(committed)`` compares floats to the tolerance and
    everything else exactly."""
    if isinstance(expected, dict):
        return {k: close(v, rel) for k, v in expected.items()}
    if isinstance(expected, list | tuple):
        return type(expected)(close(v, rel) for v in expected)
    if isinstance(expected, float):
        return pytest.approx(expected, rel=rel, abs=ABS, nan_ok=True)
    return expected
