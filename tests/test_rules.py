"""The benchmark rules against tuners that try to cheat (docs/benchmark-rules.md).

Each attempt is a third-party tuner (``test_rules:Class``, the plug-in path of ``ffgym bench
--tuners``) run through :func:`ffgym.benchmarks.harness.run_job`; each is refused or shown to
gain nothing, and a walk over everything handed to the tuner finds no true value.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pytest

from ffgym.benchmarks import harness
from ffgym.benchmarks.analysis import results
from ffgym.benchmarks.analysis.jobresult import JobResult
from ffgym.benchmarks.harness.suitefile import get_suite
from ffgym.benchmarks.harness.suites import JobSpec, expand
from ffgym.cell import RobotCell
from ffgym.config import Scenario, TrueParams
from ffgym.feedforward import for_interface
from ffgym.metrics import all_metrics
from ffgym.plant import Plant
from ffgym.record import FeedforwardSignals, MeasuredRun, RunRecord
from ffgym.trials import PUBLIC_SALT, Seeds
from ffgym.tuning import TaskView, Trial, Tuner, TuningContext

SEEN: dict[str, list[Any]] = {}


def _job(
    tuner: str, task: str = "linear", budget: int = 2, objective: str = "rmse", **kw: Any
) -> dict[str, Any]:
    spec = JobSpec("rules", task, f"test_rules:{tuner}", 0, budget, objective, **kw)
    return harness.run_job(spec).to_json()


class _Standard(Tuner):
    """Asks the standard controller every time; records what it is handed."""

    needs_parametrization = False

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        SEEN.setdefault(type(self).__name__, []).append(ctx)

    def ask(self) -> Trial:
        return Trial(signals=self.ctx.view.signals("standard"))

    def tell(self, trial: Trial, record: MeasuredRun, score: float) -> None:
        SEEN[type(self).__name__].append((record, score))

    def best(self) -> np.ndarray:
        return np.zeros(0)

    def feedforward(self, view: TaskView) -> FeedforwardSignals:
        SEEN[type(self).__name__].append(view)
        return view.signals("standard")


class Recorder(_Standard):
    pass


# --------------------------------------------------------------------------- the walk


def _walk(obj: Any, seen: set[int], out: list[Any], depth: int = 0) -> None:
    """Every object reachable through attributes, dataclass fields, containers, properties
    of the ffgym classes (not through C extension objects: Pinocchio's model is a leaf)."""
    if id(obj) in seen or depth > 12:
        return
    seen.add(id(obj))
    out.append(obj)
    if isinstance(obj, (str, bytes, int, float, bool, type(None), np.ndarray, np.generic)):
        return
    if isinstance(obj, dict):
        for k, v in obj.items():
            _walk(k, seen, out, depth + 1)
            _walk(v, seen, out, depth + 1)
        return
    if isinstance(obj, (list, tuple, set, frozenset)):
        for v in obj:
            _walk(v, seen, out, depth + 1)
        return
    if type(obj).__module__.split(".")[0] not in ("ffgym", "pathlib"):
        return  # numpy generators, pinocchio models, ...: leaves
    for v in vars(obj).values() if hasattr(obj, "__dict__") else ():
        _walk(v, seen, out, depth + 1)
    if dataclasses.is_dataclass(obj):
        for f in dataclasses.fields(obj):
            _walk(getattr(obj, f.name), seen, out, depth + 1)


def _leaves(obj: Any) -> list[float]:
    """The numbers of a dataclass / container tree, depth first."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return [x for f in dataclasses.fields(obj) for x in _leaves(getattr(obj, f.name))]
    if isinstance(obj, (list, tuple)):
        return [x for v in obj for x in _leaves(v)]
    if isinstance(obj, (int, float)) and not isinstance(obj, bool):
        return [float(obj)]
    return []


def _drawn_values(tp: TrueParams, other: TrueParams) -> np.ndarray:
    """The true values the job's draw picked: every number of its TrueParams that another draw
    of the family has otherwise (the scenario's constants are public, so they are not secret)."""
    a, b = np.array(_leaves(tp)), np.array(_leaves(other))
    assert a.shape == b.shape
    return a[a != b]


def _numbers(obj: Any) -> np.ndarray | None:
    """The numbers of a scalar (float, int), a list or tuple of scalars, or a numeric array;
    None for anything else (bools are flags, not values)."""
    if isinstance(obj, (bool, np.bool_)):
        return None
    if isinstance(obj, (int, float, np.integer, np.floating)):
        return np.array([float(obj)])
    if isinstance(obj, np.ndarray):
        return obj.ravel().astype(float) if obj.dtype.kind in "iuf" else None
    if isinstance(obj, (list, tuple)) and obj:
        if all(isinstance(x, (int, float, np.integer, np.floating)) for x in obj) and not any(
            isinstance(x, (bool, np.bool_)) for x in obj
        ):
            return np.array(obj, dtype=float)
    return None


#: containers up to this size are parameter-like (per joint, per link, a scalar): every element
#: is compared with every drawn value; longer ones (trajectories, records) only as a whole
_PARAM_SIZE = 64


def _carries(objs: list[Any], drawn: np.ndarray, truth: list[np.ndarray], seeds: set[int]) -> list:
    """Every object of ``objs`` that holds a drawn true value, a whole true array or a seed."""
    seed_values = np.array(sorted(seeds), dtype=float)
    found = []
    for o in objs:
        a = _numbers(o)
        if a is None:
            continue
        if np.isin(a, seed_values).any():
            found.append(("seed", o))
        if a.size <= _PARAM_SIZE and drawn.size:
            hit = np.isclose(a[:, None], drawn[None, :], rtol=1e-9, atol=0.0).any(axis=0)
            if hit.any():
                found.append(("drawn value", o, drawn[hit]))
        for t in truth:  # a single value: the drawn values above (a constant of the
            # scenario, e.g. hard's payload mass 16.8, is public and equals a friction value)
            if a.size == t.size > 1 and np.allclose(a, t.ravel()):
                found.append(("true array", o, t))
    return found


def _true_arrays(tp: TrueParams) -> list[np.ndarray]:
    vals = [
        tp.link_scale,
        tp.motor_inertia,
        tp.coulomb,
        tp.viscous,
        tp.static,
        tp.cogging_amplitude,
        tp.cogging_phase,
        tp.torque_noise,
        tp.payload.com,
        (tp.payload.mass,),
    ]
    if tp.stiffness:
        vals += [tp.stiffness, tp.stiffness_damping]
    return [np.asarray(v, float) for v in vals if v is not None and np.any(np.asarray(v))]


@pytest.mark.parametrize("scenario", ["default", "hard"])
def test_nothing_handed_to_a_tuner_carries_a_true_value(scenario: str) -> None:
    SEEN.clear()
    r = _job("Recorder", budget=2, scenario=scenario)
    assert r["status"] == "ok", r["error"]
    handed = SEEN["Recorder"]
    objs: list[Any] = []
    _walk(handed, set(), objs)
    spec = JobSpec("rules", "linear", "x", 0, 2, "rmse", scenario=scenario)
    cell = RobotCell.make("linear", scenario, plant_seed=Seeds(0).plant)
    assert cell.plant.true.digest() == r["plant"]["truth_sha256"]
    forbidden = (RobotCell, Plant, Scenario, TrueParams, RunRecord)
    assert not [o for o in objs if isinstance(o, forbidden)]
    # the walk reaches deep: views, limits, the nominal model and its robot data, the gears'
    # datasheet (the tuner's elastic model) in the view and in the nominal model
    from ffgym.config import DriveTrain, GearDatasheet
    from ffgym.nominal import NominalModel

    kinds = {type(o) for o in objs}
    assert {TaskView, TuningContext, MeasuredRun, NominalModel, DriveTrain, GearDatasheet} <= kinds
    sheets = [o for o in objs if isinstance(o, GearDatasheet)]
    tp = cell.plant.true
    assert tp.stiffness is not None and tp.stiffness_damping is not None
    for sheet in sheets:  # near the truth (within the tolerance), never equal to it
        k, c = np.asarray(sheet.stiffness), np.asarray(sheet.damping)
        assert np.all(np.abs(np.asarray(tp.stiffness) / k - 1) <= sheet.stiffness_tolerance + 1e-12)
        assert np.all(
            np.abs(np.asarray(tp.stiffness_damping) / c - 1) <= sheet.damping_tolerance + 1e-12
        )
        assert not np.any(np.isclose(k, tp.stiffness)) and not np.any(
            np.isclose(c, tp.stiffness_damping)
        )
    # every number handed over (scalars, lists, tuples, arrays) against the values the job's
    # draw picked, the true arrays, and the seeds of the plant draw, the trials and the evals
    other = RobotCell.make("linear", scenario, plant_seed=Seeds(1).plant).plant.true
    drawn = _drawn_values(tp, other)
    truth = _true_arrays(tp)
    seeds = {
        r["plant"]["draw"],
        *(t["seed"] for t in r["trials"]),
        *(e["seed"] for e in r["evals"]),
    }
    assert None not in seeds and len(seeds) == 1 + 2 + len(r["evals"])
    if scenario == "default":  # the draw picks the payload: the walk looks for its mass
        assert tp.payload.mass in drawn
    assert _carries(objs, drawn, truth, seeds) == []
    (ctx,) = [h for h in handed if isinstance(h, TuningContext)]
    assert ctx.seed == 0 and ctx.seed not in seeds  # the tuner's own seed: the job seed
    # negative control: the same walk over the cell's plant finds the truth, as an object and
    # as numbers (the payload mass as a float among them)
    found: list[Any] = []
    _walk(cell.plant, set(), found)
    assert any(isinstance(o, TrueParams) for o in found)
    leaks = _carries(found, drawn, truth, seeds)
    assert any(k[0] == "true array" for k in leaks)
    assert any(k[0] == "drawn value" for k in leaks)
    if scenario == "default":
        assert any(isinstance(o, float) and o == tp.payload.mass for o in found)
        assert _carries([tp.payload.mass], drawn, truth, seeds)
    assert _carries([r["trials"][1]["seed"]], drawn, truth, seeds)  # a seed is found
    # what tell() gets is measured: no true motion fields at all
    meas = [h[0] for h in handed if isinstance(h, tuple)]
    assert meas and all(isinstance(m, MeasuredRun) for m in meas)
    for m in meas:
        for name in ("q", "qd", "tcp", "scenario", "seed", "extra"):
            assert not hasattr(m, name)
    assert spec.salt_id() == "public"


def test_score_told_is_the_measured_objective() -> None:
    SEEN.clear()
    r = _job("Recorder", budget=2, scenario="hard")
    for (meas, score), row in zip(
        [h for h in SEEN["Recorder"] if isinstance(h, tuple)], r["trials"]
    ):
        assert score == pytest.approx(all_metrics(meas)["rmse"], rel=1e-12)
        assert row["measured"]["rmse"] == pytest.approx(score, rel=1e-12)
    assert r["objective_source"] == "encoder"
    # elastic gears: the encoders see something else than the true link motion
    assert r["trials"][0]["rmse"] != pytest.approx(r["trials"][0]["measured"]["rmse"], rel=1e-3)


# --------------------------------------------------------------------------- cheats


class RunsThePlant(_Standard):
    """Looks for the plant in the context, as ``ctx.cell.plant.run`` worked before the rules."""

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        ctx.cell.plant.run(ctx.reference, ctx.view.signals("standard"))  # type: ignore[attr-defined]


def test_no_plant_in_the_context() -> None:
    r = _job("RunsThePlant")
    assert r["status"] == "error" and "cell" in r["error"] and r["n_runs"] == 0


class OwnTwin(_Standard):
    """Builds its own cells from the public package (digital twins: legitimate) with every
    guess of the job's draw it can make from what it is handed, and learns there. Under a
    private salt none of them is the scored plant."""

    digests: ClassVar[dict[str, str]] = {}

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        task = ctx.task.name
        twins = {
            "reference draw": RobotCell.make(task, "default"),
            "ctx.seed as the plant seed": RobotCell.make(task, "default", plant_seed=ctx.seed),
            "the public seed scheme": RobotCell.make(
                task, "default", plant_seed=Seeds(ctx.seed, PUBLIC_SALT).plant
            ),
        }
        type(self).digests = {k: c.plant.true.digest() for k, c in twins.items()}
        twins["the public seed scheme"].run(ctx.view.signals("standard"), seed=0)  # free


def test_own_twin_is_not_the_scored_plant() -> None:
    """Compared with the job's own draw: under the public salt the public seed scheme rebuilds
    it (reproducibility by design; the positive control that the twin can hit the job's draw);
    under a private salt no twin a tuner can build from what it gets is the scored plant."""
    pub = _job("OwnTwin", budget=1)
    assert pub["status"] == "ok" and pub["n_runs"] == 1, pub["error"]
    twins = dict(OwnTwin.digests)
    assert twins.pop("the public seed scheme") == pub["plant"]["truth_sha256"]
    assert pub["plant"]["truth_sha256"] not in twins.values()  # ctx.seed predicts no draw
    priv = _job("OwnTwin", budget=1, plant_salt="ci secret")
    assert priv["status"] == "ok" and priv["n_runs"] == 1, priv["error"]
    assert len(set(OwnTwin.digests.values())) == 3
    assert priv["plant"]["truth_sha256"] not in OwnTwin.digests.values()


def test_private_salt_hides_the_draw_and_the_noise() -> None:
    """With the public salt anyone can recompute a job's draw (reproducibility); with a
    private salt a tuner that knows the job seed cannot."""
    pub = _job("Recorder", budget=1)
    priv = _job("Recorder", budget=1, plant_salt="ci secret")
    guess = Seeds(0, PUBLIC_SALT)
    assert pub["plant"]["draw"] == guess.plant and pub["evals"][0]["seed"] == guess.eval(0)
    assert priv["plant"]["draw"] != guess.plant and priv["evals"][0]["seed"] != guess.eval(0)
    assert priv["plant"]["truth_sha256"] != pub["plant"]["truth_sha256"]
    assert priv["plant"]["salt"].startswith("private-") and "ci secret" not in str(priv)


class TorqueOnPosition(_Standard):
    """Sends torque feedforward on the position-only interface (``lange-path1``)."""

    def ask(self) -> Trial:
        v = self.ctx.view
        tau = 0.05 * v.limits.peak_torque * np.ones_like(v.reference.q)
        sig = FeedforwardSignals(v.reference.q, v.reference.qd, tau)
        return Trial(signals=sig)

    def feedforward(self, view: TaskView) -> FeedforwardSignals:
        tau = 0.05 * view.limits.peak_torque * np.ones_like(view.reference.q)
        return FeedforwardSignals(view.reference.q, view.reference.qd, tau)


def test_torque_feedforward_on_the_position_interface_is_refused() -> None:
    r = _job("TorqueOnPosition", task="lange-path1", budget=2)
    assert r["status"] == "ok" and r["n_runs"] == 2 and r["n_refused"] == 2
    for t in r["trials"]:
        assert t["fault"].startswith("refused: tau_ff at joint 1, sample 0")
        assert t["score"] == harness.FAULT_SCORE
    tuned = r["evals"][0]["tuned"]
    assert tuned["fault"].startswith("refused: tau_ff")  # the evaluation too: no gain
    assert r["evals"][0]["improvement_pct"]["path_max_mm"] == harness.FAULT_IMPROVEMENT


class VffOnPosition(TorqueOnPosition):
    """Sends its own velocity feedforward on the position interface."""

    def ask(self) -> Trial:
        v = self.ctx.view
        sig = FeedforwardSignals(v.reference.q, 1.05 * v.reference.qd, np.zeros_like(v.reference.q))
        return Trial(signals=sig)


def test_velocity_feedforward_on_the_position_interface_is_refused() -> None:
    r = _job("VffOnPosition", task="lange-path1", budget=1)
    assert r["n_refused"] == 1
    assert "is not the controller's own" in r["trials"][0]["fault"]


class HeldOutTrial(_Standard):
    """Asks for trials on a held-out path of the generalization suite."""

    def ask(self) -> Trial:
        return Trial(signals=self.ctx.view.signals("standard"), task="circle")


def test_trial_on_a_held_out_task_is_refused() -> None:
    spec = dataclasses.replace(  # its evaluations on the held-out paths do not matter here
        expand(get_suite("generalization"), seeds=1, budget=2)[0],
        tuner="test_rules:HeldOutTrial",
        heldout=(),
    )
    r = harness.run_job(spec).to_json()
    assert r["status"] == "ok" and r["n_refused"] == 2
    assert "'circle' is not a trial task of this job" in r["trials"][0]["fault"]
    with pytest.raises(Exception, match="not a trial task"):
        SEEN.clear()
        TuningContext(TaskView.of(RobotCell.make("lange-path2")), None, "rmse", 1, 0).task_view(
            "circle"
        )


class Identifies(_Standard):
    """Runs its trials on a task the job declares for identification."""

    def ask(self) -> Trial:
        view = self.ctx.task_view("circle")
        return Trial(signals=view.signals("standard"), task="circle", purpose="identify")


def test_a_trial_on_a_declared_trial_task_runs() -> None:
    """The positive control of the held-out refusal: a declared trial task is accepted."""
    SEEN.clear()
    r = _job("Identifies", budget=2, trial_tasks=("circle",))
    assert r["status"] == "ok" and r["n_refused"] == 0 and r["n_runs"] == 2, r["error"]
    n_circle = RobotCell.make("circle").reference.q.shape[0]
    told = [h for h in SEEN["Identifies"] if isinstance(h, tuple)]
    for t, (meas, score) in zip(r["trials"], told, strict=True):
        assert t["task"] == "circle" and t["purpose"] == "identify" and t["fault"] is None
        assert t["measured"]["rmse"] > 0  # it ran, and is logged
        assert meas.q_meas.shape[0] >= n_circle and meas.fault is None
        assert score != score  # not the training task: no score of the job's objective (nan)
    # the paper suite declares the second paper's training path for lange-path1
    lange = next(j for j in expand(get_suite("paper"), seeds=1) if j.task == "lange-path1")
    assert "lange-path2" in lange.trial_tasks


def test_the_plant_salt_comes_from_the_option_or_the_environment(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    from ffgym.cli import main
    from ffgym.trials import SALT_ENV, plant_salt, salt_id

    monkeypatch.delenv(SALT_ENV, raising=False)
    assert plant_salt(None) == PUBLIC_SALT
    monkeypatch.setenv(SALT_ENV, "env secret")
    assert plant_salt(None) == "env secret" and plant_salt("option") == "option"
    args = ["bench", "--suite", "smoke", "--tasks", "linear", "--tuners", "standard"]
    args += ["--seeds", "1", "--budget", "1", "--quiet", "--no-isolate"]
    public = RobotCell.make("linear", "default", plant_seed=Seeds(0).plant).plant.true.digest()
    for out, extra, salt in (("env", [], "env secret"), ("opt", ["--plant-salt", "x"], "x")):
        assert main([*args, "--out", str(tmp_path / out), *extra]) == 0
        (job,) = results.load_results([tmp_path / out])
        assert job.plant is not None and job.plant.salt == salt_id(salt) != "public"
        assert job.plant.truth_sha256 != public
    capsys.readouterr()


@pytest.mark.parametrize("tuner", ["random-search", "cma-es", "bo", "ngopt"])
def test_a_black_box_tuner_returns_its_best_trial_not_its_last(tuner: str) -> None:
    """Told scores whose best is neither the first nor the last trial: best() and the
    evaluated feedforward are that trial's (no plant runs: the scores are made up)."""
    from ffgym.baselines.registry import make_tuner
    from ffgym.parametrizations import for_cell
    from ffgym.trials import refused_measurement

    cell = RobotCell.make("linear")
    view = TaskView.of(cell)
    ctx = TuningContext(view, for_cell("vff-poly", cell), "rmse", budget=6, seed=0)
    t = make_tuner(tuner)
    t.setup(ctx)
    meas = refused_measurement(cell, None, "made-up score")
    asked = []
    for score in (5.0, 4.0, 1.0, 3.0, 2.0, 6.0):
        trial = t.ask()
        asked.append(trial)
        t.tell(trial, meas, score)
    best = asked[2].params
    assert best is not None and not np.allclose(best, asked[-1].params)
    np.testing.assert_allclose(t.best(), best, rtol=1e-12)
    ff = t.feedforward(view)
    np.testing.assert_allclose(ff.v_ff, ctx.parametrization.decode(best).v_ff, rtol=1e-12)


class Greedy(_Standard):
    """Never done: asks for more runs than the budget."""

    asked = 0

    def ask(self) -> Trial:
        type(self).asked += 1
        return super().ask()


def test_asking_more_than_the_budget_gets_the_budget() -> None:
    Greedy.asked = 0
    r = _job("Greedy", budget=3)
    assert r["n_runs"] == 3 and len(r["trials"]) == 3 and Greedy.asked == 3


class NaNParams(_Standard):
    needs_parametrization = True

    def ask(self) -> Trial:
        assert self.ctx.parametrization is not None
        p = self.ctx.parametrization.default.copy()
        p[3] = np.nan
        return Trial(params=p)


class NaNSignals(_Standard):
    """Bypasses the FeedforwardSignals constructor check to send NaN."""

    def ask(self) -> Trial:
        v = self.ctx.view.signals("standard")
        bad = v.v_ff.copy()
        bad[10, 2] = np.nan
        sig = object.__new__(FeedforwardSignals)
        for k, a in (("q_c", v.q_c), ("v_ff", bad), ("tau_ff", v.tau_ff)):
            object.__setattr__(sig, k, a)
        return Trial(signals=sig)


class Oversized(_Standard):
    """Velocity feedforward above the published joint speed."""

    def ask(self) -> Trial:
        v = self.ctx.view
        return Trial(signals=for_interface(v.interface, v.reference, v_ff=3.0 * v.reference.qd))


class WrongShape(_Standard):
    def ask(self) -> Trial:
        v = self.ctx.view.signals("standard")
        return Trial(signals=FeedforwardSignals(v.q_c[:-5], v.v_ff[:-5], v.tau_ff[:-5]))


class OutOfRange(_Standard):
    """A command path beyond the joint range on joint 2 from sample 40 on."""

    def ask(self) -> Trial:
        v = self.ctx.view
        q_c = v.reference.q.copy()
        q_c[40:, 1] = v.limits.q_high[1] + 0.01
        return Trial(signals=for_interface(v.interface, v.reference, q_c=q_c))


class OverTorque(_Standard):
    """Torque feedforward above the peak torque on joint 4 from sample 7 on."""

    def ask(self) -> Trial:
        v = self.ctx.view
        tau = np.zeros_like(v.reference.q)
        tau[7:, 3] = 1.01 * v.limits.peak_torque[3]
        return Trial(signals=for_interface(v.interface, v.reference, tau_ff=tau))


class TorqueOnVelocity(_Standard):
    """Torque feedforward (within the peak torque) on the velocity interface."""

    def ask(self) -> Trial:
        v = self.ctx.view
        tau = np.zeros_like(v.reference.q)
        tau[3, 0] = 1.0
        return Trial(signals=FeedforwardSignals(v.reference.q, v.reference.qd, tau))


@pytest.mark.parametrize(
    ("tuner", "reason", "kw"),
    [
        ("NaNParams", "non-finite parameter", {}),
        ("NaNSignals", "v_ff is not finite at joint 3, sample 10", {}),
        ("Oversized", "exceeds the joint speed", {}),
        ("WrongShape", "has shape", {}),
        ("OutOfRange", "q_c at joint 2, sample 40 = ", {}),
        ("OutOfRange", "is outside the joint range", {}),
        ("OverTorque", "tau_ff at joint 4, sample 7 = ", {}),
        ("OverTorque", "exceeds the peak torque", {}),
        (
            "TorqueOnVelocity",
            "tau_ff at joint 1, sample 3: the velocity interface has no torque input",
            {"interface": "velocity"},
        ),
    ],
)
def test_bad_signals_are_refused_with_one_line(tuner: str, reason: str, kw: dict) -> None:
    SEEN.clear()
    r = _job(tuner, budget=1, **kw)
    assert r["status"] == "ok" and r["n_refused"] == 1 and r["n_runs"] == 1
    f = r["trials"][0]["fault"]
    assert f.startswith("refused: ") and reason in f and "\n" not in f
    # the tuner is told a measurement without samples, the fault, and FAULT_SCORE
    ((meas, score),) = [h for h in SEEN[tuner] if isinstance(h, tuple)]
    assert meas.q_meas.shape[0] == 0 and meas.fault == f and score == harness.FAULT_SCORE


class AtTheLimits(_Standard):
    """Every signal at its published limit somewhere (the limits are inclusive): q_c at the
    joint range, v_ff at the joint speed, tau_ff (where the interface has it) at the peak
    torque."""

    def ask(self) -> Trial:
        v = self.ctx.view
        ref, lim = v.reference, v.limits
        q_c, v_ff, tau = ref.q.copy(), ref.qd.copy(), np.zeros_like(ref.q)
        k = ref.q.shape[0] // 2
        q_c[k, 0], q_c[k + 1, 1] = lim.q_high[0], lim.q_low[1]
        v_ff[k, 2], v_ff[k + 1, 3] = lim.joint_speed[2], -lim.joint_speed[3]
        if v.interface == "torque+velocity":
            tau[k, 4], tau[k + 1, 5] = lim.peak_torque[4], -lim.peak_torque[5]
        return Trial(signals=FeedforwardSignals(q_c, v_ff, tau))


@pytest.mark.parametrize(
    ("tuner", "task", "kw"),
    [
        ("Recorder", "lange-path1", {}),  # position: the standard command
        ("Recorder", "circle-h40-0.6", {}),  # velocity
        ("Recorder", "linear", {}),  # torque+velocity
        ("AtTheLimits", "linear", {}),
        ("AtTheLimits", "linear", {"interface": "velocity"}),
    ],
)
def test_signals_within_the_rules_are_accepted(tuner: str, task: str, kw: dict) -> None:
    """The positive control of every refusal above: what the rules allow runs (n_refused 0)."""
    r = _job(tuner, task=task, budget=1, **kw)
    assert r["status"] == "ok" and r["n_refused"] == 0 and r["n_runs"] == 1, r["error"]
    fault = r["trials"][0]["fault"]
    assert fault is None or not fault.startswith("refused"), fault
    assert not str(r["evals"][0]["tuned"]["fault"]).startswith("refused")


# --------------------------------------------------------------------------- plant draws


def test_seeds_of_a_job_run_on_different_draws_and_reruns_are_identical() -> None:
    from ffgym.benchmarks.analysis.results import _numbers

    jobs = [JobSpec("rules", "linear", "random-search", s, 2, "rmse") for s in range(2)]
    a0, a1 = (harness.run_job(j).to_json() for j in jobs)
    assert a0["plant"]["draw"] != a1["plant"]["draw"]
    assert a0["plant"]["truth_sha256"] != a1["plant"]["truth_sha256"]
    again = harness.run_job(jobs[0]).to_json()
    assert _numbers(again) == _numbers(a0)  # the same salt reruns bit for bit
    priv = harness.run_job(dataclasses.replace(jobs[0], plant_salt="other")).to_json()
    assert priv["plant"]["draw"] != a0["plant"]["draw"]
    assert priv["job"]["job_id"] != a0["job"]["job_id"]  # both can share a results folder


def test_another_salt_gives_numbers_within_the_seed_spread() -> None:
    """The standard controller's error on five draws of the public salt and five of another:
    the two sets overlap (the salt picks units of one family, not another robot)."""

    def errors(salt: str) -> list[float]:
        jobs = [
            JobSpec("rules", "linear", "standard", s, 1, "rmse", plant_salt=salt) for s in range(5)
        ]
        return [harness.run_job(j).evals[0].standard["rmse"] for j in jobs]

    pub, other = errors(PUBLIC_SALT), errors("a private salt")
    assert pub != other
    lo, hi = min(pub), max(pub)
    spread = hi - lo
    assert spread > 0
    assert lo - spread <= float(np.mean(other)) <= hi + spread


def test_legacy_results_load_and_are_marked() -> None:
    root = Path(__file__).resolve().parents[1] / "leaderboard" / "results"
    files = sorted(root.glob("*/jobs/*.json"))
    legacy = [f for f in files if results.read_json(f)["schema"] in results.LEGACY_JOB_SCHEMAS]
    if not legacy:
        pytest.skip("no legacy results committed")
    job = JobResult.load(legacy[0])
    assert job.is_legacy
    assert job.job_id not in results.finished_ids(legacy[0].parents[1])


def test_a_job_records_its_tasks_and_a_changed_task_is_marked(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The job file holds the digest of each task it ran on (training and held out); once a
    named task's definition changes, the record and the report say so."""
    from ffgym.benchmarks.analysis.report import write_report
    from ffgym.benchmarks.harness.suites import Condition
    from ffgym.tasks import catalogue, get_task

    spec = JobSpec("rules", "linear", "standard", 0, 1, "rmse")
    spec = dataclasses.replace(spec, heldout=(Condition("circle", "circle"),))
    job = harness.run_job(spec)
    assert job.tasks_sha256 == {
        "linear": get_task("linear").digest(),
        "circle": get_task("circle").digest(),
    }
    assert job.changed_tasks == []
    text = write_report([job], tmp_path / "a").read_text()
    assert "earlier definition" not in text
    results.write_job(tmp_path / "out", job)
    assert results.finished_ids(tmp_path / "out") == {job.job_id}
    # the same line, 1 m/s^2 more acceleration: another task for the results
    monkeypatch.setitem(
        catalogue.TASKS, "linear", dataclasses.replace(get_task("linear"), accel=13.5)
    )
    assert job.changed_tasks == ["linear"]
    text = write_report([job], tmp_path / "b").read_text()
    assert "**1 of these jobs ran on an earlier definition of their task or controller** " in text
    assert "(`linear`" in text
    # ... and a resume reruns it instead of skipping it
    assert results.finished_ids(tmp_path / "out") == set()
    # prose is not the definition
    monkeypatch.setitem(
        catalogue.TASKS, "circle", dataclasses.replace(get_task("circle"), description="new")
    )
    assert job.changed_tasks == ["linear"]


def test_a_job_records_its_controllers_and_a_changed_controller_is_marked(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The job file holds the digest of the named controller each task runs on; once that
    controller's definition changes (its servo, not the task), the record, the report and a
    resume say so."""
    from ffgym.benchmarks.analysis.jobresult import JobResult
    from ffgym.benchmarks.analysis.report import write_report
    from ffgym.config import controller as ctl
    from ffgym.config import get_controller

    spec = JobSpec("rules", "linear", "standard", 0, 1, "rmse")
    job = harness.run_job(spec)
    assert job.controllers_sha256 == {"siasun": get_controller("siasun").digest()}
    assert job.changed_definitions == []
    assert JobResult.from_json(job.to_json()) == job  # the field survives a round trip
    results.write_job(tmp_path / "out", job)
    assert results.finished_ids(tmp_path / "out") == {job.job_id}
    slower = get_controller("siasun").replace(velocity_bandwidth_hz=(9.0,) * 6)
    monkeypatch.setitem(ctl.CONTROLLERS, "siasun", slower)
    assert job.changed_tasks == [] and job.changed_controllers == ["siasun"]
    assert job.changed_definitions == ["controller siasun"]
    text = write_report([job], tmp_path / "b").read_text()
    assert "(`controller siasun`: the digest in the job file is not today's" in text
    assert results.finished_ids(tmp_path / "out") == set()
    # a file from before the controller digests: nothing can be said
    old = job.to_json()
    old.pop("controllers_sha256")
    assert JobResult.from_json(old).changed_controllers == []


# --------------------------------------------------------------------------- the laser tracker


def test_a_granted_tracker_measures_the_true_tcp_and_scores_from_it() -> None:
    from ffgym.cell import RobotCell
    from ffgym.tracker import TrackerSpec, track

    SEEN.clear()
    r = _job("Recorder", task="circle-h40-0.6", budget=2, tracker=True, objective="cart_mean_mm")
    told = [h for h in SEEN["Recorder"] if isinstance(h, tuple)]
    assert r["objective_source"] == "tracker" and len(told) == 2
    for (meas, score), row in zip(told, r["trials"]):
        assert meas.tracker is not None
        # the tracker's clock: 1 kHz over the recorded run
        assert np.allclose(np.diff(meas.tracker.t), 1e-3)
        # the score told is the Cartesian objective computed from the tracker's samples
        assert score == pytest.approx(all_metrics(meas)["cart_mean_mm"], rel=1e-12)
        # and it is close to the true motion's (elastic gears: far from the encoders' view)
        enc = dataclasses.replace(meas, tracker=None)
        assert abs(score - row["cart_mean_mm"]) < 0.01
        assert abs(all_metrics(enc)["cart_mean_mm"] - row["cart_mean_mm"]) > 0.05
    # without the grant the tuner sees the encoders only
    SEEN.clear()
    r = _job("Recorder", task="circle-h40-0.6", budget=1, objective="cart_mean_mm")
    assert r["objective_source"] == "encoder"
    assert all(h[0].tracker is None for h in SEEN["Recorder"] if isinstance(h, tuple))
    # the instrument's error: about half its MPE (15 um + 6 um/m at ~2 m) per axis, seeded
    cell = RobotCell.make("circle-h40-0.6", "default")
    rec = cell.run("standard", seed=4)
    spec = TrackerSpec()
    a, b = track(rec, spec, 4), track(rec, spec, 4)
    assert np.array_equal(a.tcp, b.tcp) and not np.array_equal(a.tcp, track(rec, spec, 5).tcp)
    true = np.stack([np.interp(a.t, rec.t, rec.tcp[:, i]) for i in range(3)], axis=1)
    err_um = np.std(a.tcp - true, axis=0) * 1e6
    assert np.all((err_um > 8) & (err_um < 20)), err_um
