"""Robots as a dimension: drive files (coupling matrix, servo tuning), a 7-axis robot through
``ffgym run``, both env checkers and a harness job, robot fields in job files and reports, the
``robots`` suite through ``ffgym bench`` and ``ffgym report`` on the shipped classes, the
papers' robots (``kr6``, ``ir361``) and the tasks that name them."""

from __future__ import annotations

import hashlib
import json
import warnings
from dataclasses import asdict
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import ffgym  # noqa: F401  (registers the env ids)
from ffgym.benchmarks import harness
from ffgym.benchmarks.analysis import report, results
from ffgym.benchmarks.analysis.jobresult import JobResult
from ffgym.benchmarks.harness.suitefile import get_suite
from ffgym.benchmarks.harness.suites import Condition, JobSpec, expand
from ffgym.cell import RobotCell
from ffgym.config import get_controller, load_robot, shipped_robots
from ffgym.errors import ConfigError
from ffgym.parametrizations import for_cell
from ffgym.parametrizations.fir import WRIST_COUPLINGS, coupled_axes
from ffgym.plant.servo import axis_tuning

ROOT = Path(__file__).resolve().parents[1]
# a short task every shipped robot reaches (the third paper's 40 cm circle, velocity interface)
TASK = "circle-h40-0.6"


def test_ffr14_coupling_matrix_from_drive_file() -> None:
    k = np.asarray(load_robot("ffr14").drives.coupling)
    expect = np.eye(6)
    expect[4, 3], expect[5, 3], expect[5, 4] = 0.0182, -0.0167, 0.0222
    assert np.array_equal(k, expect)
    assert coupled_axes(k) == WRIST_COUPLINGS


def test_ffr7_files_and_sizes() -> None:
    from ffgym.robots.ffr7.generate import urdf

    assert (ROOT / "ffgym/robots/ffr7/ffr7.urdf").read_text() == urdf()
    r = load_robot("ffr7")
    assert r.n == 7 and "ffr7" in shipped_robots()
    assert coupled_axes(r.drives.coupling) == ((6, 5), (7, 5), (7, 6))
    bw, kp = axis_tuning(get_controller("siasun"), r.drives)
    # roll and elbow use the controller's axis-3 entry, the wrist its hand-axis entries
    assert bw.tolist() == [10.0, 10.0, 10.0, 10.0, 12.0, 12.0, 12.0]
    assert kp.tolist() == [15.0, 15.0, 15.0, 15.0, 18.0, 18.0, 18.0]
    cell = RobotCell.make(TASK, robot="ffr7")
    assert cell.reference.q.shape[1] == 7
    assert for_cell("vff-poly", cell).dim == 28
    fir = for_cell("fir", RobotCell.make(TASK, robot="ffr7", interface="position"))
    assert fir.couplings == ((6, 5), (7, 5), (7, 6)) and fir.dim == 7 * 15 + 3 * 15


@pytest.mark.parametrize("name", ["ffc10", "ffh210", "kr6", "ir361"])
def test_shipped_robot_classes(name: str) -> None:
    """The committed URDFs are their generators' output; each drive file gives a plausible
    drive train (rated torques, speeds, gears in the class ranges; elastic gears)."""
    import importlib

    gen = importlib.import_module(f"ffgym.robots.{name}.generate")
    text = gen.urdf_text() if name == "ffc10" else gen.urdf()
    assert (ROOT / f"ffgym/robots/{name}/{name}.urdf").read_text() == text
    r = load_robot(name)
    d = r.drives
    assert r.n == 6 and len(d.stiffness) == 6 and len(d.stiffness_damping) == 6
    assert r.rated_speed == (1.0 if name == "ffc10" else None)  # ISO 9283 rated path speed
    assert all(40 <= g <= 300 for g in d.gear)
    # the tasks of the robots suite are reachable and within the joint limits
    cell = RobotCell.make(TASK, robot=name)
    assert cell.reference.q.shape == (cell.reference.n_samples, 6)


#: the papers' robots: payload (kg), reach to the wrist centre (m), and the lowest
#: locked-rotor resonance of axes 1-3 (Hz) at least / at most
PAPER_ROBOTS = {"kr6": (6.0, 1.611, 18.0, 30.0), "ir361": (8.0, 1.607, 24.0, 45.0)}


@pytest.mark.parametrize("name", sorted(PAPER_ROBOTS))
def test_paper_robots_classes(name: str) -> None:
    """The second and third papers' robots: their class's payload and reach, coupled hand axes
    (KUKA's wrist gear train), the KR 6-class arm's light forearm against FFR14's, and the
    IR 361-class arm's stiff transmissions (its paper: "high transmission stiffness")."""
    import importlib

    from ffgym.nominal import NominalModel
    from ffgym.robots.info import axis_table

    payload, reach, res_lo, res_hi = PAPER_ROBOTS[name]
    r = load_robot(name)
    assert name in shipped_robots() and r.payload.mass == payload
    assert coupled_axes(r.drives.coupling) == WRIST_COUPLINGS
    j = importlib.import_module(f"ffgym.robots.{name}.generate").JOINTS
    # a1 + a2 + hypot(d4, a3): the wrist centre's distance from axis 1, arm stretched
    a1, a2, a3, d4 = j[1].xyz[0], j[2].xyz[2], j[3].xyz[2], j[3].xyz[0] + j[4].xyz[0]
    assert a1 + a2 + np.hypot(d4, a3) == pytest.approx(reach, abs=2e-3)
    assert j[0].xyz[2] + j[1].xyz[2] > 0.6  # a floor-mounted arm's shoulder height
    nm = NominalModel.for_scenario(r, "ideal")
    rows = axis_table(name)
    res = min(row["locked_rotor_resonance_hz"] for row in rows[:3])
    assert res_lo <= res <= res_hi
    ffr14 = min(row["locked_rotor_resonance_hz"] for row in axis_table("ffr14")[:3])
    assert res > ffr14  # stiffer (ir361) or lighter (kr6) than FFR14
    if name == "kr6":  # arm + wrist lighter than FFR14's (the 6 kg wrist)
        masses = [nm.model.inertias[i].mass for i in range(3, 7)]
        ref = NominalModel.for_scenario(load_robot("ffr14"), "ideal").model
        assert sum(masses) < 0.75 * sum(ref.inertias[i].mass for i in range(3, 7))


def test_tasks_run_on_their_papers_robots() -> None:
    """Each paper's tasks name its robot (``Task.robot``): a cell, a suite entry, an env and
    ``ffgym run`` without a robot follow it; the FFR14 versions keep their own names."""
    from ffgym.tasks import TASKS

    expect = {"linear": "ffr14", "circle": "ffr14", "lange-path1": "kr6", "lange-path2": "kr6"}
    expect |= {t: "ir361" for t in ("circle-h40-0.6", "circle-v30-0.6", "circle-v40-0.3")}
    for task, robot in expect.items():
        assert TASKS[task].robot == robot
        assert RobotCell.make(task).robot.name == robot
        if robot != "ffr14":
            ffr = TASKS[f"{task}-ffr14"]
            assert ffr.robot == "ffr14" and ffr.path == TASKS[task].path
            assert RobotCell.make(ffr).robot.name == "ffr14"
    # an explicit robot wins over the task's
    assert RobotCell.make("lange-path1", robot="ffr14").robot.name == "ffr14"
    paper = {j.task: j.robot for j in expand(get_suite("paper"), seeds=1)}
    assert paper == {t: r for t, r in expect.items()}
    env = gym.make("ffgym/PathTuning-v0", task="lange-path1", parametrization="fir")
    assert env.unwrapped.slots[0].cell.robot.name == "kr6"
    env.close()


def test_old_ffr14_job_files_of_moved_tasks_stay_ffr14() -> None:
    """A job file of the FFR14-only paper suite (no robot field) reads back as that job on
    FFR14 with its id unchanged; the same task now trains on its paper's robot, another id."""
    old = expand(get_suite("paper"), seeds=1, tasks=["lange-path1"])[0]
    d = {k: v for k, v in old.to_dict().items() if k != "robot"}
    legacy = JobSpec.from_dict(d)
    assert legacy.robot == "ffr14" and old.robot == "kr6"
    assert legacy.job_id.startswith("paper__lange-path1__") and "__kr6__" in old.job_id


def test_ffc10_matches_the_published_dh_table() -> None:
    """Forward kinematics of the generated URDF = the UR10e-class DH chain (standard DH)."""
    import pinocchio as pin

    from ffgym.robots.ffc10.generate import DH, TOOL

    model = pin.buildModelFromUrdf(str(ROOT / "ffgym/robots/ffc10/ffc10.urdf"))
    data = model.createData()
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(-3, 3, 6)
        t = np.eye(4)
        for (a, d, al), th in zip(DH, q):
            ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
            t = t @ np.array(
                [
                    [ct, -st * ca, st * sa, a * ct],
                    [st, ct * ca, -ct * sa, a * st],
                    [0, sa, ca, d],
                    [0, 0, 0, 1],
                ]
            )
        pin.framesForwardKinematics(model, data, q)
        tool = data.oMf[model.getFrameId("tool0")]
        np.testing.assert_allclose(tool.translation, t[:3, 3] + TOOL * t[:3, 2], atol=1e-7)
        np.testing.assert_allclose(tool.rotation[:, 0], t[:3, 2], atol=1e-7)  # tool axis


def test_bad_drive_file_is_one_line(tmp_path: Path) -> None:
    src = ROOT / "ffgym/robots/ffr14"
    (tmp_path / "r.urdf").write_text((src / "ffr14.urdf").read_text())
    text = (src / "drives.toml").read_text().replace("  [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],\n", "", 1)
    (tmp_path / "drives.toml").write_text(text)
    with pytest.raises(ConfigError, match=r"drives.toml: \[coupling\] matrix is 5x6"):
        load_robot(str(tmp_path / "r.urdf"))
    with pytest.raises(ConfigError, match="unknown robot 'nope'"):
        load_robot("nope")


def test_ffgym_run_on_7_axes(capsys: pytest.CaptureFixture) -> None:
    from ffgym.cli import main

    assert main(["run", TASK, "--robot", "ffr7", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["robot"] == "ffr7" and len(out["joint_rmse_mrad"]) == 7
    assert out["fault"] is None
    # of the order of FFR14's (the same cell, one more axis): not a broken plant
    assert 0.2 < out["cart_mean_mm"] < 5.0


def test_env_checkers_on_7_axes() -> None:
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make("ffgym/PathTuning-v0", task=TASK, parametrization="vff-poly", robot="ffr7")
    assert env.observation_space.shape == (12 + 2 * 7,)
    assert env.action_space.shape == (28,)
    assert len(env.unwrapped.observation_names) == 26
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped)
        sb3_check_env(env.unwrapped, warn=True)
    env.close()


def test_harness_job_on_7_axes_and_report(tmp_path: Path) -> None:
    spec = JobSpec(
        suite="robots-test",
        task=TASK,
        tuner="random-search",
        seed=0,
        budget=2,
        objective="cart_mean_mm",
        robot="ffr7",
        heldout=(Condition("ffr7-circle", "circle-v30-0.6"),),
    )
    assert "__ffr7__" in spec.job_id
    job = harness.run_job(spec)
    out = job.to_json()
    assert out["status"] == "ok", out["error"]
    assert out["n_runs"] == 2 and out["job"]["robot"] == "ffr7"
    assert [e["robot"] for e in out["evals"]] == ["ffr7", "ffr7"]
    assert len(out["evals"][0]["tuned"]["joint_rmse_mrad"]) == 7
    results.write_job(tmp_path, job)
    # a job file from before the robot field: same job on ffr14, no "robot" keys anywhere
    old = json.loads(json.dumps(out))
    del old["job"]["robot"]
    for e in old["evals"]:
        del e["robot"]
    legacy = JobSpec.from_dict({k: v for k, v in old["job"].items() if k != "job_id"})
    assert legacy.robot == "ffr14"
    old["job"]["job_id"] = legacy.job_id
    results.write_job(tmp_path, JobResult.from_json(old))
    jobs = results.load_results([tmp_path])
    assert sorted(j.job.robot for j in jobs) == ["ffr14", "ffr7"]
    summary = results.summary_table(jobs)
    assert set(summary["robot"]) == {"ffr14", "ffr7"}
    md = report.write_report(jobs, tmp_path / "report").read_text()
    assert "### robot `ffr7` (robots-test)" in md and "### robot `ffr14` (robots-test)" in md
    assert f"train {TASK} on ffr7" in md


def test_job_ids_of_ffr14_unchanged() -> None:
    spec = expand(get_suite("smoke"), seeds=1)[0]
    assert spec.robot == "ffr14"
    d = asdict(spec)
    del d["robot"]  # the id as computed before the robot field existed
    del d["trial_tasks"], d["plant_salt"], d["tracker"]  # nor the rules fields (at defaults)
    del d["task_defs"]  # ... and before suite files could define tasks
    del d["tuner_path"], d["tuner_args"]  # ... or tuners take settings
    d["heldout"] = [{**asdict(c), "scenario": {}, "controller": {}} for c in spec.heldout]
    for c in d["heldout"]:
        del c["robot"]
    d["fallback"] = dict(spec.fallback)
    h = hashlib.sha1(json.dumps(d, sort_keys=True).encode()).hexdigest()[:8]
    assert spec.job_id == f"smoke__linear__none__s0__{h}"
    assert expand(get_suite("smoke"), seeds=1, robot="ffr7")[0].job_id != spec.job_id


def test_robots_suite_spans_the_shipped_classes() -> None:
    jobs = expand(get_suite("robots"), seeds=1)
    three, papers = {"ffr14", "ffc10", "ffh210"}, {"ir361", "kr6"}
    assert {j.robot for j in jobs} == three | papers
    for j in jobs:  # each trains on one robot and is evaluated on the others
        others = {c.robot for c in j.heldout if c.robot}
        # the three classes' entries are those of the three-class suite (job ids unchanged)
        assert others == ((three if j.robot in three else three | papers) - {j.robot})
    harness.validate(jobs)


@pytest.mark.slow  # 27 s of jobs for the report headings
def test_bench_robots_suite_cli(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from ffgym.cli import main

    out = tmp_path / "res"
    args = ["bench", "--suite", "robots", "--tuners", "standard", "--seeds", "1"]
    assert main([*args, "--budget", "1", "--out", str(out), "--quiet"]) == 0
    jobs = results.load_results([out])
    assert sorted(j.job.robot for j in jobs) == ["ffc10", "ffh210", "ffr14", "ir361", "kr6"]
    assert main(["report", str(out), "--out", str(tmp_path / "rep")]) == 0
    md = (tmp_path / "rep" / "README.md").read_text()
    for r in ("ffr14", "ffc10", "ffh210", "ir361", "kr6"):
        assert f"### robot `{r}` (robots)" in md


def test_gain_tables_cover_every_axis_or_say_which_is_missing() -> None:
    """A 7-axis arm on the 6-entry tables: with its servo_axis map it is tuned; without one,
    the error names the axis and the table (no value silently reused)."""
    import dataclasses

    ffr7 = load_robot("ffr7")
    bw, kp = axis_tuning(get_controller("siasun"), ffr7.drives)
    assert len(bw) == len(kp) == 7
    bare = dataclasses.replace(ffr7.drives, servo_axis=())
    with pytest.raises(ConfigError, match=r"velocity_bandwidth_hz has 6 entries, axis 7"):
        axis_tuning(get_controller("siasun"), bare)
