"""Task files (TOML): one ``[task]`` table, parsed and validated into a :class:`~ffgym.tasks.task.Task`.

The same task tables define a suite file's own tasks (``[tasks.NAME]``, read by
:mod:`ffgym.benchmarks.harness.suitefile`; format and units: ``docs/tasks.md``). Every error is one line
naming the file and the key (or, for TOML syntax and CSV samples, the line), raised as
:class:`~ffgym.errors.ConfigError`.

A task definition is kept as plain data (the validated TOML table, CSV file names made
absolute and pinned by their SHA-256), so job specs carry it to worker processes and into the
results unchanged; :func:`build_task` turns it into a :class:`~ffgym.tasks.task.Task` wherever it
is needed.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np

from ffgym.config import get_controller
from ffgym.errors import ConfigError, FFGymError
from ffgym.tasks.geometry import (
    CartesianPath,
    Orientation,
    chain,
    circle,
    line,
    polyline,
    read_path_csv,
    spline,
)
from ffgym.tasks.task import Task, measure_error
from ffgym.tasks.validate import (
    Where,
    check_keys,
    choice,
    number,
    read_toml,
    robot_ref,
    string,
    vec,
    vecs,
)

PATH_KINDS = ("line", "circle", "polyline", "spline", "csv")
_PATH_KEYS: dict[str, tuple[set[str], set[str]]] = {  # kind -> (required, optional) keys
    "line": ({"from", "to"}, set()),
    "circle": ({"center", "radius"}, {"normal", "start"}),
    "polyline": ({"waypoints"}, {"blend"}),
    "spline": ({"waypoints"}, set()),
    "csv": ({"file"}, {"sha256"}),
}
_TASK_NUMBERS = ("speed", "accel", "jerk", "lateral_accel", "lead", "settle", "size")
_TASK_KEYS = {
    "measure",
    "name",
    "path",
    "orientation",
    "controller",
    "robot",
    "kind",
    "plane",
    "description",
    "source",
    *_TASK_NUMBERS,
}


def _csv_file(d: dict[str, Any], where: Where, base: Path) -> Path:
    f = Path(string(d["file"], where / "file"))
    return f if f.is_absolute() else base / f


def _sha256(f: Path, where: Where) -> str:
    try:
        return hashlib.sha256(f.read_bytes()).hexdigest()
    except OSError as e:
        raise where.error(f"cannot read path file {f}: {e.strerror or e}") from None


def _segment(d: Any, where: Where, base: Path) -> tuple[CartesianPath, str, Orientation | None]:
    if not isinstance(d, dict):
        raise where.error("must be a table with a 'kind'")
    kind = choice(d.get("kind"), where / "kind", PATH_KINDS)
    req, opt = _PATH_KEYS[kind]
    check_keys(d, where, req | opt | {"kind"}, req)
    try:
        if kind == "line":
            return line(vec(d["from"], where / "from"), vec(d["to"], where / "to")), kind, None
        if kind == "circle":
            c = circle(
                vec(d["center"], where / "center"),
                number(d["radius"], where / "radius", positive=True),
                vec(d.get("normal", [0, 0, 1]), where / "normal"),
                vec(d["start"], where / "start") if "start" in d else None,
            )
            return c, kind, None
        if kind == "polyline":
            blend = number(d.get("blend", 0.0), where / "blend", minimum=0.0)
            return polyline(vecs(d["waypoints"], where / "waypoints"), blend), kind, None
        if kind == "spline":
            return spline(vecs(d["waypoints"], where / "waypoints")), kind, None
        f = _csv_file(d, where, base)
        if "sha256" in d and _sha256(f, where / "file") != d["sha256"]:
            raise (where / "file").error(f"{f} changed since the suite was read (SHA-256 differs)")
        pts, ori = read_path_csv(f)
        return spline(pts), "sampled", ori
    except ConfigError:
        raise
    except FFGymError as e:  # a TaskError of the geometry or a CSV error (file:line:column)
        raise where.error(str(e)) from None


def _orientation(v: Any, where: Where) -> Orientation:
    if not isinstance(v, list) or not v:
        raise where.error("must be a list of keyframes {at = fraction, rpy_deg = [r, p, y]}")
    at, rpy = [], []
    for i, k in enumerate(v):
        check_keys(k, where / i, {"at", "rpy_deg"}, {"at", "rpy_deg"})
        at.append(number(k["at"], where / i / "at", minimum=0.0))
        rpy.append(vec(k["rpy_deg"], where / i / "rpy_deg"))
    try:
        return Orientation(tuple(at), tuple(rpy))
    except FFGymError as e:
        raise where.error(str(e)) from None


def _size(path: CartesianPath) -> float:
    pts, _, _ = path.sample(np.linspace(0.0, path.length, 400))
    return float(np.max(np.ptp(pts, axis=0)))


def build_task(name: str, d: dict[str, Any], file: str | Path = "<task>") -> Task:
    """A :class:`Task` from a task table (of a task or suite file, or a job's definition);
    relative CSV file names are relative to ``file``'s folder."""
    return _build(name, d, Where(file, f"tasks.{name}"), Path(file).parent)


def _build(name: str, d: Any, where: Where, base: Path) -> Task:
    check_keys(d, where, _TASK_KEYS, {"path", "speed"})
    name = string(d.get("name", name), where / "name")
    raw = d["path"]
    parts = raw if isinstance(raw, list) else [raw]
    if not parts:
        raise (where / "path").error("needs at least one segment")
    segs = [
        _segment(p, where / "path" / i if isinstance(raw, list) else where / "path", base)
        for i, p in enumerate(parts)
    ]
    path = chain(*(p for p, _, _ in segs))
    kinds = {k for _, k, _ in segs}
    kind = kinds.pop() if len(segs) == 1 else "composite"
    orientation = None
    csv_ori = [o for _, _, o in segs if o is not None]
    if csv_ori:
        if len(segs) > 1:
            raise (where / "path").error(
                "a CSV path with orientation columns must be the task's only segment"
            )
        orientation = csv_ori[0]
    if "orientation" in d:
        if orientation is not None:
            raise (where / "orientation").error("the CSV file already gives the orientation")
        orientation = _orientation(d["orientation"], where / "orientation")
    kw: dict[str, Any] = {
        k: number(d[k], where / k, positive=k not in ("lead", "settle", "size"), minimum=0.0)
        for k in _TASK_NUMBERS
        if k in d
    }
    if "controller" in d:
        try:
            get_controller(string(d["controller"], where / "controller"))
        except FFGymError as e:
            raise (where / "controller").error(str(e)) from None
        kw["controller"] = d["controller"]
    if "plane" in d:
        kw["plane"] = choice(d["plane"], where / "plane", ("horizontal", "vertical", "other"))
    if "kind" in d:
        kw["kind"] = choice(
            d["kind"], where / "kind", ("line", "circle", "polyline", "spline", "sampled")
        )
    for k in ("description", "source"):
        if k in d:
            kw[k] = string(d[k], where / k)
    if "measure" in d:
        m = d["measure"]
        if not (isinstance(m, list) and len(m) == 2):
            raise (where / "measure").error("expected [from, to]: fractions of the path length")
        lo, hi = (number(x, where / "measure") for x in m)
        why = measure_error((lo, hi))
        if why is not None:
            raise (where / "measure").error(why)
        kw["measure"] = (lo, hi)
    kw.setdefault("kind", kind)
    kw.setdefault("size", _size(path))
    try:
        return Task(name=name, path=path, orientation=orientation, **kw)
    except FFGymError as e:
        raise where.error(str(e)) from None


def task_definition(name: str, d: Any, where: Where, base: Path) -> dict[str, Any]:
    """Validate a task table and return it as plain data with CSV files absolute and pinned."""
    task = _build(name, d, where, base)
    out = dict(d)
    raw = out["path"]
    parts = [dict(p) for p in (raw if isinstance(raw, list) else [raw])]
    for p in parts:
        if p["kind"] == "csv":
            f = _csv_file(p, where, base).resolve()
            p["file"], p["sha256"] = str(f), _sha256(f, where / "path" / "file")
    out["path"] = parts if isinstance(raw, list) else parts[0]
    out["name"] = task.name
    return out


def load_task_file(file: str | Path) -> tuple[Task, str | None]:
    """``ffgym run --task-file F``: the task and its robot (None: the default robot)."""
    f = Path(file)
    data = read_toml(f)
    where = Where(f)
    check_keys(data, where, {"task"}, {"task"})
    d = data["task"]
    task = _build(f.stem, d, where / "task", f.parent)
    robot = robot_ref(d["robot"], where / "task" / "robot", f.parent) if "robot" in d else None
    return task, robot
