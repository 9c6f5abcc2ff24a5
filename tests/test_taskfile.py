"""Task and suite files (TOML): shipped suites, user suites with spline and CSV paths, errors."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ffgym.benchmarks.harness.suitefile import SUITE_DIR, SUITES, get_suite, load_suite_file
from ffgym.benchmarks.harness.suites import JobSpec, expand, job_task
from ffgym.benchmarks.harness.sweep import run_job
from ffgym.errors import ConfigError
from ffgym.tasks import load_task_file

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def _cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ffgym.cli", *args], capture_output=True, text=True, cwd=cwd
    )


def test_shipped_suites_are_the_toml_files() -> None:
    files = sorted(p.stem for p in SUITE_DIR.glob("*.toml"))
    assert files == sorted(SUITES)
    assert {"smoke", "paper", "generalization", "robustness"} <= set(SUITES)
    rob = SUITES["robustness"].entries[0].heldout
    assert dict(next(c for c in rob if c.name == "delay").scenario) == {"delay_cycles": 2}
    assert dict(next(c for c in rob if c.name == "gain").controller)["kp_scale"] == 0.8
    # named-task jobs carry no task definitions (their ids do not depend on the file form)
    assert all("task_defs" not in j.to_dict() for j in expand(SUITES["smoke"]))


def test_task_file_builds_spline_with_orientation() -> None:
    task, robot = load_task_file(EXAMPLES / "weld-seam.toml")
    assert task.name == "weld-seam" and task.kind == "spline" and robot == "ffr14"
    assert task.orientation is not None and task.orientation.rpy_deg[1] == (15.0, 0.0, 0.0)
    assert (task.speed, task.accel, task.jerk, task.lateral_accel) == (0.4, 4.0, 40.0, 6.0)


def test_cli_run_task_file() -> None:
    r = _cli("run", "--task-file", str(EXAMPLES / "weld-seam.toml"), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["task"] == "weld-seam" and out["fault"] is None and 0 < out["rmse"] < 10


def test_user_suite_with_spline_and_csv_runs_a_job(tmp_path: Path) -> None:
    suite = get_suite(str(EXAMPLES / "my-suite.toml"))
    assert suite.name == "my-suite" and set(suite.tasks) == {"weld-seam", "glue-bead"}
    jobs = expand(suite, tuners=["random-search"], seeds=1, budget=2)
    spec = jobs[0]
    csv = spec.task_defs["glue-bead"]["path"]
    assert Path(csv["file"]).is_absolute() and len(csv["sha256"]) == 64
    # the spec is plain data: it survives JSON and still builds the same tasks
    again = JobSpec.from_dict(json.loads(json.dumps(spec.to_dict())))
    assert again.job_id == spec.job_id
    assert job_task(again, "glue-bead") == job_task(spec, "glue-bead")
    assert job_task(spec, "glue-bead").kind == "sampled"
    out = run_job(spec).to_json()
    assert out["status"] == "ok", out["error"]
    assert out["n_runs"] == 2
    assert [e["condition"] for e in out["evals"]] == ["train", "glue-bead", "delay"]
    for e in out["evals"]:
        assert e["tuned"]["fault"] is None and np.isfinite(e["improvement_pct"]["rmse"])


def test_csv_changed_after_reading_is_refused(tmp_path: Path) -> None:
    for f in ("my-suite.toml", "glue-bead.csv"):
        shutil.copy(EXAMPLES / f, tmp_path / f)
    spec = expand(load_suite_file(tmp_path / "my-suite.toml"), seeds=1)[0]
    with (tmp_path / "glue-bead.csv").open("a") as fh:
        fh.write("1.0,0.3,0.6,0,0,0\n")
    with pytest.raises(ConfigError, match="changed since the suite was read"):
        job_task(spec, "glue-bead")


GOOD_TASK = 'speed = 0.3\npath = { kind = "spline", waypoints = [[0.9,-0.2,0.6],[1.0,0,0.6],[0.9,0.2,0.6]] }\n'
HEAD = '[suite]\ntuners = ["standard"]\nseeds = 1\nbudget = 2\n'


@pytest.mark.parametrize(
    "files, needle",
    [
        # 1. TOML syntax: the line
        (
            {"s.toml": HEAD + "[[entries]]\ntask = linear\n"},
            r"s\.toml: TOML syntax error: .*line 6",
        ),
        # 2. a typo in a task table: file and key
        (
            {
                "s.toml": HEAD + "[tasks.t]\n" + GOOD_TASK + "sped = 1\n[[entries]]\n"
                'task = "t"\nobjective = "rmse"\n'
            },
            r"s\.toml: tasks\.t\.sped: unknown key",
        ),
        # 3. a bad CSV sample: file, line and column of the CSV, and the suite key
        (
            {
                "s.toml": HEAD + '[tasks.t]\nspeed = 0.3\npath = { kind = "csv", file = "p.csv" }\n'
                '[[entries]]\ntask = "t"\nobjective = "rmse"\n',
                "p.csv": "x,y,z\n0.9,0,0.6\n0.9,0.1,0.6\n0.9,O.2,0.6\n",
            },
            r"s\.toml: tasks\.t\.path: .*p\.csv:4:2: y = 'O\.2' is not a finite number",
        ),
        # wrong types and unknown names: the key
        (
            {
                "s.toml": HEAD + '[[entries]]\ntask = "linear"\nobjective = "rmse"\n'
                'heldout = [{ task = "circle", scenario = { delay = 2 } }]\n'
            },
            r"s\.toml: entries\[0\]\.heldout\[0\]\.scenario\.delay: unknown key",
        ),
        (
            {
                "s.toml": HEAD.replace("seeds = 1", 'seeds = "two"') + "[[entries]]\n"
                'task = "linear"\nobjective = "rmse"\n'
            },
            r"s\.toml: suite\.seeds: must be an integer",
        ),
        (
            {"s.toml": HEAD + '[[entries]]\ntask = "lineal"\nobjective = "rmse"\n'},
            r"s\.toml: entries\[0\]\.task: unknown value 'lineal'",
        ),
        (
            {
                "s.toml": HEAD
                + "[tasks.t]\n"
                + GOOD_TASK.replace("0.3", "-1")
                + '[[entries]]\ntask = "t"\nobjective = "rmse"\n'
            },
            r"s\.toml: tasks\.t\.speed: must be positive",
        ),
    ],
    ids=["toml-syntax", "unknown-key", "csv-cell", "scenario-key", "type", "task-name", "value"],
)
def test_malformed_suite_is_one_line_with_file_and_key(
    tmp_path: Path, files: dict[str, str], needle: str
) -> None:
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    with pytest.raises(ConfigError, match=needle) as e:
        load_suite_file(tmp_path / "s.toml")
    assert "\n" not in str(e.value)


def test_cli_bad_suite_and_task_file_exit_2_one_line(tmp_path: Path) -> None:
    (tmp_path / "s.toml").write_text(HEAD + '[[entries]]\ntask = "linear"\nobjective = "rmsee"\n')
    r = _cli("bench", "--suite", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert "s.toml: entries[0].objective: unknown objective 'rmsee'" in r.stderr
    (tmp_path / "t.toml").write_text(
        '[task]\nspeed = 0.3\npath = { kind = "line", from = [1, 0, 0.6] }\n'
    )
    r = _cli("run", "--task-file", str(tmp_path / "t.toml"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "t.toml: task.path.to: missing (required)" in r.stderr


def test_suite_robots_per_suite_entry_and_condition(tmp_path: Path) -> None:
    (tmp_path / "r.toml").write_text(
        HEAD.replace("seeds = 1", 'seeds = 1\nrobot = "ffr7"')
        + '[[entries]]\ntask = "linear"\nobjective = "rmse"\n'
        + 'heldout = [{ name = "on-ffr14", task = "linear", robot = "ffr14" }]\n'
        + '[[entries]]\ntask = "circle"\nobjective = "rmse"\nrobot = "ffr14"\n'
    )
    s = load_suite_file(tmp_path / "r.toml")
    assert [e.robot for e in s.entries] == ["ffr7", "ffr14"]
    assert s.entries[0].heldout[0].robot == "ffr14"
    jobs = expand(s)
    assert [j.robot for j in jobs] == ["ffr7", "ffr14"] and "ffr7" in jobs[0].job_id


def test_task_file_chains_every_path_kind(tmp_path: Path) -> None:
    shutil.copy(EXAMPLES / "glue-bead.csv", tmp_path / "bead.csv")
    (tmp_path / "t.toml").write_text(
        "[task]\nspeed = 0.3\nplane = 'horizontal'\n"
        "[[task.path]]\nkind = 'line'\nfrom = [0.9, -0.3, 0.6]\nto = [0.9, -0.25, 0.6]\n"
        "[[task.path]]\nkind = 'polyline'\nwaypoints = [[0.9, -0.25, 0.6], [0.95, -0.25, 0.6],"
        " [0.95, -0.2, 0.6]]\nblend = 0.01\n"
        "[[task.path]]\nkind = 'spline'\nwaypoints = [[0.95, -0.2, 0.6], [1.0, -0.1, 0.62],"
        " [0.95, 0.0, 0.6]]\n"
        "[[task.path]]\nkind = 'circle'\ncenter = [0.9, 0.0, 0.6]\nradius = 0.05\n"
        "start = [1, 0, 0]\n"
        "[[task.path]]\nkind = 'csv'\nfile = 'bead.csv'\n"
    )
    with pytest.raises(ConfigError, match=r"t\.toml: task\.path: a CSV path with orientation"):
        load_task_file(tmp_path / "t.toml")
    lines = (tmp_path / "bead.csv").read_text().splitlines()
    (tmp_path / "bead.csv").write_text(
        "x,y,z\n" + "\n".join(",".join(r.split(",")[:3]) for r in lines[3:]) + "\n"
    )
    task, robot = load_task_file(tmp_path / "t.toml")
    assert robot is None and task.kind == "composite" and task.plane == "horizontal"
    kinds = [type(s).__name__ for s in task.path.segments]
    assert kinds == ["Line", "Line", "Arc", "Line", "Spline", "Arc", "Spline"]
    assert len(task.path.corners()) >= 2  # direction changes between the pieces: stops


def test_suite_entry_grants_the_tracker(tmp_path: Path) -> None:
    entry = '[[entries]]\ntask = "circle-h40-0.6"\nobjective = "cart_mean_mm"\n'
    (tmp_path / "s.toml").write_text(HEAD + entry + "tracker = true\n")
    s = load_suite_file(tmp_path / "s.toml")
    assert s.entries[0].tracker and all(j.tracker for j in expand(s))
    (tmp_path / "b.toml").write_text(HEAD + entry + 'tracker = "yes"\n')
    with pytest.raises(ConfigError, match=r"b\.toml: entries\[0\]\.tracker: must be true or false"):
        load_suite_file(tmp_path / "b.toml")
