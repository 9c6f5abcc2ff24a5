"""The plant's fingerprint: the numbers a change of the physics engine or the numerical stack
would move, computed on the stack this process runs.

    python -m tools.fingerprint [--out F.json] [--envs] [--quiet]

* one standard run (seed 0, the reference draw of ``default``) of every paper task on its paper's
  robot and of ``circle-h40-0.6`` on every other shipped robot: the objective (joint RMSE, mrad),
  the maximum path error (mm) and the maximum Cartesian error (mm);
* with ``--envs``: the zero-action reward (``reset(seed=0)``) of every current env id.
The output records :func:`ffgym.provenance.stack_versions` beside the numbers, so two
fingerprints say what moved and which package did (``tools.deps_drift``, ``tools.engine_table``).
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings

from tqdm import tqdm

from ffgym.provenance import stack_versions

#: (task, robot): the paper tasks on their robots, then the shipped robots not covered by them
RUNS: tuple[tuple[str, str], ...] = (
    ("linear", "ffr14"),
    ("circle", "ffr14"),
    ("circle-h40-0.6", "ir361"),
    ("circle-v30-0.6", "ir361"),
    ("circle-v40-0.3", "ir361"),
    ("lange-path1", "kr6"),
    ("lange-path2", "kr6"),
    ("circle-h40-0.6", "ffc10"),
    ("circle-h40-0.6", "ffh210"),
    ("circle-h40-0.6", "ffr7"),
)
METRICS: tuple[str, ...] = ("rmse", "path_max_mm", "cart_max_mm")


def standard_runs(quiet: bool = False) -> dict[str, float]:
    from ffgym.cell import RobotCell
    from ffgym.metrics import all_metrics

    out: dict[str, float] = {}
    for task, robot in tqdm(RUNS, desc="standard runs", disable=quiet, leave=False):
        cell = RobotCell.make(task, "default", robot=robot)
        m = all_metrics(cell.plant.run(cell.reference, cell.signals("standard"), seed=0))
        for k in METRICS:
            out[f"run {task} ({robot}) {k}"] = float(m[k])
    return out


def env_rewards(quiet: bool = False) -> dict[str, float]:
    import gymnasium
    import numpy as np

    from ffgym.envs import LATEST_IDS, register_envs

    register_envs()
    out: dict[str, float] = {}
    for env_id in tqdm(LATEST_IDS, desc="env ids", disable=quiet, leave=False):
        env = gymnasium.make(env_id)
        env.reset(seed=0)
        _, r, *_ = env.step(np.zeros(env.action_space.shape, dtype=env.action_space.dtype))
        out[f"env {env_id} zero-action reward"] = float(r)
        env.close()
    return out


def fingerprint(envs: bool = False, quiet: bool = False) -> dict[str, object]:
    numbers = standard_runs(quiet)
    if envs:
        numbers.update(env_rewards(quiet))
    return {"stack": stack_versions(), "numbers": numbers}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", help="write the JSON here (default: stdout)")
    ap.add_argument("--envs", action="store_true", help="also the env ids' zero-action rewards")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    args = ap.parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the engine's own warnings are part of what is measured
        fp = fingerprint(args.envs, args.quiet)
    text = json.dumps(fp, indent=1)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text + "\n")
    else:
        sys.stdout.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
