"""The papers' blocks: the calibration table against the papers, the headline numbers, the
first and third reproduce commands' tables and studies, and the band table with its ablation,
plant draws and step-size convergence (all but the calibration from the committed
``docs/results/*.json``; the second paper's page: :mod:`ffgym.docfigures.lange`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ffgym.docfigures.common import Repo, fenced
from ffgym.papers import FIRST_T4

#: (task, feedforward) rows of the calibration table
CALIBRATION_ROWS: tuple[tuple[str, str], ...] = (
    ("linear", "none"),
    ("linear", "standard"),
    ("linear", "model"),
    ("circle", "standard"),
    ("circle", "model"),
    ("circle-h40-0.6", "standard"),
    ("circle-v30-0.6", "standard"),
    ("circle-v40-0.3", "standard"),
    ("lange-path1", "standard"),
    ("lange-path2", "standard"),
)


def _metrics(task: str, feedforward: str, scenario: str = "default") -> dict[str, Any]:
    from ffgym.cell import RobotCell
    from ffgym.metrics import all_metrics

    return all_metrics(RobotCell.make(task, scenario).run(feedforward, seed=0))


def _j13(m: dict[str, Any]) -> float:
    return float(np.sqrt(np.mean(np.square(m["joint_rmse_mrad"][:3]))))


def calibration_block(repo: Repo) -> str:
    """The calibration table and the checks under it (default scenario, seed 0)."""
    rows = {(t, f): _metrics(t, f) for t, f in CALIBRATION_ROWS}
    lines = [
        "| task | feedforward | J1-3 RMSE | rmse (all joints) | cart mean | cart max | "
        "path rms | path max |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for (t, f), m in rows.items():
        vals = [_j13(m), m["rmse"], m["cart_mean_mm"], m["cart_max_mm"]]
        vals += [m["path_rms_mm"], m["path_max_mm"]]
        lines.append(f"| {t} | {f} | " + " | ".join(f"{v:.2f}" for v in vals) + " |")
    lin = rows[("linear", "standard")]
    per_joint = lin["joint_rmse_mrad"]
    ratio = rows[("linear", "none")]["rmse"] / lin["rmse"]
    ideal_std = _metrics("linear", "standard", "ideal")["rmse"]
    ideal_model = _metrics("linear", "model", "ideal")["rmse"]
    h40 = rows[("circle-h40-0.6", "standard")]
    v30 = rows[("circle-v30-0.6", "standard")]
    v40 = rows[("circle-v40-0.3", "standard")]
    p1 = rows[("lange-path1", "standard")]
    lines += [
        "",
        f"Against the papers: linear joint RMSE {min(per_joint):.1f}-{max(per_joint):.1f} mrad "
        "per joint (first paper, Table 3: 1.1-2.9); circle-h40-0.6 d_mean "
        f"{h40['cart_mean_mm']:.2f} mm (third paper, Table 2: 1.42 mm), circle-v30-0.6 "
        f"{v30['cart_mean_mm']:.2f} mm (1.02), circle-v40-0.3 {v40['cart_mean_mm']:.2f} mm "
        f"(0.26); lange-path1 max path error {p1['path_max_mm']:.2f} mm (second paper, Table 1: "
        f"5.37). `none` / `standard` on linear (objective `rmse`) = {ratio:.1f}x. Wiring: in the "
        f"`ideal` scenario `model` gives {ideal_model:.4f} mrad against `standard` "
        f"{ideal_std:.2f} mrad on linear ({ideal_std / ideal_model:.0f}x).",
    ]
    return "\n".join(lines)


def _cut(values: Sequence[float]) -> str:
    """Reductions in % as the papers print them ("-60 to -81"): the change of the error."""
    lo, hi = min(values), max(values)
    return f"{-lo:+.0f} to {-hi:+.0f}"  # a negative reduction (a larger error) prints as +


def reproduce_block(repo: Repo) -> str:
    """The headline numbers of the three reproduce commands (from ``docs/results/*.json``)."""
    x = repo.load("xgboost-ilc")
    p = repo.load("pre-compensation")
    lg = repo.load("lange")
    res = x["torque_residual_reduction_pct"]
    lin = x["joint_rmse_reduction_pct_linear"]
    cir = x["joint_rmse_reduction_pct_circle"]
    it_l, it_c = x["iterations_linear"], x["iterations_circle"]
    cases = {c["case"]: c for c in p["cases"]}
    h40 = cases["circle-h40-0.6"]
    rows = {r["controller"]: r for r in lg["rows"]}
    best_adapted = min(
        (r for k, r in rows.items() if k.startswith("adapted")), key=lambda r: r["path1_max_mm"]
    )
    best_cmd = min(
        (r for k, r in rows.items() if k.startswith("commands")), key=lambda r: r["path1_max_mm"]
    )
    return "\n".join(
        [
            "| command | our result (default scenario, seed 0) | paper |",
            "|---|---|---|",
            "| `ffgym reproduce xgboost-ilc` | Table 2: torque residual RMSE "
            f"{_cut(res)} % per joint; Table 3: joint RMSE {_cut(lin)} % (linear), "
            f"{_cut(cir)} % (circle) against the nominal-torque-feedforward start, in "
            f"{it_l['torque']}+{it_l['velocity']} / {it_c['torque']}+{it_c['velocity']} "
            "iterations | -78 to -94 %; -60 to -81 % / -21 to -44 %; 2+2 / 1+2 |",
            "| `ffgym reproduce pre-compensation` | 40 cm circle at 0.6 m/s: d_mean "
            f"{h40['d_mean_without_mm']:.2f} -> {h40['d_mean_with_mm']:.3f} mm, d_max "
            f"{h40['d_max_without_mm']:.2f} -> {h40['d_max_with_mm']:.2f} mm; "
            f"{p['runs_used']} runs | 1.42 -> 0.25 mm, 2.01 -> 0.45 mm |",
            "| `ffgym reproduce lange` | path 1 max path error: standard "
            f"{rows['standard']['path1_max_mm']:.2f}, universal "
            f"{rows['universal']['path1_max_mm']:.2f}, best adapted "
            f"{best_adapted['path1_max_mm']:.2f} ({best_adapted['controller']}), best learned "
            f"commands {best_cmd['path1_max_mm']:.2f} mm ({best_cmd['controller']}); "
            f"{lg['runs_used']} runs | 5.37, 1.37, 0.62, 0.12 mm |",
        ]
    )


def xgboost_ilc_tables_block(repo: Repo) -> str:
    """``ffgym reproduce xgboost-ilc`` tables, from ``docs/results/xgboost-ilc.json``."""
    from ffgym.benchmarks.experiments.reproduce_xgboost_ilc import format_tables

    return fenced(format_tables(repo.load("xgboost-ilc")))


def precomp_tables_block(repo: Repo) -> str:
    """``ffgym reproduce pre-compensation`` tables, from ``docs/results/pre-compensation.json``."""
    from ffgym.benchmarks.experiments.reproduce_precomp import format_text

    return fenced(format_text(repo.load("pre-compensation")))


#: the path-profile study of docs/xgboost_ilc.md (``ffgym reproduce xgboost-ilc --earlier-paths
#: --json --accel A --jerk J``; the profile is read from each file): the files of docs/results,
#: ``xgboost-ilc-earlier`` = the paths in their earlier definition (CHANGELOG.md)
XGBOOST_PROFILE: tuple[str, ...] = (
    "xgboost-ilc-profile-7.5",
    "xgboost-ilc-profile-10",
    "xgboost-ilc-earlier",
    "xgboost-ilc-profile-15",
    "xgboost-ilc-profile-20",
    "xgboost-ilc-circle-12",
    "xgboost-ilc-circle-5",
)


def xgboost_profile_block(repo: Repo) -> str:
    """Per path profile of the first paper's two tasks in their earlier definition (CHANGELOG.md):
    the line's Table 4 from the encoders (before / after), the circle's speed, and the band rows of
    both tasks (gains, starting points in band)."""
    return _profile_table(
        repo, XGBOOST_PROFILE, "xgboost-ilc-earlier", "ffgym 0.4's paths", "circle-v2"
    )


def _profile_table(
    repo: Repo, names: Sequence[str], shipped_name: str, label: str, circle_task: str
) -> str:
    """One row per committed ``ffgym reproduce xgboost-ilc`` output of ``names`` (``shipped_name``
    marked ``label``), after the paper's row."""
    import dataclasses

    from ffgym.tasks import get_task

    p4 = FIRST_T4["linear"]
    circle = get_task(circle_task)
    paper = {b["case"]: b["paper_ratio"] for b in repo.load("xgboost-ilc")["bands"]}

    def paper_gain(task: str) -> float:
        return float(paper[f"first, {task}, RMS-over-joints RMSE ratio"])

    lines = [
        "| accel (m/s^2) / jerk (m/s^3) / lateral accel (m/s^2) | line mean before / after (mm) "
        "| line max before / after (mm) | line gain | circle speed (m/s) | circle gain "
        "| starting points in band: line, circle (of 6 each) |",
        "|---|---|---|---|---|---|---|",
        f"| paper (not given) | {p4['mean'][0]:.2f} / {p4['mean'][1]:.2f} "
        f"| {p4['max'][0]:.2f} / {p4['max'][1]:.2f} | {paper_gain('linear'):.2f}x "
        f"| {circle.speed:g} | {paper_gain('circle'):.2f}x | |",
    ]
    for name in names:
        d = repo.load(name)
        prof = d["profile"]["circle"]
        band = {b["case"]: b for b in d["bands"]}

        def g(task: str) -> str:
            b = band[f"first, {task}, RMS-over-joints RMSE ratio"]
            return f"{b['ratio']:.2f}x" + ("" if b["ok"] else "*")

        def starts(task: str) -> int:
            return sum(b["ok"] for c, b in band.items() if c.startswith(f"first, {task}, nominal"))

        mean = [d[f"cart_mean_{k}_encoder_mm"]["linear"] for k in ("model", "tuned")]
        mx = [d[f"cart_max_{k}_encoder_mm"]["linear"] for k in ("model", "tuned")]
        # the circle's attained speed: what the path planner makes of the profile
        motion = dataclasses.replace(circle, **prof).motion(0.001)
        speed = float(motion.sd.max())
        shipped = f" ({label})" if name == shipped_name else ""
        lines.append(
            f"| {prof['accel']:g} / {prof['jerk']:g} / {prof['lateral_accel']:g}{shipped} "
            f"| {mean[0]:.2f} / {mean[1]:.2f} | {mx[0]:.2f} / {mx[1]:.2f} | {g('linear')} "
            f"| {speed:.2f} | {g('circle')} | {starts('linear')}, {starts('circle')} |"
        )
    return "\n".join(lines)


#: the profile rule re-applied on the calibrated paths (``ffgym reproduce xgboost-ilc --json
#: --accel A --jerk J``): ``xgboost-ilc`` = the tasks
XGBOOST_CALIBRATED_PROFILE: tuple[str, ...] = (
    "xgboost-ilc-calibrated-profile-12.5",
    "xgboost-ilc-calibrated-profile-14",
    "xgboost-ilc-calibrated-profile-15",
    "xgboost-ilc",
    "xgboost-ilc-calibrated-profile-17.5",
)


#: the "calibrate the starting points instead" runs of docs/xgboost_ilc.md (``ffgym reproduce
#: xgboost-ilc --earlier-paths --json --tool ... [--lateral-accel L]``; the settings are read
#: from each file)
XGBOOST_TOOL: tuple[str, ...] = (
    "xgboost-ilc-earlier",
    "xgboost-ilc-tool-best-line",
    "xgboost-ilc-tool-best-line-circle-12",
    "xgboost-ilc-tool-best",
    "xgboost-ilc-tool-best-circle-12",
)


def xgboost_orientation_block(repo: Repo) -> str:
    """The first paper's starting points over the tool-orientation grid (per joint: the
    shipped orientation, the smallest and largest over the grid, the grid's best), then the
    band rows of the first paper with the best orientations, with and without a slower
    circle."""
    grid = repo.load("xgboost-ilc-orientations")
    joints = " | ".join(f"J{j}" for j in range(1, 7))
    lines = [
        f"| path: nominal-ff RMSE / paper's (window 0.5-2) | {joints} | in the window |",
        "|---|" + "---|" * 7,
    ]
    for path, d in grid["paths"].items():
        b = d["best"]
        rows = (
            (
                f"paths' orientation ({d['shipped']['tilt']:g}, {d['shipped']['pitch']:g})",
                d["shipped"]["ratio"],
                d["shipped"]["in"],
            ),
            (f"smallest over {d['reachable']} orientations", d["min"], None),
            (f"largest over {d['reachable']} orientations", d["max"], None),
            (f"best: ({b['tilt']:g}, {b['pitch']:g})", b["ratio"], b["in"]),
        )
        for label, ratio, n_in in rows:
            cells = " | ".join(f"{x:.2f}" for x in ratio)
            lines.append(f"| {path}, {label} | {cells} | {'' if n_in is None else n_in} |")
    earlier = repo.load("xgboost-ilc-earlier")["profile"]["circle"]["lateral_accel"]
    lines += ["", *_first_rows(repo, [(n, None) for n in XGBOOST_TOOL], earlier)]
    return "\n".join(lines)


def _first_rows(repo: Repo, runs: list[tuple[str, str | None]], lateral: float) -> list[str]:
    """A table of the first paper's band rows, one row per committed ``ffgym reproduce
    xgboost-ilc`` output (``runs``: file, label; None: its options), with the other two
    papers' rows as committed added up; ``lateral``: the circle's lateral acceleration the
    options are relative to."""
    lines = [
        "| `ffgym reproduce xgboost-ilc` | gain rows in band (of 8) | starting points in band "
        "(of 12) | line gain | circle gain | torque residual reduction J4 / J5 (%) "
        "| all three papers: gain rows (of 17), starting points (of 13) |",
        "|---|---|---|---|---|---|---|",
    ]
    # the other papers' rows as committed (their reproduce runs do not depend on these tasks)
    others = [x for n in ("lange", "pre-compensation") for x in repo.load(n)["bands"]]
    other_gains = sum(x["ok"] for x in others if "standard path rms" not in x["case"])
    other_starts = sum(x["ok"] for x in others if "standard path rms" in x["case"])
    n_gains = sum("standard path rms" not in x["case"] for x in others)
    for name, label in runs:
        d = repo.load(name)
        band = {x["case"]: x for x in d["bands"]}
        args = " ".join(f"`--tool {t}={a:g},{b:g}`" for t, (a, b) in d.get("tool", {}).items())
        lat = d["profile"]["circle"]["lateral_accel"]
        if lat != lateral:
            args += f" `--lateral-accel {lat:g}`"
        if label is None:
            label = args or "(ffgym 0.4's paths)"

        def g(case: str, fmt: str = "{:.2f}x") -> str:
            x = band[case]
            return fmt.format(x["ratio"]) + ("" if x["ok"] else "*")

        gains = [x for c, x in band.items() if "nominal-ff" not in c]
        starts = [x for c, x in band.items() if "nominal-ff" in c]
        lines.append(
            f"| {label} | {sum(x['ok'] for x in gains)} "
            f"| {sum(x['ok'] for x in starts)} "
            f"| {g('first, linear, RMS-over-joints RMSE ratio')} "
            f"| {g('first, circle, RMS-over-joints RMSE ratio')} "
            f"| {g('first, torque residual reduction J4 (%)', '{:.1f}')} / "
            f"{g('first, torque residual reduction J5 (%)', '{:.1f}')} "
            f"| {sum(x['ok'] for x in gains) + other_gains} of {len(gains) + n_gains}, "
            f"{sum(x['ok'] for x in starts) + other_starts} of {len(starts) + len(others) - n_gains} |"
        )
    return lines


def xgboost_calibration_block(repo: Repo) -> str:
    """The first paper's circle over speed and place (the placement sweep: per lateral
    acceleration its best centre), the line's best orientation on the calibrated profile, then
    the band rows before and after the calibration."""
    place = repo.load("xgboost-ilc-placement")
    joints = " | ".join(f"J{j}" for j in range(1, 7))
    lines = [
        f"| circle: lateral accel (m/s^2) / speed (m/s) | best centre x, z (m) | {joints} "
        "| in the window |",
        "|---|---|" + "---|" * 7,
    ]
    pick = place["pick"]
    for a, b in place["best_per_lateral_accel"].items():
        v = (float(a) * place["radius_m"]) ** 0.5
        mark = " (the pick)" if pick is not None and b == pick else ""
        cells = " | ".join(f"{x:.2f}" for x in b["ratio"])
        lines.append(
            f"| {float(a):g} / {v:.2f}{mark} | {b['x']:.2f}, {b['z']:.2f} | {cells} | {b['in']} |"
        )
    line = repo.load("xgboost-ilc-orientations-calibrated")["paths"]["linear"]
    mine, best = line["shipped"], line["best"]
    lines += [
        "",
        f"| line, on the calibrated profile: orientation | {joints} | in the window |",
        "|---|" + "---|" * 7,
    ]
    for label, p in (
        (f"the line's ({mine['tilt']:g}, {mine['pitch']:g})", mine),
        (f"best of {line['reachable']}: ({best['tilt']:g}, {best['pitch']:g})", best),
    ):
        cells = " | ".join(f"{x:.2f}" for x in p["ratio"])
        lines.append(f"| {label} | {cells} | {p['in']} |")
    earlier = repo.load("xgboost-ilc-earlier")["profile"]["circle"]["lateral_accel"]
    rows: list[tuple[str, str | None]] = [
        ("xgboost-ilc-earlier", "ffgym 0.4's paths"),
        ("xgboost-ilc", "the paths (ffgym 0.5)"),
    ]
    profile = _profile_table(repo, XGBOOST_CALIBRATED_PROFILE, "xgboost-ilc", "the tasks", "circle")
    return "\n".join([profile, "", *lines, "", *_first_rows(repo, rows, earlier)])


def _in_band(bands: list[dict[str, Any]]) -> tuple[tuple[int, int], tuple[int, int]]:
    """(in band, total) of the gain rows and of the starting-point ("/ paper") rows."""
    starts = [b for b in bands if "/ paper" in b["case"]]
    gains = [b for b in bands if "/ paper" not in b["case"]]
    return (sum(b["ok"] for b in gains), len(gains)), (sum(b["ok"] for b in starts), len(starts))


def _all_bands(repo: Repo) -> list[dict[str, Any]]:
    return [
        b for name in ("xgboost-ilc", "pre-compensation", "lange") for b in repo.load(name)["bands"]
    ]


def bands_block(repo: Repo) -> str:
    """The band table: the ``bands`` of the three committed reproduce outputs."""
    from ffgym.benchmarks.experiments.bands import format_table

    bands = _all_bands(repo)
    (ok, n_gains), (ok_starts, n_starts) = _in_band(bands)
    return (
        format_table(bands) + f"\n\n{ok} of {n_gains} gain rows and {ok_starts} of "
        f"{n_starts} starting-point rows in band."
    )


def _bandvalue_range(b: dict[str, Any]) -> str:
    return f"{b['low']:.2f}-" + ("" if b["high"] is None else f"{b['high']:.2f}")


def bands_summary_block(repo: Repo) -> str:
    """One line per paper: its gain rows in band, and the misses with their bands."""
    lines = []
    for name in ("xgboost-ilc", "pre-compensation", "lange"):
        bands = [b for b in repo.load(name)["bands"] if "/ paper" not in b["case"]]
        miss = [
            f"{b['case'].split(', ', 1)[1]} {b['ratio']:.2f} (band {_bandvalue_range(b)})"
            for b in bands
            if not b["ok"]
        ]
        ok = sum(b["ok"] for b in bands)
        line = f"- `ffgym reproduce {name}`: {ok} of {len(bands)} gain ratios in band"
        lines.append(line + (f"; missed: {'; '.join(miss)}." if miss else "."))
    return "\n".join(lines)


def ablation_block(repo: Repo) -> str:
    """The ablation table, from ``docs/results/ablation.json``
    (``python -m ffgym.benchmarks.experiments.bands --ablation --json``)."""
    from ffgym.benchmarks.experiments.bands import format_ablation

    ab = repo.load("ablation")
    return format_ablation(ab) + (
        f"\n\nScenario `{ab['base']}`, seed {ab['seed']}; {ab['wall_s'] / 60:.0f} min of wall time."
    )


def draws_block(repo: Repo) -> str:
    """The band table on several plant draws, from ``docs/results/bands-draws.json``
    (``python -m ffgym.benchmarks.experiments.bands --plant-seeds 1,2,3 --json``)."""
    from ffgym.benchmarks.experiments.bands import format_draws

    d = repo.load("bands-draws")
    counts = []
    for name, bands in d["table"].items():
        (ok, n_gains), (ok_starts, n_starts) = _in_band(bands)
        counts.append(
            f"{name}: {ok} of {n_gains} gain rows, {ok_starts} of {n_starts} starting points"
        )
    note = f"\n\n{d['note']}." if d.get("note") else ""
    return (
        format_draws(d) + f"\n\nScenario `{d['base']}`, seed {d['seed']}, plant draws "
        f"{', '.join(map(str, d['plant_seeds']))} beside the reference draw. In band: "
        + "; ".join(counts)
        + "."
        + note
    )


def convergence_block(repo: Repo) -> str:
    """Worst metric change when the physics step is halved, default and default-v1
    (``python -m ffgym.benchmarks.experiments.bands --convergence [--scenario default-v1] --json``)."""
    a, b = repo.load("convergence-default"), repo.load("convergence-default-v1")
    rows_b = {(r["task"], r["substeps"]): r for r in b["rows"]}
    lines = [
        "| task | physics steps per servo cycle | default: worst change when halved | "
        "default-v1: worst change |",
        "|---|---|---|---|",
    ]
    for r in a["rows"]:
        rb = rows_b[(r["task"], r["substeps"])]
        lines.append(
            f"| {r['task']} | {r['substeps']} ({1e3 * r['physics_dt']:.3f} ms) | "
            f"{100 * r['worst_change']:.2f} % | {100 * rb['worst_change']:.2f} % |"
        )
    return "\n".join(lines)
