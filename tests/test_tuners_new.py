"""The tuners beyond the papers at tiny budgets: P-type and norm-optimal ILC, Bayesian
optimisation (Optuna), NGOpt (Nevergrad); and that none of them runs the scored plant outside
ask/tell."""

from __future__ import annotations

import dataclasses
import warnings
from collections import Counter
from collections.abc import Callable

import numpy as np
import pytest

from ffgym.baselines.ilc.lifted import CHANNEL_OF_INTERFACE, LoopModel, hat_basis
from ffgym.baselines.registry import TUNERS, tuner_class
from ffgym.benchmarks.harness.suitefile import get_suite
from ffgym.benchmarks.harness.suites import JobSpec, expand
from ffgym.benchmarks.harness.sweep import run_job
from ffgym.cell import RobotCell
from ffgym.plant import Plant
from ffgym.record import FeedforwardSignals

NEW = ("p-ilc", "no-ilc", "bo", "ngopt", "twin-ilc")
#: signals, or how to build them on a cell
Signals = FeedforwardSignals | Callable[[RobotCell], FeedforwardSignals]


def _spec(
    tuner: str, task: str, budget: int, seed: int = 0, scenario: str | None = None
) -> JobSpec:
    (spec,) = [
        s
        for s in expand(
            get_suite("paper"), tuners=[tuner], seeds=seed + 1, budget=budget, tasks=[task]
        )
        if s.seed == seed
    ]
    return spec if scenario is None else dataclasses.replace(spec, scenario=scenario)


def _job(tuner: str, task: str, budget: int, seed: int = 0, scenario: str | None = None) -> dict:
    out = run_job(_spec(tuner, task, budget, seed, scenario)).to_json()
    assert out["status"] == "ok", out["error"]
    return out


def _told(spec: JobSpec, out: dict, sig: Signals, trial: int) -> float:
    """The score a tuner is told for signals ``sig`` run on the job's plant draw with the noise
    of trial ``trial`` of the job ``out``: what the harness computes, recomputed here."""
    from ffgym.benchmarks.harness.jobs import make_cell
    from ffgym.metrics import objective
    from ffgym.trials import measured_run

    cell = make_cell(spec, plant_seed=out["plant"]["draw"])
    rec = cell.run(sig(cell) if callable(sig) else sig, seed=out["trials"][trial]["seed"])
    return float(objective(spec.objective)(measured_run(rec, cell)))


def _gain(out: dict) -> float:
    key = {"rmse": "rmse", "cart_mean_mm": "cart_mean_mm", "max_path_error": "path_max_mm"}[
        out["job"]["objective"]
    ]
    return float(out["evals"][0]["improvement_pct"][key])


def test_registered() -> None:
    for name in NEW:
        assert name in TUNERS
        assert tuner_class(name).name == name


@pytest.mark.parametrize("task", ["circle", "circle-v30-0.6", "lange-path2"])
def test_lifted_model_predicts_the_loop(task: str) -> None:
    """On the ideal plant (true == nominal, no friction) the lifted model predicts the measured
    response to a smooth correction within 20 % on every motor."""
    cell = RobotCell.make(task, "ideal")
    ref, nom = cell.reference, cell.nominal
    lm = LoopModel.build(ref, nom, cell.controller, delay_cycles=0)
    ch = CHANNEL_OF_INTERFACE[cell.interface]
    knots = lm.knots
    P = lm.lifted(ch, knots)
    t = np.linspace(0, 1, len(knots))[:, None]
    scale = {"q_c": 1e-3, "v_ff": 1e-2, "tau_ff": 1.0}[ch]
    um = scale * np.sin(2 * np.pi * 2 * t + np.arange(6)[None, :]) * np.sin(np.pi * t)
    um[0] = 0.0
    from ffgym.baselines.ilc.tuner import KnotSignals

    ks = KnotSignals(ref, nom, cell.controller, cell.interface)
    r0 = cell.run(ks.signals(np.zeros_like(um)), seed=1)
    r1 = cell.run(ks.signals(um), seed=1)
    G = nom.G
    measured = ((r1.q_meas - r0.q_meas) @ G.T)[knots]
    predicted = np.einsum("imk,ki->mi", P, um)
    rel = np.linalg.norm(measured - predicted, axis=0) / np.linalg.norm(measured, axis=0)
    assert np.all(rel < 0.2), rel
    assert hat_basis(10, np.array([0, 4, 9])).sum(axis=1) == pytest.approx(np.ones(10))


@pytest.mark.parametrize("task", ["circle", "circle-v30-0.6", "lange-path2"])
def test_ilc_improves_in_four_runs(task: str) -> None:
    """Both ILCs (all three interfaces) improve the paper objective within 4 runs, the
    norm-optimal one by more than half."""
    p = _job("p-ilc", task, 4)
    n = _job("no-ilc", task, 4)
    assert p["n_runs"] == n["n_runs"] == 4
    assert _gain(p) > 5.0
    assert _gain(n) > 50.0
    assert _gain(n) > _gain(p)


@pytest.mark.parametrize("tuner", ["bo", "ngopt"])
def test_blackbox_library_tuners(tuner: str) -> None:
    """First run is the default; the best told run is what is evaluated; seeded reruns agree."""
    from ffgym.parametrizations import for_cell

    spec = _spec(tuner, "circle", 5)
    a = _job(tuner, "circle", 5)
    b = _job(tuner, "circle", 5)
    assert a["parametrization"] == "precomp" and a["n_runs"] == 5
    assert a["best_params"] == b["best_params"]
    scores = [t["score"] for t in a["trials"]]
    # trial 0 is the default: the standard controller on trial 0's noise scores the same
    assert _told(spec, a, lambda c: c.signals("standard"), 0) == pytest.approx(scores[0], rel=1e-9)
    # best_params are the best told trial's: run on that trial's noise they score its score
    k = int(np.argmin(scores))
    best = np.asarray(a["best_params"])

    def decoded(c: RobotCell) -> FeedforwardSignals:
        return for_cell("precomp", c).decode(best)

    assert _told(spec, a, decoded, k) == pytest.approx(scores[k], rel=1e-9)


def test_no_tuner_runs_the_plant_outside_ask_tell(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every run on the scored plant is a counted trial or an evaluation run: count the calls of
    Plant.run per plant (digest of the true parameters) while each new tuner tunes."""
    calls: Counter[str] = Counter()
    orig = Plant.run

    def counting(self: Plant, *a, **kw):  # type: ignore[no-untyped-def]
        calls[self.true.digest()] += 1
        return orig(self, *a, **kw)

    monkeypatch.setattr(Plant, "run", counting)
    for tuner in NEW:
        calls.clear()
        out = _job(tuner, "circle", 2)
        scored = out["plant"]["truth_sha256"]  # the job's hidden plant draw
        assert calls[scored] == out["n_runs"] + 2 * len(out["evals"]), tuner


def test_twin_ilc_beats_the_paper_method_in_three_runs() -> None:
    """The moonshot on the first paper's circle: its third run is below the best paper method's
    committed final error (xgboost-ilc 0.131 mrad), its twin start alone below the standard
    controller by more than 80 %. On the plant those figures were committed on (default-v1)."""
    out = _job("twin-ilc", "circle", 3, scenario="default-v1")
    scores = [t["score"] for t in out["trials"]]
    std = out["evals"][0]["standard"]["rmse"]
    assert scores[0] < 0.2 * std
    assert min(scores) < 0.131
    assert out["evals"][0]["tuned"]["rmse"] < 0.131


def test_twin_ilc_transfers_to_another_path() -> None:
    """feedforward() on a path the tuner never ran (twin learning plus the torque residual of the
    training runs) beats the standard controller there by more than half."""
    from ffgym.benchmarks.harness.suites import Condition

    (spec,) = expand(get_suite("paper"), tuners=["twin-ilc"], seeds=1, budget=2, tasks=["circle"])
    spec = dataclasses.replace(spec, heldout=(Condition("linear", "linear"),))
    out = run_job(spec).to_json()
    assert out["status"] == "ok", out["error"]
    held = out["evals"][1]
    assert held["split"] == "heldout" and held["improvement_pct"]["rmse"] > 50.0


def test_zero_shot_proposes_without_runs_and_refines() -> None:
    """The shipped model proposes a feedforward for a path it never saw that beats the
    standard controller; the first trial is that proposal; ILC then improves on it."""
    from ffgym.baselines.ilc.zero_shot_model import MLP, MODEL_FILE, propose

    assert MODEL_FILE.stat().st_size < 2_000_000
    mlp = MLP.load()
    assert "command" in mlp.meta and not set(mlp.meta["paths"]) & {"circle-v30-0.6"}
    out = _job("zero-shot", "circle-v30-0.6", 2)
    # the job's plant is a hidden draw of the scenario: compare on that draw
    cell = RobotCell.make("circle-v30-0.6", plant_seed=out["plant"]["draw"])
    sig = propose(mlp, cell.reference, cell.nominal, cell.controller, cell.interface)
    from ffgym.metrics import all_metrics
    from ffgym.trials import measured_run

    std = all_metrics(cell.run("standard", seed=5))["cart_mean_mm"]
    rec = cell.run(sig, seed=5)
    zs = all_metrics(rec)["cart_mean_mm"]
    assert zs < 0.5 * std
    zs = all_metrics(measured_run(rec, cell))["cart_mean_mm"]  # what the tuner is told: measured
    scores = [t["score"] for t in out["trials"]]
    assert scores[0] == pytest.approx(zs, rel=0.2)
    # the first trial is that proposal: on trial 0's noise it scores exactly what was told
    spec = _spec("zero-shot", "circle-v30-0.6", 2)
    assert _told(spec, out, sig, 0) == pytest.approx(scores[0], rel=1e-9)
    assert scores[1] < scores[0]  # ILC refines it


def test_zero_shot_model_records_todays_plant(monkeypatch: pytest.MonkeyPatch) -> None:
    """The shipped model records the plant it was trained on, and it is today's (a change of
    the scenario, the robot or a controller fails here until the model is retrained); a stale
    or missing stamp warns and is noted in every trial's info."""
    from ffgym.baselines.ilc.zero_shot import ZeroShot
    from ffgym.baselines.ilc.zero_shot_model import MLP
    from ffgym.envs.common import StalePlantWarning, plant_mismatch
    from ffgym.trials import Seeds, TrialRunner

    meta = MLP.load().meta
    # today's plant (a model from before the engine was recorded: by its definition hash)
    assert plant_mismatch(meta["plant_version"], meta["scenario"], meta["robot"], "x") is None
    cell = RobotCell.make("circle-v30-0.6", interface="velocity")
    ctx = TrialRunner(
        cell_for=lambda t: cell, task=cell.task.name, budget=1, objective="rmse", seeds=Seeds(0)
    ).context()
    tuner = ZeroShot()
    with warnings.catch_warnings():
        warnings.simplefilter("error", StalePlantWarning)
        tuner.setup(ctx)  # another robot than the model's: transfer, not a stale model
    assert tuner.plant_note is None and "plant_note" not in tuner.ask().info
    stale = dict(meta, plant_version={**meta["plant_version"], "hash": "0" * 64})
    real_load = MLP.load
    monkeypatch.setattr(
        MLP,
        "load",
        classmethod(lambda cls, path=None: dataclasses.replace(real_load(), meta=stale)),
    )
    with pytest.warns(StalePlantWarning, match="trained on plant default on ffr14 .000000000000"):
        tuner.setup(ctx)
    assert "zero_shot_train" in (tuner.plant_note or "")
    assert tuner.ask().info["plant_note"] == tuner.plant_note


def test_tuner_tables_runs_to_reach() -> None:
    from ffgym.benchmarks.analysis.jobresult import (
        Evaluation,
        JobResult,
        JobSpecRecord,
        TrialResult,
    )
    from ffgym.benchmarks.analysis.tuner_tables import moonshot_rows, runs_to_reach
    from ffgym.benchmarks.harness import PAPER_OBJECTIVE

    def job(tuner: str, trials: list[float], final: float | None) -> JobResult:
        spec = JobSpecRecord(
            "paper", "circle", tuner, 0, 30, "rmse", None, None, (), {}, "", "", tuner
        )
        runs = tuple(
            TrialResult(k, "", "circle", k, v, False, {"rmse": v}, None, {}, 0.0)
            for k, v in enumerate(trials)
        )
        ev = Evaluation("train", "circle", "", "train", 0, {"rmse": final}, {}, {})
        n = len(trials)
        return JobResult("ffgym.bench.job/2", spec, "ok", *[None] * 4, runs, (ev,), None, n, 0, 0.0)

    j = job("twin-ilc", [1.0, 0.5, 0.1, 0.05], 0.04)
    assert runs_to_reach(j, "rmse", 0.2) == 3.0
    assert runs_to_reach(j, "rmse", 0.01) == float("inf")
    (row,) = moonshot_rows([j, job("xgboost-ilc", [2.0, 0.2], 0.2)], "twin-ilc", PAPER_OBJECTIVE)
    assert row["paper"] == "xgboost-ilc" and row["reach"] == 3.0
    assert row["ratio"] == pytest.approx(5.0)
    # a tuned run the drive refused has no metric: the row counts it failed, it does not crash
    (row,) = moonshot_rows(
        [j, job("twin-ilc", [1.0], None), job("xgboost-ilc", [0.2], 0.2)],
        "twin-ilc",
        PAPER_OBJECTIVE,
    )
    assert row["final"] == float("inf") and row["ratio"] == 0.0
