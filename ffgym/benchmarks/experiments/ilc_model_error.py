"""Model-error analysis of the lifted ILC model: ``python -m ffgym.benchmarks.experiments.ilc_model_error``.

For each task and plant variant, one smooth random correction (motor side, on the channel of
the task's interface) is sent on top of the standard feedforward, twice with the same noise
seed, with and without it. The measured response (difference of the two encoder trajectories
at the knots) is compared with the lifted model's prediction; printed is the relative error
``|measured - predicted| / |measured|`` per motor. Variants: the ``ideal`` plant (true ==
nominal, no friction), then one effect of the ``default`` scenario at a time, then ``default``.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
from scipy.ndimage import gaussian_filter1d

from ffgym.baselines.ilc.lifted import CHANNEL_OF_INTERFACE, LoopModel
from ffgym.baselines.ilc.tuner import KnotSignals
from ffgym.cell import RobotCell
from ffgym.config import get_scenario

VARIANTS: dict[str, dict[str, object]] = {
    "ideal": {},
    "+friction": dict(friction=True),
    "+stribeck": dict(friction=True, stribeck=True),
    "+link/payload/gear errors": dict(
        link_error=0.03, payload_mass_error=0.07, payload_com_shift=0.02, gear_inertia=0.15
    ),
    "+delay 1": dict(delay_cycles=1),
}
SCALE = {"q_c": 1e-3, "v_ff": 1e-2, "tau_ff": 1.0}


def relative_errors(task: str, scenario: object, delay: int, seed: int = 0) -> np.ndarray:
    cell = RobotCell.make(task, scenario)  # type: ignore[arg-type]
    ref, nom = cell.reference, cell.nominal
    lm = LoopModel.build(ref, nom, cell.controller, delay_cycles=delay)
    ch = CHANNEL_OF_INTERFACE[cell.interface]
    knots = lm.knots
    P = lm.lifted(ch, knots)
    rng = np.random.default_rng(seed)
    u = gaussian_filter1d(rng.standard_normal((len(knots), ref.n_joints)), 5, axis=0)
    u *= 3 * SCALE[ch]
    u[0] = 0.0
    ks = KnotSignals(ref, nom, cell.controller, cell.interface)
    r0 = cell.run(ks.signals(np.zeros_like(u)), seed=3)
    r1 = cell.run(ks.signals(u), seed=3)
    measured = ((r1.q_meas - r0.q_meas) @ nom.G.T)[knots]
    predicted = np.einsum("imk,ki->mi", P, u)
    return np.linalg.norm(measured - predicted, axis=0) / np.linalg.norm(measured, axis=0)


def rows(tasks: list[str]) -> list[dict[str, object]]:
    """One row per task and plant variant: the relative prediction error per motor."""
    out: list[dict[str, object]] = []
    for task in tasks:
        for name, changes in VARIANTS.items():
            sc = get_scenario("ideal").replace(name=f"ideal{name}", **changes)
            d = int(changes.get("delay_cycles", 0))  # type: ignore[call-overload]
            out.append(
                {"task": task, "plant": name, "error": relative_errors(task, sc, d).tolist()}
            )
        out.append(
            {
                "task": task,
                "plant": "default",
                "error": relative_errors(task, "default", 1).tolist(),
            }
        )
    return out


def markdown(rows: list[dict[str, object]]) -> str:
    lines = ["| task | plant | relative prediction error per motor |", "|---|---|---|"]
    for r in rows:
        err = " ".join(f"{x:.2f}" for x in r["error"])  # type: ignore[attr-defined]
        lines.append(f"| {r['task']} | {r['plant']} | {err} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ffgym.benchmarks.experiments.ilc_model_error")
    ap.add_argument("--tasks", default="linear,circle-v30-0.6,lange-path2")
    ap.add_argument("--json", action="store_true", help="print the rows as JSON")
    a = ap.parse_args(argv)
    r = rows(a.tasks.split(","))
    print(json.dumps({"tasks": a.tasks.split(","), "rows": r}, indent=1) if a.json else markdown(r))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
