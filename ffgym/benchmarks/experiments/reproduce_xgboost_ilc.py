"""``ffgym reproduce xgboost-ilc [--json] [--plot DIR] [--seed S] [--jacobian loop|paper]``.

Runs the first paper's protocol (:mod:`.tuner`) on ``linear`` and ``circle`` (torque+velocity
interface, default scenario) through the one trial loop and prints its Tables 2, 3 and 4 beside
ours. Every plant run of the tuner is counted in ``runs_used``; the before/after rows are three
extra evaluation runs per task (standard, model, tuned) on one fresh noise seed never used in
tuning (the evaluation stream of :class:`ffgym.seeds.Seeds`). The tuner learns from measured
joint errors; the tables report the true ones.

Paper (first): "Data-Driven Feedforward Optimization Algorithm for Industrial Robots",
preprint, Preprints.org 202511.2049, 26 November 2025 (authors not verified; see
:mod:`ffgym.papers`).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ffgym.baselines.xgboost_ilc.tuner import XGBoostILC
from ffgym.benchmarks.experiments.bands import xgboost_ilc_bands
from ffgym.cell import RobotCell
from ffgym.cliutil import (
    Parser,
    add_plant_seed,
    add_quiet,
    add_scenario,
    add_seed,
    positive_float,
    positive_int,
    progress,
    require,
)
from ffgym.config import tool_rotation
from ffgym.errors import FFGymError
from ffgym.feedforward import nominal_torque
from ffgym.metrics import all_metrics, torque_residual_rmse
from ffgym.papers import FIRST_T2, FIRST_T3, FIRST_T4
from ffgym.record import RunRecord
from ffgym.tasks import Task, get_task
from ffgym.trials import Refusal, Seeds, TrialRunner, evaluate, measured_run
from ffgym.tuning import TaskView

TASKS = ("linear", "circle")


def first_task(path: str, earlier: bool = False) -> Task:
    """The first paper's ``path`` (``linear`` or ``circle``), in its earlier definition
    (CHANGELOG.md) if ``earlier`` (``linear-v2``, ``circle-v2``)."""
    return get_task(f"{path}-v2" if earlier else path)


# the paper's numbers (Tables 2-4), typed once in ffgym.papers
PAPER_T2, PAPER_T3, PAPER_T4 = FIRST_T2, FIRST_T3, FIRST_T4


def run_protocol(
    task: str | Task,
    seed: int = 0,
    scenario: str = "default",
    budget: int = 20,
    robot: str | None = None,
    plant_seed: int | None = None,
    **tuner_kwargs: Any,
) -> tuple[XGBoostILC, RobotCell, TrialRunner]:
    """Tune ``task`` with the xgboost-ilc tuner through the one trial loop (trial ``i`` gets
    the noise seed ``Seeds(seed).trial(i)``) on the plant draw ``plant_seed`` (None: the
    scenario's reference draw); ``task``: a named task or a :class:`~ffgym.tasks.Task`."""
    cell = RobotCell.make(task, scenario, robot=robot, plant_seed=plant_seed)
    name = cell.task.name
    runner = TrialRunner(
        cell_for=lambda t: (
            cell if t == name else RobotCell.make(t, scenario, robot=robot, plant_seed=plant_seed)
        ),
        task=name,
        budget=budget,
        objective="rmse",
        seeds=Seeds(seed),
        parametrization="vff-poly",
        keep_records=True,
    )
    tuner = XGBoostILC(**tuner_kwargs)
    runner.drive(tuner)
    return tuner, cell, runner


def _pct(before: Sequence[float], after: Sequence[float]) -> list[float]:
    return [100.0 * (1.0 - a / b) if b > 0 else 0.0 for b, a in zip(before, after)]


def _in_loop_table2(tuner: XGBoostILC, cell: RobotCell) -> tuple[list[float], list[float]] | None:
    """Residual of the last torque-iteration run: measured torque minus the theoretical torque
    (Eq. 1) and minus the tau_ff* that was actually sent (Eq. 2)."""
    runs = [s for s in tuner.steps if s.stage == "torque" and s.tau_ff is not None]
    if not runs:
        return None
    s = runs[-1]
    assert s.tau_ff is not None
    th = nominal_torque(cell.reference, cell.nominal)
    return torque_residual_rmse(s.record, th), torque_residual_rmse(s.record, s.tau_ff)


def reproduce(
    seed: int = 0,
    jacobian: str = "paper",
    plot_dir: Path | None = None,
    n_estimators: int | None = None,
    robot: str | None = None,
    scenario: str = "default",
    on_task: Callable[[], object] | None = None,
    plant_seed: int | None = None,
    profile: Mapping[str, float] | None = None,
    tool: Mapping[str, tuple[float, float]] | None = None,
    earlier: bool = False,
) -> dict[str, Any]:
    """Tables 2-4 on both tasks; ``robot`` None: the tasks' own robot (``Task.robot``,
    ``ffr14``); ``on_task`` is called after each task (progress); ``profile``: ``accel``
    (m/s^2), ``jerk`` (m/s^3) and/or ``lateral_accel`` (m/s^2, the circle's speed) set on both
    paths (``--accel``/``--jerk``/``--lateral-accel``, a sensitivity study; None: the tasks as
    defined); ``tool``: per path, the tool orientation (tilt about world x, pitch about world
    y, degrees, :func:`~ffgym.config.tool_rotation`; ``--tool``, a sensitivity study; a path
    not named keeps its task's); ``earlier``: the paths in their earlier definition (CHANGELOG.md)
    (``linear-v2``, ``circle-v2``; ``--earlier-paths``), what the studies before ran on."""
    robot = robot or get_task(TASKS[0]).robot
    prof = dict(profile or {})
    tools = dict(tool or {})
    unknown = set(tools) - set(TASKS)
    if unknown:
        raise FFGymError(
            f"--tool: unknown path(s) {', '.join(sorted(unknown))}; known: linear, circle"
        )
    tasks = {
        t: dataclasses.replace(
            k,
            accel=prof.get("accel", k.accel),
            jerk=prof.get("jerk", k.jerk),
            lateral_accel=prof.get("lateral_accel", k.lateral_accel),
            rotation=tool_rotation(*tools[t]) if t in tools else k.rotation,
        )
        for t, k in ((t, first_task(t, earlier)) for t in TASKS)
    }
    out: dict[str, Any] = {
        "robot": robot,
        **({"paths": "earlier"} if earlier else {}),
        "plant_seed": plant_seed,
        "profile": {
            t: {"accel": k.accel, "jerk": k.jerk, "lateral_accel": k.lateral_accel}
            for t, k in tasks.items()
        },
        **({"tool": {t: list(v) for t, v in tools.items()}} if tools else {}),
        "cart_mean_before_mm": {},
        "cart_mean_after_mm": {},
        "cart_max_before_mm": {},
        "cart_max_after_mm": {},
        "runs_used": {},
        "cart_mean_standard_mm": {},
        "cart_max_standard_mm": {},
    }
    fit_times: list[float] = []
    pred_us: list[float] = []
    t_start = time.perf_counter()
    for task in TASKS:
        tuner, cell, runner = run_protocol(
            tasks[task],
            seed,
            scenario,
            robot=robot,
            plant_seed=plant_seed,
            jacobian=jacobian,
            n_estimators=n_estimators,
        )
        fit_times += tuner.fit_times
        pred_us += tuner.predict_us
        es = Seeds(seed).eval(TASKS.index(task))
        recs: dict[str, RunRecord] = {}
        for name, ff in (
            ("standard", "standard"),
            ("model", "model"),
            ("tuned", tuner.feedforward(TaskView.of(cell))),
        ):
            rec = evaluate(cell, ff, es)
            if isinstance(rec, Refusal):
                raise FFGymError(f"the controller refused the {name} feedforward: {rec.reason}")
            recs[name] = rec
        m = {k: all_metrics(r) for k, r in recs.items()}
        for k, r in recs.items():  # as the paper measured: the controller's encoder logs
            me = all_metrics(measured_run(r, cell))
            out[f"joint_rmse_{k}_encoder_mrad_{task}"] = me["joint_rmse_mrad"]
            # Table 4 "calculated using the actual joint values": TCP by FK of the encoders
            out.setdefault(f"cart_mean_{k}_encoder_mm", {})[task] = me["cart_mean_mm"]
            out.setdefault(f"cart_max_{k}_encoder_mm", {})[task] = me["cart_max_mm"]
        before, after, std = (m[k]["joint_rmse_mrad"] for k in ("model", "tuned", "standard"))
        out[f"joint_rmse_before_mrad_{task}"] = before
        out[f"joint_rmse_after_mrad_{task}"] = after
        out[f"joint_rmse_reduction_pct_{task}"] = _pct(before, after)
        out[f"joint_rmse_standard_mrad_{task}"] = std
        out[f"joint_rmse_reduction_vs_standard_pct_{task}"] = _pct(std, after)
        it = tuner.iterations()
        out[f"iterations_{task}"] = {
            "torque": it["torque"],
            "velocity": it["vff"],
            "total": it["torque"] + it["vff"],
        }
        out[f"measured_rmse_per_run_mrad_{task}"] = tuner.summary()["measured_rmse_mrad"]
        out["cart_mean_before_mm"][task] = m["model"]["cart_mean_mm"]
        out["cart_mean_after_mm"][task] = m["tuned"]["cart_mean_mm"]
        out["cart_max_before_mm"][task] = m["model"]["cart_max_mm"]
        out["cart_max_after_mm"][task] = m["tuned"]["cart_max_mm"]
        out["cart_mean_standard_mm"][task] = m["standard"]["cart_mean_mm"]
        out["cart_max_standard_mm"][task] = m["standard"]["cart_max_mm"]
        out["runs_used"][task] = len(tuner.steps)
        if task == "circle":
            if tuner.table2 is None:
                raise FFGymError("Table 2 needs n_data >= 3 (a held-out data run)")
            out["torque_residual_rmse_model"] = tuner.table2.model
            out["torque_residual_rmse_hybrid"] = tuner.table2.hybrid
            out["torque_residual_reduction_pct"] = tuner.table2.reduction_pct
            il = _in_loop_table2(tuner, cell)
            if il is not None:
                out["torque_residual_rmse_model_in_loop"] = il[0]
                out["torque_residual_rmse_hybrid_in_loop"] = il[1]
                out["torque_residual_reduction_pct_in_loop"] = _pct(*il)
        if plot_dir is not None:
            _plot(tuner, runner, task, recs, plot_dir)
        if on_task is not None:
            on_task()
    out["train_s_per_joint"] = float(np.mean(fit_times)) if fit_times else float("nan")
    out["predict_us_per_sample"] = float(np.median(pred_us)) if pred_us else float("nan")
    out["n_estimators"] = n_estimators or 750
    out["jacobian"] = jacobian
    out["seed"] = seed
    out["scenario"] = scenario
    out["wall_s"] = time.perf_counter() - t_start
    out["bands"] = xgboost_ilc_bands(out)
    return out


def _plot(
    tuner: XGBoostILC,
    runner: TrialRunner,
    task: str,
    evals: dict[str, RunRecord],
    plot_dir: Path,
) -> Path:
    """Joint error per iteration (paper Fig. 8-9): pre-optimisation, each feedforward iteration
    (true motion: the trial loop's records, in the order of the tuner's steps)."""
    import matplotlib.pyplot as plt

    from ffgym.plots import run_figure

    true = runner.records
    runs: dict[str, RunRecord] = {}
    if true and true[0] is not None:
        runs["pre-opt (model tau_ff)"] = true[0]
    for s, r in zip(tuner.steps, true):
        if s.stage != "data" and r is not None:
            runs[f"{'tau_ff' if s.stage == 'torque' else 'v_ff'} iteration {s.index}"] = r
    runs["tuned (eval seed)"] = evals["tuned"]
    fig = run_figure(
        evals["tuned"],
        records=runs,
        title=f"xgboost-ilc on {task}: joint error per iteration (first paper, Fig. 8-9)",
    )
    plot_dir.mkdir(parents=True, exist_ok=True)
    path = plot_dir / f"xgboost_ilc_{task}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _row(label: str, vals: Sequence[float], fmt: str = "{:8.3f}") -> str:
    return f"  {label:<34}" + "".join(fmt.format(v) for v in vals)


def format_tables(r: dict[str, Any]) -> str:
    n = len(r["torque_residual_rmse_model"])
    j = "".join(f"{'joint ' + str(i + 1):>8}" for i in range(n))
    lines = [
        "Table 2  torque residual RMSE (N m), circle, held-out execution (fresh noise)",
        f"  {'':<34}{j}",
        _row("paper  mechanism model", PAPER_T2["model"]),
        _row("paper  hybrid model", PAPER_T2["hybrid"]),
        _row("paper  reduction %", PAPER_T2["pct"], "{:8.1f}"),
        _row("ours   mechanism model", r["torque_residual_rmse_model"]),
        _row("ours   hybrid model", r["torque_residual_rmse_hybrid"]),
        _row("ours   reduction %", r["torque_residual_reduction_pct"], "{:8.1f}"),
    ]
    if "torque_residual_rmse_hybrid_in_loop" in r:
        lines += [
            _row("ours   in loop: tau_ff* sent", r["torque_residual_rmse_hybrid_in_loop"]),
            _row(
                "ours   in loop: reduction %", r["torque_residual_reduction_pct_in_loop"], "{:8.1f}"
            ),
        ]
    lines += [
        f"  train {r['train_s_per_joint']:.2f} s per joint model (paper 0.5 s), predict "
        f"{r['predict_us_per_sample']:.2f} us per sample in batch (paper < 20 us)",
        "",
        "Table 3  joint RMSE (mrad) before (nominal-model tau_ff) / after",
        f"  {'':<34}{j}",
    ]
    for task in TASKS:
        p = PAPER_T3[task]
        it = r[f"iterations_{task}"]
        lines += [
            f" {task}: paper {p['iterations']} iterations, ours {it['torque']} + {it['velocity']} "
            f"(torque + velocity), {r['runs_used'][task]} plant runs incl. data collection",
            _row("paper  before", p["before"]),
            _row("paper  after", p["after"]),
            _row("paper  reduction %", p["pct"], "{:8.1f}"),
            _row("ours   standard controller", r[f"joint_rmse_standard_mrad_{task}"]),
            _row("ours   before (model tau_ff)", r[f"joint_rmse_before_mrad_{task}"]),
            _row("ours   after", r[f"joint_rmse_after_mrad_{task}"]),
            _row("ours   reduction % vs model", r[f"joint_rmse_reduction_pct_{task}"], "{:8.1f}"),
            _row(
                "ours   reduction % vs standard",
                r[f"joint_rmse_reduction_vs_standard_pct_{task}"],
                "{:8.1f}",
            ),
        ]
    lines += [
        "",
        "Table 4  Cartesian error (mm), before (model tau_ff) / after; true motion, and from "
        "the encoders by FK as the paper computed it",
        f"  {'':<20}{'paper pre':>10}{'paper post':>11}{'std':>8}{'before':>8}{'after':>8}"
        f"{'enc before':>12}{'enc after':>11}",
    ]
    for task in TASKS:
        for key, name in (("mean", "average"), ("max", "maximum")):
            pp = PAPER_T4[task][key]
            lines.append(
                f"  {task + ' ' + name:<20}{pp[0]:>10.2f}{pp[1]:>11.2f}"
                f"{r[f'cart_{key}_standard_mm'][task]:>8.2f}"
                f"{r[f'cart_{key}_before_mm'][task]:>8.2f}{r[f'cart_{key}_after_mm'][task]:>8.2f}"
                f"{r[f'cart_{key}_model_encoder_mm'][task]:>12.2f}"
                f"{r[f'cart_{key}_tuned_encoder_mm'][task]:>11.2f}"
            )
    lines.append(f"\n(jacobian={r['jacobian']}, seed {r['seed']}, {r['wall_s']:.0f} s)")
    return "\n".join(lines)


def _tool_arg(text: str) -> tuple[str, tuple[float, float]]:
    """argparse ``type=`` for ``--tool PATH=TILT,PITCH`` (degrees, each within +-90)."""
    path, eq, angles = text.partition("=")
    try:
        tilt, pitch = (float(a) for a in angles.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected PATH=TILT,PITCH in degrees, got {text!r}"
        ) from None
    if not eq or path not in TASKS:
        raise argparse.ArgumentTypeError(f"PATH must be linear or circle, got {path!r}")
    if not all(np.isfinite(a) and abs(a) <= 90 for a in (tilt, pitch)):
        raise argparse.ArgumentTypeError(f"angles must be within +-90 deg, got {angles}")
    return path, (tilt, pitch)


def main(argv: Sequence[str] | None = None) -> int:
    ap = Parser(prog="ffgym reproduce xgboost-ilc", description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the results as JSON")
    ap.add_argument(
        "--plot", metavar="DIR", type=Path, help="write joint-error-per-iteration plots"
    )
    add_seed(ap, "campaign seed (noise seeds derive from it, >= 0)")
    ap.add_argument(
        "--jacobian",
        choices=("paper", "loop"),
        default="paper",
        help="ILC regressor: Eq. 17 as printed (default, the paper's method) or filtered "
        "through the nominal servo loop (our variant)",
    )
    add_scenario(ap)
    add_plant_seed(ap)
    ap.add_argument(
        "--trees", type=positive_int, default=None, help="XGBoost trees (default 750, Table 1)"
    )
    ap.add_argument(
        "--robot",
        default=None,
        help="a shipped robot name or a URDF path (default: the tasks' robot, ffr14)",
    )
    ap.add_argument(
        "--accel",
        type=positive_float,
        default=None,
        metavar="M/S2",
        help="path acceleration limit of both paths, m/s^2 (a sensitivity study; default: the "
        "tasks' own, 16)",
    )
    ap.add_argument(
        "--jerk",
        type=positive_float,
        default=None,
        metavar="M/S3",
        help="path jerk limit of both paths, m/s^3 (default: the tasks' own, 160)",
    )
    ap.add_argument(
        "--lateral-accel",
        type=positive_float,
        default=None,
        metavar="M/S2",
        help="curves are slowed to this lateral acceleration, m/s^2 (the circle's speed; "
        "default: the tasks' own: the circle's 14)",
    )
    ap.add_argument(
        "--tool",
        type=_tool_arg,
        action="append",
        default=[],
        metavar="PATH=TILT,PITCH",
        help="the tool orientation of one path (linear or circle): tilted TILT deg about world "
        "x and PITCH deg about world y from pointing down (repeatable; a sensitivity study; "
        "default: the task's: linear -20,-25, circle the robot's 25,0)",
    )
    ap.add_argument(
        "--earlier-paths",
        action="store_true",
        help="run the paths as ffgym 0.4 defined them (linear-v2, circle-v2: profile 12.5 m/s^2 "
        "and 125 m/s^3, the robot's tool orientation, the circle at 1.5 m/s)",
    )
    add_quiet(ap)
    args = ap.parse_args(list(argv) if argv is not None else None)
    require("ml", "ffgym reproduce xgboost-ilc")
    with progress(len(TASKS), "reproduce xgboost-ilc", args.quiet, unit="task") as bar:
        r = reproduce(
            seed=args.seed,
            jacobian=args.jacobian,
            plot_dir=args.plot,
            n_estimators=args.trees,
            robot=args.robot,
            scenario=args.scenario,
            on_task=bar.update,
            plant_seed=args.plant_seed,
            profile={
                k: v
                for k, v in (
                    ("accel", args.accel),
                    ("jerk", args.jerk),
                    ("lateral_accel", args.lateral_accel),
                )
                if v is not None
            },
            tool=dict(args.tool),
            earlier=args.earlier_paths,
        )
    print(json.dumps(r, indent=1) if args.json else format_tables(r))
    return 0
