"""The ISO 9283 experiment: every test path at 100 %, 50 % and 10 % of the rated path speed,
``cycles`` runs each, evaluated and set beside the published range of the robot class."""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from ffgym.benchmarks.experiments.iso9283.characteristics import cornering, path_characteristics
from ffgym.benchmarks.experiments.iso9283.paths import (
    CORNER_BLEND,
    DEFAULT_CUBE,
    PATH_NAMES,
    RATED_SPEED,
    SPEED_FRACTIONS,
    IsoCube,
    IsoPath,
    check_reachable,
    iso_paths,
    iso_task,
)
from ffgym.config import DEFAULT_ROBOT
from ffgym.errors import FFGymError
from ffgym.record import RunRecord

# What manufacturers publish for 6-axis arms of this class (10-20 kg payload, 1.4-1.9 m reach),
# ISO 9283 at rated load; sources and test conditions in docs/fidelity.md ("ISO 9283").
PUBLISHED: dict[str, Any] = {
    "robot_class": "6-axis arm, 10-20 kg payload, 1.4-1.9 m reach",
    "RP_mm": (0.04, 0.05),  # pose repeatability: KUKA KR 16 family +-0.04/0.05, ABB IRB 2600 0.04
    "RT_p_mm": (0.05, 0.25),  # path repeatability: ABB IRB 2600 0.13-0.16; class spread around it
    "AT_p_mm": (0.5, 2.0),  # path accuracy: ABB IRB 2600 ~1 mm (with its model-based control)
    "rows": ("line", "circle-large"),  # compared at the rated speed
    "sources": (
        "KUKA KR 16 / KR 16-2 data sheets (pose repeatability, ISO 9283)",
        "ABB IRB 2600 product specification (ISO 9283 performance table: RP, RT, AT)",
    ),
}


def run_cycles(
    p: IsoPath,
    speed: float,
    feedforward: str,
    scenario: str,
    seed: int,
    cycles: int,
    progress: Any = None,
    workers: int = 1,
    robot: str = DEFAULT_ROBOT,
) -> list[RunRecord]:
    """``cycles`` runs of test path ``p`` at ``speed`` (m/s) with the seeds seed + cycle."""
    from ffgym.cell import RobotCell

    cell = RobotCell.make(iso_task(p, speed), scenario, robot=robot)
    sig = cell.signals(feedforward)
    ref, plant = cell.reference, cell.plant

    def one(j: int) -> RunRecord:
        rec = plant.run(ref, sig, seed=seed + j)
        if progress is not None:
            progress.update(1)
        return rec

    # the servo kernel releases the GIL: cycles run in parallel threads
    with ThreadPoolExecutor(max(workers, 1)) as pool:
        return list(pool.map(one, range(cycles)))


def evaluate(p: IsoPath, records: Sequence[RunRecord]) -> dict[str, Any]:
    """All ISO metrics of the runs of one test path (mm), with the fault count."""
    row = path_characteristics(records)
    if p.corners:
        row.update(cornering(records, p.corners))
    else:
        row.update({"CR_mm": None, "CO_mm": None})
    row["faults"] = sum(r.fault is not None for r in records)
    return row


def run_experiment(
    feedforward: str = "standard",
    scenario: str = "default",
    seed: int = 0,
    cycles: int = 10,
    cube: IsoCube = DEFAULT_CUBE,
    fractions: Sequence[float] = SPEED_FRACTIONS,
    paths: Sequence[str] = PATH_NAMES,
    progress: bool = False,
    keep: bool = False,
    robot: str = DEFAULT_ROBOT,
) -> dict[str, Any]:
    """The ISO 9283 path test: every path x speed (fraction of :data:`RATED_SPEED`) for
    ``cycles`` cycles. Returns one JSON-able dict; with ``keep`` the first cycle's record of
    each row is under ``"_records"`` (for plots)."""
    import os

    from tqdm import tqdm

    if cycles < 2:
        raise FFGymError("the ISO 9283 path test needs at least 2 cycles (RT_p)")
    all_paths = iso_paths(cube)
    unknown = [n for n in paths if n not in all_paths]
    if unknown:
        raise FFGymError(f"unknown ISO 9283 path {unknown[0]!r}; known: {', '.join(all_paths)}")
    from ffgym.config import load_robot

    rated = load_robot(robot).rated_speed or RATED_SPEED  # the robot's own, if its file says
    speeds = [f * rated for f in fractions]
    t0 = time.perf_counter()
    check_reachable(cube, scenario, speeds, robot)  # IK of every path x speed: ~9 s, then cached
    rows: list[dict[str, Any]] = []
    kept: dict[tuple[str, float], RunRecord] = {}
    bar = tqdm(
        total=len(paths) * len(speeds) * cycles,
        desc="iso9283",
        unit="run",
        disable=not progress,
        file=sys.stderr,
        dynamic_ncols=True,
        mininterval=0.5,
    )
    with bar:
        for name in paths:
            p = all_paths[name]
            for frac, v in zip(fractions, speeds):
                recs = run_cycles(
                    p, v, feedforward, scenario, seed, cycles, bar, os.cpu_count() or 1, robot
                )
                ref = recs[0].reference
                v_max = float(np.max(np.linalg.norm(np.diff(ref.tcp, axis=0), axis=1)) / ref.dt)
                rows.append(
                    {
                        "path": name,
                        "speed_pct": round(100 * frac),
                        "speed_m_s": v,
                        "max_speed_m_s": v_max,
                        **evaluate(p, recs),
                    }
                )
                if keep:
                    kept[(name, frac)] = recs[0]
    pl = cube.plane()
    out: dict[str, Any] = {
        "robot": robot,
        "feedforward": feedforward,
        "scenario": scenario,
        "seed": seed,
        "cycles": cycles,
        "rated_speed_m_s": rated,
        "cube": {"center_m": list(cube.center), "edge_m": cube.edge},
        "plane": {
            "corners_m": {k: list(v) for k, v in pl.corners().items()},
            "normal": pl.normal.tolist(),
        },
        "paths": {n: all_paths[n].description for n in paths},
        "corner_blend_m": CORNER_BLEND,
        "rows": rows,
        # the published range is that of FFR14's class (10-20 kg arms): other robots get none
        "published": published_comparison(rows) if robot == "ffr14" else None,
        "wall_s": time.perf_counter() - t0,
    }
    if keep:
        out["_records"] = kept
    return out


def published_comparison(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Our RT_p and AT_p at the rated speed on the compared paths, beside :data:`PUBLISHED`."""
    sel = [r for r in rows if r["path"] in PUBLISHED["rows"] and r["speed_pct"] == 100]
    out: dict[str, Any] = {k: list(v) if isinstance(v, tuple) else v for k, v in PUBLISHED.items()}
    for key in ("RT_p_mm", "AT_p_mm"):
        vals = [r[key] for r in sel if r[key] is not None]
        lo, hi = PUBLISHED[key]
        out[f"ours_{key}"] = {r["path"]: r[key] for r in sel}
        out[f"{key}_in_range"] = bool(vals) and all(lo <= v <= hi for v in vals)
    return out
