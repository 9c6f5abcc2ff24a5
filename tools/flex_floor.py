"""What the error left by ``flex-ilc`` is made of (docs/tuners.md, "Past the elastic floor").

    python tools/flex_floor.py --tasks linear,circle --seed 0 --runs 8

For each task, on the paper suite's job (its plant draw, its trial and evaluation noise):

* ``standard``: the standard controller's true error;
* ``encoder ILC``: ``twin-ilc`` after the same runs (the elastic floor: the encoders on the path);
* ``flex-ilc``: the tuner's true error after ``--runs`` runs (fresh-noise evaluation);
* ``its estimate``: the same metric of the tuner's own link estimate of that evaluation (what
  its ILC sees and drives down);
* ``estimate error``: the metric of the links placed at ``q_d - (q_true - q_estimate)``, i.e.
  of the estimate's error alone, split into the share of the datasheet's stiffness error
  (``K tolerance``: the measured gear torque's dynamic part times ``1/K_true - 1/K_sheet``)
  and the rest (gear hysteresis, the rotors' unknown gearbox inertia, damping, noise);
* ``oracle ILC``: the same tuner learning on the *true* link error (no estimate error): what the
  run-to-run non-repeatability (disturbance, friction drift, payload variation, noise) leaves;
  the leaderboard's reference row (:mod:`ffgym.benchmarks.experiments.oracle`, the same class).

This script looks at the truth (it builds the job's cell); it is an analysis, not a tuner.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

import numpy as np

from ffgym.baselines.ilc.flex_ilc import FlexILC
from ffgym.baselines.ilc.twin_ilc import TwinILC
from ffgym.benchmarks.experiments.oracle import Oracle
from ffgym.benchmarks.harness import Condition, JobSpec, expand, get_suite, job_seeds, make_cell
from ffgym.metrics import objective
from ffgym.trials import TrialRunner, measured_run
from ffgym.tuning import Tuner


def _spec(task: str, seed: int) -> JobSpec:
    specs = expand(get_suite("paper"), tuners=["none"], seeds=seed + 1, tasks=[task])
    return next(s for s in specs if s.seed == seed)


def _drive(tuner: Tuner, spec: JobSpec, runs: int) -> tuple[Tuner, Any, Any]:
    seeds = job_seeds(spec)
    cell = make_cell(spec, plant_seed=seeds.plant)
    runner = TrialRunner(
        cell_for=lambda t: (
            cell if t == spec.task else make_cell(spec, Condition(t, t), plant_seed=seeds.plant)
        ),
        task=spec.task,
        budget=runs,
        objective=spec.objective,
        seeds=seeds,
        trial_tasks=spec.trial_tasks,
    )
    runner.drive(tuner, truth=tuner.see if isinstance(tuner, Oracle) else None)
    ff = tuner.feedforward(runner.view(spec.task))
    return tuner, cell, cell.run(ff, seed=seeds.eval(0))


def analyse(task: str, seed: int, runs: int) -> dict[str, float]:
    spec = _spec(task, seed)
    score = objective(spec.objective)
    flex, cell, ev = _drive(FlexILC(patience=0), spec, runs)
    assert isinstance(flex, FlexILC)
    meas = measured_run(ev, cell)
    q_est = flex.link_estimate(meas)
    ref = cell.reference
    nom = cell.nominal

    def at(q: np.ndarray) -> float:
        """The metric of the links placed at q (the nominal kinematics are the plant's)."""
        return float(score(dataclasses.replace(meas, q_meas=q, tcp_encoder=nom.fk_positions(q))))

    tp = cell.plant.true
    sheet = nom.gears
    err = np.asarray(ev.q) - q_est
    if sheet is not None and tp.stiffness is not None:
        phi = meas.q_meas + flex.inv.comp[: meas.n_samples]
        acc = np.gradient(np.gradient(phi, ref.dt, axis=0), ref.dt, axis=0)
        tau_s = meas.tau_joint_meas - acc @ nom.motor_inertia_joint.T
        grav = flex.inv.comp[: meas.n_samples] * np.asarray(sheet.stiffness)
        dk = 1.0 / np.asarray(tp.stiffness) - 1.0 / np.asarray(sheet.stiffness)
        e_k = -(tau_s - grav) * dk  # the link sits this much off the estimate from K alone
    else:
        e_k = np.zeros_like(err)
    std = cell.run("standard", seed=job_seeds(spec).eval(0))
    _, _, tw = _drive(TwinILC(patience=0), spec, runs)
    _, _, orc = _drive(Oracle(), spec, runs)
    qd = ref.q[: meas.n_samples]
    return {
        "standard": float(score(std)),
        "encoder ILC": float(score(tw)),
        "flex-ilc": float(score(ev)),
        "its estimate": at(q_est),
        "estimate error": at(qd + err),
        "  K tolerance": at(qd + e_k),
        "  the rest": at(qd + err - e_k),
        "oracle ILC": float(score(orc)),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", default="linear,circle")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--runs", type=int, default=8)
    a = p.parse_args()
    tasks = a.tasks.split(",")
    rows = {t: analyse(t, a.seed, a.runs) for t in tasks}
    keys = list(next(iter(rows.values())))
    print("| | " + " | ".join(tasks) + " |")
    print("|---|" + "---|" * len(tasks))
    for k in keys:
        print(f"| {k} | " + " | ".join(f"{rows[t][k]:.4f}" for t in tasks) + " |")


if __name__ == "__main__":
    main()
