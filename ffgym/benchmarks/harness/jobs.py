"""The pieces of one job and the checks of a sweep before it runs.

:func:`job_seeds` (the job's seed scheme), :func:`job_tuner` (its tuner with its settings),
:func:`make_cell` (the cell of its training task or of an evaluation condition, on a plant draw)
and :func:`resolve_parametrization` are what :func:`ffgym.benchmarks.harness.run_job` and the
Python API (:mod:`ffgym.api`) build a job from; :func:`validate` finds every mistake of a sweep
(names, tuners and what they declare, interfaces, unreachable paths) before its first job.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterable
from typing import Any, cast

from ffgym.baselines.registry import make_tuner
from ffgym.benchmarks.harness.isolation import IsolatedTuner, Isolation, isolated_class, start_tuner
from ffgym.benchmarks.harness.suites import Condition, JobSpec, job_task
from ffgym.cell import RobotCell
from ffgym.config import INTERFACES, Interface, get_scenario, load_robot, robot_label
from ffgym.errors import ConfigError, TaskError
from ffgym.metrics import objective
from ffgym.parametrizations import parametrization_class
from ffgym.seeds import PUBLIC_SALT
from ffgym.trials import Seeds
from ffgym.tuning import Tuner

__all__ = [
    "isolated_tuner",
    "job_seeds",
    "job_tuner",
    "make_cell",
    "parametrization_name",
    "resolve_parametrization",
    "validate",
]


# --------------------------------------------------------------------------- seeds


def job_seeds(spec: JobSpec) -> Seeds:
    """The seed scheme of a job (plant draw, trial and evaluation noise), salted by its plant
    salt: see :class:`ffgym.seeds.Seeds`."""
    if spec.plant_salt.startswith("private-"):
        raise ConfigError(
            "this job was read back from a result file of a private plant salt; rerun it with "
            "the salt itself (--plant-salt or FFGYM_PLANT_SALT)"
        )
    return Seeds(spec.seed, spec.plant_salt)


def job_tuner(spec: JobSpec) -> Tuner:
    """The job's tuner: its class (a name, ``module:Class`` or ``file.py:Class``) built with
    the job's settings (``tuner_args``)."""
    return make_tuner(spec.tuner_load, **dict(spec.tuner_args))


# --------------------------------------------------------------------------- cells


def make_cell(
    spec: JobSpec, condition: Condition | None = None, plant_seed: int | None = None
) -> RobotCell:
    """The cell of a job's training task, or of an evaluation condition (its plant changes; a
    condition may name another robot), on the plant draw ``plant_seed`` (None: the scenario's
    reference draw)."""
    task = job_task(spec, condition.task if condition else spec.task)
    scenario = get_scenario(spec.scenario)
    overrides: dict[str, Any] = {}
    if condition is not None:
        if condition.scenario:
            scenario = scenario.replace(
                name=f"{scenario.name}+{condition.name}", **dict(condition.scenario)
            )
        base = task.controller_config()
        for k, v in condition.controller:
            if k.endswith("_scale"):  # kp_scale -> kp * factor, per joint
                key = {"kp_scale": "kp", "velocity_bandwidth_scale": "velocity_bandwidth_hz"}.get(k)
                if key is None:
                    raise ConfigError(f"condition {condition.name!r}: unknown gain scale {k!r}")
                overrides[key] = tuple(float(x) * float(v) for x in getattr(base, key))
            else:
                overrides[k] = v
    robot = (condition.robot if condition is not None else None) or spec.robot
    interface = cast("Interface | None", spec.interface)  # validated by RobotCell.make
    return RobotCell.make(
        task, scenario, interface=interface, robot=robot, plant_seed=plant_seed, **overrides
    )


def resolve_parametrization(spec: JobSpec, tuner: Tuner, interface: str) -> str:
    """The job's parametrisation: the spec's, else the tuner's default, else the suite's
    fallback for this interface (generic tuners on e.g. a position interface)."""
    return parametrization_name(spec, tuner.parametrization, interface)


def parametrization_name(spec: JobSpec, name: str, interface: str) -> str:
    """:func:`resolve_parametrization` for a default parametrisation ``name`` (a tuner class's,
    or the Python API's)."""
    if spec.parametrization:
        return spec.parametrization
    try:
        fits = interface in parametrization_class(name).interfaces
    except (ConfigError, ImportError):
        fits = False
    fb = dict(spec.fallback).get(interface)
    return fb if (not fits and fb) else name


# --------------------------------------------------------------------------- checks


def isolated_tuner(spec: JobSpec, iso: Isolation | None) -> IsolatedTuner | None:
    """The job's tuner in its own process where ``iso`` applies to the job, else None. A
    private salt is kept out of the tuner process's environment under any name."""
    public = spec.plant_salt == PUBLIC_SALT
    if iso is None or not iso.applies(spec.tuner_load, public):
        return None
    secrets = () if public else (spec.plant_salt,)
    return start_tuner(spec.tuner_load, iso, dict(spec.tuner_args), secrets)


def _declared_class(job: JobSpec, iso: Isolation | None) -> type[Tuner]:
    """What the job's tuner declares, read from the tuner built once with the job's settings
    (:func:`~ffgym.baselines.registry.make_tuner`: its extra, its settings' names, types and
    values, a model path it loads). A tuner that runs isolated is built in its own process:
    the harness never imports code it isolates."""
    if iso is not None and iso.applies(job.tuner_load, job.plant_salt == PUBLIC_SALT):
        return isolated_class(job.tuner_load, iso, dict(job.tuner_args))
    with contextlib.redirect_stdout(sys.stderr):  # its prints, as in its job (run_job)
        return type(make_tuner(job.tuner_load, **dict(job.tuner_args)))


def validate(
    jobs: Iterable[JobSpec],
    isolation: Isolation | None = None,
    reference: type[Tuner] | None = None,
) -> None:
    """Fail fast (ConfigError / TaskError, one line) on everything that cannot work, before
    any run: names, tuners (their settings and what they declare they need), interfaces and
    parametrisations, and every task's reference on its robot (reachable, within the joint
    speeds: what ``ffgym run`` checks first). ``reference``: the class every job runs instead
    of its named tuner (the oracle reference: checked as declared, never looked up by name)."""
    jobs = list(jobs)
    if isolation is not None and any(
        isolation.applies(j.tuner_load, False) for j in jobs if j.plant_salt != PUBLIC_SALT
    ):
        isolation.check_private()  # fail closed: no private-salt tuner runs unsealed
    classes: dict[str, type[Tuner]] = {}
    for j in jobs:
        key = repr((j.tuner_load, j.tuner_args, j.plant_salt == PUBLIC_SALT))
        if key not in classes:
            classes[key] = reference or _declared_class(j, isolation)
    for name in sorted(
        {j.robot for j in jobs} | {c.robot for j in jobs for c in j.heldout if c.robot}
    ):
        load_robot(name)
    for j in jobs:
        task = job_task(j, j.task)
        objective(j.objective)
        get_scenario(j.scenario)
        if j.parametrization:
            parametrization_class(j.parametrization)
        for c in j.heldout:
            job_task(j, c.task)
        for t in j.trial_tasks:
            job_task(j, t)
        if j.interface is not None and j.interface not in INTERFACES:
            raise ConfigError(f"unknown interface {j.interface!r}; known: {', '.join(INTERFACES)}")
        _check_declared(
            j,
            classes[repr((j.tuner_load, j.tuner_args, j.plant_salt == PUBLIC_SALT))],
            j.interface or task.controller_config().interface,
        )
    _check_references(jobs)


def _check_declared(job: JobSpec, cls: type[Tuner], interface: str) -> None:
    """What the tuner class declares it needs (:class:`~ffgym.tuning.Tuner`), against the job."""
    where = f"tuner {job.tuner!r} on task {job.task!r}"
    if cls.interfaces and interface not in cls.interfaces:
        raise ConfigError(
            f"{where}: it tunes the {' or '.join(cls.interfaces)} interface, the job has "
            f"{interface!r} (choose another tuner, or --interface)"
        )
    missing = [t for t in cls.needs_trial_tasks if t != job.task and t not in job.trial_tasks]
    if missing:
        raise ConfigError(
            f"{where}: it runs trials on {', '.join(missing)}, which the suite entry does not "
            "declare (trial_tasks)"
        )
    if cls.needs_parametrization:
        name = parametrization_name(job, cls.parametrization, interface)
        fits = parametrization_class(name).interfaces
        if interface not in fits:
            raise ConfigError(
                f"{where}: its parametrisation {name!r} needs the {' or '.join(fits)} "
                f"interface, the job has {interface!r} (give --parametrization)"
            )


def _check_references(jobs: list[JobSpec]) -> None:
    """Build each distinct task's reference once on the scenario's reference draw: an
    unreachable or singular point, or a joint too fast, is found before the first job."""
    seen: set[str] = set()
    for j in jobs:
        conds = [None, *(Condition(t, t) for t in j.trial_tasks), *j.heldout]
        for c in conds:
            name = c.task if c is not None else j.task
            robot = (c.robot if c is not None else None) or j.robot
            key = repr((name, j.task_defs.get(name), robot, j.interface, j.scenario, c))
            if key in seen:
                continue
            seen.add(key)
            try:
                _ = make_cell(j, c).reference
            except TaskError as e:
                raise TaskError(f"task {name!r} on robot {robot_label(robot)}: {e}") from None
