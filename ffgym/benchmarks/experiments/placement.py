"""The first paper's circle: its speed and place, calibrated to its starting points (issue 20).

    python -m ffgym.benchmarks.experiments.placement [--json] [--quiet] [--quick]

The paper gives the circle's radius (100 mm) and the programmed speed (1.5 m/s), not where the
circle is nor how fast its controller drove the curve; it says the circle "has fewer high-speed
segments on the joint side" than its line and a smaller error before optimisation. For each
lateral acceleration of :data:`LATERAL` (m/s^2: the curve runs at sqrt(a r)) and each centre of
a grid in front of the robot (horizontal plane, y = 0; x and z in m), one run of the nominal
model feedforward on ``ffgym reproduce xgboost-ilc``'s plant gives the circle's six starting
points (:func:`ffgym.benchmarks.experiments.orientation.starting_points`, window 0.5-2).

The rule: the fastest circle of the grid at which all six can be in the window, placed at the
best centre at that speed (:func:`~ffgym.benchmarks.experiments.orientation.best_point`). The
shipped ``circle`` is the pick (``FIRST_CIRCLE_LATERAL``, ``FIRST_CIRCLE_CENTER``; a test
checks it against the committed output). Printed: per lateral acceleration, its best centre;
``--json``: every grid point too.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import warnings
from typing import Any

import numpy as np
from tqdm import tqdm

from ffgym.benchmarks.experiments.orientation import (
    ROBOT_TOOL,
    best_point,
    in_window,
    starting_points,
)
from ffgym.errors import TaskError
from ffgym.tasks import circle, get_task
from ffgym.tasks.catalogue import FIRST_CIRCLE_RADIUS

#: lateral accelerations of the grid, m/s^2 (25: the task default, 1.5 m/s on r = 100 mm)
LATERAL = (8.0, 10.0, 12.5, 14.0, 15.0, 16.0, 20.0, 25.0)
#: circle centres of the grid, m
XS = tuple(float(x) for x in np.round(np.arange(0.6, 1.2001, 0.05), 3))
ZS = tuple(float(z) for z in np.round(np.arange(0.3, 1.1001, 0.1), 3))
RADIUS = FIRST_CIRCLE_RADIUS


def circle_points(lateral: float, x: float, z: float) -> list[float] | None:
    """The circle's starting points at ``lateral`` m/s^2 centred at (x, 0, z); None where the
    circle needs a joint beyond its position or speed limits."""
    task = dataclasses.replace(
        get_task("circle"),
        name="circle-placed",
        path=circle((x, 0.0, z), RADIUS),
        lateral_accel=lateral,
    )
    try:
        return starting_points(task, *ROBOT_TOOL)
    except TaskError:
        return None


def sweep(
    quiet: bool = False,
    lateral: tuple[float, ...] = LATERAL,
    xs: tuple[float, ...] = XS,
    zs: tuple[float, ...] = ZS,
) -> dict[str, Any]:
    points: list[dict[str, Any]] = []
    grid = [(a, x, z) for a in lateral for x in xs for z in zs]
    for a, x, z in tqdm(grid, desc="circle placements", disable=quiet):
        r = circle_points(a, x, z)
        points.append(
            {
                "lateral_accel": a,
                "x": x,
                "z": z,
                "ratio": r,
                "in": None if r is None else in_window(r),
            }
        )
    best = {
        str(a): best_point(mine)
        for a in lateral
        if (mine := [p for p in points if p["lateral_accel"] == a and p["ratio"] is not None])
    }
    full = [b for b in best.values() if b["in"] == 6]
    pick = max(full, key=lambda b: b["lateral_accel"]) if full else None
    return {
        "radius_m": RADIUS,
        "tool": list(ROBOT_TOOL),
        "best_per_lateral_accel": best,
        "pick": pick,
        "points": points,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument(
        "--quick",
        action="store_true",
        help="a smoke run: two speeds on a coarse grid of centres (not the calibration)",
    )
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")  # the ffr14 plant's stale-cache notes are not results
    r = sweep(args.quiet, LATERAL[::4], XS[::6], ZS[::4]) if args.quick else sweep(args.quiet)
    if args.json:
        print(json.dumps(r, indent=1))
        return 0
    print("lateral accel (m/s^2), speed (m/s): best centre (x, z, m), starting points J1-J6")
    for a, b in r["best_per_lateral_accel"].items():
        ratios = " ".join(f"{v:.2f}" for v in b["ratio"])
        v = np.sqrt(float(a) * RADIUS)
        print(f"  {float(a):5.1f} {v:5.2f}: ({b['x']:.2f}, {b['z']:.2f}) {b['in']} of 6: {ratios}")
    p = r["pick"]
    print(
        "pick: none has all six in the window"
        if p is None
        else f"pick: {p['lateral_accel']:g} m/s^2 at ({p['x']:.2f}, 0, {p['z']:.2f})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
