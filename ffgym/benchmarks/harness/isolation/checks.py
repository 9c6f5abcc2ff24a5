"""What a tuner reports, made safe to record and print: counts checked, text made one line.

A tuner's numbers (``train_runs``) go into job files and tables, its text (an exception's type,
message and place, its declared name) into job files and onto the user's terminal. A count
that is not a non-negative integer is refused; text loses every control character (newlines,
terminal escapes), so no tuner can print a forged line of the harness.
"""

from __future__ import annotations

from typing import Any

from ffgym.errors import FFGymError

#: the largest plant-run count a tuner may report (10^12 runs: far beyond any training)
MAX_COUNT = 10**12
#: characters kept of one line of a tuner's text
MAX_LINE = 500


class ReportError(FFGymError):
    """A number a tuner reports that is not what the contract says."""


def one_line(text: Any, limit: int = MAX_LINE) -> str:
    """``text`` as one printable line: control characters (newlines and escapes included)
    become spaces, runs of spaces one, at most ``limit`` characters."""
    s = "".join(c if c.isprintable() else " " for c in str(text))
    s = " ".join(s.split())
    return s if len(s) <= limit else s[: limit - 3] + "..."


def count(value: Any, what: str) -> int | None:
    """A run count a tuner reports (None: none): an int in [0, :data:`MAX_COUNT`], else a
    :class:`ReportError` naming it."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_COUNT:
        raise ReportError(
            f"the tuner reports {what} = {one_line(repr(value), 60)}, not a count of plant "
            f"runs (an integer in 0..{MAX_COUNT})"
        )
    return value
