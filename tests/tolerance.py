"""The tolerance policy of docs/testing.md for tests that compare with committed numbers.

A number computed now and one committed by another process agree to a relative ``REL``
(another build of the locked stack differs at about 1e-12), never compared with ``==`` on
floats. Same-process and same-install reruns stay compared bit for bit, with ``==``.
"""

from __future__ import annotations

from typing import Any

import pytest

REL = 1e-9


def close(expected: Any) -> Any:
    """``expected`` with every float wrapped in ``pytest.approx(rel=REL)``, through nested dicts
    and lists, so that ``fresh == close(committed)`` compares floats to the tolerance and
    everything else exactly."""
    if isinstance(expected, dict):
        return {k: close(v) for k, v in expected.items()}
    if isinstance(expected, list | tuple):
        return type(expected)(close(v) for v in expected)
    if isinstance(expected, float):
        return pytest.approx(expected, rel=REL, nan_ok=True)
    return expected
