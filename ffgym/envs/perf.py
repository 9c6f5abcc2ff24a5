"""Cost of the env wrapper on top of a bare plant run (same process, same task)."""

from __future__ import annotations

import time

import gymnasium
import numpy as np

from ffgym.cell import RobotCell
from ffgym.envs.path_tuning import PathTuningEnv


def measure_env_overhead(n: int = 20, env_id: str = "ffgym/LinearPath-v3") -> dict[str, float]:
    """Time ``n`` env steps (reset + step with the zero action) against ``n`` bare
    ``RobotCell.run("standard")`` calls of the same task.

    Returns ``env_steps_per_s``, ``bare_runs_per_s`` (1/s) and ``overhead_pct`` (percent extra
    time per env step over a bare run; the bare run is the plant only, no metrics).
    """
    from ffgym.envs.registration import register_envs

    register_envs()  # the ids (import ffgym would do it too, and pull in the API)

    env = gymnasium.make(env_id)
    base = env.unwrapped
    assert isinstance(base, PathTuningEnv)
    cell: RobotCell = base.slots[0].cell
    zero = np.zeros(base.action_space.shape, np.float32)
    env.reset(seed=0)
    env.step(zero)  # warm-up: numba cache, references, metrics
    cell.run("standard", seed=0)

    def timed_env() -> float:
        t0 = time.perf_counter()
        for i in range(n):
            env.reset(seed=i)
            env.step(zero)
        return time.perf_counter() - t0

    def timed_bare() -> float:
        t0 = time.perf_counter()
        for i in range(n):
            cell.run("standard", seed=i)
        return time.perf_counter() - t0

    # interleave and keep the best of three: the machine is shared
    t_env = t_bare = float("inf")
    for _ in range(3):
        t_bare = min(t_bare, timed_bare())
        t_env = min(t_env, timed_env())
    env.close()
    return {
        "env_steps_per_s": n / t_env,
        "bare_runs_per_s": n / t_bare,
        "overhead_pct": 100.0 * (t_env / t_bare - 1.0),
    }


if __name__ == "__main__":
    import json

    print(json.dumps(measure_env_overhead(), indent=2))
