"""Train the ``zero-shot`` model: ``python -m ffgym.benchmarks.experiments.zero_shot_train [--paths 48]``.

1. Generate ``--paths`` random paths (lines, circles in any plane, blended polylines; placed in
   the workspace of the named tasks, sizes 0.1-1.0 m, speeds 0.3-1.5 m/s) on the three papers'
   controllers, all on the velocity interface. Unreachable draws are skipped.
2. On the digital twin (nominal model, :mod:`ffgym.baselines.ilc.twin`) refine each path's
   feedforward by norm-optimal ILC (:func:`ffgym.baselines.ilc.twin_ilc.twin_refine`).
3. Fit the MLP of :mod:`.model` (torch, Adam, MSE) to the refined velocity corrections and save
   the weights as ``model.npz`` (numpy inference).

Nothing here touches a scored plant or a held-out path; the run takes a few minutes on one
core. Needs torch (the ``rl`` extra). The model's meta records the plant family it was trained
on (``plant_version`` of :data:`SCENARIO` on :data:`ROBOT`), which the tuner checks against
the job's (:class:`~ffgym.envs.common.StalePlantWarning`).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from ffgym.baselines.ilc.twin_ilc import twin_refine
from ffgym.baselines.ilc.zero_shot_model import MLP, MODEL_FILE, N_FEATURES, features
from ffgym.cell import RobotCell
from ffgym.config import DEFAULT_ROBOT
from ffgym.envs.common import plant_version
from ffgym.errors import FFGymError
from ffgym.parametrizations.sequence import ipo_knots
from ffgym.tasks import Task, circle, custom_task, line, polyline

#: the plant family of the twin it learns on (the nominal model of this scenario's reference
#: draw on this robot)
SCENARIO, ROBOT = "default", DEFAULT_ROBOT

PROFILES = {
    "siasun": {},
    "comrade": dict(accel=3.0, jerk=30.0),
    "krc1": dict(accel=8.0, jerk=80.0, lateral_accel=12.0),
}


def random_task(rng: np.random.Generator, k: int) -> Task:
    ctl = ("siasun", "comrade", "krc1")[k % 3]
    c = np.array([rng.uniform(0.85, 1.1), rng.uniform(-0.2, 0.2), rng.uniform(0.5, 0.8)])
    kind = ("line", "circle", "polyline")[int(rng.integers(3))]
    if kind == "line":
        d = rng.standard_normal(3)
        d /= np.linalg.norm(d)
        half = rng.uniform(0.1, 0.5)
        path = line(tuple(c - half * d), tuple(c + half * d))
        size = 2 * half
    elif kind == "circle":
        n = rng.standard_normal(3)
        n /= np.linalg.norm(n)
        size = 2 * rng.uniform(0.05, 0.2)
        path = circle(tuple(c), size / 2, tuple(n))
    else:
        pts = [tuple(c + rng.uniform(-0.15, 0.15, 3)) for _ in range(4)]
        path = polyline(pts, blend=0.02)
        size = 0.3
    speed = float(rng.uniform(0.3, 1.5))
    return custom_task(
        path,
        speed,
        f"zs-{k}-{kind}",
        kind=kind,
        size=float(size),
        plane="other",
        controller=ctl,
        robot=ROBOT,
        **PROFILES[ctl],
    )


def dataset(n_paths: int, seed: int, iterations: int) -> tuple[np.ndarray, np.ndarray, list[str]]:
    rng = np.random.default_rng(seed)
    X: list[np.ndarray] = []
    Y: list[np.ndarray] = []
    names: list[str] = []
    k = 0
    while len(names) < n_paths and k < 20 * n_paths:
        task = random_task(rng, k)
        k += 1
        try:
            cell = RobotCell.make(task, SCENARIO, robot=ROBOT, interface="velocity")
            ref, nom, ctl = cell.reference, cell.nominal, cell.controller
        except FFGymError:
            continue
        if ref.n_samples > 6000:
            continue
        sig = twin_refine(ref, nom, ctl, "velocity", iterations)
        knots = ipo_knots(ref.n_samples, ctl.ipo_every)
        y = ((sig.v_ff - ref.qd) @ nom.G.T)[knots]  # motor rad/s at the knots
        X.append(features(ref, nom, ctl).reshape(-1, N_FEATURES))
        Y.append(y.reshape(-1))
        names.append(task.name)
        print(f"  path {len(names)}/{n_paths}: {task.name} ({task.controller}, {len(knots)} knots)")
    return np.concatenate(X), np.concatenate(Y), names


def fit(X: np.ndarray, Y: np.ndarray, seed: int, steps: int, hidden: int) -> MLP:
    import torch

    torch.manual_seed(seed)
    x_mean, x_std = X.mean(0), X.std(0) + 1e-9
    y_std = float(Y.std() + 1e-12)
    xt = torch.tensor((X - x_mean) / x_std, dtype=torch.float32)
    yt = torch.tensor(Y / y_std, dtype=torch.float32)[:, None]
    net = torch.nn.Sequential(
        torch.nn.Linear(X.shape[1], hidden),
        torch.nn.Tanh(),
        torch.nn.Linear(hidden, hidden),
        torch.nn.Tanh(),
        torch.nn.Linear(hidden, 1),
    )
    opt = torch.optim.Adam(net.parameters(), lr=2e-3)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, steps)
    g = torch.Generator().manual_seed(seed)
    for step in range(steps):
        idx = torch.randint(0, len(xt), (2048,), generator=g)
        loss = torch.mean((net(xt[idx]) - yt[idx]) ** 2)
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        if step % 1000 == 0 or step == steps - 1:
            with torch.no_grad():
                full = float(torch.mean((net(xt) - yt) ** 2))
            print(f"  step {step}: normalised MSE {full:.4f}")
    lin = [m for m in net if isinstance(m, torch.nn.Linear)]
    return MLP(
        tuple(m.weight.detach().numpy().T.astype(np.float64) for m in lin),
        tuple(m.bias.detach().numpy().astype(np.float64) for m in lin),
        x_mean,
        x_std,
        y_std,
        {},
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ffgym.benchmarks.experiments.zero_shot_train")
    ap.add_argument("--paths", type=int, default=48, help="generated training paths")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--iterations", type=int, default=6, help="twin ILC iterations per path")
    ap.add_argument("--steps", type=int, default=6000, help="Adam steps")
    ap.add_argument("--hidden", type=int, default=64)
    ap.add_argument("--out", type=Path, default=MODEL_FILE)
    a = ap.parse_args(argv)
    if a.paths < 1 or a.steps < 1:
        print("ffgym: --paths and --steps must be >= 1", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    X, Y, names = dataset(a.paths, a.seed, a.iterations)
    t1 = time.perf_counter()
    model = fit(X, Y, a.seed, a.steps, a.hidden)
    meta = {
        "command": "python -m ffgym.benchmarks.experiments.zero_shot_train "
        f"--paths {a.paths} --seed {a.seed} --iterations {a.iterations} "
        f"--steps {a.steps} --hidden {a.hidden}",
        "scenario": SCENARIO,
        "robot": ROBOT,
        "plant_version": plant_version(SCENARIO, ROBOT),
        "paths": names,
        "samples": int(len(Y)),
        "data_s": round(t1 - t0, 1),
        "fit_s": round(time.perf_counter() - t1, 1),
    }
    model = MLP(model.weights, model.biases, model.x_mean, model.x_std, model.y_std, meta)
    model.save(a.out)
    print(f"wrote {a.out} ({a.out.stat().st_size / 1024:.0f} kB): {meta['samples']} samples")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
