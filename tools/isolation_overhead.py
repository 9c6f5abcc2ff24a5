"""What running each job's tuner in its own process costs (issue 19), on the paper suite.

    python -m tools.isolation_overhead [--tuners standard,random-search,cma-es] [--budget 10]
                                       [--seeds 1] [--tasks a,b] [--json]

Every job of the suite (its tasks x ``--tuners`` x ``--seeds``, ``--budget`` plant runs) runs
twice in this one process, in-process and isolated (:mod:`ffgym.benchmarks.harness.isolation`,
``--isolate``), alternating so that machine load hits both alike, after one warm-up job of each
kind (numba's cache, the imports). Printed:

* ``in_process_s`` / ``isolated_s``: summed wall time of the jobs;
* ``overhead_pct``: ``100 (isolated_s / in_process_s - 1)`` (goal: under 10);
* ``per_job_overhead_s``: the extra wall time per job (starting the tuner process, the pipe);
* ``identical``: every isolated job file equals its in-process one but for wall times;
* ``namespaces``: the tuner processes ran in their own Linux namespaces;
* ``cores``, ``load_avg``: the machine's cores and its 1-minute load average before and after
  (each isolated job starts an interpreter: on a loaded machine that costs wall time, on one
  with a free core the spare process started during the job before hides it).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from typing import Any

from ffgym.benchmarks.harness.isolation import Isolation, namespace_prefix
from ffgym.benchmarks.harness.suitefile import get_suite
from ffgym.benchmarks.harness.suites import expand
from ffgym.benchmarks.harness.sweep import run_job


def _numbers(job: dict[str, Any]) -> dict[str, Any]:
    j = {k: v for k, v in job.items() if k != "wall_s"}
    j["trials"] = [{k: v for k, v in t.items() if k != "wall_s"} for t in job["trials"]]
    return j


def measure(
    tuners: list[str], budget: int, seeds: int, tasks: list[str] | None = None
) -> dict[str, Any]:
    load0 = os.getloadavg()[0]
    iso = Isolation(mode="on")
    jobs = expand(get_suite("paper"), tuners, seeds, budget, tasks=tasks)
    run_job(jobs[0])  # warm-up of both kinds
    run_job(jobs[0], iso)
    t_in = t_iso = 0.0
    identical = True
    for k, spec in enumerate(jobs):
        runs = [(None, "in"), (iso, "iso")]
        for mode, kind in runs if k % 2 == 0 else runs[::-1]:
            t0 = time.perf_counter()
            job = run_job(spec, mode).to_json()
            dt = time.perf_counter() - t0
            if job["status"] != "ok":
                raise SystemExit(f"{spec.job_id} ({kind}): {job['error']}")
            if kind == "in":
                t_in, ref = t_in + dt, job
            else:
                t_iso, other = t_iso + dt, job
        identical &= _numbers(ref) == _numbers(other)
    return {
        "suite": "paper",
        "tuners": tuners,
        "budget": budget,
        "seeds": seeds,
        "jobs": len(jobs),
        "in_process_s": round(t_in, 2),
        "isolated_s": round(t_iso, 2),
        "overhead_pct": round(100.0 * (t_iso / t_in - 1.0), 1),
        "per_job_overhead_s": round((t_iso - t_in) / len(jobs), 3),
        "identical": identical,
        "namespaces": namespace_prefix() is not None,
        "cores": os.cpu_count(),
        "load_avg": [round(load0, 2), round(os.getloadavg()[0], 2)],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tools.isolation_overhead")
    p.add_argument("--tuners", default="standard,random-search,cma-es")
    p.add_argument("--budget", type=int, default=10)
    p.add_argument("--seeds", type=int, default=1)
    p.add_argument("--tasks", help="comma-separated paper tasks (default: all)")
    p.add_argument("--json", action="store_true", help="print only the JSON object")
    a = p.parse_args(argv)
    tasks = a.tasks.split(",") if a.tasks else None
    r = measure(a.tuners.split(","), a.budget, a.seeds, tasks)
    if a.json:
        print(json.dumps(r))
    else:
        print(json.dumps(r, indent=1))
        print(
            f"isolation costs {r['overhead_pct']} % of wall time "
            f"({r['per_job_overhead_s']} s per job of {r['jobs']})"
        )
    return 0 if r["identical"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
