"""``python -m ffgym.robots.info [ROBOT ...] [--calibration]``: a robot's drive data as the servo
sees it, and its standard controller's errors on the papers' paths.

Per axis: gear ratio, peak joint torque, the nominal joint-side inertia at the home pose (links
+ payload + reflected rotors, the diagonal of the mass matrix), the locked-rotor resonance of
the gearbox spring on the link inertia, ``sqrt(k / M_ii) / 2 pi`` (what the velocity loops must
stay below when the gears are elastic), its damping ratio, and the velocity-loop bandwidth and
position gain on a controller. With ``--calibration``: the standard controller (the "before"
of every table) on the third paper's circles and the second paper's paths, next to those
papers' measured standard-controller errors, and on the first paper's line. The numbers of
docs/robots.md come from this command.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from typing import Any

import numpy as np

from ffgym.config import get_controller, load_robot, shipped_robots
from ffgym.nominal import NominalModel
from ffgym.papers import SECOND_T1
from ffgym.plant.servo import axis_tuning
from ffgym.provenance import with_stack


def axis_table(robot: str, controller: str = "siasun") -> list[dict[str, Any]]:
    r = load_robot(robot)
    nm = NominalModel.for_scenario(r, "ideal")
    q = np.asarray(r.home, float)
    import pinocchio as pin

    m_links = pin.crba(nm.model, nm.data, q)
    m_links = np.triu(m_links) + np.triu(m_links, 1).T
    m_all = m_links + nm.motor_inertia_joint
    d = r.drives
    bw, kp = axis_tuning(get_controller(controller), d)
    rows = []
    for i in range(r.n):
        row: dict[str, Any] = {
            "axis": i + 1,
            "gear": d.gear[i],
            "peak_joint_torque_Nm": float(d.peak_motor_torque()[i] * d.gear[i]),
            "inertia_home_kgm2": float(m_all[i, i]),
            "velocity_bandwidth_hz": float(bw[i]),
            "kp_per_s": float(kp[i]),
        }
        if d.stiffness:
            k, c = d.stiffness[i], (d.stiffness_damping or (0.0,) * r.n)[i]
            row["locked_rotor_resonance_hz"] = float(np.sqrt(k / m_links[i, i]) / (2 * np.pi))
            row["damping_ratio"] = float(c / (2 * np.sqrt(k * m_links[i, i])))
        rows.append(row)
    return rows


#: the tasks of the calibration: the third paper's circles, the second paper's paths and the
#: first paper's line
CALIBRATION_TASKS: tuple[str, ...] = (
    "circle-h40-0.6",
    "circle-v30-0.6",
    "circle-v40-0.3",
    "lange-path1",
    "lange-path2",
    "linear",
)
#: the third paper's standard-controller errors (d_mean, d_max in mm; Tables 2-3, "without
#: compensation")
PAPER_STANDARD_MM: dict[str, tuple[float, float]] = {
    "circle-h40-0.6": (1.422, 2.01),
    "circle-v30-0.6": (1.017, 1.72),
    "circle-v40-0.3": (0.260, 0.67),
}
#: the second paper's standard controller (path rms, path max in mm; Table 1, first row)
_RMS1, _MAX1, _RMS2, _MAX2 = SECOND_T1["standard"]
assert _RMS2 is not None and _MAX2 is not None  # the standard row has both paths
PAPER_STANDARD_PATH_MM: dict[str, tuple[float, float]] = {
    "lange-path1": (_RMS1, _MAX1),
    "lange-path2": (_RMS2, _MAX2),
}


def calibration(robot: str, scenario: str = "default", seeds: int = 3) -> list[dict[str, Any]]:
    """Standard controller on :data:`CALIBRATION_TASKS`, mean over noise seeds 0..seeds-1."""
    from ffgym.cell import RobotCell
    from ffgym.errors import TaskError
    from ffgym.metrics import all_metrics

    rows: list[dict[str, Any]] = []
    for task in CALIBRATION_TASKS:
        row: dict[str, Any] = {"robot": robot, "task": task, "scenario": scenario}
        try:
            cell = RobotCell.make(task, scenario, robot=robot)
            ms = [all_metrics(cell.run("standard", seed=s)) for s in range(seeds)]
        except TaskError as e:  # e.g. the path needs more joint speed than the robot has
            row["error"] = str(e)
            rows.append(row)
            continue
        for k in ("cart_mean_mm", "cart_max_mm", "path_rms_mm", "path_max_mm", "rmse"):
            row[k] = float(np.mean([m[k] for m in ms]))
        row["joint_rmse_mrad"] = np.mean([m["joint_rmse_mrad"] for m in ms], axis=0).tolist()
        row["faults"] = sum(m["fault"] is not None for m in ms)
        if task in PAPER_STANDARD_MM:
            pm, px = PAPER_STANDARD_MM[task]
            row["paper_cart_mean_mm"], row["paper_cart_max_mm"] = pm, px
            row["ratio_mean"] = row["cart_mean_mm"] / pm
        if task in PAPER_STANDARD_PATH_MM:
            pr, px = PAPER_STANDARD_PATH_MM[task]
            row["paper_path_rms_mm"], row["paper_path_max_mm"] = pr, px
            row["ratio_path_rms"] = row["path_rms_mm"] / pr
        rows.append(row)
    return rows


def format_calibration(result: dict[str, Any]) -> str:
    """The text table of ``--calibration`` from its ``--json`` result."""
    lines = [
        f"standard controller, scenario {result['scenario']}, mean over {result['seeds']} noise "
        "seeds, true motion; mean / max: d_mean / d_max (circles, line), path rms / path max "
        "(lange paths); paper: the third paper's (circles) and the second paper's (lange "
        "paths) measured standard controller; ratio = ours / paper on the first",
        f"  {'robot':<7} {'task':<15} {'mean mm':>9} {'max mm':>9} {'paper':>12} "
        f"{'ratio':>6} {'rmse mrad':>9}  joint RMSE mrad",
    ]
    for name, rows in result["robots"].items():
        for r in rows:
            if "error" in r:
                lines.append(f"  {name:<7} {r['task']:<15} n/a: {r['error']}")
                continue
            path = "paper_path_rms_mm" in r  # the second paper's paths: path errors
            mean, mx = (
                (r["path_rms_mm"], r["path_max_mm"])
                if path
                else (r["cart_mean_mm"], r["cart_max_mm"])
            )
            paper, ratio = "-", "-"
            if path:
                paper = f"{r['paper_path_rms_mm']:.2f} / {r['paper_path_max_mm']:.2f}"
                ratio = f"{r['ratio_path_rms']:.2f}"
            elif "paper_cart_mean_mm" in r:
                paper = f"{r['paper_cart_mean_mm']:.2f} / {r['paper_cart_max_mm']:.2f}"
                ratio = f"{r['ratio_mean']:.2f}"
            joints = " ".join(f"{v:.2f}" for v in r["joint_rmse_mrad"])
            fault = f"  faults {r['faults']}" if r["faults"] else ""
            lines.append(
                f"  {name:<7} {r['task']:<15} {mean:>9.3f} {mx:>9.3f} {paper:>12} {ratio:>6} "
                f"{r['rmse']:>9.3f}  {joints}{fault}"
            )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ffgym.robots.info", description=__doc__)
    ap.add_argument(
        "robots", nargs="*", help=f"default: all shipped ({', '.join(shipped_robots())})"
    )
    ap.add_argument("--controller", default="siasun")
    ap.add_argument("--json", action="store_true")
    ap.add_argument(
        "--calibration",
        action="store_true",
        help="standard-controller errors on the papers' circles and line instead",
    )
    ap.add_argument("--scenario", default="default", help="plant scenario of --calibration")
    ap.add_argument("--seeds", type=int, default=3, help="noise seeds of --calibration (mean)")
    a = ap.parse_args(list(argv) if argv is not None else None)
    names = a.robots or shipped_robots()
    if a.calibration:
        cal = {name: calibration(name, a.scenario, a.seeds) for name in names}
        result = with_stack({"scenario": a.scenario, "seeds": a.seeds, "robots": cal})
        print(json.dumps(result, indent=1) if a.json else format_calibration(result))
        return 0
    out = {name: axis_table(name, a.controller) for name in names}
    if a.json:
        print(json.dumps(out, indent=1))
        return 0
    for name, rows in out.items():
        print(f"{name} ({a.controller}):")
        print("  axis   gear  peak N m  M_ii kg m^2  res. Hz  zeta   bw Hz  kp 1/s")
        for r in rows:
            res = r.get("locked_rotor_resonance_hz", float("nan"))
            z = r.get("damping_ratio", float("nan"))
            print(
                f"  {r['axis']:>4} {r['gear']:>6.0f} {r['peak_joint_torque_Nm']:>9.0f} "
                f"{r['inertia_home_kgm2']:>12.3f} {res:>8.1f} {z:>5.3f} "
                f"{r['velocity_bandwidth_hz']:>7.1f} {r['kp_per_s']:>7.1f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
