"""``ffgym reproduce lange``: the second paper's Table 1 (and Fig. 5-7) on the simulated robot
(by default the paths' own robot, ``kr6``, the KR 6-class arm of the paper's KUKA KR 6/1).

Section 4's experiment: a universal FIR controller trained on ``lange-path2``; adapted
controllers trained on from it on ``lange-path1`` (four variants, the paper's stage order);
the learned commands of ``lange-path1`` executed directly (four variants). Every plant run of a
tuner is a counted trial of the one trial loop (:class:`ffgym.trials.TrialRunner`,
``runs_used``); evaluations use fresh noise seeds (not counted). The tuners learn from
measurements (encoder positions); Table 1 is printed in both views: the path errors as the paper
measured them (forward kinematics of the encoders) and on the true link motion.
Path errors are ``path_rms_mm`` and ``path_max_mm`` (perpendicular to the motion).

Paper (second): F. Lange and G. Hirzinger, "Adaptive minimization of the maximal path
deviations of industrial robots", European Control Conference (ECC), 1999.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ffgym.baselines.lange.learn import LangeConfig
from ffgym.baselines.lange.tuner import STAGES, LangeAdapted, LangeCommands, LangeUniversal
from ffgym.benchmarks.experiments.bands import lange_bands
from ffgym.cell import RobotCell
from ffgym.cliutil import (
    SERVO_FIELDS,
    Parser,
    add_plant_seed,
    add_quiet,
    add_scenario,
    add_seed,
    positive_float,
    positive_int,
    progress,
    servo_setting,
)
from ffgym.errors import FFGymError
from ffgym.metrics import path_max_mm, path_rms_mm
from ffgym.papers import SECOND_T1
from ffgym.record import FeedforwardSignals, MeasuredRun, RunRecord
from ffgym.tasks import get_task
from ffgym.tasks.geometry import Arc
from ffgym.trials import Refusal, Seeds, TrialRunner, evaluate, measured_run
from ffgym.tuning import TaskView, Tuner

PATH1, PATH2 = "lange-path1", "lange-path2"
VARIANTS = tuple(STAGES)  # rms-joint, max-joint, rms-path, max-path

PAPER = SECOND_T1  # Table 1 of the paper (mm): path 1 rms, max, path 2 rms, max


class _Campaign:
    """The tuners of the experiment, one after the other, through the one trial loop
    (:class:`~ffgym.trials.TrialRunner`): every trial is checked, counted and gets fresh noise
    (seed index = runs before it in the campaign); evaluations use the evaluation stream."""

    def __init__(
        self,
        scenario: str,
        seed: int,
        budget: int,
        robot: str | None = None,  # None: each task's own robot
        plant_seed: int | None = None,
        servo: Mapping[str, Any] | None = None,  # ControllerConfig fields (sensitivity runs)
        speed_scale: float = 1.0,  # both paths' motion this much faster in time (sensitivity)
        earlier: bool = False,  # the paths' earlier definitions (EARLIER_LANGE, ``-vff``)
    ) -> None:
        self.scenario, self.seed, self.budget, self.robot = scenario, seed, budget, robot
        self.plant_seed = plant_seed
        self.servo: dict[str, Any] = dict(servo or {})
        self.speed_scale = speed_scale
        self.earlier = earlier
        self.seeds = Seeds(seed)
        self.cells: dict[str, RobotCell] = {}
        self.runs = 0
        self.drives = 0

    def cell(self, task: str) -> RobotCell:
        if task not in self.cells:
            self.cells[task] = RobotCell.make(
                get_task(self.task_name(task)).time_scaled(self.speed_scale),
                self.scenario,
                robot=self.robot,
                plant_seed=self.plant_seed,
                **self.servo,
            )
        return self.cells[task]

    def task_name(self, task: str) -> str:
        """The named task run for ``task`` (PATH1, PATH2): its earlier definition if asked."""
        return f"{task}-vff" if self.earlier else task

    def view(self, task: str) -> TaskView:
        return TaskView.of(self.cell(task))

    def drive(self, tuner: Tuner, task: str) -> Tuner:
        runner = TrialRunner(
            cell_for=self.cell,
            task=task,
            budget=self.budget,
            objective="max_path_error",
            seeds=self.seeds,
            trial_tasks=(PATH2,) if task == PATH1 else (),
            offset=self.runs,
        )
        runner.drive(tuner, runner.context(tuner_seed=self.seed * 1000 + self.drives))
        self.runs += runner.used
        self.drives += 1
        return tuner

    def evaluate(self, task: str, ff: FeedforwardSignals | str, index: int) -> RunRecord:
        rec = evaluate(self.cell(task), ff, self.seeds.eval(index))
        if isinstance(rec, Refusal):
            raise FFGymError(f"the controller refused the feedforward on {task}: {rec.reason}")
        return rec


#: rows of Table 1: standard, universal, adapted and learned commands per variant
ROWS = 2 + 2 * len(VARIANTS)


def circle_radius_error_mm(rec: RunRecord | MeasuredRun) -> float:
    """Mean radial error on path 1's circle (mm; < 0: the circle is executed too small, as the
    paper's standard controller executed it): in-plane distance to the circle's centre minus
    its radius, over the samples whose desired point lies on the circle; the encoder view for a
    :class:`~ffgym.record.MeasuredRun`, the true motion for a run record."""
    arc = max(
        (s for s in get_task(PATH1).path.segments if isinstance(s, Arc)), key=lambda a: a.radius
    )
    c, n = np.asarray(arc.center), np.cross(arc.u, arc.v)

    def in_plane(p: np.ndarray) -> np.ndarray:
        d = p - c
        return np.linalg.norm(d - np.outer(d @ n, n), axis=1)

    on = (np.abs(in_plane(rec.tcp_d) - arc.radius) < 1e-6) & (np.abs((rec.tcp_d - c) @ n) < 1e-6)
    p = rec.tcp_encoder if isinstance(rec, MeasuredRun) else rec.tcp
    return float(np.mean(in_plane(p[on]) - arc.radius) * 1e3)


def paper_robot() -> str:
    """The robot the paper's paths are written for (``Task.robot``: the KR 6-class ``kr6``)."""
    return get_task(PATH1).robot


def reproduce(
    scenario: str = "default",
    seed: int = 0,
    budget: int = 60,
    learning: LangeConfig | None = None,
    robot: str | None = None,
    on_row: Callable[[], object] | None = None,
    plant_seed: int | None = None,
    servo: Mapping[str, Any] | None = None,
    speed_scale: float = 1.0,
    earlier: bool = False,
) -> tuple[list[dict[str, Any]], int, dict[str, RunRecord]]:
    """Rows of Table 1, the plant runs used by the tuners, and the path-1 records (plots).
    ``learning``: the tuners' learning parameters (None: :class:`LangeConfig`'s defaults);
    ``robot`` None: the paths' own robot (:func:`paper_robot`); ``on_row`` is called after each
    of the :data:`ROWS` rows (progress); ``servo``: controller fields set on both paths'
    controller (``--servo``, a sensitivity study; None: the paths' controller as shipped);
    ``speed_scale``: both paths' motion that much faster in time (:meth:`Task.time_scaled`);
    ``earlier``: the paths' earlier definitions (CHANGELOG.md) (``lange-path*-vff``: full speed, the
    KRC1 with velocity feedforward), which the sensitivity studies of docs/lange.md ran on."""
    cfg = learning or LangeConfig()
    h = _Campaign(
        scenario, seed, budget, robot or paper_robot(), plant_seed, servo, speed_scale, earlier
    )
    rows: list[dict[str, Any]] = []
    recs: dict[str, RunRecord] = {}

    def row(name: str, ff1: FeedforwardSignals | str, ff2: FeedforwardSignals | str | None) -> None:
        r1 = h.evaluate(PATH1, ff1, 0)
        recs[name] = r1
        r2 = h.evaluate(PATH2, ff2, 1) if ff2 is not None else None
        m1 = measured_run(r1, h.cell(PATH1))
        m2 = measured_run(r2, h.cell(PATH2)) if r2 else None
        p = PAPER[name]
        rows.append(
            {
                "controller": name,
                "path1_rms_mm": path_rms_mm(r1),
                "path1_max_mm": path_max_mm(r1),
                "path2_rms_mm": path_rms_mm(r2) if r2 else None,
                "path2_max_mm": path_max_mm(r2) if r2 else None,
                "paper_path1_rms_mm": p[0],
                "paper_path1_max_mm": p[1],
                "paper_path2_rms_mm": p[2],
                "paper_path2_max_mm": p[3],
                # as the paper measured: forward kinematics of the joint positions it logged
                "path1_rms_encoder_mm": path_rms_mm(m1),
                "path1_max_encoder_mm": path_max_mm(m1),
                "path2_rms_encoder_mm": path_rms_mm(m2) if m2 else None,
                "path2_max_encoder_mm": path_max_mm(m2) if m2 else None,
                "path1_circle_radius_error_encoder_mm": circle_radius_error_mm(m1),
                "path1_circle_radius_error_mm": circle_radius_error_mm(r1),
                "fault": r1.fault or (r2.fault if r2 else None),
            }
        )
        if on_row is not None:
            on_row()

    row("standard", "standard", "standard")
    uni = h.drive(LangeUniversal(cfg), PATH2)
    assert isinstance(uni, LangeUniversal)
    row("universal", uni.feedforward(h.view(PATH1)), uni.feedforward(h.view(PATH2)))
    trained = uni.universal()
    for v in VARIANTS:
        ad = h.drive(LangeAdapted(v, universal=trained, config=cfg), PATH1)
        row(f"adapted-{v}", ad.feedforward(h.view(PATH1)), ad.feedforward(h.view(PATH2)))
    # the learned commands reuse the identified coarse model (Fig. 3: one model, two learners)
    for v in VARIANTS:
        cm = h.drive(LangeCommands(v, model=trained.model, config=cfg), PATH1)
        row(f"commands-{v}", cm.feedforward(h.view(PATH1)), None)
    return rows, h.runs, recs


#: the FIR structures of ``--fir-fit``: (name, future increments, past increments)
FIR_FITS: tuple[tuple[str, int, int], ...] = (
    ("Eq. 4 + 6: 15 future increments", 15, 0),
    ("30 future increments", 30, 0),
    ("15 future + 15 past increments", 15, 15),
)


def fir_fit(
    scenario: str = "default",
    seed: int = 0,
    learning: LangeConfig | None = None,
    robot: str | None = None,
    plant_seed: int | None = None,
    servo: Mapping[str, Any] | None = None,
    earlier: bool = False,
) -> dict[str, Any]:
    """What the paper's FIR structure can represent at best: the learned commands of path 1
    (rms-joint stages, from the universal controller's model) fitted by least squares with
    the features of Eq. 4 + 6 (each motor's own and its wrist couplings' increments), in
    sample, then executed; beside it the same fit with more future or with past increments.
    A development check of the analysis in docs/lange.md; its runs are not Table 1's."""
    from ffgym.baselines.lange.learn import MotorFrame
    from ffgym.parametrizations.fir import coupled_axes

    h = _Campaign(scenario, seed, 60, robot or paper_robot(), plant_seed, servo, earlier=earlier)
    cfg = learning or LangeConfig()
    uni = h.drive(LangeUniversal(cfg), PATH2)
    assert isinstance(uni, LangeUniversal)
    model = uni.universal().model
    cm = h.drive(LangeCommands("rms-joint", model=model, config=cfg), PATH1)
    assert isinstance(cm, LangeCommands) and cm.dtheta is not None
    target = cm.dtheta  # theta_c* - theta_d at the knots (motor rad)
    frame = MotorFrame(h.view(PATH1))
    theta = frame.ref.q @ frame.G.T
    k, last, every = frame.knots, frame.ref.n_samples - 1, h.cell(PATH1).controller.ipo_every
    pairs = coupled_axes(h.cell(PATH1).robot.drives.coupling)

    def executed(name: str, d: np.ndarray, unexplained: list[float] | None) -> dict[str, Any]:
        rec = h.evaluate(PATH1, frame.signals(d), 0)
        enc = measured_run(rec, h.cell(PATH1))
        return {
            "fit": name,
            "unexplained_pct": unexplained,
            "path1_rms_encoder_mm": path_rms_mm(enc),
            "path1_max_encoder_mm": path_max_mm(enc),
            "path1_rms_mm": path_rms_mm(rec),
            "path1_max_mm": path_max_mm(rec),
        }

    rows = [executed("standard", np.zeros_like(target), None)]
    rows.append(executed("learned commands (rms-joint)", target, None))
    for name, ahead, past in FIR_FITS:
        fit, unexplained = np.zeros_like(target), []
        steps = [*range(1, ahead + 1), *(-i for i in range(1, past + 1))]
        for j in range(target.shape[1]):
            sources = [j] + [j1 - 1 for jj, j1 in pairs if jj - 1 == j]
            H = np.stack(
                [
                    theta[np.clip(k + every * i, 0, last), s] - theta[k, s]
                    for s in sources
                    for i in steps
                ],
                axis=1,
            )
            w, *_ = np.linalg.lstsq(H, target[:, j], rcond=None)
            fit[:, j] = H @ w
            unexplained.append(
                float(100 * np.linalg.norm(target[:, j] - fit[:, j]) / np.linalg.norm(target[:, j]))
            )
        rows.append(executed(name, fit, unexplained))
    return {
        "robot": h.robot,
        "scenario": scenario,
        "servo": h.servo,
        **({"paths": "earlier"} if earlier else {}),
        "rows": rows,
        "runs_used": h.runs,
    }


def format_fir_fit(r: dict[str, Any]) -> str:
    """The ``--fir-fit`` table from its ``--json`` result."""
    lines = [
        f"in-sample least-squares FIR fits of the learned commands of path 1 on {r['robot']}, "
        f"scenario {r['scenario']}",
        f"{'':36s} {'encoder rms':>11s} {'max':>6s} {'true rms':>9s} {'max':>6s}  "
        "unexplained per axis",
    ]
    for row in r["rows"]:
        un = row["unexplained_pct"]
        lines.append(
            f"{row['fit']:36s} {row['path1_rms_encoder_mm']:11.3f} "
            f"{row['path1_max_encoder_mm']:6.3f} {row['path1_rms_mm']:9.3f} "
            f"{row['path1_max_mm']:6.3f}  "
            + ("-" if un is None else " ".join(f"{x:.0f}%" for x in un))
        )
    return "\n".join(lines)


def _fmt(x: float | None) -> str:
    return "    -" if x is None else f"{x:6.3f}"


#: the two views of Table 1: as the paper measured (joint encoders, nominal forward
#: kinematics) and the true motion of the links (what the leaderboard scores)
VIEWS: dict[str, str] = {
    "encoder": "encoder view (the paper's measurement: forward kinematics of the joint encoders)",
    "true": "true motion (the links, gear deflection included)",
}


def table(rows: list[dict[str, Any]], view: str = "true") -> str:
    """Table 1 in one view (:data:`VIEWS`); rows without encoder values show the true ones."""
    suffix = "_encoder_mm" if view == "encoder" else "_mm"
    head = (
        f"{'controller':20s} | {'path 1 rms':>17s} | {'path 1 max':>17s} | "
        f"{'path 2 rms':>17s} | {'path 2 max':>17s}\n{'':20s} | "
        + " | ".join(["   ours   paper"] * 4).replace("   ours", "  ours ")
        + "   (mm)"
    )
    lines = [head]
    for r in rows:
        cells = []
        for key in ("path1_rms", "path1_max", "path2_rms", "path2_max"):
            ours = r.get(key + suffix, r[key + "_mm"])
            cells.append(f"{_fmt(ours)}  {_fmt(r['paper_' + key + '_mm'])}")
        lines.append(f"{r['controller']:20s} | " + " | ".join(f"{c:>17s}" for c in cells))
    return "\n".join(lines)


def format_text(r: dict[str, Any]) -> str:
    """Table 1 of ``ffgym reproduce lange`` from its ``--json`` result: both views."""
    robot = f" on {r['robot']}" if r.get("robot") else ""
    blocks = [
        f"Table 1{robot}, {title}:\n{table(r['rows'], view)}" for view, title in VIEWS.items()
    ]
    return "\n\n".join(blocks) + f"\n\nplant runs used by the tuners: {r['runs_used']}"


def plot(recs: dict[str, RunRecord], out: Path) -> list[Path]:
    """XY plots of the critical part of path 1 (its circle) like the paper's Fig. 5-7, with the
    path error magnified."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    figs = {
        "fig5_standard.png": ("standard",),
        "fig6_feedforward.png": ("universal", "adapted-max-path"),
        "fig7_commands.png": ("commands-rms-joint", "commands-max-path"),
    }
    ref = recs["standard"].reference
    # the critical part: the loop of path 1 (desired TCP on its circle, centre and radius of
    # ffgym.tasks.catalogue._lange_path1)
    centre, radius = np.array([1.05, 0.12, 0.5]), 0.12
    on_loop = np.abs(np.linalg.norm(ref.tcp - centre, axis=1) - radius) < 1e-6
    geo = ref.geometry[np.abs(np.linalg.norm(ref.geometry - centre, axis=1) - radius) < 1e-6]
    paths = []
    for fname, names in figs.items():
        fig, ax = plt.subplots(figsize=(6, 6), constrained_layout=True)
        e_ps = {}
        for name in names:
            r = recs[name]
            e = r.tcp - r.tcp_d
            t = r.tangent
            e_ps[name] = e - np.einsum("ij,ij->i", e, t)[:, None] * t  # path error only
        # one round magnification per figure: the largest shown error ~ a quarter of the radius
        worst = max(np.linalg.norm(v[on_loop[: len(v)]], axis=1).max() for v in e_ps.values())
        raw = 0.25 * radius / max(worst, 1e-9)
        decade = 10 ** np.floor(np.log10(raw))
        mag = float(max(f * decade for f in (1, 2, 5) if f * decade <= raw))
        ax.plot(geo[:, 0] * 1e3, geo[:, 1] * 1e3, "k-", lw=1.0, label="desired")
        for (name, e_p), style in zip(e_ps.items(), ("-", "--")):
            r = recs[name]
            sel = on_loop[: r.n_samples]
            p = (r.tcp_d + mag * e_p)[sel] * 1e3
            ax.plot(
                p[:, 0],
                p[:, 1],
                style,
                lw=1.2,
                label=f"{name} (path error x{mag:g}, max {path_max_mm(r):.2f} mm)",
            )
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_title(f"lange-path1, critical part ({fname.split('_')[0]} of the paper)")
        ax.legend(fontsize=7, loc="lower left")
        fig.savefig(out / fname, dpi=110)
        plt.close(fig)
        paths.append(out / fname)
    return paths


def main(argv: Sequence[str] | None = None) -> int:
    ap = Parser(
        prog="ffgym reproduce lange",
        description='Lange and Hirzinger, "Adaptive minimization of the maximal path '
        'deviations of industrial robots" (ECC 1999): Table 1 and Fig. 5-7',
    )
    ap.add_argument("--json", action="store_true", help="print the rows as JSON")
    ap.add_argument("--plot", metavar="DIR", help="write the XY plots of path 1 (Fig. 5-7)")
    add_scenario(ap)
    add_plant_seed(ap)
    add_seed(ap, "campaign seed (>= 0)")
    ap.add_argument(
        "--stage-runs",
        type=positive_int,
        default=LangeConfig.stage_runs,
        help="cap on the runs of one learning stage (default %(default)s)",
    )
    ap.add_argument(
        "--smooth-factor",
        type=positive_float,
        default=LangeConfig.smooth_factor,
        help="smoothing of the learned commands: prior std of the change between neighbouring "
        "corrections, in units of the axis' rms error (default %(default)s; smaller = smoother)",
    )
    ap.add_argument(
        "--couplings",
        choices=("wrist", "all"),
        default="wrist",
        help="Eq. 6 couplings of the FIR controllers: the paper's wrist terms, or all",
    )
    ap.add_argument(
        "--robot",
        default=None,
        help="a shipped robot name or a URDF path (default: the paths' robot, kr6)",
    )
    ap.add_argument(
        "--fir-fit",
        action="store_true",
        help="instead of Table 1: the best the FIR structure can do on path 1 (in-sample fits)",
    )
    ap.add_argument(
        "--servo",
        metavar="FIELD=VALUE",
        type=servo_setting,
        action="append",
        default=[],
        help="set a servo-tuning field of the paths' controller (krc1; krc1-vff with --earlier-paths) for a sensitivity study: "
        f"{', '.join(SERVO_FIELDS)}; per-joint fields take one number or one per joint "
        "(e.g. integral_corner_ratio=0.05, kp=18,18,18,21,21,21); repeatable",
    )
    ap.add_argument(
        "--speed-scale",
        type=positive_float,
        default=1.0,
        metavar="F",
        help="run both paths F times as fast in time (speed x F, accelerations x F^2, jerk x "
        "F^3; the paper gives no speed: a sensitivity study; default 1, not with --fir-fit)",
    )
    ap.add_argument(
        "--earlier-paths",
        action="store_true",
        help="run the paths' definitions before ffgym 0.4 (lange-path1-vff, lange-path2-vff: "
        "1.2 and 1.0 m/s on the KRC1 with velocity feedforward), as the sensitivity studies did",
    )
    add_quiet(ap)
    args = ap.parse_args(list(argv) if argv is not None else None)
    if args.fir_fit and args.speed_scale != 1.0:
        ap.error("--speed-scale is not available with --fir-fit")
    robot = args.robot or paper_robot()
    learning = LangeConfig(
        stage_runs=args.stage_runs, smooth_factor=args.smooth_factor, couplings=args.couplings
    )
    servo = dict(args.servo)
    if args.fir_fit:
        fits = fir_fit(
            args.scenario, args.seed, learning, robot, args.plant_seed, servo, args.earlier_paths
        )
        print(json.dumps(fits, indent=1) if args.json else format_fir_fit(fits))
        return 0
    t0 = time.perf_counter()
    with progress(ROWS, "reproduce lange", args.quiet, unit="row") as bar:
        rows, runs, recs = reproduce(
            args.scenario,
            args.seed,
            learning=learning,
            robot=robot,
            on_row=bar.update,
            plant_seed=args.plant_seed,
            servo=servo,
            speed_scale=args.speed_scale,
            earlier=args.earlier_paths,
        )
    wall = time.perf_counter() - t0
    if args.json:
        out = {
            "robot": robot,
            "plant_seed": args.plant_seed,
            "servo": servo,
            **({"speed_scale": args.speed_scale} if args.speed_scale != 1.0 else {}),
            **({"paths": "earlier"} if args.earlier_paths else {}),
            "rows": rows,
            "runs_used": runs,
            "wall_s": round(wall, 1),
        }
        out["bands"] = lange_bands(rows)
        print(json.dumps(out, indent=1))
    else:
        print(format_text({"robot": robot, "rows": rows, "runs_used": runs}))
        print(f"wall time {wall:.0f} s")
    if args.plot:
        for p in plot(recs, Path(args.plot)):
            print(f"wrote {p}", file=sys.stderr if args.json else sys.stdout)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
