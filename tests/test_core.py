"""Core: robot, nominal model vs true plant, servo, tasks, metrics, CLI (issue 2)."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from ffgym.cell import RobotCell
from ffgym.config import ControllerConfig, get_controller, get_scenario, load_robot, true_params
from ffgym.errors import ConfigError, TaskError
from ffgym.metrics import all_metrics
from ffgym.nominal import NominalModel
from ffgym.plant import build_mjmodel
from ffgym.record import FeedforwardSignals, RunRecord
from ffgym.tasks import TASKS, custom_task, line, polyline

ROOT = Path(__file__).resolve().parents[1]


def j123(m: dict) -> float:
    return float(np.sqrt(np.mean(np.square(m["joint_rmse_mrad"][:3]))))


@pytest.fixture(scope="module")
def linear_runs() -> dict[str, dict]:
    out = {}
    for sc in ("default", "ideal"):
        cell = RobotCell.make("linear", sc)
        for mode in ("none", "standard", "model"):
            out[f"{sc}/{mode}"] = all_metrics(cell.run(mode, seed=0))
    return out


# ----------------------------------------------------------------- robot and models


def test_urdf_matches_generator() -> None:
    from ffgym.robots.ffr14.generate import urdf_text

    assert (ROOT / "ffgym/robots/ffr14/ffr14.urdf").read_text() == urdf_text()


def _true_and_nominal(scenario: str):
    """The robot, its true MuJoCo model + data, and its nominal model in one scenario (rigid
    gears: the rigid-body comparison needs one coordinate per joint)."""
    robot = load_robot()
    sc = get_scenario(scenario)
    rigid = sc.replace(elasticity=False)
    model, _ = build_mjmodel(robot, true_params(robot, rigid), get_controller("siasun"))
    return robot, model, mujoco.MjData(model), NominalModel.for_scenario(robot, sc)


def test_mujoco_inverse_dynamics_equals_pinocchio_rnea() -> None:
    """True plant with all effects off == nominal model, to 1e-6 relative, on random states."""
    robot, model, data, nominal = _true_and_nominal("ideal")
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.uniform(nominal.lower, nominal.upper) * 0.8
        qd, qdd = rng.uniform(-2, 2, 6), rng.uniform(-10, 10, 6)
        data.qpos[:], data.qvel[:], data.qacc[:] = q, qd, qdd
        mujoco.mj_inverse(model, data)
        tau_pin = nominal.rigid_body_torque(q, qd, qdd)
        rel = np.abs(data.qfrc_inverse - tau_pin) / np.maximum(np.abs(tau_pin), 1.0)
        assert rel.max() < 1e-6, (data.qfrc_inverse, tau_pin)


def test_default_scenario_differs_from_nominal() -> None:
    """The gap is real in 'default': payload, links and rotor inertia differ."""
    robot, model, data, nominal = _true_and_nominal("default")
    q = np.asarray(robot.home)
    data.qpos[:] = q
    data.qvel[:] = 0
    data.qacc[:] = np.ones(6)
    mujoco.mj_inverse(model, data)
    rel = np.abs(data.qfrc_inverse - nominal.rigid_body_torque(q, np.zeros(6), np.ones(6)))
    assert rel.max() > 0.5  # N m


def test_recorded_tcp_equals_nominal_forward_kinematics() -> None:
    cell = RobotCell.make("circle")
    rec = cell.run("standard", seed=0)
    fk = cell.nominal.fk_positions(rec.q[::50])
    assert np.abs(fk - rec.tcp[::50]).max() < 1e-9


def test_coupled_wrist_motor_matrix() -> None:
    G = load_robot().drives.motor_matrix()
    assert G[4, 3] != 0 and G[5, 3] != 0 and G[5, 4] != 0  # hand axes are coupled
    assert np.allclose(np.triu(G, 1), 0)


def test_other_urdf_loads_through_the_same_loader() -> None:
    erd = pytest.importorskip("cmeel")  # example-robot-data ships through cmeel
    urdfs = list(
        Path(erd.__file__)
        .parents[1]
        .glob("cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf")
    )
    if not urdfs:
        pytest.skip("example-robot-data not installed")
    robot = load_robot(str(urdfs[0]))
    q0 = (0.0, -1.2, 1.5, -1.9, -1.57, 0.0)
    robot = dataclasses.replace(robot, home=q0)
    nominal = NominalModel.for_scenario(robot, "default")
    p0, rot = nominal.fk(np.asarray(q0))
    task = custom_task(
        line(tuple(p0), tuple(p0 + [0.0, 0.15, 0.0])), speed=0.3, rotation=tuple(map(tuple, rot))
    )
    rec = RobotCell.make(task, robot=robot).run("standard", seed=0)
    m = all_metrics(rec)
    assert rec.fault is None and 0 < m["rmse"] < 50


# ----------------------------------------------------------------- tasks


@pytest.mark.parametrize("name", list(TASKS))
def test_named_task_reference_is_smooth_and_exact(name: str) -> None:
    cell = RobotCell.make(name)
    ref = cell.reference
    fk = cell.nominal.fk_positions(ref.q[::20])
    assert np.abs(fk - ref.tcp[::20]).max() < 1e-8  # IK converged everywhere
    # no IK chatter: the third derivative stays physical (rad/s^3); single-sample spikes
    # remain where a line meets an arc (a curvature step, as on a real G1 blend)
    assert np.percentile(np.abs(ref.qddd).max(axis=1), 99) < 2000
    assert np.all(ref.qd[-10:] == 0) and np.all(ref.qd[0] == 0)  # rest before/after
    assert ref.t[-1] > ref.motion_end  # settling tail


def test_polyline_blends_are_tangent_and_slow_down() -> None:
    path = polyline([(0.9, -0.2, 0.6), (0.9, 0.0, 0.6), (1.1, 0.0, 0.6)], blend=0.02)
    assert path.corners() == []  # blended: no stop needed
    sharp = polyline([(0.9, -0.2, 0.6), (0.9, 0.0, 0.6), (1.1, 0.0, 0.6)], blend=0.0)
    assert len(sharp.corners()) == 1
    mo = custom_task(path, speed=1.0, lateral_accel=5.0).motion(0.001)
    assert mo.sd.max() > 0.9 and np.abs(np.diff(mo.sd)).max() < 0.05


def test_unreachable_path_names_the_point() -> None:
    task = custom_task(line((1.0, 0.0, 0.6), (2.5, 0.0, 0.6)), speed=0.5)
    with pytest.raises(TaskError, match=r"path point \d+ at \("):
        _ = RobotCell.make(task).reference


def test_ik_takes_a_wound_wrist_joint_back_by_whole_turns() -> None:
    """Far from the home pose, Newton's iteration on the first path point can wind a wrist
    joint by several turns (the line with its tool tilted 25 deg and pitched -45 deg: joint 4
    beyond its limits, which refused the task). The same TCP pose a whole number of turns
    nearer home is within the limits: the path is reachable and starts there."""
    from ffgym.config import tool_rotation
    from ffgym.tasks import get_task

    task = dataclasses.replace(get_task("linear"), rotation=tool_rotation(25.0, -45.0))
    nom = RobotCell.make(task, "ideal").nominal
    pts = task.path.sample(np.linspace(0.0, 0.1, 101))[0]
    rot = np.asarray(task.rotation, float)
    home = np.asarray(nom.robot.home, float)
    wound, _ = nom.ik(pts[0], rot, home, tol=1e-12, max_iter=200)
    assert np.any((wound < nom.lower) | (wound > nom.upper))  # what the iteration gives
    q = nom.ik_path(pts, rot, home)
    assert np.all((q >= nom.lower) & (q <= nom.upper))
    assert np.abs(q[0] - home).max() <= np.pi
    turns = (q[0] - wound) / (2 * np.pi)
    assert np.allclose(turns, np.round(turns), atol=1e-9)  # whole turns: the same TCP pose
    assert np.allclose(nom.fk_positions(q[:1])[0], pts[0], atol=1e-9)


def test_rates_must_divide() -> None:
    with pytest.raises(ConfigError, match="rates do not divide"):
        ControllerConfig(ipo_dt=0.0045)
    with pytest.raises(ConfigError, match="physics_dt"):
        ControllerConfig(physics_dt=0.0003)
    for g in (-0.1, 1.5, float("nan")):
        with pytest.raises(ConfigError, match="position_vff_gain must be within"):
            ControllerConfig(position_vff_gain=g)


# ----------------------------------------------------------------- calibration (DESIGN 3)


def test_calibration_linear(linear_runs: dict[str, dict]) -> None:
    std = linear_runs["default/standard"]
    assert 0.3 <= j123(std) <= 5.0
    assert 0.5 <= std["cart_max_mm"] <= 15.0
    assert linear_runs["default/none"]["rmse"] >= 5 * std["rmse"]


def test_calibration_circle_h40() -> None:
    m = all_metrics(RobotCell.make("circle-h40-0.6").run("standard", seed=0))
    assert 0.2 <= m["cart_mean_mm"] <= 5.0


def test_wiring_ideal_model_feedforward(linear_runs: dict[str, dict]) -> None:
    """With a perfect model the torque feedforward removes >= 90 % of the error."""
    assert linear_runs["ideal/model"]["rmse"] * 10 <= linear_runs["ideal/standard"]["rmse"]


# ----------------------------------------------------------------- determinism and faults


def _arrays(rec: RunRecord) -> dict[str, np.ndarray]:
    return {
        f.name: getattr(rec, f.name)
        for f in dataclasses.fields(rec)
        if isinstance(getattr(rec, f.name), np.ndarray)
    }


def test_same_seed_bit_identical_other_seed_other_noise() -> None:
    cell = RobotCell.make("circle")
    a, b, c = (cell.run("standard", seed=s) for s in (3, 3, 4))
    for name, arr in _arrays(a).items():
        assert np.array_equal(arr, _arrays(b)[name]), name
    assert not np.array_equal(a.tau_motor_meas, c.tau_motor_meas)
    assert not np.array_equal(a.q_meas, c.q_meas)
    assert all_metrics(a) == all_metrics(b)


def test_diverging_feedforward_records_fault_with_finite_metrics() -> None:
    cell = RobotCell.make("linear")
    ref = cell.reference
    ff = FeedforwardSignals(q_c=ref.q, v_ff=25.0 * ref.qd, tau_ff=np.zeros_like(ref.q))
    rec = cell.run(ff, seed=0)
    assert rec.fault is not None and ("following error" in rec.fault or "overspeed" in rec.fault)
    assert rec.n_samples < ref.n_samples
    m = all_metrics(rec)
    tail = ("settle_residual_mm", "settling_time_s")
    assert all(np.isfinite(v) for k, v in m.items() if isinstance(v, float) and k not in tail)
    # stopped during the motion: there is no settling tail to measure
    assert rec.fault_time < ref.motion_end and all(np.isnan(m[k]) for k in tail)


def test_nan_feedforward_is_rejected() -> None:
    ref = RobotCell.make("linear").reference
    v = ref.qd.copy()
    v[10, 2] = np.nan
    with pytest.raises(ValueError, match="sample 10, joint 3"):
        FeedforwardSignals(q_c=ref.q, v_ff=v, tau_ff=np.zeros_like(v))


def test_metrics_are_zero_for_perfect_tracking() -> None:
    rec = RobotCell.make("circle").run("standard", seed=0)
    ref = rec.reference
    perfect = dataclasses.replace(rec, q=ref.q, tcp=ref.tcp)
    m = all_metrics(perfect)
    assert max(m["joint_rmse_mrad"]) == 0 and m["cart_max_mm"] == 0
    assert m["contour_max_mm"] < 1e-3 and m["path_max_mm"] == 0


def test_path_error_is_perpendicular_part() -> None:
    m = all_metrics(RobotCell.make("linear").run("standard", seed=0))
    # cart error^2 = tracking^2 + path^2 (rms over samples)
    assert np.isclose(m["cart_rms_mm"] ** 2, m["tracking_rms_mm"] ** 2 + m["path_rms_mm"] ** 2)
    assert m["contour_max_mm"] <= m["cart_max_mm"] + 1e-9


# ----------------------------------------------------------------- CLI


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "ffgym.cli", *args], capture_output=True, text=True, timeout=300
    )


def test_cli_run_json_has_every_metric(tmp_path: Path) -> None:
    png = tmp_path / "run.png"
    p = _cli("run", "linear", "--json", "--seed", "5", "--plot", str(png))
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    for key in (
        "task",
        "controller",
        "scenario",
        "seed",
        "joint_rmse_mrad",
        "joint_max_mrad",
        "cart_mean_mm",
        "cart_max_mm",
        "cart_rms_mm",
        "path_rms_mm",
        "path_max_mm",
        "tracking_rms_mm",
        "contour_max_mm",
        "fault",
        "wall_s",
    ):
        assert key in out
    assert out["seed"] == 5 and len(out["joint_rmse_mrad"]) == 6
    ref = all_metrics(RobotCell.make("linear").run("standard", seed=5))
    assert out["joint_rmse_mrad"] == ref["joint_rmse_mrad"]
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    "args,needle",
    [
        (("run", "no-such-task"), "unknown task 'no-such-task'"),
        (("run", "custom", "--waypoints", "1,0,0.6 2.6,0,0.6"), "unreachable"),
        (("run", "linear", "--ipo-dt", "0.0045"), "rates do not divide"),
        (("run", "linear", "--scenario", "nope"), "unknown scenario"),
    ],
)
def test_cli_bad_input_one_line_exit_2(args: tuple[str, ...], needle: str) -> None:
    p = _cli(*args)
    assert p.returncode == 2
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0], p.stderr
    assert "Traceback" not in p.stderr


def test_cli_tasks_lists_every_task() -> None:
    p = _cli("tasks", "--json")
    assert p.returncode == 0
    rows = json.loads(p.stdout)
    assert {r["task"] for r in rows} == set(TASKS)
    lin = next(r for r in rows if r["task"] == "linear")
    assert float(lin["length_m"]) == pytest.approx(1.4) and float(lin["speed_m_s"]) == 1.5


# ----------------------------------------------------------------- joint elasticity (hard)


def test_elastic_gears_deflect_and_stiff_limit_is_rigid() -> None:
    rigid = RobotCell.make("linear", "default-v1")
    base = get_scenario("default-v1")
    stiff = RobotCell.make(
        "linear",
        base.replace(name="stiff", elasticity=True, stiffness_scale=30.0, physics_substeps=4),
    )
    soft = RobotCell.make(
        "linear", base.replace(name="elastic", elasticity=True, physics_substeps=4)
    )
    r_rigid, r_stiff, r_soft = (c.run("standard", seed=0) for c in (rigid, stiff, soft))
    assert soft.plant.model.nv == 12 and rigid.plant.model.nv == 6
    m_rigid, m_stiff = all_metrics(r_rigid)["rmse"], all_metrics(r_stiff)["rmse"]
    assert abs(m_stiff - m_rigid) < 0.03 * m_rigid  # 30x stiffer gears behave like rigid ones
    # the encoders sit on the motors: with elastic gears they no longer see the link deflection
    gap_soft = np.abs(r_soft.q_meas - r_soft.q).max()
    gap_rigid = np.abs(r_rigid.q_meas - r_rigid.q).max()
    assert gap_soft > 20 * gap_rigid and gap_soft > 1e-4
    assert r_soft.fault is None


def test_cells_of_one_task_and_draw_share_their_reference() -> None:
    """A sweep's jobs on one (task, draw) build the IK once; another draw or controller its own."""
    a = RobotCell.make("linear", "default", plant_seed=3)
    b = RobotCell.make("linear", "default", plant_seed=3)
    assert a is not b and a.reference is b.reference
    c = RobotCell.make("linear", "default", plant_seed=4)
    assert c.reference is not a.reference
    d = RobotCell.make("linear", "default", plant_seed=3, servo_dt=0.002)
    assert d.reference is not a.reference and d.reference.dt == 0.002
