"""Which definitions a job file recorded have changed since: the tasks and controllers whose
digest today is not the one the job ran on (a resume reruns such a job, a report marks it)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from ffgym.config import get_controller
from ffgym.errors import FFGymError
from ffgym.tasks import build_task, get_task


def _changed(recorded: Mapping[str, str], today: Callable[[str], str]) -> list[str]:
    """The names of ``recorded`` whose digest ``today`` is another, or that are gone."""
    out = []
    for name, digest in recorded.items():
        try:
            now: str | None = today(name)
        except FFGymError:
            now = None
        if now != digest:
            out.append(name)
    return out


def changed_controllers(recorded: Mapping[str, str]) -> list[str]:
    """The controllers of ``recorded`` (a job file's ``controllers_sha256``) whose definition
    today is not the one the job ran on, or is gone."""
    return _changed(recorded, lambda name: get_controller(name).digest())


def changed_tasks(
    recorded: Mapping[str, str], task_defs: Mapping[str, Any], suite: str
) -> list[str]:
    """The tasks of ``recorded`` (a job file's ``tasks_sha256``) whose definition today (the
    job's own ``task_defs``, else the named task) is not the one the job ran on, or is gone."""

    def today(name: str) -> str:
        d = task_defs.get(name)
        return (get_task(name) if d is None else build_task(name, d, suite)).digest()

    return _changed(recorded, today)
