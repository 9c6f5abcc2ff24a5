"""``ffgym`` command line.

    ffgym tasks                       list the named tasks
    ffgym tuners                      list the tuners (registered and installed plugins)
    ffgym run TASK [options]          execute one path on the simulated cell
    ffgym run --task-file F.toml      ... a task from a task file (docs/tasks.md)
    ffgym bench / report ...          benchmark harness (ffgym.benchmarks.cli)
    ffgym audit --plant-salt S DIR    check result files' truth hashes (ffgym.benchmarks.harness.audit)
    ffgym train ALGO ...              train an RL tuner (ffgym.benchmarks.experiments.rl.train)
    ffgym iso9283 ...                 ISO 9283 path test (ffgym.benchmarks.experiments.iso9283)
    ffgym reproduce NAME ...          reproduce a paper's tables (ffgym.benchmarks.experiments)
    ffgym experiment [NAME ...]       list or run a registered experiment

User errors print one line on stderr and exit with code 2; nothing prints a traceback. The
parser and the shared options live in :mod:`ffgym.cliutil`.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from ffgym.benchmarks.experiments.registry import EXPERIMENTS, get_experiment, of_kind
from ffgym.cliutil import (
    Parser,
    add_feedforward,
    add_scenario,
    add_seed,
    missing_message,
    nonnegative_int,
    text_table,
)
from ffgym.errors import FFGymError
from ffgym.provenance import one_line_warnings

if TYPE_CHECKING:
    from ffgym.tasks import Task

# subcommands implemented elsewhere: name -> "module:function(argv) -> int"
DELEGATED: dict[str, str] = {
    "bench": "ffgym.benchmarks.cli:bench_main",
    "report": "ffgym.benchmarks.cli:report_main",
    "audit": "ffgym.benchmarks.harness.audit:audit_main",
    "train": EXPERIMENTS["train"].entry,
    "iso9283": EXPERIMENTS["iso9283"].entry,
}
REPRODUCE: dict[str, str] = {n: e.entry for n, e in of_kind("reproduce").items()}
# what `ffgym --help` says of each subcommand
HELP: dict[str, str] = {
    "tasks": "list the named tasks (length, speed, duration, controller configuration)",
    "tuners": "list the tuners: name, interfaces, the extra each needs, description",
    "run": "execute one path once on the simulated robot cell and print its metrics",
    "bench": "run a benchmark suite: task x tuner x seed jobs with a plant-run budget",
    "report": "Markdown tables and PNG plots of benchmark results",
    "audit": "recompute the plant draws of result files from the salt, check their truth hashes",
    "train": "train a stable-baselines3 agent (ppo, sac, td3) as a feedforward tuner",
    "iso9283": "the ISO 9283 path test (path accuracy, repeatability, corner errors)",
    "reproduce": "reproduce a paper's tables: " + ", ".join(REPRODUCE),
    "experiment": "run a registered experiment (without NAME: list them)",
}


def _vec(text: str, n: int | None = None) -> tuple[float, ...]:
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise FFGymError(f"not a comma-separated list of numbers: {text!r}") from None
    if n is not None and len(v) != n:
        raise FFGymError(f"expected {n} comma-separated numbers, got {text!r}")
    return v


def _vec3(v: tuple[float, ...]) -> tuple[float, float, float]:
    return (v[0], v[1], v[2])


def _custom_task(args: argparse.Namespace) -> Task:
    from ffgym.tasks import circle, custom_task, polyline

    if args.waypoints:
        pts = [_vec3(_vec(p, 3)) for p in args.waypoints.replace(";", " ").split()]
        path, kind = polyline(pts, blend=args.blend), "polyline"
    elif args.circle:
        v = _vec(args.circle)
        if len(v) not in (4, 7):
            raise FFGymError("--circle takes cx,cy,cz,r or cx,cy,cz,r,nx,ny,nz (m)")
        normal = _vec3(v[4:7]) if len(v) == 7 else (0.0, 0.0, 1.0)
        path, kind = circle(_vec3(v[:3]), v[3], normal), "circle"
    else:
        raise FFGymError("task 'custom' needs --waypoints or --circle")
    return custom_task(path, speed=args.speed, kind=kind, size=path.length)


def _cmd_tasks(args: argparse.Namespace) -> int:
    from ffgym.tasks import TASKS

    rows = []
    for t in TASKS.values():
        cfg = t.controller_config()
        rows.append(
            (
                t.name,
                t.kind,
                f"{t.path.length:.3f}",
                f"{t.speed:.2f}",
                f"{t.duration(cfg.servo_dt):.2f}",
                f"{cfg.name} ({cfg.interface})",
                t.robot,
                t.description,
            )
        )
    if args.json:
        keys = (
            *("task", "kind", "length_m", "speed_m_s", "duration_s", "controller", "robot"),
            "description",
        )
        print(json.dumps([dict(zip(keys, r)) for r in rows], indent=1))
        return 0
    head = (
        *("task", "kind", "length m", "speed m/s", "duration s", "controller", "robot"),
        "description",
    )
    print("\n".join(text_table(head, rows)))
    return 0


def _cmd_tuners(args: argparse.Namespace) -> int:
    from ffgym.baselines.registry import list_tuners

    infos = list_tuners()
    if args.json:
        keys = (
            *("name", "path", "source", "description", "interfaces", "extra"),
            *("needs_trial_tasks", "serves_heldout_tasks"),
        )
        print(json.dumps([{k: getattr(t, k) for k in keys} for t in infos], indent=1))
        return 0
    rows = [
        (
            t.name,
            ",".join(t.interfaces) or "any",
            t.extra or "-",
            t.description + ("" if t.source == "registry" else f" [{t.source}: {t.path}]"),
        )
        for t in infos
    ]
    head = ("tuner", "interfaces", "extra", "description")
    print("\n".join(text_table(head, rows)))
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from ffgym.cell import RobotCell
    from ffgym.metrics import all_metrics

    robot = args.robot
    if args.task_file is not None:
        from ffgym.tasks import load_task_file

        if args.task is not None:
            raise FFGymError("give a task name or --task-file, not both")
        task, file_robot = load_task_file(args.task_file)
        robot = robot or file_robot
    elif args.task is None:
        raise FFGymError("ffgym run: give a task name (see `ffgym tasks`) or --task-file F.toml")
    else:
        task = _custom_task(args) if args.task == "custom" else args.task
    overrides = {
        k: getattr(args, k)
        for k in ("physics_dt", "servo_dt", "ipo_dt")
        if getattr(args, k) is not None
    }
    cell = RobotCell.make(
        task,
        args.scenario,
        interface=args.interface,
        robot=robot,
        plant_seed=args.plant_seed,
        **overrides,
    )
    robot = robot or cell.task.robot  # no --robot: the robot the task is written for
    ref = cell.reference  # IK of the path: raises a TaskError naming an unreachable point
    sig = cell.signals(args.feedforward)
    plant = cell.plant
    t0 = time.perf_counter()
    rec = plant.run(ref, sig, seed=args.seed)
    wall = time.perf_counter() - t0
    m = all_metrics(rec)
    out = {
        "task": cell.task.name,
        "robot": robot,
        "feedforward": args.feedforward,
        "controller": cell.controller.name,
        "scenario": cell.scenario.name,
        "seed": args.seed,
        "plant_seed": args.plant_seed,
        "truth_sha256": plant.true.digest(),
        "interface": cell.interface,
        **m,
        "wall_s": wall,
    }
    if args.plot:
        from ffgym.plots import save_run_plot

        save_run_plot(rec, args.plot, feedforward=args.feedforward)
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"{out['task']} | robot {cell.robot.name} | feedforward {args.feedforward} | "
            f"controller {cell.controller.name} ({cell.interface}) | scenario "
            f"{out['scenario']} | seed {args.seed} | {rec.n_samples} samples in {wall:.3f} s"
        )
        draw = "reference draw" if args.plant_seed is None else f"draw {args.plant_seed}"
        print(f"  plant: {draw} of the scenario's family, truth_sha256 {out['truth_sha256']}")
        print("  joint RMSE (mrad): " + "  ".join(f"{v:7.3f}" for v in m["joint_rmse_mrad"]))
        print("  joint max  (mrad): " + "  ".join(f"{v:7.3f}" for v in m["joint_max_mrad"]))
        print(
            f"  cartesian mean/rms/max: {m['cart_mean_mm']:.3f} / {m['cart_rms_mm']:.3f} / "
            f"{m['cart_max_mm']:.3f} mm;  path rms/max: {m['path_rms_mm']:.3f} / "
            f"{m['path_max_mm']:.3f} mm;  tracking rms {m['tracking_rms_mm']:.3f} mm;  "
            f"contour max {m['contour_max_mm']:.3f} mm"
        )
        print(f"  objective rmse {m['rmse']:.4f} mrad;  fault: {m['fault']}")
        if args.plot:
            print(f"  plot: {args.plot}")
    return 0


def _delegate(target: str, argv: Sequence[str]) -> int:
    mod_name, fn_name = target.split(":")
    mod = importlib.import_module(mod_name)
    fn: Callable[[Sequence[str]], int] = getattr(mod, fn_name)
    return int(fn(list(argv)) or 0)


def build_parser() -> argparse.ArgumentParser:
    from ffgym.config import INTERFACES, shipped_robots

    p = Parser(
        prog="ffgym",
        description="Learning feedforward control of industrial robots: a simulated robot "
        "cell, Gymnasium environments, the papers' tuners and a benchmark harness. "
        "`ffgym COMMAND --help` gives the options of each command.",
    )
    sub = p.add_subparsers(dest="cmd", parser_class=Parser, metavar="COMMAND")
    t = sub.add_parser("tasks", help=HELP["tasks"], description=HELP["tasks"])
    t.add_argument("--json", action="store_true", help="print a JSON list")
    tu = sub.add_parser("tuners", help=HELP["tuners"], description=HELP["tuners"])
    tu.add_argument("--json", action="store_true", help="print a JSON list")
    r = sub.add_parser("run", help=HELP["run"], description=HELP["run"])
    r.add_argument(
        "task",
        nargs="?",
        help="a task name from `ffgym tasks`, or 'custom' with --waypoints/--circle",
    )
    r.add_argument(
        "--task-file",
        metavar="F.toml",
        help="run the [task] of a task file (geometry, speed, limits, controller, robot; "
        "format in docs/tasks.md)",
    )
    add_feedforward(r)
    add_scenario(r)
    r.add_argument(
        "--interface",
        default=None,
        choices=INTERFACES,
        help="override the interface of the task's controller configuration",
    )
    add_seed(r)
    r.add_argument(
        "--plant-seed",
        type=nonnegative_int,
        default=None,
        metavar="N",
        help="run draw N of the scenario's plant family (a job file's plant.draw replays the "
        "plant that job was scored on; default: the reference draw)",
    )
    r.add_argument(
        "--robot",
        help=f"shipped robot name ({', '.join(shipped_robots())}) or a URDF path "
        "(default: the task file's robot, else the task's own: `ffgym tasks`)",
    )
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.add_argument("--plot", metavar="FILE.png", help="joint errors and XY path plot")
    for name in ("physics-dt", "servo-dt", "ipo-dt"):
        r.add_argument(f"--{name}", type=float, default=None, help=f"override {name} (s)")
    r.add_argument("--waypoints", help="custom polyline 'x,y,z x,y,z ...' (m)")
    r.add_argument("--circle", help="custom circle 'cx,cy,cz,r[,nx,ny,nz]' (m)")
    r.add_argument("--blend", type=float, default=0.01, help="custom polyline blend radius (m)")
    r.add_argument("--speed", type=float, default=0.5, help="custom path speed (m/s)")
    rp = sub.add_parser("reproduce", help=HELP["reproduce"], description=HELP["reproduce"])
    rp.add_argument("name", choices=sorted(REPRODUCE))
    ex = sub.add_parser("experiment", help=HELP["experiment"], description=HELP["experiment"])
    ex.add_argument("name", nargs="?", choices=sorted(EXPERIMENTS))
    for name in DELEGATED:
        sub.add_parser(name, help=HELP[name], add_help=False)
    return p


def _cmd_experiments() -> int:
    width = max(map(len, EXPERIMENTS))
    for e in EXPERIMENTS.values():
        print(f"{e.name:<{width}}  {e.kind:<9}  {e.description}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    one_line_warnings()  # a warning is one line on the command line, never a source excerpt
    try:
        if argv and argv[0] in DELEGATED:
            return _delegate(DELEGATED[argv[0]], argv[1:])
        if len(argv) >= 2 and argv[0] == "reproduce" and argv[1] in REPRODUCE:
            return _delegate(REPRODUCE[argv[1]], argv[2:])
        if len(argv) >= 2 and argv[0] == "experiment" and not argv[1].startswith("-"):
            return _delegate(get_experiment(argv[1]).entry, argv[2:])
        args = build_parser().parse_args(argv)
        if args.cmd == "tasks":
            return _cmd_tasks(args)
        if args.cmd == "tuners":
            return _cmd_tuners(args)
        if args.cmd == "run":
            return _cmd_run(args)
        if args.cmd == "experiment":
            return _cmd_experiments()
        build_parser().print_help()
        return 2
    except FFGymError as e:
        print(f"ffgym: error: {e}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as e:  # an optional extra that is not installed
        if e.name is None or e.name.split(".")[0] in ("ffgym",):
            raise
        two = argv[:1] in (["reproduce"], ["experiment"])
        cmd = " ".join(["ffgym", *argv[:2]]) if two else f"ffgym {argv[0]}"
        print(f"ffgym: error: {missing_message(e.name, cmd)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ffgym: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
