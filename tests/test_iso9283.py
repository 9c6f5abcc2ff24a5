"""ISO 9283 path test: geometry, metrics on synthetic records with known answers, the CLI, and
real-run sanity."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ffgym.benchmarks.experiments import iso9283 as iso
from ffgym.cell import RobotCell
from ffgym.cli import main as cli_main
from ffgym.errors import TaskError
from ffgym.record import FeedforwardSignals, Reference, RunRecord


def _reference(name: str, speed: float = iso.RATED_SPEED) -> Reference:
    return RobotCell.make(iso.iso_task(iso.iso_paths()[name], speed)).reference


def _record(ref: Reference, tcp: np.ndarray, seed: int = 0) -> RunRecord:
    """A synthetic record of ``ref`` whose true TCP is ``tcp``; joints irrelevant (zeros)."""
    z = np.zeros_like(ref.q)
    return RunRecord(
        reference=ref,
        feedforward=FeedforwardSignals(z, z, z),
        scenario="synthetic",
        controller="synthetic",
        interface="torque+velocity",
        seed=seed,
        q=z,
        qd=z,
        tcp=np.asarray(tcp, float),
        q_meas=z,
        qd_meas=z,
        tau_motor_cmd=z,
        tau_motor_meas=z,
        tau_joint_meas=z,
    )


def _perp(ref: Reference) -> np.ndarray:
    """A unit vector normal to the line's direction."""
    d = ref.tangent[len(ref.t) // 2]
    v = np.cross(d, [0.0, 0.0, 1.0])
    return v / np.linalg.norm(v)


# --------------------------------------------------------------------------- geometry


def test_geometry_follows_iso9283() -> None:
    cube = iso.DEFAULT_CUBE
    pl = cube.plane()
    verts = {tuple(np.round(v, 9)) for v in cube.vertices()}
    for p in pl.corners().values():  # the plane passes through two opposite cube edges
        assert tuple(np.round(p, 9)) in verts
    assert abs(pl.normal @ pl.u) < 1e-12 and abs(pl.normal @ pl.w) < 1e-12
    paths = iso.iso_paths(cube)
    assert list(paths) == list(iso.PATH_NAMES)
    assert paths["line"].path.length == pytest.approx(0.8 * math.sqrt(3) * cube.edge)
    assert paths["circle-large"].path.length == pytest.approx(math.pi * 0.8 * cube.edge)
    assert paths["circle-small"].path.length == pytest.approx(math.pi * 0.08 * cube.edge)
    corners = paths["corners"].corners
    assert len(corners) == 4
    for c in corners:  # right angles, every corner in the plane
        assert abs(np.dot(c.incoming, c.outgoing)) < 1e-12
        assert abs((np.asarray(c.point) - pl.center) @ pl.normal) < 1e-12
    for p in paths.values():  # every path lies in the test plane
        geo = p.path.sample(np.linspace(0, p.path.length, 200))[0]
        assert np.abs((geo - pl.center) @ pl.normal).max() < 1e-12
    iso.check_reachable(cube, speeds=[iso.RATED_SPEED])  # builds every reference at 100 %


def test_unreachable_cube_is_a_clear_task_error() -> None:
    far = iso.IsoCube(center=(1.6, 0.0, 0.7), edge=0.4)
    with pytest.raises(TaskError, match=r"cube centre \(1\.6, 0\.0, 0\.7\).*'line'.*unreachable"):
        iso.check_reachable(far, speeds=[iso.RATED_SPEED])
    assert cli_main(["iso9283", "--cycles", "1", "--quiet"]) == 2  # RT_p needs >= 2


# --------------------------------------------------------------------------- metrics


def test_constant_offset_gives_at_offset_and_zero_rt() -> None:
    ref = _reference("line")
    off = 0.002 * _perp(ref)
    recs = [_record(ref, ref.tcp + off, seed=j) for j in range(3)]
    assert iso.path_accuracy(recs) == pytest.approx(0.002, abs=1e-9)
    assert iso.path_repeatability(recs) == pytest.approx(0.0, abs=1e-12)  # identical cycles
    # a circle shifted out of its plane: AT_p = shift
    cref = _reference("circle-large")
    n = iso.DEFAULT_CUBE.plane().normal
    crecs = [_record(cref, cref.tcp + 0.0015 * n)] * 2
    assert iso.path_accuracy(crecs) == pytest.approx(0.0015, abs=1e-9)
    assert iso.path_repeatability(crecs) == pytest.approx(0.0, abs=1e-12)


def test_lag_along_the_path_is_not_a_path_error() -> None:
    # AT_p is measured in the normal plane: a TCP 30 ms late on the line is still on the line
    ref = _reference("line")
    late = np.concatenate([np.repeat(ref.tcp[:1], 30, axis=0), ref.tcp[:-30]])
    rec = _record(ref, late)
    assert iso.path_accuracy([rec, rec]) < 1e-9
    assert np.linalg.norm(late - ref.tcp, axis=1).max() > 0.03  # 45 mm behind at 1.5 m/s


def test_repeatability_known_answer() -> None:
    ref = _reference("line")
    e, d = _perp(ref), 0.001
    recs = [_record(ref, ref.tcp + k * d * e, seed=k) for k in range(3)]
    # barycentre at d: l = (d, 0, d), l_bar = 2d/3, S_l = d / sqrt 3
    assert iso.path_accuracy(recs) == pytest.approx(d, abs=1e-9)
    assert iso.path_repeatability(recs) == pytest.approx((2 / 3 + math.sqrt(3)) * d, rel=1e-9)
    sym = [_record(ref, ref.tcp + d * e), _record(ref, ref.tcp - d * e)]
    assert iso.path_accuracy(sym) == pytest.approx(0.0, abs=1e-9)
    assert iso.path_repeatability(sym) == pytest.approx(d, rel=1e-9)
    with pytest.raises(ValueError):
        iso.path_repeatability(recs[:1])
    with pytest.raises(ValueError, match="different paths"):
        iso.path_accuracy(
            [recs[0], _record(_reference("circle-small"), _reference("circle-small").tcp)]
        )


def test_corner_deviations_known_answer() -> None:
    c = iso.Corner(
        point=(0.0, 0.0, 0.0), incoming=(1.0, 0.0, 0.0), outgoing=(0.0, 1.0, 0.0), leg_out=0.2
    )
    s = np.linspace(0, 1, 2001)[:, None]
    # through the corner, 2 mm past it, then parallel to the outgoing leg: CR 0, CO 2 mm
    tcp = np.concatenate([[-0.1, 0, 0] + s * [0.102, 0, 0], [0.002, 0, 0] + s * [0, 0.1, 0]])
    cr, co = iso.corner_deviations(tcp, c)
    assert cr == pytest.approx(0.0, abs=1e-4) and co == pytest.approx(0.002, abs=1e-9)
    # cutting the corner with a chamfer from 6 mm before to 6 mm after: CR = 6 / sqrt 2 mm
    cut = np.concatenate(
        [
            [-0.1, 0, 0] + s * [0.094, 0, 0],
            [-0.006, 0, 0] + s * [0.006, 0.006, 0],
            [0, 0.006, 0] + s * [0, 0.094, 0],
        ]
    )
    cr, co = iso.corner_deviations(cut, c)
    assert cr == pytest.approx(0.006 / math.sqrt(2), rel=1e-6) and co == pytest.approx(
        0.0, abs=1e-12
    )


def test_command_path_cornering_is_the_programmed_blend() -> None:
    ref = _reference("corners")
    p = iso.iso_paths()["corners"]
    out = iso.cornering([_record(ref, ref.tcp)] * 2, p.corners)
    blend_cr = iso.CORNER_BLEND * (math.sqrt(2) - 1) * 1e3  # mm, right-angle arc of radius r
    assert out["CR_mm"] == pytest.approx(blend_cr, abs=0.05)
    assert out["CR_cmd_mm"] == pytest.approx(out["CR_mm"], abs=1e-9)
    assert out["CO_mm"] == pytest.approx(0.0, abs=1e-6)


# --------------------------------------------------------------------------- real runs


def test_real_runs_model_beats_none_and_repeatability_is_small() -> None:
    p = iso.iso_paths()["line"]
    at = {}
    for ctrl in ("none", "model"):
        recs = iso.run_cycles(p, iso.RATED_SPEED, ctrl, "default", seed=0, cycles=3, workers=2)
        assert all(r.fault is None for r in recs)
        row = iso.path_characteristics(recs)
        at[ctrl] = row["AT_p_mm"]
        # run-to-run variation of the default plant: tenths of a millimetre at most
        assert 0.0 < row["RT_p_mm"] < min(0.5 * row["AT_p_mm"], iso.PUBLISHED["RT_p_mm"][1])
        # at most the end point: a lagging TCP may stop short of the last normal plane
        assert row["fallback_share"] <= 2 / row["points"]
    assert at["model"] < at["none"]


@pytest.mark.slow  # 20 s of runs for the JSON shape
def test_cli_json_shape(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli_main(["iso9283", "--cycles", "2", "--json", "--quiet"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["cycles"] == 2 and res["feedforward"] == "standard" and res["rated_speed_m_s"] == 1.5
    rows = res["rows"]
    assert [(r["path"], r["speed_pct"]) for r in rows] == [
        (n, pct) for n in iso.PATH_NAMES for pct in (100, 50, 10)
    ]
    for r in rows:
        assert r["AT_p_mm"] > 0 and r["RT_p_mm"] > 0 and r["faults"] == 0
        if r["path"] == "corners":
            assert r["CR_mm"] > 0 and r["CO_mm"] >= 0
        else:
            assert r["CR_mm"] is None and r["CO_mm"] is None
    # slower is more accurate on the line and the large circle
    by = {(r["path"], r["speed_pct"]): r["AT_p_mm"] for r in rows}
    for n in ("line", "circle-large"):
        assert by[(n, 10)] < by[(n, 100)]
