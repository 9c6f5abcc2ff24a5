"""Suite files (TOML): the parser and validator, and the shipped suites.

A suite file holds a ``[suite]`` table (tuners, seeds, budget, scenario, robot), task
definitions in ``[tasks.NAME]`` tables (task tables as in a task file, read by
:mod:`ffgym.tasks.taskfile`) and training entries in ``[[entries]]`` with their held-out
conditions (format and units: ``docs/tasks.md``). Every error is one line naming the file and
the key, raised as :class:`~ffgym.errors.ConfigError`. Tuner names are checked against the
registry without importing the tuners (one may need an optional extra); objectives against
:func:`ffgym.metrics.objective`.

The shipped suites are ``ffgym/benchmarks/suites/*.toml`` (:data:`SUITES`, read on import);
:func:`get_suite` also takes a file name.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path as FilePath
from typing import Any

from ffgym.baselines.registry import is_path, known_tuners
from ffgym.benchmarks import SUITE_DIR
from ffgym.benchmarks.harness.suites import Condition, Suite, SuiteEntry, TunerChoice
from ffgym.config import DEFAULT_ROBOT, INTERFACES, ControllerConfig, Scenario, get_scenario
from ffgym.errors import ConfigError, FFGymError
from ffgym.metrics import objective
from ffgym.tasks import TASKS, task_definition
from ffgym.tasks.validate import (
    Where,
    boolean,
    check_keys,
    choice,
    integer,
    read_toml,
    robot_ref,
    string,
)

_SUITE_KEYS = {"name", "description", "tuners", "seeds", "budget", "scenario", "robot"}
_ENTRY_KEYS = {
    "task",
    "objective",
    "heldout",
    "interface",
    "fallback",
    "robot",
    "trial_tasks",
    "tracker",
}
_CONDITION_KEYS = {"name", "task", "scenario", "controller", "robot"}
_TUNER_KEYS = {"name", "tuner", "args"}
GAIN_SCALES = ("kp_scale", "velocity_bandwidth_scale")


def _mapping(v: Any, where: Where, allowed: set[str]) -> tuple[tuple[str, Any], ...]:
    check_keys(v, where, allowed)
    for k, x in v.items():
        if isinstance(x, dict | list):
            raise (where / k).error(f"must be a number, boolean or string, got {x!r}")
    return tuple(sorted(v.items()))


def _condition(v: Any, where: Where, tasks: set[str], base: FilePath) -> Condition:
    check_keys(v, where, _CONDITION_KEYS, {"task"})
    task = choice(v["task"], where / "task", sorted(tasks))
    sc_fields = {f.name for f in dataclasses.fields(Scenario)} - {"name"}
    ctl_fields = {f.name for f in dataclasses.fields(ControllerConfig)} - {"name"}
    return Condition(
        string(v.get("name", task), where / "name"),
        task,
        scenario=_mapping(v.get("scenario", {}), where / "scenario", sc_fields),
        controller=_mapping(
            v.get("controller", {}), where / "controller", ctl_fields | set(GAIN_SCALES)
        ),
        robot=robot_ref(v["robot"], where / "robot", base) if "robot" in v else None,
    )


def _tuner_ref(t: str, where: Where, base: FilePath) -> str:
    """A tuner name (checked without importing: a tuner may need an optional extra), a
    ``module:Class``, or a ``file.py:Class`` (relative to the suite file)."""
    known = known_tuners()
    if t in known:
        return t
    if not is_path(t):
        raise where.error(
            f"unknown tuner {t!r}; known: {', '.join(known)} (or module:Class, file.py:Class)"
        )
    mod, _, cls = t.rpartition(":")
    if mod.endswith(".py") and not FilePath(mod).is_absolute():
        mod = str((base / mod).resolve())
        if not FilePath(mod).is_file():
            raise where.error(f"no such tuner file {mod}")
    return f"{mod}:{cls}"


def _tuners(v: Any, where: Where, base: FilePath) -> tuple[list[str], dict[str, TunerChoice]]:
    """``tuners = ["standard", { name = "cma-small", tuner = "cma-es", args = { popsize = 4 }
    }]``: the names in order and the tuners with settings."""
    if not isinstance(v, list) or not v:
        raise where.error("must be a non-empty list of tuner names or {name, tuner, args} tables")
    names: list[str] = []
    settings: dict[str, TunerChoice] = {}
    for i, t in enumerate(v):
        wt = where / i
        if isinstance(t, dict):
            check_keys(t, wt, _TUNER_KEYS, {"tuner"})
            tuner = _tuner_ref(string(t["tuner"], wt / "tuner"), wt / "tuner", base)
            # default name: a registered tuner's own; a class's ``name`` (read when it loads)
            name = string(t["name"], wt / "name") if "name" in t else ""
            args = t.get("args", {})
            check_keys(args, wt / "args", set(args))
            key = name or tuner
            own = "" if is_path(tuner) else tuner
            settings[key] = TunerChoice(name or own, tuner, tuple(sorted(args.items())))
            names.append(key)
        else:
            names.append(_tuner_ref(string(t, wt), wt, base))
    if len(set(names)) != len(names):
        raise where.error(f"a tuner is listed twice: {', '.join(names)}")
    return names, settings


def load_suite_file(file: str | FilePath) -> Suite:
    """A :class:`~ffgym.benchmarks.harness.suites.Suite` from a suite file (validated: every error
    names the file and the key)."""
    f = FilePath(file)
    data = read_toml(f)
    top = Where(f)
    check_keys(data, top, {"suite", "tasks", "entries"}, {"suite", "entries"})
    s = data["suite"]
    ws = top / "suite"
    check_keys(s, ws, _SUITE_KEYS, {"tuners", "seeds", "budget"})
    name = string(s.get("name", f.stem), ws / "name")
    tuners, tuner_settings = _tuners(s["tuners"], ws / "tuners", f.parent)
    scenario = string(s.get("scenario", "default"), ws / "scenario")
    try:
        get_scenario(scenario)
    except FFGymError as e:
        raise (ws / "scenario").error(str(e)) from None
    # None: each entry trains on its task's robot (``Task.robot``; suite-file tasks: the default)
    robot = robot_ref(s["robot"], ws / "robot", f.parent) if "robot" in s else None
    defs: dict[str, dict[str, Any]] = {}
    tdefs = data.get("tasks", {})
    check_keys(tdefs, top / "tasks", set(tdefs))
    for tname, td in tdefs.items():
        if tname in TASKS:
            raise (top / "tasks" / tname).error(
                f"shadows the named task {tname!r}; choose another name"
            )
        if isinstance(td, dict) and "name" in td and td["name"] != tname:
            raise (top / "tasks" / tname / "name").error("must equal the table's name")
        if isinstance(td, dict) and "robot" in td:
            raise (top / "tasks" / tname / "robot").error(
                "in a suite the robot is set by [suite] robot, an entry's or a condition's robot"
            )
        defs[tname] = task_definition(tname, td, top / "tasks" / tname, f.parent)
    known = set(TASKS) | set(defs)
    entries = data["entries"]
    if not isinstance(entries, list) or not entries:
        raise (top / "entries").error("needs at least one [[entries]] table")
    out = []
    for i, ent in enumerate(entries):
        we = top / "entries" / i
        check_keys(ent, we, _ENTRY_KEYS, {"task", "objective"})
        task = choice(ent["task"], we / "task", sorted(known))
        try:
            objective(string(ent["objective"], we / "objective"))
        except FFGymError as bad:
            raise (we / "objective").error(str(bad)) from None
        interface = None
        if "interface" in ent:
            interface = choice(ent["interface"], we / "interface", list(INTERFACES))
        fallback = ent.get("fallback", {})
        check_keys(fallback, we / "fallback", set(INTERFACES))
        for k, v in fallback.items():
            string(v, we / "fallback" / k)
        heldout = ent.get("heldout", [])
        if not isinstance(heldout, list):
            raise (we / "heldout").error("must be a list of [[entries.heldout]] tables")
        conds = tuple(
            _condition(c, we / "heldout" / k, known, f.parent) for k, c in enumerate(heldout)
        )
        trial_tasks = ent.get("trial_tasks", [])
        if not isinstance(trial_tasks, list):
            raise (we / "trial_tasks").error("must be a list of task names")
        trial_tasks = [
            choice(t, we / "trial_tasks" / k, sorted(known)) for k, t in enumerate(trial_tasks)
        ]
        names = [c.name for c in conds]
        if len(set(names)) != len(names) or "train" in names:
            raise (we / "heldout").error(
                f"condition names must be distinct and not 'train': {', '.join(names)}"
            )
        out.append(
            SuiteEntry(
                task,
                ent["objective"],
                heldout=conds,
                interface=interface,
                fallback=fallback,
                robot=robot_ref(ent["robot"], we / "robot", f.parent)
                if "robot" in ent
                else robot or (TASKS[task].robot if task in TASKS else DEFAULT_ROBOT),
                trial_tasks=tuple(trial_tasks),
                tracker=boolean(ent["tracker"], we / "tracker") if "tracker" in ent else False,
            )
        )
    return Suite(
        name,
        string(s.get("description", f"suite file {f.name}"), ws / "description"),
        tuple(out),
        tuners=tuple(tuners),
        seeds=integer(s["seeds"], ws / "seeds"),
        budget=integer(s["budget"], ws / "budget"),
        scenario=scenario,
        tasks=defs,
        tuner_settings=tuner_settings,
    )


# --------------------------------------------------------------------------- the shipped suites


def _shipped() -> dict[str, Suite]:
    out = {}
    for f in sorted(SUITE_DIR.glob("*.toml")):
        suite = load_suite_file(f)
        out[suite.name] = suite
    return out


#: the shipped suites, one TOML file each in ``ffgym/benchmarks/suites/``
SUITES: dict[str, Suite] = _shipped()

#: each paper task's objective (the ``paper`` suite)
PAPER_OBJECTIVE: dict[str, str] = {e.task: e.objective for e in SUITES["paper"].entries}

#: held-out paths of the ``generalization`` suite
GENERALIZATION_HELDOUT: tuple[str, ...] = tuple(
    c.task for c in SUITES["generalization"].entries[0].heldout
)


def get_suite(name: str) -> Suite:
    """A shipped suite by name, or a suite file (``*.toml``)."""
    if name in SUITES:
        return SUITES[name]
    if name.endswith(".toml") or FilePath(name).is_file():
        return load_suite_file(name)
    raise ConfigError(f"unknown suite {name!r}; known: {', '.join(SUITES)}, or a suite file F.toml")
