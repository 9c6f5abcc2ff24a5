"""Free-form paths: splines through waypoints, orientation along the path, CSV samples."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ffgym.cell import RobotCell
from ffgym.errors import TaskError
from ffgym.tasks import Orientation, custom_task, read_path_csv, spline

ROOT = Path(__file__).resolve().parents[1]
WAYPOINTS = [(0.9, -0.3, 0.6), (1.0, -0.1, 0.65), (0.95, 0.1, 0.55), (1.05, 0.3, 0.6)]


def _smooth(ref) -> None:
    """IK converged, jerk physical (no chatter), at rest before and after."""
    assert np.percentile(np.abs(ref.qddd).max(axis=1), 99) < 2000
    assert np.all(ref.qd[0] == 0) and np.all(ref.qd[-10:] == 0)
    # velocity from the Jacobian agrees with the IK positions
    g = np.gradient(ref.q, ref.dt, axis=0)
    assert np.abs(g - ref.qd).max() < 2e-3 * max(1.0, np.abs(ref.qd).max())


def test_spline_passes_through_waypoints_by_arc_length() -> None:
    path = spline(WAYPOINTS)
    s = np.linspace(0, path.length, 4001)
    pts, tan, kap = path.sample(s)
    # arc-length parametrised: |dp/ds| = 1, tangents are unit and continuous
    speed = np.linalg.norm(np.diff(pts, axis=0), axis=1) / np.diff(s)
    assert np.abs(speed - 1).max() < 1e-4
    assert np.abs(np.linalg.norm(tan, axis=1) - 1).max() < 1e-12
    assert np.abs(np.diff(tan, axis=0)).max() < 5e-3
    # C2: curvature continuous (no steps of the lateral acceleration)
    assert np.abs(np.diff(kap)).max() < 0.05 * kap.max()
    for w in WAYPOINTS:
        assert np.linalg.norm(pts - w, axis=1).min() < 2e-4
    assert np.allclose(pts[0], WAYPOINTS[0]) and np.allclose(pts[-1], WAYPOINTS[-1])
    assert path.corners() == []


def test_spline_rejects_coincident_waypoints() -> None:
    with pytest.raises(TaskError, match="waypoints 1 and 2 coincide"):
        spline([(0.9, 0, 0.6), (1.0, 0, 0.6), (1.0, 0, 0.6)])


def test_orientation_keyframes_reached_and_reference_smooth() -> None:
    ori = Orientation((0.0, 0.5, 1.0), ((0, 0, 0), (15, -10, 0), (0, 20, 10)))
    task = custom_task(spline(WAYPOINTS), speed=0.5, kind="spline", orientation=ori)
    cell = RobotCell.make(task)
    ref = cell.reference
    _smooth(ref)
    base = Rotation.from_matrix(np.asarray(cell.robot.tool_rotation))
    n_lead = int(round(task.lead / ref.dt))
    for k, rpy in ((0, ori.rpy_deg[0]), (len(ref.t) - 1, ori.rpy_deg[-1])):
        p, R = cell.nominal.fk(ref.q[max(k, n_lead)])
        want = Rotation.from_euler("xyz", rpy, degrees=True) * base
        assert (Rotation.from_matrix(R) * want.inv()).magnitude() < 1e-8
        assert np.allclose(p, ref.tcp[k], atol=1e-9)
    # the tool really turns: 20+ degrees between start and end
    r0 = Rotation.from_matrix(cell.nominal.fk(ref.q[0])[1])
    r1 = Rotation.from_matrix(cell.nominal.fk(ref.q[-1])[1])
    assert np.degrees((r1 * r0.inv()).magnitude()) > 20
    # angular velocity of J qd equals the finite difference of the FK rotation
    k = len(ref.t) // 2
    w = (cell.nominal.jacobian(ref.q[k]) @ ref.qd[k])[3:]
    Ra, Rb = cell.nominal.fk(ref.q[k - 1])[1], cell.nominal.fk(ref.q[k + 1])[1]
    w_fd = Rotation.from_matrix(Rb @ Ra.T).as_rotvec() / (2 * ref.dt)
    assert np.abs(w - w_fd).max() < 1e-3 * max(1.0, np.abs(w).max())


def test_two_keyframes_are_slerp() -> None:
    ori = Orientation((0.0, 1.0), ((0, 0, 0), (30, 0, 0)))
    rot, rate = ori.evaluate(np.array([0.0, 0.25, 0.5, 1.0]), np.eye(3))
    angles = [np.degrees(Rotation.from_matrix(r).magnitude()) for r in rot]
    assert np.allclose(angles, [0, 7.5, 15, 30], atol=1e-9)
    assert np.allclose(rate, [np.radians(30), 0, 0], atol=1e-9)


@pytest.mark.parametrize(
    "at", [(0.0, 0.5), (0.2, 1.0), (0.0, 0.6, 0.4, 1.0)], ids=["end", "start", "order"]
)
def test_orientation_keyframes_must_rise_from_0_to_1(at: tuple[float, ...]) -> None:
    with pytest.raises(TaskError, match="must rise from 0 to 1"):
        Orientation(at, tuple((0.0, 0.0, 0.0) for _ in at))


def test_csv_path_resampled_to_the_servo_grid() -> None:
    f = ROOT / "examples" / "glue-bead.csv"
    pts, ori = read_path_csv(f)
    assert len(pts) == 81 and ori is not None and len(ori.at) == 81
    path = spline(pts)
    task = custom_task(path, speed=0.3, kind="sampled", orientation=ori, lateral_accel=5.0)
    ref = RobotCell.make(task).reference
    _smooth(ref)
    assert np.allclose(ref.tcp[-1], pts[-1]) and np.allclose(ref.tcp[0], pts[0])
    # the reference is on the servo grid and far denser than the samples
    assert np.allclose(np.diff(ref.t), ref.dt) and len(ref.t) > 10 * len(pts)


def test_csv_without_orientation_and_with_repeats(tmp_path: Path) -> None:
    f = tmp_path / "p.csv"
    f.write_text("x,y,z\n0.9,-0.1,0.6\n0.9,-0.1,0.6\n0.95,0,0.6\n0.9,0.1,0.6\n")
    pts, ori = read_path_csv(f)
    assert ori is None and len(pts) == 3  # the repeated sample (at rest) is dropped


@pytest.mark.parametrize(
    "text, where, needle",
    [
        ("x,y,z\n0.9,0,0.6\n0.9,abc,0.6\n", ":3:2:", "y = 'abc' is not a finite number"),
        ("x,y,z\n0.9,0,0.6\n0.9,0.1\n", ":3:3:", "expected 3 values"),
        ("# comment\nx,y,q\n0.9,0,0.6\n", ":2:1:", "header must be"),
        ("x,y,z,roll,pitch,yaw\n0.9,0,0.6,0,0,0\n0.9,0.1,0.6,0,0,inf\n", ":3:6:", "yaw"),
        ("x,y,z\n0.9,0,0.6\n", ":", "at least two distinct samples"),
    ],
    ids=["number", "count", "header", "inf", "short"],
)
def test_bad_csv_is_one_line_naming_file_line_column(
    tmp_path: Path, text: str, where: str, needle: str
) -> None:
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(TaskError) as e:
        read_path_csv(f)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"{f}{where}") and needle in msg


def test_missing_csv_names_the_file(tmp_path: Path) -> None:
    with pytest.raises(TaskError, match=r"cannot read path file .*nope\.csv"):
        read_path_csv(tmp_path / "nope.csv")


def test_periodic_circle_measures_its_middle_revolution() -> None:
    from ffgym.metrics import all_metrics
    from ffgym.tasks import PERIODS, get_task

    task = get_task("circle-h40-0.6")
    assert task.measure == (1 / PERIODS, 1 - 1 / PERIODS)
    cell = RobotCell.make("circle-h40-0.6", "default")
    ref = cell.reference
    t0, t1 = ref.measured_span()
    assert ref.motion_start < t0 < t1 < ref.motion_end
    # the window starts and ends where the TCP has gone round once and twice: back at the start
    k0, k1 = int(round(t0 / ref.dt)), int(round(t1 / ref.dt))
    start = ref.tcp[int(round(ref.motion_start / ref.dt))]
    assert np.linalg.norm(ref.tcp[k0] - start) < 2e-3
    assert np.linalg.norm(ref.tcp[k1] - start) < 2e-3
    # steady speed over the window (no start or stop inside it)
    v = np.linalg.norm(np.gradient(ref.tcp[k0:k1], ref.dt, axis=0), axis=1)
    assert np.all(np.abs(v - task.speed) < 0.01 * task.speed)
    # the metrics cover the window only: the start-up peak of the standard controller is left
    # out, so the window's maximum is below the whole motion's
    rec = cell.run("standard", seed=0)
    m = all_metrics(rec)
    d = np.linalg.norm(rec.tcp - ref.tcp, axis=1) * 1e3
    whole = d[int(round(ref.motion_start / ref.dt)) : int(round(ref.motion_end / ref.dt))]
    assert m["cart_max_mm"] == pytest.approx(float(np.max(d[k0:k1])), rel=1e-9)
    assert m["cart_max_mm"] < float(np.max(whole))


def test_task_file_measure_window(tmp_path: Path) -> None:
    from ffgym.errors import ConfigError
    from ffgym.tasks import load_task_file

    body = 'speed = 0.3\npath = { kind = "line", from = [1, -0.2, 0.6], to = [1, 0.2, 0.6] }\n'
    (tmp_path / "t.toml").write_text("[task]\n" + body + "measure = [0.25, 0.75]\n")
    task, _ = load_task_file(tmp_path / "t.toml")
    assert task.measure == (0.25, 0.75)
    (tmp_path / "bad.toml").write_text("[task]\n" + body + "measure = [0.8, 0.2]\n")
    with pytest.raises(ConfigError, match=r"bad\.toml: task\.measure: expected 0 <= from < to"):
        load_task_file(tmp_path / "bad.toml")
