"""Performance of one servo-in-the-loop run against the bare physics (DESIGN 10).

    python -m tools.perf [--json] [--task linear] [--repeat 7]

* ``run_wall_s``: one full run of the task (servo, effects, recording), median of repeats;
* ``physics_wall_s``: bare ``mj_step`` for the same number of physics steps, same model, same
  process, one C call (``mj_step(m, d, nstep)``), median of repeats;
* ``ratio``: their quotient (goal <= 2.0);
* ``batch_runs_per_s``: runs per second with one thread per core (the kernel releases the GIL),
  and ``batch_scaling``: that rate over the single-thread rate divided by the core count;
* ``env_steps_per_s`` / ``env_overhead_pct``: the Gymnasium env on top of a bare run (if the
  envs are installed);
* ``record_mb``: memory of one RunRecord's arrays (what a tuner keeps per trial), and
  ``max_rss_mb``: the process's peak resident memory at the end.
All figures are ratios measured in one process, so machine noise largely cancels.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import time
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numpy as np

from ffgym.cell import RobotCell
from ffgym.provenance import with_stack

#: the env whose cost over a bare run is measured: the latest id of the first task
ENV_ID = "ffgym/LinearPath-v3"


def _median_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def measure(task: str = "linear", repeat: int = 7, scenario: str = "default") -> dict[str, float]:
    cell = RobotCell.make(task, scenario)
    ref, sig, plant = cell.reference, cell.signals("standard"), cell.plant
    plant.run(ref, sig, seed=0)  # warm-up: numba cache, workspace
    run_s = _median_time(lambda: plant.run(ref, sig, seed=1), repeat)

    n_steps = ref.n_samples * cell.controller.substeps
    model = plant.model.__copy__()
    data = mujoco.MjData(model)

    def physics() -> None:
        mujoco.mj_resetData(model, data)
        n = ref.q.shape[1]
        data.qpos[:n] = ref.q[0]
        data.qpos[n:] = ref.q[0][: model.nq - n]  # elastic gears: motor side at the links
        mujoco.mj_forward(model, data)
        hold = np.linalg.inv(plant.G).T @ data.qfrc_bias[:n]  # hold still
        data.act[:] = data.ctrl[:] = hold
        mujoco.mj_step(model, data, nstep=n_steps)

    physics()
    phys_s = _median_time(physics, repeat)

    cores = os.cpu_count() or 1
    n_batch = 4 * cores
    seeds = list(range(n_batch))
    with ThreadPoolExecutor(cores) as pool:
        list(pool.map(lambda s: plant.run(ref, sig, seed=s), range(cores)))  # warm workspaces
        t0 = time.perf_counter()
        list(pool.map(lambda s: plant.run(ref, sig, seed=s), seeds))
        batch_s = time.perf_counter() - t0
    rec = plant.run(ref, sig, seed=2)
    record_bytes = sum(v.nbytes for v in vars(rec).values() if isinstance(v, np.ndarray))
    out = {
        "task": task,
        "scenario": scenario,
        "samples": ref.n_samples,
        "physics_steps": n_steps,
        "run_wall_s": run_s,
        "physics_wall_s": phys_s,
        "ratio": run_s / phys_s,
        "batch_runs_per_s": n_batch / batch_s,
        "cores": cores,
        "batch_scaling": (n_batch / batch_s) * run_s / cores,
    }
    try:
        from ffgym.envs.perf import measure_env_overhead
    except ImportError:
        pass
    else:
        env = measure_env_overhead(env_id=ENV_ID)
        out["env_id"] = ENV_ID
        out["env_steps_per_s"] = env["env_steps_per_s"]
        out["env_overhead_pct"] = env["overhead_pct"]
    out["record_mb"] = record_bytes / 2**20
    out["max_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", action="store_true")
    p.add_argument("--task", default="linear")
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--scenario", default="default")
    args = p.parse_args()
    out = measure(args.task, args.repeat, args.scenario)
    if args.json:
        print(json.dumps(with_stack(out)))
    else:
        for k, v in out.items():
            print(f"{k:18s} {v:.4g}" if isinstance(v, float) else f"{k:18s} {v}")


if __name__ == "__main__":
    main()
