"""What it costs to search the plant seed from a tuner's view (issue 35, docs/benchmark-rules.md).

    python -m tools.plant_seed_search [--robot kr6] [--scenario default] [--candidates 20000]
                                      [--json]

A tuner is given its gears' datasheet stiffness; the true stiffness is the drive file's value
times the scenario's ``stiffness_scale`` (the same for every unit), so ``true / datasheet - 1``
gives the datasheet errors, and those are raw N(0,1) outputs of one generator stream of the
plant seed (:func:`ffgym.config.params.gear_datasheet`). Checking one candidate seed is
rebuilding that stream and comparing. This script draws one unit (a seed from the job seed
scheme under the public salt, so its answer is known), runs the check in plain Python/NumPy on
``--candidates`` seeds around the true one, and prints:

* ``found``: the seeds the check accepts (it must be exactly the true one: the check is sound);
* ``us_per_candidate``: wall time of one check on this machine (one core);
* ``seed_bits``: the width of the plant seed; ``core_hours``: the whole space at that cost;
  ``minutes_on_1000_cores``: the same spread over 1000 cores.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

import numpy as np

from ffgym.config.params import STIFFNESS_TOLERANCE, _true_gears, draw_rng, gear_datasheet
from ffgym.config.robot import load_robot
from ffgym.config.scenario import get_scenario
from ffgym.seeds import PUBLIC_SALT, Seeds

#: the plant seed's width: ``Seeds._seed`` keeps one 32-bit word of the SeedSequence state
SEED_BITS = 32


def measure(robot: str, scenario: str, candidates: int, job_seed: int = 7) -> dict[str, Any]:
    spec, sc = load_robot(robot), get_scenario(scenario)
    truth = Seeds(job_seed, PUBLIC_SALT).plant
    sheet = gear_datasheet(spec, sc, truth)
    if sheet is None:
        raise SystemExit(f"{robot} under {scenario} has rigid gears: nothing to search")
    k_true = np.asarray(_true_gears(spec, sc)[0])
    # what the tuner computes once: the datasheet errors, as N(0,1) outputs (unclipped ones)
    z = 2.0 * (k_true / np.asarray(sheet.stiffness) - 1.0) / STIFFNESS_TOLERANCE
    ok = np.abs(z) < 2.0 - 1e-9  # clipped ones say only "at the tolerance"
    n = len(k_true)
    lo = max(truth - candidates // 2, 0)
    found = []
    t0 = time.perf_counter()
    for s in range(lo, lo + candidates):
        got = draw_rng(sc, s, 4).standard_normal((2, n))[0]
        if np.allclose(got[ok], z[ok], rtol=0, atol=1e-9):
            found.append(s)
    dt = time.perf_counter() - t0
    per = dt / candidates
    space = 2.0**SEED_BITS
    return {
        "robot": robot,
        "scenario": scenario,
        "candidates": candidates,
        "true_seed_found": found == [truth],
        "found": len(found),
        "us_per_candidate": round(per * 1e6, 1),
        "seed_bits": SEED_BITS,
        "core_hours": round(space * per / 3600.0, 1),
        "minutes_on_1000_cores": round(space * per / 60.0 / 1000.0, 1),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tools.plant_seed_search")
    p.add_argument("--robot", default="kr6")
    p.add_argument("--scenario", default="default")
    p.add_argument("--candidates", type=int, default=20_000)
    p.add_argument("--json", action="store_true", help="print only the JSON object")
    a = p.parse_args(argv)
    r = measure(a.robot, a.scenario, a.candidates)
    print(json.dumps(r) if a.json else json.dumps(r, indent=1))
    return 0 if r["true_seed_found"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
