"""Issue 36, items 1 and 2: the model-based ILC tuners keep their signals within the published
drive limits by construction, and their lifted models are stable and factorable on any robot
(docs/tuners.md, "Limits and stability")."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import ffgym.baselines.ilc.tuner as ilc_tuner
from ffgym.baselines.ilc.flex import TwoMassLoop, flex_start, stable_inner
from ffgym.baselines.ilc.flex_ilc import FlexILC
from ffgym.baselines.ilc.lifted import LoopModel, ModelConditionError
from ffgym.baselines.ilc.tuner import ModelFallbackWarning, NormOptimalILC
from ffgym.benchmarks import harness
from ffgym.benchmarks.harness.suites import JobSpec
from ffgym.cell import RobotCell
from ffgym.config import RobotSpec, load_robot, shipped_robots
from ffgym.feedforward import LIMIT_MARGIN, Limits, check_signals, within_limits
from ffgym.tasks import custom_task, line
from ffgym.trials import TrialRunner

# the first paper's circle (ffr14, torque+velocity) 1.4x faster: the nominal torque of joint 2
# comes to 1.06x its peak, so every torque feedforward the ILC learns there asks for more
_S = 1.4
FAST_CIRCLE = {
    "path": {"kind": "circle", "center": [0.8, 0.0, 0.7], "radius": 0.1},
    "speed": 1.5 * _S,
    "accel": 16.0 * _S**2,
    "jerk": 160.0 * _S**3,
    "lateral_accel": 15.0 * _S**2,
    "robot": "ffr14",
}


def _fast_job(tuner: str, budget: int) -> dict[str, Any]:
    args = (("twin_iterations", 2),) if tuner in ("twin-ilc", "flex-ilc") else ()
    spec = JobSpec(
        "limits",
        "fast-circle",
        tuner,
        0,
        budget,
        "rmse",
        task_defs={"fast-circle": FAST_CIRCLE},
        tuner_args=args,
    )
    return harness.run_job(spec).to_json()


@pytest.mark.parametrize(
    ("tuner", "budget"), [("flex-ilc", 5), ("twin-ilc", 5), ("no-ilc", 5), ("p-ilc", 8)]
)
def test_the_ilc_tuners_learn_within_the_limits_where_the_free_update_exceeds_them(
    tuner: str, budget: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Without the projection the same job is refused at least once (the free update asks for
    more than the peak torque); with it no run is refused, and the tuned error is no worse
    than the best unrefused run of the free job."""
    with monkeypatch.context() as m:
        m.setattr(ilc_tuner, "within_limits", lambda i, r, lim, ff, margin=LIMIT_MARGIN: ff)
        free = _fast_job(tuner, budget)
    assert free["status"] == "ok", free.get("error")
    refused = [t for t in free["trials"] if t["fault"] and t["fault"].startswith("refused")]
    assert refused and "exceeds the peak torque" in refused[0]["fault"]
    best_free = min(t["rmse"] for t in free["trials"] if t["fault"] is None)
    held = _fast_job(tuner, budget)
    assert held["status"] == "ok", held.get("error")
    assert held["n_refused"] == 0 and all(t["fault"] is None for t in held["trials"])
    ev = held["evals"][0]
    assert ev["tuned"]["fault"] is None and ev["tuned"]["rmse"] <= best_free


def test_within_limits_projects_onto_the_margin_box_and_leaves_signals_within_as_they_are() -> None:
    cell = RobotCell.make("circle")
    r, nom = cell.reference, cell.nominal
    lim = Limits.published(nom, cell.controller)
    ff = flex_start(r, nom, cell.controller, "torque+velocity", nom.gears)
    assert within_limits("torque+velocity", r, lim, ff) is ff  # the paper task: untouched
    big = type(ff)(q_c=ff.q_c, v_ff=3.0 * ff.v_ff, tau_ff=3.0 * ff.tau_ff)
    assert check_signals("torque+velocity", r, lim, big) is not None
    held = within_limits("torque+velocity", r, lim, big)
    assert check_signals("torque+velocity", r, lim, held) is None
    peak = np.abs(held.tau_ff).max(0)
    assert np.all(peak <= LIMIT_MARGIN * lim.peak_torque * (1 + 1e-12))
    over = np.abs(big.tau_ff).max(0) > LIMIT_MARGIN * lim.peak_torque
    assert over.any() and np.allclose(peak[over], LIMIT_MARGIN * lim.peak_torque[over])
    assert np.all(np.abs(held.v_ff) <= LIMIT_MARGIN * lim.joint_speed * (1 + 1e-12))
    # position: a lead whose derived speed is too fast is scaled back, within the range too
    lead = type(ff)(q_c=r.q + 1.0 * r.qd, v_ff=r.qd, tau_ff=0 * r.q)
    pos = within_limits("position", r, lim, lead)
    assert check_signals("position", r, lim, pos) is None


# --------------------------------------------------------------------------- any robot

_ERD_ARMS = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "ur10": "ur_description/urdf/ur10_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
    "z1": "z1_description/urdf/z1.urdf",
    "xarm7": "xarm_description/urdf/xarm7.urdf",
}


def _erd_urdf(name: str) -> str:
    erd = pytest.importorskip("cmeel")  # example-robot-data ships through cmeel
    root = Path(erd.__file__).parents[1] / "cmeel.prefix/share/example-robot-data/robots"
    f = root / _ERD_ARMS[name]
    if not f.exists():
        pytest.skip(f"example-robot-data has no {_ERD_ARMS[name]}")
    return str(f)


def _short_line(robot: RobotSpec) -> RobotCell:
    """A 5 cm line from the robot's home pose, tool orientation held."""
    from ffgym.nominal import NominalModel

    nominal = NominalModel.for_scenario(robot, "default")
    p0, rot = nominal.fk(np.asarray(robot.home))
    task = custom_task(
        line(tuple(p0), tuple(p0 + [0.0, 0.05, 0.0])),
        speed=0.3,
        rotation=tuple(map(tuple, rot)),
    )
    return RobotCell.make(task, robot=robot)


@pytest.mark.parametrize("name", shipped_robots() + list(_ERD_ARMS))
def test_the_lifted_models_are_finite_and_factorable_on_every_robot(name: str) -> None:
    """The rigid and the two-mass lifted model of a short path, on every shipped robot and the
    example-robot-data arms: finite, and the norm-optimal step factors (no fallback). The
    inner steps come from the spring and the damper: UR10's wrist needs the damper's."""
    robot = load_robot(name if name in shipped_robots() else _erd_urdf(name))
    cell = _short_line(robot)
    ref, nom, ctl = cell.reference, cell.nominal, cell.controller
    assert nom.gears is not None
    two = TwoMassLoop.build_elastic(ref, nom, ctl, nom.gears)
    dti = ctl.servo_dt / ctl.substeps / two.inner
    mu = 1.0 / two.j_motor + 1.0 / two.inertia.min(axis=0)
    assert np.all(two.d * mu * dti <= 0.5 + 1e-12)  # the damper term, explicit Euler < 2
    assert np.all(np.sqrt(two.k * mu) * dti <= 0.5 + 1e-12)  # the spring term
    for loop in (LoopModel.build(ref, nom, ctl), two):
        ilc = NormOptimalILC()
        ilc.controller = ctl
        with_model = ilc.use_model(lambda: loop, "tau_ff", ref.n_samples)
        assert with_model and not ilc.notes
        assert ilc.P is not None and np.all(np.isfinite(ilc.P))
        du = ilc.delta(
            np.zeros((ilc.P.shape[2] + 1, ref.n_joints)), np.ones((len(ilc.out_idx), ref.n_joints))
        )
        assert np.all(np.isfinite(du))


def test_stable_inner_refuses_a_model_without_mass() -> None:
    one = np.ones(2)
    with pytest.raises(ModelConditionError, match="not positive"):
        stable_inner(one, one, one, np.array([[1.0, 0.0]]), 1e-4)
    assert stable_inner(one, 0 * one, one, np.ones((1, 2)), 1e-4) == 1


def test_flex_ilc_falls_back_with_a_recorded_reason_where_its_model_is_ill_conditioned(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A two-mass model that overflows (the UR10's before the damper's bound): flex-ilc learns
    with the rigid model instead and says why; where that fails too it keeps its start."""
    from ffgym.benchmarks.harness.jobs import job_seeds, make_cell

    spec = JobSpec(
        "limits", "fast-circle", "flex-ilc", 0, 2, "rmse", task_defs={"fast-circle": FAST_CIRCLE}
    )
    seeds = job_seeds(spec)
    cell = make_cell(spec, plant_seed=seeds.plant)

    def runner() -> TrialRunner:
        return TrialRunner(
            cell_for=lambda t: cell, task=spec.task, budget=2, objective="rmse", seeds=seeds
        )

    def nan_pair(self: TwoMassLoop, channel: str, out_idx: Any = None) -> Any:
        P = np.full((self.inertia.shape[1], len(out_idx), len(self.knots)), np.nan)
        return P, P

    monkeypatch.setattr(TwoMassLoop, "lifted_pair", nan_pair)
    tuner = FlexILC(twin_iterations=1)
    with pytest.warns(ModelFallbackWarning, match="not finite"):
        runner().drive(tuner)
    assert type(tuner.loop) is LoopModel and tuner.P is not None
    assert any("not finite" in n for n in tuner.notes) and any("rigid" in n for n in tuner.notes)
    assert tuner.ask().info["notes"] == tuner.notes
    # no model at all: no learning step, the start feedforward
    monkeypatch.setattr(LoopModel, "lifted", lambda self, c, o=None: nan_pair(self, c, o)[0])
    tuner = FlexILC(twin_iterations=1)
    with pytest.warns(ModelFallbackWarning):
        r = runner()
        tuner.setup(r.context())
    assert tuner.P is None  # the start (held within the limits), and no step from it
    assert np.array_equal(tuner.u, tuner.ks.project(0 * tuner.u))
    e = np.ones((len(tuner.out_idx), cell.reference.n_joints))
    assert np.array_equal(tuner.update(tuner.u, e, 1.0), tuner.u)


def test_flex_ilc_runs_on_the_ur10() -> None:
    """The issue's crash (``cho_factor``: infs or NaNs): a tiny flex-ilc job on UR10 from
    example-robot-data ends ok, unrefused, better than the standard controller."""
    urdf = _erd_urdf("ur10")
    robot = load_robot(urdf)
    p0 = _short_line(robot).reference.tcp[0]  # the home pose's tool point
    task = {
        "path": {"kind": "line", "from": [*map(float, p0)], "to": [*map(float, p0 + [0, 0.05, 0])]},
        "speed": 0.3,
    }
    spec = JobSpec(
        "limits",
        "ur10-line",
        "flex-ilc",
        0,
        1,
        "rmse",
        robot=urdf,
        task_defs={"ur10-line": task},
        tuner_args=(("twin_iterations", 1),),
    )
    r = harness.run_job(spec).to_json()
    assert r["status"] == "ok", r.get("traceback")
    assert r["n_refused"] == 0
    ev = r["evals"][0]
    assert ev["tuned"]["fault"] is None and ev["tuned"]["rmse"] < ev["standard"]["rmse"]
