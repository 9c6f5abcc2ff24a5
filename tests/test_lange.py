"""Second paper (Lange & Hirzinger) baselines: Kalman filters, learning, tuners, reproduce CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ffgym.baselines.lange.kalman import (
    ImpulseModel,
    InversePrior,
    RecursiveKF,
    identify,
    inverse_kf,
    max_error_sigma,
)
from ffgym.baselines.lange.learn import LangeConfig, MotorFrame, score
from ffgym.baselines.lange.tuner import LangeAdapted, LangeCommands, LangeUniversal
from ffgym.benchmarks.experiments.reproduce_lange import (
    FIR_FITS,
    PATH1,
    _Campaign,
    fir_fit,
    main,
    paper_robot,
)
from ffgym.cell import RobotCell
from ffgym.cli import main as cli_main
from ffgym.errors import ConfigError
from ffgym.tasks import custom_task, line

TAPS = np.r_[0.0, 0.3, 0.45, 0.25, 0.05, -0.05, -0.02, 0.0, 0.01, 0.01, 0.0]


def test_recursive_kf_recovers_linear_parameters() -> None:
    rng = np.random.default_rng(0)
    H = rng.standard_normal((400, 3))
    x = np.array([0.5, -1.0, 2.0])
    kf = RecursiveKF(np.zeros(3), np.full(3, 100.0))
    kf.run(H, H @ x + 1e-3 * rng.standard_normal(400), 1e-6)
    np.testing.assert_allclose(kf.x, x, atol=1e-3)


def test_identify_recovers_impulse_response_from_excitation() -> None:
    rng = np.random.default_rng(1)
    N, n_g, lead = 600, 10, 1
    q0 = np.cumsum(np.full((N, 1), 1e-3), axis=0)  # a ramp
    model = ImpulseModel(g=TAPS[None], lead=lead, sigma=np.ones(1))
    runs = []
    for _ in range(2):
        qc = q0 + 2e-3 * rng.standard_normal((N, 1))
        q = q0 + 1e-4 + model.predict_delta(qc - q0)  # Eq. 1 with a constant bias
        runs.append((qc, q, q0))
    est = identify(runs, n_g=n_g, lead=lead)
    np.testing.assert_allclose(est.g[0], TAPS, atol=2e-2)


def test_inverse_kf_inverts_the_model_and_is_linear_in_n() -> None:
    model = ImpulseModel(g=np.tile(TAPS, (2, 1)), lead=1, sigma=np.full(2, 1e-6))
    N = 300
    t = np.linspace(0, 1, N)
    true = np.stack([1e-3 * np.sin(2 * np.pi * t), 5e-4 * np.cos(3 * t) - 5e-4], axis=1)
    true[0] = 0
    e = model.predict_delta(true)
    prior = InversePrior(step=np.full(2, 1e-2), smooth=np.full(2, 1e-2))
    d = inverse_kf(model, e, np.full(e.shape, 1e-6), prior)
    assert d[0] == pytest.approx(0.0, abs=1e-12)  # the start command stays
    # what matters is that the predicted errors vanish
    resid = e - model.predict_delta(d)
    assert np.sqrt(np.mean(resid**2)) < 0.02 * np.sqrt(np.mean(e**2))
    # path form with an identity Jacobian gives the same answer
    d2 = inverse_kf(
        model, e, np.full(e.shape, 1e-6), prior, jac=np.broadcast_to(np.eye(2), (N, 2, 2))
    )
    np.testing.assert_allclose(d, d2, atol=1e-9)


def test_max_error_weighting_eq8() -> None:
    e = np.array([1.0, 0.5, 0.01])
    s = max_error_sigma(e, 2.0, alpha=8, e_min_ratio=0.1)
    assert s[0] == pytest.approx(2.0)
    assert s[1] == pytest.approx(2.0 * 2**8)
    assert s[2] == pytest.approx(2.0 * 10**8)  # floored at e_min


def test_config_rejects_bad_values() -> None:
    with pytest.raises(ConfigError):
        LangeConfig(excitation_runs=1)
    with pytest.raises(ConfigError):
        LangeConfig(couplings="some")
    with pytest.raises(ConfigError):
        LangeAdapted("best")
    with pytest.raises(ConfigError):
        LangeUniversal(no_such_option=1)
    with pytest.raises(ConfigError, match="smooth_factor"):
        LangeConfig(smooth_factor=0.0)


@pytest.fixture(scope="module")
def short_task():  # a 0.3 m line on the KRC1 (12 ms interpolation, position interface) at the
    # second paper's path speeds
    return custom_task(
        line((0.9, -0.15, 0.6), (0.9, 0.15, 0.6)), speed=0.4, name="lange-short", controller="krc1"
    )


def test_end_to_end_short_path(short_task) -> None:
    """Universal -> adapted (max-path) and learned commands on a short path: every run is
    counted, the errors drop, seeded runs repeat bit for bit."""
    h = _Campaign("default", 3, budget=40)
    h.cells[short_task.name] = RobotCell.make(short_task)
    name = short_task.name
    cell = h.cell(name)
    frame = MotorFrame(cell)
    std = h.evaluate(name, "standard", 0)
    uni = h.drive(LangeUniversal(stage_runs=3), name)
    n_uni = h.runs
    assert n_uni == len(uni.history) and n_uni >= 3 + 1  # excitation + start + learning
    assert [x["purpose"] for x in uni.history[:3]] == ["excite"] * 3
    r_uni = h.evaluate(name, uni.feedforward(h.view(name)), 0)
    assert score(frame, r_uni, "rms-joint") < 0.5 * score(frame, std, "rms-joint")
    cm = h.drive(LangeCommands("max-path", model=uni.universal().model, stage_runs=3), name)
    r_cm = h.evaluate(name, cm.feedforward(h.view(name)), 0)
    assert score(frame, r_cm, "max-path") < 0.3 * score(frame, std, "max-path")
    assert h.runs == n_uni + len(cm.history)
    # best() is the sequence layout: knots x joints
    assert cm.best().shape == (frame.n_knots * 6,)
    # determinism: the same tuner with the same seeds learns the same commands
    h2 = _Campaign("default", 3, budget=40)
    h2.cells[name] = cell
    h2.runs = n_uni
    cm2 = h2.drive(LangeCommands("max-path", model=uni.universal().model, stage_runs=3), name)
    np.testing.assert_array_equal(cm.best(), cm2.best())
    with pytest.raises(ConfigError):
        cm.feedforward(h.view("lange-path2"))


def test_reproduce_cli_rejects_bad_input(capsys) -> None:
    assert cli_main(["reproduce", "lange", "--stage-runs", "0"]) == 2
    assert "stage-runs" in capsys.readouterr().err


def test_reproduce_runs_on_the_papers_robot() -> None:
    """The paper's paths are written for its KR 6-class arm; the campaign follows them."""
    from ffgym.benchmarks.experiments.reproduce_precomp import paper_robot as precomp_robot

    assert paper_robot() == "kr6" and precomp_robot() == "ir361"
    assert _Campaign("default", 0, 1).cell(PATH1).robot.name == "kr6"
    assert _Campaign("default", 0, 1, robot="ffr14").cell(PATH1).robot.name == "ffr14"
    # --servo sets the paths' controller fields for a sensitivity study (both paths alike)
    h = _Campaign("default", 0, 1, servo={"integral_corner_ratio": 0.05, "kp": (30.0,)})
    for task in (PATH1, "lange-path2"):
        ctl = h.cell(task).controller
        assert (ctl.name, ctl.integral_corner_ratio, ctl.kp) == ("krc1", 0.05, (30.0,))
    assert _Campaign("default", 0, 1).cell(PATH1).controller.integral_corner_ratio == 0.25


#: the paths' digests (Task.digest) recorded in the job files ffgym 0.3 wrote, for example
#: leaderboard/results/generalization/jobs/*.json before 0.4 regenerated them
DIGESTS_0_3 = {
    "lange-path1": "177ba14b6776562113a9f2032a6f5246af5c86eb6fd8f23886cc8a23b0352282",
    "lange-path2": "6c7e3361182e42a6c7062acf397a6036301b901cde0232b9950fc2444c2e7def",
}


def test_the_earlier_paths_are_what_earlier_results_ran_on() -> None:
    """``lange-path*-vff`` is the 0.3 definition (under its 0.3 name and controller name it has
    the digest the 0.3 job files recorded); the shipped path is it at LANGE_TIME_SCALE on the
    KRC1 without velocity feedforward, and ``--earlier-paths`` runs it."""
    import dataclasses

    from ffgym.config import get_controller
    from ffgym.tasks import get_task
    from ffgym.tasks.catalogue import LANGE_TIME_SCALE

    for name, digest in DIGESTS_0_3.items():
        earlier = get_task(f"{name}-vff")
        assert dataclasses.replace(earlier, name=name, controller="krc1").digest() == digest
        now = get_task(name)
        assert now.digest() != digest and now.controller == "krc1"
        assert now.speed == pytest.approx(earlier.speed * LANGE_TIME_SCALE, rel=1e-12)
        assert now.jerk == pytest.approx(earlier.jerk * LANGE_TIME_SCALE**3, rel=1e-12)
    assert get_controller("krc1").position_vff_gain == 0.0
    assert get_controller("krc1-vff").position_vff_gain == 1.0
    assert get_controller("krc1").replace(position_vff_gain=1.0, name="krc1-vff") == get_controller(
        "krc1-vff"
    )
    h = _Campaign("default", 0, 1, earlier=True)
    assert h.cell(PATH1).task.speed == 1.2 and h.cell(PATH1).controller.name == "krc1-vff"


def test_the_shipped_paths_are_the_studied_speed_and_servo() -> None:
    """Two committed outputs of two commands: ``ffgym reproduce lange`` on the shipped paths and
    the sensitivity run on the earlier paths with the adopted servo and speed; the same
    Table 1 to the last bit."""
    from pathlib import Path

    results = Path(__file__).resolve().parents[1] / "docs" / "results"
    shipped = json.loads((results / "lange.json").read_text())
    studied = json.loads((results / "lange-servo-no-vff-speed-0.37.json").read_text())
    assert studied["paths"] == "earlier" and "paths" not in shipped
    assert studied["servo"] == {"position_vff_gain": 0.0} and studied["speed_scale"] == 0.37
    assert shipped["rows"] == studied["rows"] and shipped["bands"] == studied["bands"]


@pytest.mark.slow
def test_fir_fit_shows_the_structural_limit() -> None:
    """On the paths' earlier definitions (the KRC1 with velocity feedforward), Eq. 4 + 6 fitted
    in sample to the learned commands stays below the universal band's floor on the ideal
    plant, and with past increments the same fit passes it; on the shipped servo (no velocity
    feedforward) future increments alone pass it (docs/lange.md)."""

    def gains(earlier: bool) -> dict[str, float]:
        rows = {
            x["fit"]: x["path1_max_encoder_mm"] for x in fir_fit("ideal", earlier=earlier)["rows"]
        }
        return {k: rows["standard"] / v for k, v in rows.items()}

    before = gains(True)
    assert before[FIR_FITS[0][0]] < 2.47 < before[FIR_FITS[2][0]]
    assert before["learned commands (rms-joint)"] > before[FIR_FITS[2][0]]
    assert gains(False)[FIR_FITS[0][0]] > 2.47


@pytest.mark.slow
def test_reproduce_table1_in_kind(capsys) -> None:
    assert main(["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["robot"] == "kr6"  # the paper's robot class
    rows = {r["controller"]: r for r in out["rows"]}
    assert len(rows) == 10 and out["runs_used"] > 0
    # the paper's claims as it measured them: path errors from the measured joint positions (on
    # the true link motion the elastic gears set a floor that all learned commands share)
    mx = {k: r["path1_max_encoder_mm"] for k, r in rows.items()}
    best_ff = min(mx[k] for k in rows if k.startswith(("adapted", "universal")))
    assert all(mx[k] < best_ff for k in rows if k.startswith("commands"))
    assert mx["commands-max-path"] < mx["commands-rms-joint"]
    assert mx["adapted-max-path"] < mx["standard"]
    assert rows["adapted-max-path"]["path1_max_mm"] < rows["standard"]["path1_max_mm"]
    assert all(rows[k]["path2_rms_mm"] is None for k in rows if k.startswith("commands"))


def test_circle_radius_error_reads_a_shrunk_circle() -> None:
    """Path 1's circle executed 1 mm inside (outside) reads -1 mm (+1 mm), the rest ignored."""
    import dataclasses

    from ffgym.benchmarks.experiments.reproduce_lange import circle_radius_error_mm
    from ffgym.tasks.geometry import Arc

    cell = RobotCell.make(PATH1, "ideal")
    rec = cell.plant.run(cell.reference, cell.signals("standard"), seed=0)
    arc = max((s for s in cell.task.path.segments if isinstance(s, Arc)), key=lambda a: a.radius)
    c = np.asarray(arc.center)
    for shift in (-1e-3, 1e-3):
        d = rec.tcp_d - c
        moved = rec.tcp_d + shift * d / np.linalg.norm(d, axis=1)[:, None]
        far = np.abs(np.linalg.norm(d, axis=1) - arc.radius) > 1e-6  # off the circle: a big error
        moved[far] += 0.05
        rec2 = dataclasses.replace(rec, tcp=moved)
        assert circle_radius_error_mm(rec2) == pytest.approx(shift * 1e3, abs=1e-6)
