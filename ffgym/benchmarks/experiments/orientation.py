"""The first paper's starting points over tool orientations (issue 20).

    python -m ffgym.benchmarks.experiments.orientation [--step 15] [--limit 60] [--json]
        [--earlier-paths]

The paper gives neither path's tool orientation; the circle uses the robot's (``ffr14``:
pointing down, tilted 25 deg about world x), the line the one this sweep
picks (``FIRST_LINE_TOOL``; ``--earlier-paths``: the paths in their earlier definition
(CHANGELOG.md), both on the robot's). For each path (``linear``, ``circle``) and each orientation of
a grid (tilt about world x and pitch about world y from pointing down,
:func:`ffgym.config.tool_rotation`, every ``--step`` deg within +-``--limit``, plus the shipped
one), one run of the nominal model feedforward on ``ffgym reproduce xgboost-ilc``'s plant (scenario
``default``, the reference draw, its evaluation noise seed) gives the joint RMSE at the encoders;
divided by Table 3's pre-optimization RMSE it is the band table's starting point (window 0.5-2,
:func:`ffgym.benchmarks.experiments.bands.level_band`).

Printed per path: per joint the smallest and largest ratio over the grid and the shipped one,
and the orientation that brings most joints into the window (ties: the smallest sum of
|log ratio|); orientations at which a path needs a joint beyond its position or speed limits are
recorded and skipped.
``--json``: every grid point too.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import warnings
from typing import Any

import numpy as np
from tqdm import tqdm

from ffgym.benchmarks.experiments.bands import FIRST_T3, level_band
from ffgym.benchmarks.experiments.reproduce_xgboost_ilc import TASKS, first_task
from ffgym.cell import RobotCell
from ffgym.config import tool_rotation
from ffgym.errors import TaskError
from ffgym.metrics import all_metrics
from ffgym.tasks import Task
from ffgym.tasks.catalogue import FIRST_LINE_TOOL
from ffgym.trials import Refusal, Seeds, evaluate, measured_run

#: the robot's tool orientation (ffr14's tilt), the circle's
ROBOT_TOOL = (25.0, 0.0)


def shipped(path: str, earlier: bool = False) -> tuple[float, float]:
    """The tool orientation (tilt, pitch, deg) ``path`` runs with."""
    return FIRST_LINE_TOOL if path == "linear" and not earlier else ROBOT_TOOL


def starting_points(
    path: str | Task, tilt: float, pitch: float, seed: int = 0, earlier: bool = False
) -> list[float]:
    """Nominal-feedforward joint RMSE at the encoders / Table 3's, one run (the reproduce's
    evaluation noise seed for the path); ``path``: ``linear`` or ``circle``, or a variant of
    one of them (its name with a suffix)."""
    base = first_task(path, earlier) if isinstance(path, str) else path
    name = next(n for n in TASKS if base.name.startswith(n))
    task = dataclasses.replace(base, rotation=tool_rotation(tilt, pitch))
    cell = RobotCell.make(task, "default")
    rec = evaluate(cell, "model", Seeds(seed).eval(TASKS.index(name)))
    if isinstance(rec, Refusal):
        raise RuntimeError(f"{task.name} at tilt {tilt}, pitch {pitch}: refused: {rec.reason}")
    rmse = all_metrics(measured_run(rec, cell))["joint_rmse_mrad"]
    return [float(r / p) for r, p in zip(rmse, FIRST_T3[name][0], strict=True)]


def in_window(ratios: list[float]) -> int:
    return sum(level_band("", 1.0, r)["ok"] for r in ratios)


def best_point(points: list[dict[str, Any]]) -> dict[str, Any]:
    """The calibration rule: the point with the most starting points in the window; ties, the
    smallest sum of |log ratio| (the nearest to the paper's on the whole)."""
    ok = [p for p in points if p["ratio"] is not None]
    return max(ok, key=lambda p: (p["in"], -float(np.sum(np.abs(np.log(p["ratio"]))))))


def sweep(
    step: float = 15.0, limit: float = 60.0, quiet: bool = False, earlier: bool = False
) -> dict[str, Any]:
    axis = np.arange(-limit, limit + 1e-9, step)
    base = [(float(a), float(b)) for a in axis for b in axis]
    out: dict[str, Any] = {"step_deg": step, "limit_deg": limit, "paths": {}}
    if earlier:
        out["paths_defined"] = "earlier"
    own = {path: shipped(path, earlier) for path in TASKS}
    grids = {path: base if o in base else [*base, o] for path, o in own.items()}
    with tqdm(total=sum(map(len, grids.values())), desc="orientations", disable=quiet) as bar:
        for path, grid in grids.items():
            points: list[dict[str, Any]] = []
            for tilt, pitch in grid:
                try:
                    r = starting_points(path, tilt, pitch, earlier=earlier)
                except TaskError as e:  # a joint's position or speed limit at this orientation
                    points.append({"tilt": tilt, "pitch": pitch, "ratio": None, "error": str(e)})
                else:
                    points.append({"tilt": tilt, "pitch": pitch, "ratio": r, "in": in_window(r)})
                bar.update()
            ok = [p for p in points if p["ratio"] is not None]
            best = best_point(points)
            ratios = np.array([p["ratio"] for p in ok])
            mine = next(p for p in points if (p["tilt"], p["pitch"]) == own[path])
            out["paths"][path] = {
                "min": ratios.min(axis=0).tolist(),
                "max": ratios.max(axis=0).tolist(),
                "shipped": mine,
                "best": best,
                "reachable": len(ok),
                "points": points,
            }
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--step", type=float, default=15.0, help="grid step, deg (default 15)")
    ap.add_argument("--limit", type=float, default=60.0, help="grid half-width, deg (60)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument(
        "--earlier-paths", action="store_true", help="the paths as ffgym 0.4 defined them"
    )
    args = ap.parse_args(argv)
    if not (0 < args.step <= args.limit <= 90):
        print("orientation: need 0 < --step <= --limit <= 90", file=sys.stderr)
        return 2
    warnings.simplefilter("ignore")  # the ffr14 plant's stale-cache notes are not results
    r = sweep(args.step, args.limit, args.quiet, args.earlier_paths)
    if args.json:
        print(json.dumps(r, indent=1))
        return 0
    for path, d in r["paths"].items():
        b = d["best"]
        print(
            f"{path}: starting point per joint (ours / paper), window 0.5-2, over "
            f"{d['reachable']} of {len(d['points'])} orientations (the others beyond joint limits)"
        )
        print("  min     " + " ".join(f"{x:6.2f}" for x in d["min"]))
        print("  max     " + " ".join(f"{x:6.2f}" for x in d["max"]))
        print("  shipped " + " ".join(f"{x:6.2f}" for x in d["shipped"]["ratio"]))
        print(
            f"  best: tilt {b['tilt']:g}, pitch {b['pitch']:g}: {b['in']} of 6 in the window: "
            + " ".join(f"{x:.2f}" for x in b["ratio"])
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
