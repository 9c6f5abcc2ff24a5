"""What every block needs: the source checkout it reads (:class:`Repo`) and a few formatters.

The blocks read the repository, not the installed package: the documents, the committed command
outputs ``docs/results/*.json`` and the committed leaderboard jobs ``leaderboard/results/``. The
checkout is found from the current directory upward (:func:`find_repo`), not from this file, so
that an installed wheel finds it too.
"""

from __future__ import annotations

import json
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from ffgym.errors import FFGymError

if TYPE_CHECKING:
    from ffgym.benchmarks.analysis.jobresult import JobResult

NOT_A_CHECKOUT = (
    "ffgym.docfigures works on a source checkout: run it from the repository or pass --root"
)


@dataclass(frozen=True)
class Repo:
    """A source checkout of ffgym at ``root``."""

    root: Path

    @property
    def results(self) -> Path:
        """The committed command outputs."""
        return self.root / "docs" / "results"

    @property
    def leaderboard(self) -> Path:
        """The committed leaderboard jobs, one directory per suite run."""
        return self.root / "leaderboard" / "results"

    def load(self, name: str) -> dict[str, Any]:
        """The committed output ``docs/results/NAME.json``."""
        data: dict[str, Any] = json.loads((self.results / f"{name}.json").read_text())
        return data


def is_checkout(directory: Path) -> bool:
    """True if ``directory`` holds the ``pyproject.toml`` of the ``ffgym`` project."""
    try:
        meta = tomllib.loads((directory / "pyproject.toml").read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False
    project = meta.get("project")
    return isinstance(project, dict) and project.get("name") == "ffgym"


def find_repo(root: str | Path | None = None, start: Path | None = None) -> Repo:
    """The checkout at ``root`` if given, else the first directory from ``start`` (default: the
    current directory) upward that is one; a :class:`~ffgym.errors.FFGymError` otherwise."""
    if root is not None:
        d = Path(root).resolve()
        if not is_checkout(d):
            raise FFGymError(
                f"--root {root}: not an ffgym source checkout (no pyproject.toml of ffgym)"
            )
        return Repo(d)
    here = (start or Path.cwd()).resolve()
    for d in (here, *here.parents):
        if is_checkout(d):
            return Repo(d)
    raise FFGymError(NOT_A_CHECKOUT)


def fenced(text: str) -> str:
    """``text`` as a fenced Markdown code block."""
    return "```text\n" + text.rstrip("\n") + "\n```"


def value_range(values: Sequence[float], fmt: str = "{:.2f}") -> str:
    """``lo-hi`` of ``values`` in format ``fmt``, or one value when both print the same."""
    lo, hi = min(values), max(values)
    return (
        fmt.format(lo) if fmt.format(lo) == fmt.format(hi) else f"{fmt.format(lo)}-{fmt.format(hi)}"
    )


def is_train(condition: str) -> bool:
    return condition == "train"


def not_train(condition: str) -> bool:
    return condition != "train"


def improvements(
    jobs: Sequence[JobResult],
    metric: str,
    tuner: str,
    cond: Callable[[str], bool],
    suite: str | None = None,
) -> list[float]:
    """Improvement % of ``metric`` over the evaluations ``cond`` accepts (by condition name) of
    ``tuner``'s jobs (of ``suite`` if given)."""
    return [
        float(cast(float, e.improvement_pct[metric]))
        for j in jobs
        if j.job.tuner == tuner and suite in (None, j.job.suite)
        for e in j.evals
        if cond(e.condition)
    ]
