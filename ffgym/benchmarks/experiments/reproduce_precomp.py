"""``ffgym reproduce pre-compensation [--json]``: the third paper's Tables 1-3 on the simulated robot
(by default the circles' own robot, ``ir361``, the IR 361-class arm of the paper's KUKA IR 361).

The tuner runs once on the reference circle (``circle-h40-0.6``, the paper's Table 2 circle):
excitation runs, the controller identification, 15 averaged executions for the scales and the
time shift. Its compensation is then evaluated, with fresh noise and next to the standard
controller (unity velocity feedforward) on the same noise, on the reference circle and on the
two validation circles of Table 3. Trials run through the one trial loop
(:class:`ffgym.trials.TrialRunner`) with the harness's seed scheme (:class:`ffgym.seeds.Seeds`
of the job seed): trial ``i`` uses ``trial(i)``, evaluation of case ``k`` uses ``eval(k)``; the
plant is the scenario's reference draw. The tuner learns from measurements; the tables report
the true Cartesian errors.

Paper (third): "Improving the Dynamic Accuracy of Industrial Robots by Trajectory
Pre-Compensation" (KUKA IR 361; authors, venue and year not verified, see :mod:`ffgym.papers`).
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ffgym.baselines.precomp.tuner import PreCompensation
from ffgym.benchmarks.experiments.bands import precomp_bands
from ffgym.benchmarks.harness import Condition, JobSpec, job_seeds, make_cell
from ffgym.cliutil import (
    Parser,
    add_plant_seed,
    add_quiet,
    add_scenario,
    add_seed,
    nonnegative_int,
    positive_int,
    progress,
)
from ffgym.errors import ConfigError
from ffgym.metrics import all_metrics
from ffgym.papers import THIRD_T1, THIRD_T23
from ffgym.tasks import get_task
from ffgym.trials import Refusal, TrialRunner, measured_run
from ffgym.trials import evaluate as run_evaluation
from ffgym.tuning import TaskView

REFERENCE = "circle-h40-0.6"
CASES: tuple[str, ...] = ("circle-h40-0.6", "circle-v30-0.6", "circle-v40-0.3")
PAPER = THIRD_T23  # paper Tables 2-3: d_mean without, with; d_max without, with (mm)
PAPER_TABLE1 = THIRD_T1  # paper Table 1: max |q_d - q|, joints 1-3 (mrad)
OBJECTIVE = "cart_mean_mm"  # the paper's criterion d_mean


def paper_robot() -> str:
    """The robot the paper's circles are written for (``Task.robot``: the IR 361-class
    ``ir361``)."""
    return get_task(REFERENCE).robot


def tune(
    seed: int = 0,
    scenario: str = "default",
    n_tune: int = 15,
    n_excite: int = 2,
    robot: str | None = None,
    plant_seed: int | None = None,
) -> tuple[PreCompensation, JobSpec, int]:
    """Run the tuner on the reference circle through the one trial loop (every plant run is
    checked and counted); ``robot`` None: the circles' own robot (:func:`paper_robot`).
    Returns the tuner, the job spec (for the cells) and the runs used."""
    robot = robot or paper_robot()
    budget = n_excite + n_tune
    spec = JobSpec(
        suite="paper3",
        task=REFERENCE,
        tuner="pre-compensation",
        seed=seed,
        budget=budget,
        objective=OBJECTIVE,
        scenario=scenario,
        robot=robot,
    )
    cell = make_cell(spec, plant_seed=plant_seed)
    tuner = PreCompensation(n_excite=n_excite, n_tune=n_tune)
    runner = TrialRunner(
        cell_for=lambda t: (
            cell if t == REFERENCE else make_cell(spec, Condition(t, t), plant_seed=plant_seed)
        ),
        task=REFERENCE,
        budget=budget,
        objective=OBJECTIVE,
        seeds=job_seeds(spec),
    )
    runner.drive(tuner)
    return tuner, spec, runner.used


def evaluate(
    tuner: PreCompensation,
    spec: JobSpec,
    n_eval: int = 1,
    on_case: Callable[[], object] | None = None,
    plant_seed: int | None = None,
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Cases table (Tables 2-3) and the joint table (Table 1), means over ``n_eval`` seeds;
    ``on_case`` is called after each case (progress)."""
    cases: list[dict[str, Any]] = []
    joint: dict[str, Any] = {}
    seeds = job_seeds(spec)
    for k, case in enumerate(CASES):
        ecell = (
            make_cell(spec, plant_seed=plant_seed)
            if case == spec.task
            else make_cell(spec, Condition(case, case), plant_seed=plant_seed)
        )
        ff = tuner.feedforward(TaskView.of(ecell))
        rows: dict[str, list[dict[str, Any]]] = {"with": [], "without": []}
        enc: dict[str, list[dict[str, Any]]] = {"with": [], "without": []}
        for i in range(n_eval):
            seed = seeds.eval(k + len(CASES) * i)
            for which, sig in (("with", ff), ("without", "standard")):
                rec = run_evaluation(ecell, sig, seed)
                if isinstance(rec, Refusal):
                    raise ConfigError(f"the controller refused the compensation: {rec.reason}")
                rows[which].append(all_metrics(rec))
                # as the paper measured: forward kinematics of the motor encoders
                enc[which].append(all_metrics(measured_run(rec, ecell)))
        faults = [m["fault"] for r in rows.values() for m in r if m["fault"]]

        def mean(which: str, key: str) -> float:
            return float(np.mean([m[key] for m in rows[which]]))

        p = PAPER[case]
        cases.append(
            {
                "case": case,
                "d_mean_without_mm": mean("without", "cart_mean_mm"),
                "d_mean_with_mm": mean("with", "cart_mean_mm"),
                "d_max_without_mm": mean("without", "cart_max_mm"),
                "d_max_with_mm": mean("with", "cart_max_mm"),
                **{
                    f"{key}_{which}_encoder_mm": float(np.mean([m[metric] for m in enc[which]]))
                    for key, metric in (("d_mean", "cart_mean_mm"), ("d_max", "cart_max_mm"))
                    for which in ("without", "with")
                },
                "paper_d_mean_without_mm": p[0],
                "paper_d_mean_with_mm": p[1],
                "paper_d_max_without_mm": p[2],
                "paper_d_max_with_mm": p[3],
                "faults": faults,
            }
        )
        if case == REFERENCE:
            for which in ("without", "with"):
                jm = np.mean([m["joint_max_mrad"] for m in rows[which]], axis=0)
                joint[f"joint_max_{which}_mrad"] = jm.tolist()
                joint[f"paper_joint_max_{which}_mrad"] = list(PAPER_TABLE1[which])
        if on_case is not None:
            on_case()
    joint["case"] = REFERENCE
    return cases, joint


def _ratio(a: float, b: float) -> str:
    return f"{a / b:5.1f}x" if b > 0 else "   inf"


def format_text(r: dict[str, Any]) -> str:
    """The tables of ``ffgym reproduce pre-compensation`` from its ``--json`` result."""
    cases, joint, rep = r["cases"], r["joint_table"], r["method"]
    runs, scenario, n_eval = r["runs_used"], r["scenario"], r["n_eval"]
    robot = f" on {r['robot']}" if r.get("robot") else ""
    lines = [
        f"Trajectory pre-compensation (third paper){robot}, scenario {scenario}, mean over "
        f"{n_eval} fresh noise seed(s)",
        f"tuned on {REFERENCE}: {runs} plant runs ({rep['runs']['excite']} excitation, "
        f"{rep['runs']['tune']} averaged executions)",
        "",
    ]
    lines.append("Tables 2-3: Cartesian deviation d (mm)       ours                       paper")
    lines.append(
        f"{'case':16s} {'':9s} {'without':>8s} {'with':>8s} {'ratio':>6s}   "
        f"{'without':>8s} {'with':>8s} {'ratio':>6s}"
    )
    for c in cases:
        for key, label in (("d_mean", "d_mean"), ("d_max", "d_max")):
            a, b = c[f"{key}_without_mm"], c[f"{key}_with_mm"]
            pa, pb = c[f"paper_{key}_without_mm"], c[f"paper_{key}_with_mm"]
            lines.append(
                f"{c['case'] if key == 'd_mean' else '':16s} {label:9s} {a:8.3f} {b:8.3f} "
                f"{_ratio(a, b)}   {pa:8.3f} {pb:8.3f} {_ratio(pa, pb)}"
            )
        if c["faults"]:
            lines.append(f"  faults: {'; '.join(c['faults'])}")
    lines += [
        "",
        f"Table 1: max |q_d - q| (mrad) on {REFERENCE}   ours (without -> with)   "
        "paper (without -> with)",
    ]
    for j in range(3):
        lines.append(
            f"  joint {j + 1}                                {joint['joint_max_without_mrad'][j]:6.2f} -> "
            f"{joint['joint_max_with_mrad'][j]:5.2f}          {PAPER_TABLE1['without'][j]:5.2f} -> "
            f"{PAPER_TABLE1['with'][j]:5.2f}"
        )
    ctrl = rep.get("controller", {})
    if ctrl:
        lines += [
            "",
            "identified velocity controller (joint side, axes 1-6):",
            "  Kv (N m s/rad) " + " ".join(f"{x:9.1f}" for x in ctrl["kv_joint"]),
            "  Ki (N m/rad)   " + " ".join(f"{x:9.1f}" for x in ctrl["ki_joint"]),
            "  Kp (1/s)       " + " ".join(f"{x:9.2f}" for x in ctrl["kp"]),
            f"  delays (servo cycles): position {ctrl['delay_pos']}, velocity feedforward "
            f"{ctrl['delay_vff']}, torque {ctrl['delay_torque']}",
        ]
    if "s_rb" in rep:
        lines += [
            "tuned scale factors and time shift:",
            "  s_rb " + " ".join(f"{x:6.3f}" for x in rep["s_rb"]),
            "  s_fr " + " ".join(f"{x:6.3f}" for x in rep["s_fr"]),
            f"  time shift {rep['delta_s'] * 1e3:.2f} ms (paper: ~3 ms)",
        ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = Parser(
        prog="ffgym reproduce pre-compensation",
        description="Third paper, Tables 1-3: pre-compensation vs the "
        "standard controller on three circles.",
    )
    ap.add_argument("--json", action="store_true", help="print the results as JSON")
    add_seed(ap, "job seed (noise of tuning and evaluation, >= 0)")
    add_scenario(ap)
    add_plant_seed(ap)
    ap.add_argument(
        "--n-tune",
        type=nonnegative_int,
        default=15,
        help="executions of the reference circle averaged for tuning (paper: 15)",
    )
    ap.add_argument(
        "--n-eval",
        type=positive_int,
        default=3,
        help="fresh noise seeds per case and controller (means are reported)",
    )
    ap.add_argument(
        "--robot",
        default=None,
        help="a shipped robot name or a URDF path (default: the circles' robot, ir361)",
    )
    add_quiet(ap)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    with progress(1 + len(CASES), "reproduce pre-compensation", args.quiet, unit="step") as bar:
        tuner, spec, runs = tune(
            args.seed, args.scenario, args.n_tune, robot=args.robot, plant_seed=args.plant_seed
        )
        bar.update()
        cases, joint = evaluate(
            tuner, spec, args.n_eval, on_case=bar.update, plant_seed=args.plant_seed
        )
    result = {
        "cases": cases,
        "runs_used": runs,
        "joint_table": joint,
        "eval_runs": 2 * len(CASES) * args.n_eval,
        "n_eval": args.n_eval,
        "method": tuner.report(),
        "scenario": args.scenario,
        "robot": spec.robot,
        "plant_seed": args.plant_seed,
        "seed": args.seed,
        "bands": precomp_bands(cases),
    }
    if args.json:
        json.dump(result, sys.stdout, indent=2)
        print()
    else:
        print(format_text(result))
        print(f"wall time {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
