"""xgboost-ilc baseline (first paper): residual model, Eq. 18 ILC, tuner end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip(
    "xgboost", reason="xgboost not installed (pip install xgboost-cpu scikit-learn)"
)

from ffgym.baselines.registry import tuner_class
from ffgym.baselines.xgboost_ilc.ilc import loop_filter, lstsq_step
from ffgym.baselines.xgboost_ilc.residual import HybridTorqueModel, XGBParams, training_sample
from ffgym.baselines.xgboost_ilc.tuner import XGBoostILC, measured_rmse
from ffgym.benchmarks.experiments.reproduce_xgboost_ilc import main as reproduce_main
from ffgym.cell import RobotCell
from ffgym.errors import ConfigError, FFGymError
from ffgym.tasks import custom_task, line
from ffgym.trials import Seeds, TrialRunner
from ffgym.tuning import TaskView, Trial, TuningContext

FEW_TREES = 40


def short_line():
    return custom_task(
        line((1.0, -0.25, 0.6), (1.0, 0.25, 0.6)),
        speed=1.0,
        name="short-line",
        kind="line",
        size=0.5,
        settle=0.2,
    )


@pytest.fixture(scope="module")
def cell() -> RobotCell:
    return RobotCell.make(short_line())


def _tune(cell: RobotCell, seed: int = 0, **kw):
    runner = TrialRunner(
        cell_for=lambda t: cell,
        task=cell.task.name,
        budget=12,
        objective="rmse",
        seeds=Seeds(seed),
        parametrization="vff-poly",
    )
    trials: list[Trial] = []

    class Logged(XGBoostILC):
        def ask(self) -> Trial:
            trials.append(super().ask())
            return trials[-1]

    tuner = runner.drive(Logged(n_estimators=FEW_TREES, **kw))
    return tuner, trials


def test_registered() -> None:
    assert tuner_class("xgboost-ilc") is XGBoostILC


def test_lstsq_step_recovers_coefficients() -> None:
    t = np.linspace(0, 1, 500)
    J = np.stack([np.sin(3 * t), np.cos(5 * t), t**2, np.exp(t)], axis=1)
    c = np.array([0.3, -1.2, 2.0, 0.01])
    np.testing.assert_allclose(lstsq_step(J, J @ c, ridge=0.0), c, rtol=1e-8, atol=1e-10)


def test_loop_filter_dc_gain_is_one_over_kp() -> None:
    # a constant velocity deficit dv leaves a steady position error dv / K_p
    y = loop_filter(np.ones((4000, 1)), 1e-3, kp=15.0, wv=60.0)
    assert y[-1, 0] == pytest.approx(1 / 15.0, rel=1e-3)


def test_residual_model_beats_nominal_on_held_out_run(cell: RobotCell) -> None:
    nom = cell.nominal
    runs = [cell.run("model", seed=s) for s in (1, 2, 3)]
    m = HybridTorqueModel(params=XGBParams(n_estimators=FEW_TREES))
    m.fit([training_sample(runs[1], nom, runs[0])])
    assert len(m.train_s_per_joint) == 6 and m.n_train == runs[1].n_samples
    r1, r2 = m.evaluate(runs[2], nom, runs[1])  # fresh noise, not trained on
    # the large axes by more than half; the wrist, whose residual is near the run-to-run
    # variation of the default plant, still clearly
    assert all(h < 0.5 * b for b, h in zip(r1[:3], r2[:3])), (r1, r2)
    assert all(h < 0.8 * b for b, h in zip(r1, r2)), (r1, r2)
    tau, th = m.feedforward(cell.reference, nom, runs[2].tau_joint_meas)
    assert tau.shape == th.shape == cell.reference.q.shape and np.all(np.isfinite(tau))
    # (no timed assertion: the prediction speed is python -m tools.speed_checks's)


def test_tuner_end_to_end(cell: RobotCell) -> None:
    tuner, trials = _tune(cell)
    assert tuner.done()
    purposes = [t.purpose for t in trials]
    assert purposes[:3] == ["identify"] * 3 and set(purposes[3:]) == {"tune"}
    for t in trials:  # the harness logs trial info as JSON
        json.dumps(t.info)
    it = tuner.iterations()
    assert 1 <= it["torque"] <= 2 and 1 <= it["vff"] <= 2
    assert tuner.table2 is not None and all(p > 0 for p in tuner.table2.reduction_pct)
    before = tuner.steps[0].measured_rmse_mrad
    final = cell.run(tuner.feedforward(TaskView.of(cell)), seed=777)
    assert final.fault is None
    assert measured_rmse(final) < 0.5 * before
    # the learned parameters differ from unity vff and the tau_ff is the learned one
    assert not np.allclose(tuner.best(), np.tile([0, 1, 0, 0], 6))
    # another path: the general residual model + the same vff-poly parameters
    other = RobotCell.make(
        custom_task(
            line((1.0, 0.0, 0.5), (1.0, 0.3, 0.7)), speed=0.8, name="other-line", settle=0.2
        )
    )
    sig = tuner.feedforward(TaskView.of(other))
    assert sig.tau_ff.shape == other.reference.q.shape and np.all(np.isfinite(sig.tau_ff))


def test_seeded_campaign_is_bit_for_bit(cell: RobotCell) -> None:
    a, _ = _tune(cell, seed=3, max_vff_iter=1, max_torque_iter=1)
    b, _ = _tune(cell, seed=3, max_vff_iter=1, max_torque_iter=1)
    assert np.array_equal(a.best(), b.best())
    assert np.array_equal(a.best_tau_ff, b.best_tau_ff)
    assert [s.measured_rmse_mrad for s in a.steps] == [s.measured_rmse_mrad for s in b.steps]


def test_rejects_position_interface() -> None:
    c = RobotCell.make(short_line(), interface="position")
    ctx = TuningContext(TaskView.of(c), None, "rmse", 5, 0)
    with pytest.raises(ConfigError, match="'position' interface"):
        XGBoostILC().setup(ctx)
    with pytest.raises(ConfigError):
        XGBoostILC(n_data=1)


def test_reproduce_cli_errors() -> None:
    with pytest.raises(FFGymError):
        reproduce_main(["--trees", "0"])
    with pytest.raises(FFGymError):
        reproduce_main(["--jacobian", "nope"])


@pytest.mark.slow
def test_reproduce_meets_paper_claims() -> None:
    from ffgym.benchmarks.experiments.reproduce_xgboost_ilc import reproduce

    r = reproduce(seed=0)
    # Table 2: the band floor of the torque-residual reduction on every joint
    assert min(r["torque_residual_reduction_pct"]) >= 70
    # Table 3 at the encoders (as the paper measured): both paths improve on every joint
    # against the nominal-model start, in at most 4 iterations as in the paper
    for task in ("linear", "circle"):
        before = np.asarray(r[f"joint_rmse_model_encoder_mrad_{task}"])
        after = np.asarray(r[f"joint_rmse_tuned_encoder_mrad_{task}"])
        assert np.all(after < before), task
        assert r[f"iterations_{task}"]["total"] <= 4


def test_orientation_grid_measures_the_reproduce_starting_points() -> None:
    """ffgym.benchmarks.experiments.orientation's run at the shipped orientation is the reproduce's
    starting-point measurement (the committed xgboost-ilc.json), so its grid in
    docs/xgboost_ilc.md is comparable with the band table; another orientation changes it."""
    from pathlib import Path

    from ffgym.benchmarks.experiments.orientation import shipped, starting_points

    d = json.loads((Path(__file__).parents[1] / "docs/results/xgboost-ilc.json").read_text())
    rows = {b["case"]: b["ratio"] for b in d["bands"]}
    ours = starting_points("linear", *shipped("linear"))
    want = [rows[f"first, linear, nominal-ff RMSE J{j} / paper"] for j in range(1, 7)]
    assert np.allclose(ours, want, atol=1e-4)
    other = starting_points("linear", 0.0, 0.0)
    assert abs(other[3] - ours[3]) > 0.1  # J4 moves with the tilt


def _results(name: str) -> dict:
    from pathlib import Path

    return json.loads((Path(__file__).parents[1] / f"docs/results/{name}.json").read_text())


def test_the_shipped_circle_is_the_placement_rules_pick() -> None:
    """The circle's speed and place are the committed placement sweep's pick (the fastest
    lateral acceleration of the grid with all six starting points in the window 0.5-2, at its
    best centre), and a fresh run of that point measures what the file says."""
    from ffgym.benchmarks.experiments.placement import circle_points
    from ffgym.tasks import get_task
    from ffgym.tasks.catalogue import FIRST_CIRCLE_CENTER, FIRST_CIRCLE_LATERAL

    d = _results("xgboost-ilc-placement")
    full = {
        p["lateral_accel"]
        for p in d["points"]
        if p["ratio"] is not None and all(0.5 <= r <= 2.0 for r in p["ratio"])
    }
    assert max(full) == FIRST_CIRCLE_LATERAL  # no faster circle of the grid has all six in
    pick = d["pick"]
    assert (pick["lateral_accel"], pick["x"], pick["z"]) == (
        FIRST_CIRCLE_LATERAL,
        FIRST_CIRCLE_CENTER[0],
        FIRST_CIRCLE_CENTER[2],
    )
    circle = get_task("circle")
    assert circle.lateral_accel == FIRST_CIRCLE_LATERAL
    start = circle.path.sample(np.array([0.0]))[0][0]
    assert np.allclose(start, np.add(FIRST_CIRCLE_CENTER, (0.1, 0.0, 0.0)))
    fresh = circle_points(pick["lateral_accel"], pick["x"], pick["z"])
    assert fresh is not None and np.allclose(fresh, pick["ratio"], atol=1e-9)
    # and the reproduce measured the same circle
    rows = {b["case"]: b["ratio"] for b in _results("xgboost-ilc")["bands"]}
    want = [rows[f"first, circle, nominal-ff RMSE J{j} / paper"] for j in range(1, 7)]
    assert np.allclose(fresh, want, atol=1e-4)


def test_the_line_orientation_and_the_profile_are_their_rules_picks() -> None:
    """The line's tool orientation is the orientation sweep's pick on the earlier paths and
    again on the calibrated profile (the rules agree), and the profile is the one of the
    committed sweep whose line maximum before optimisation is nearest Table 4's."""
    from ffgym.papers import FIRST_T4
    from ffgym.tasks.catalogue import FIRST_ACCEL, FIRST_JERK, FIRST_LINE_TOOL

    for name in ("xgboost-ilc-orientations", "xgboost-ilc-orientations-calibrated"):
        best = _results(name)["paths"]["linear"]["best"]
        assert (best["tilt"], best["pitch"]) == FIRST_LINE_TOOL, name
    runs = [
        _results(n)
        for n in (
            "xgboost-ilc",
            *(f"xgboost-ilc-calibrated-profile-{a}" for a in ("12.5", "14", "15", "17.5")),
        )
    ]
    target = FIRST_T4["linear"]["max"][0]
    nearest = min(runs, key=lambda d: abs(d["cart_max_model_encoder_mm"]["linear"] - target))
    assert (nearest["profile"]["linear"]["accel"], nearest["profile"]["linear"]["jerk"]) == (
        FIRST_ACCEL,
        FIRST_JERK,
    )
    assert "tool" not in runs[0]  # the committed reproduce ran the tasks as shipped
