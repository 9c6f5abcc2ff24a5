"""Issue 21: the gear datasheet a user has, and ``flex-ilc``, the tuner that learns on the link
error estimated from it (docs/tuners.md)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from ffgym.baselines.ilc.flex import TwoMassLoop, flex_start, flexible_inverse
from ffgym.baselines.ilc.flex_ilc import FlexILC
from ffgym.baselines.ilc.lifted import LoopModel
from ffgym.baselines.ilc.twin import digital_twin
from ffgym.benchmarks import harness
from ffgym.benchmarks.harness.suitefile import get_suite
from ffgym.benchmarks.harness.suites import JobSpec, expand
from ffgym.cell import RobotCell
from ffgym.config import (
    GearDatasheet,
    TrueParams,
    gear_datasheet,
    get_scenario,
    load_robot,
    nominal_params,
    true_params,
)
from ffgym.feedforward import check_signals
from ffgym.metrics import rmse
from ffgym.plant import Plant
from ffgym.seeds import Seeds
from ffgym.tuning import TaskView


@pytest.mark.parametrize("scenario", ["default", "hard"])
def test_nominal_stiffness_is_the_datasheet_value_not_the_true_draw(scenario: str) -> None:
    robot = load_robot("ffr14")
    sc = get_scenario(scenario)
    for seed in range(3):
        draw = Seeds(seed).plant
        sheet = nominal_params(robot, sc, draw).gears
        tp = true_params(robot, sc, draw)
        assert isinstance(sheet, GearDatasheet) and sheet == gear_datasheet(robot, sc, draw)
        assert tp.stiffness is not None and tp.stiffness_damping is not None
        k, c = np.asarray(sheet.stiffness), np.asarray(sheet.damping)
        # the unit's true value lies within the catalogue's tolerance of the datasheet value
        assert np.all(np.abs(np.asarray(tp.stiffness) / k - 1) <= sheet.stiffness_tolerance)
        assert np.all(np.abs(np.asarray(tp.stiffness_damping) / c - 1) <= sheet.damping_tolerance)
        assert not np.any(np.isclose(k, tp.stiffness))
        assert sheet.source
    # the datasheet is in the nominal model, its robot data and the view
    cell = RobotCell.make("linear", scenario, plant_seed=Seeds(0).plant)
    nom = cell.nominal
    assert nom.gears == nominal_params(robot, sc, Seeds(0).plant).gears
    assert np.array_equal(nom.stiffness, nom.gears.stiffness)  # type: ignore[union-attr]
    assert nom.robot.drives.stiffness == nom.gears.stiffness  # type: ignore[union-attr]
    assert TaskView.of(cell).gears is nom.gears
    # rigid plants have no datasheet gears
    assert nominal_params(robot, get_scenario("ideal")).gears is None
    assert RobotCell.make("linear", "default-v1").nominal.gears is None


def test_the_datasheet_changes_no_plant() -> None:
    """The true draws are what they were: the datasheet comes from its own random stream."""
    robot = load_robot("ffr14")
    sc = get_scenario("default")
    tp = true_params(robot, sc, Seeds(0).plant)
    assert tp.stiffness == tuple(np.asarray(robot.drives.stiffness, float))
    # the committed leaderboard's truth hash of paper / linear / seed 0
    cell = RobotCell.make("linear", "default", plant_seed=Seeds(0).plant)
    assert cell.plant.true.digest()[:16] == "0d3a9a6b86959977"


def test_elastic_twin_has_the_datasheet_gears() -> None:
    cell = RobotCell.make("linear", "default", plant_seed=Seeds(1).plant)
    nom = cell.nominal
    elastic = digital_twin(nom, cell.controller, 1, elastic=True)
    rigid = digital_twin(nom, cell.controller, 1, elastic=False)
    assert elastic.true.stiffness == nom.gears.stiffness  # type: ignore[union-attr]
    assert elastic.true.stiffness_damping == nom.gears.damping  # type: ignore[union-attr]
    assert elastic.true.stiffness != cell.plant.true.stiffness
    assert rigid.true.stiffness is None
    # no datasheet (a rigid robot's nominal model): the twin stays rigid
    ideal = RobotCell.make("linear", "ideal")
    assert digital_twin(ideal.nominal, ideal.controller, 1, elastic=True).true.stiffness is None


def test_flexible_inverse_leads_the_links_by_the_deflection() -> None:
    cell = RobotCell.make("linear", "default", plant_seed=Seeds(0).plant)
    ref, nom = cell.reference, cell.nominal
    inv = flexible_inverse(ref, nom, nom.gears, cell.controller.ipo_every)
    k = np.asarray(nom.gears.stiffness)  # type: ignore[union-attr]
    tau = nom.gear_torque(ref.q, ref.qd, ref.qdd)
    # motor = link + tau / K (up to the damper's share); the motor torque adds the rotors'
    defl = tau / k
    assert np.abs(inv.motor - ref.q - defl).max() < 0.05 * np.abs(defl).max()
    assert np.allclose(inv.motor - inv.comp, inv.reported)
    rigid = flexible_inverse(ref, nom, None)
    assert np.allclose(rigid.tau_motor, nom.inverse_dynamics(ref.q, ref.qd, ref.qdd))
    assert not rigid.offset.any()
    # the start signals are accepted by every interface
    for iface in ("torque+velocity", "velocity", "position"):
        c = RobotCell.make("linear", "default", interface=iface)  # type: ignore[arg-type]
        ff = flex_start(c.reference, c.nominal, c.controller, iface, c.nominal.gears)
        assert check_signals(iface, c.reference, TaskView.of(c).limits, ff) is None  # type: ignore[arg-type]


def test_two_mass_loop_is_the_rigid_loop_with_stiff_gears() -> None:
    cell = RobotCell.make("linear", "default", plant_seed=Seeds(0).plant)
    ref, nom, ctl = cell.reference, cell.nominal, cell.controller
    sheet = nom.gears
    assert sheet is not None
    stiff = GearDatasheet(tuple(1e3 * np.asarray(sheet.stiffness)), sheet.damping)
    rigid = LoopModel.build(ref, nom, ctl)
    two = TwoMassLoop.build_elastic(ref, nom, ctl, stiff)
    idx = rigid.output_grid()[::4]
    u = np.zeros((ref.n_samples, 1))
    u[200:400] = 1.0  # a torque pulse on every motor
    a = rigid.simulate(None, None, u, idx)
    b = two.simulate(None, None, u, idx)
    assert np.allclose(a, b, rtol=0.05, atol=0.02 * np.abs(a).max())
    # with the datasheet gears the link lags the motor under the load
    soft = TwoMassLoop.build_elastic(ref, nom, ctl, sheet)
    m, link = soft._run(None, None, u, idx)
    assert not np.allclose(m, link)


def _job(budget: int = 2, **kw: Any) -> tuple[dict[str, Any], JobSpec]:
    spec = next(
        s for s in expand(get_suite("paper"), tuners=["flex-ilc"], seeds=1, tasks=["linear"])
    )
    spec = JobSpec(
        spec.suite,
        spec.task,
        "flex-ilc",
        0,
        budget,
        spec.objective,
        robot=spec.robot,
        tuner_args=tuple(sorted({"twin_iterations": 1, **kw}.items())),
    )
    return harness.run_job(spec).to_json(), spec


def test_flex_ilc_runs_within_a_tiny_budget_and_holds_no_true_value() -> None:
    """A job of 2 runs beats the standard controller by far on the true motion; the rules walk
    over the tuner itself after it: no cell, plant, scenario, true parameters, plant records,
    and no array equal to a true parameter of the job's plant."""
    from test_rules import _true_arrays, _walk

    held: list[FlexILC] = []
    orig = FlexILC.setup

    def setup(self: FlexILC, ctx: Any) -> None:
        held.append(self)
        orig(self, ctx)

    FlexILC.setup = setup  # type: ignore[method-assign]
    try:
        r, spec = _job(budget=2)
    finally:
        FlexILC.setup = orig  # type: ignore[method-assign]
    assert r["status"] == "ok" and held, r.get("traceback")
    assert r["n_runs"] <= 2 and r["n_refused"] == 0
    ev = r["evals"][0]
    # what it learns is the link error: the true motion is far better than the standard's
    assert ev["tuned"]["rmse"] < 0.5 * ev["standard"]["rmse"]
    objs: list[Any] = []
    _walk(held[0], set(), objs)
    from ffgym.record import RunRecord

    # the twin's records are RunRecords of the user's own simulation; none is kept
    assert not [o for o in objs if isinstance(o, (RobotCell, Plant, TrueParams, RunRecord))]
    cell = RobotCell.make("linear", "default", plant_seed=Seeds(0).plant)
    assert cell.plant.true.digest() == r["plant"]["truth_sha256"]
    truth = _true_arrays(cell.plant.true)
    for o in objs:
        if isinstance(o, (tuple, np.ndarray)):
            a = np.asarray(o, dtype=object)
            if a.dtype == object and not all(isinstance(x, (int, float)) for x in a.ravel()):
                continue
            a = a.astype(float)
            for t in truth:
                assert not (a.shape == t.shape and np.allclose(a, t)), (o, t)


def test_flex_ilc_fuses_a_granted_tracker() -> None:
    """With the tracker granted the link estimate moves toward the measured TCP: the TCP of
    the fused estimate is nearer the tracker's samples than the encoder-and-torque one's."""
    spec = next(
        s
        for s in expand(get_suite("paper-tracker"), tuners=["flex-ilc"], seeds=1)
        if s.task == "linear"
    )
    assert spec.tracker
    from ffgym.benchmarks.harness.jobs import job_seeds, make_cell
    from ffgym.trials import TrialRunner

    seeds = job_seeds(spec)
    cell = make_cell(spec, plant_seed=seeds.plant)
    runner = TrialRunner(
        cell_for=lambda t: cell, task=spec.task, budget=1, objective=spec.objective, seeds=seeds
    )
    from ffgym.tracker import TrackerSpec

    runner.tracker = TrackerSpec()
    tuner = FlexILC(twin_iterations=1)
    ctx = runner.context()
    tuner.setup(ctx)
    meas, _ = runner.run(tuner.ask())
    assert meas.tracker is not None
    fused = tuner.link_estimate(meas)
    tuner.tracker_fusion = False
    plain = tuner.link_estimate(meas)
    t = meas.t
    tr = meas.tracker
    tcp = np.stack([np.interp(t, tr.t, tr.tcp[:, i]) for i in range(3)], axis=1)
    nom = cell.nominal
    d_fused = np.linalg.norm(nom.fk_positions(fused) - tcp, axis=1).mean()
    d_plain = np.linalg.norm(nom.fk_positions(plain) - tcp, axis=1).mean()
    assert d_fused < 0.8 * d_plain


@pytest.mark.parametrize("gain", [1.0, 0.5, 0.0])
def test_position_inverse_follows_the_drives_velocity_feedforward(gain: float) -> None:
    """The position-interface start solves kp c + g c' = ... for the drive's feedforward gain g:
    with full, half or no velocity feedforward it cuts the standard command's error >= 10x."""
    c = RobotCell.make("lange-path1", "ideal", position_vff_gain=gain)
    ff = flex_start(c.reference, c.nominal, c.controller, "position", c.nominal.gears)
    std = c.plant.run(c.reference, c.signals("standard"), seed=0)
    assert rmse(c.plant.run(c.reference, ff, seed=0)) < 0.1 * rmse(std)


def test_the_position_start_command_stays_within_the_joint_speed() -> None:
    """A lead on ``lange-path1``'s corner asks the position interface for more than the joint
    speed; ``within_joint_speed`` scales that joint's offset so the drive accepts it, and
    leaves a command within the limits as it is (bit for bit)."""
    from ffgym.baselines.ilc.flex import within_joint_speed
    from ffgym.feedforward import Limits, for_interface

    cell = RobotCell.make("lange-path1")
    r, nom = cell.reference, cell.nominal
    limits = Limits.of(nom)
    lead = r.q + 1.0 * r.qd  # a 1 s lead: its derived speed includes qdd (s)
    assert check_signals("position", r, limits, for_interface("position", r, q_c=lead))
    fixed = within_joint_speed(r, nom, lead)
    assert check_signals("position", r, limits, for_interface("position", r, q_c=fixed)) is None
    assert not np.array_equal(fixed, lead)
    small = r.q + 1e-4 * r.qd
    assert np.array_equal(within_joint_speed(r, nom, small), small)
