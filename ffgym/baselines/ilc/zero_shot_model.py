"""``zero-shot``: a learned inverse of the servo loop, in the spirit of Chen and Wen (a neural
network trained on ILC-refined commands of many simulated trajectories that proposes the
command for a new trajectory without running it).

What it learns: per motor, the velocity-feedforward correction (rad/s, motor side, on top of the
unity velocity feedforward) that norm-optimal ILC on the digital twin converged to, from the
local reference around each interpolation instant: the desired motor speed and acceleration,
the nominal motor torque through the inverse of the velocity PI (the third paper's
pre-compensation, rad/s) and the same torque over ``kv``, each at seven time offsets from
-40 ms to +40 ms, and the controller's published settings (position gain, velocity bandwidth,
interpolation and servo periods). One small MLP (32-64-64-1, tanh) serves every motor, path
and controller. Trained only on generated paths on the twin (nominal model; never on the scored
plant nor on the held-out paths of the ``generalization`` suite): ``python -m
ffgym.benchmarks.experiments.zero_shot_train`` (docs/tuners.md). Inference is numpy only (no torch at run
time); the weights ship in the package (``ilc/zero_shot_model.npz``, a few tens of kB).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ffgym.config import ControllerConfig
from ffgym.errors import ConfigError
from ffgym.feedforward import for_interface
from ffgym.nominal import NominalModel
from ffgym.parametrizations.precomp import pi_inverse
from ffgym.parametrizations.sequence import ipo_knots
from ffgym.plant.servo import derive_gains
from ffgym.provenance import with_stack
from ffgym.record import FeedforwardSignals, Reference

MODEL_FILE = Path(__file__).with_name("zero_shot_model.npz")
OFFSETS_S = (-0.04, -0.02, -0.01, 0.0, 0.01, 0.02, 0.04)
N_FEATURES = 4 * len(OFFSETS_S) + 4


def motor_signals(
    reference: Reference, nominal: NominalModel, controller: ControllerConfig
) -> tuple[np.ndarray, np.ndarray]:
    """Servo-grid per-motor signals (N, n, 4) and controller settings (n, 4)."""
    G = np.asarray(nominal.G, float)
    Ginv = np.linalg.inv(G)
    g = derive_gains(nominal, controller)
    tau = nominal.inverse_dynamics(reference.q, reference.qd, reference.qdd) @ Ginv  # motor rows
    pc = pi_inverse(tau, g.kv, g.ki, reference.dt)
    sig = np.stack(
        [reference.qd @ G.T, 0.05 * (reference.qdd @ G.T), pc, tau / g.kv[None, :]], axis=2
    )
    wv = g.kv / g.inertia
    ctl = np.stack(
        [
            g.kp / 20.0,
            wv / 100.0,
            np.full_like(g.kp, controller.ipo_dt * 100.0),
            np.full_like(g.kp, controller.servo_dt * 1000.0),
        ],
        axis=1,
    )
    return sig, ctl


def features(
    reference: Reference, nominal: NominalModel, controller: ControllerConfig
) -> np.ndarray:
    """(M, n, N_FEATURES) at the interpolation instants (knots) of the controller."""
    sig, ctl = motor_signals(reference, nominal, controller)
    t = reference.t
    knots = ipo_knots(reference.n_samples, controller.ipo_every)
    tk = t[knots]
    cols = []
    for off in OFFSETS_S:
        ts = np.clip(tk + off, t[0], t[-1])
        idx = np.clip(np.round((ts - t[0]) / reference.dt).astype(int), 0, len(t) - 1)
        cols.append(sig[idx])  # (M, n, 4)
    x = np.concatenate(cols, axis=2)
    c = np.broadcast_to(ctl[None, :, :], (len(knots), *ctl.shape))
    return np.concatenate([x, c], axis=2)


@dataclass(frozen=True)
class MLP:
    """A small tanh MLP with input/output normalisation (numpy inference)."""

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    x_mean: np.ndarray
    x_std: np.ndarray
    y_std: float
    meta: dict

    def __call__(self, x: np.ndarray) -> np.ndarray:
        h = (x - self.x_mean) / self.x_std
        for k, (W, b) in enumerate(zip(self.weights, self.biases)):
            h = h @ W + b
            if k < len(self.weights) - 1:
                h = np.tanh(h)
        return h[..., 0] * self.y_std

    def save(self, path: Path) -> None:
        arrays = {f"W{k}": W for k, W in enumerate(self.weights)}
        arrays.update({f"b{k}": b for k, b in enumerate(self.biases)})
        arrays.update(
            x_mean=self.x_mean,
            x_std=self.x_std,
            y_std=np.array(self.y_std),
            meta=np.array(json.dumps(with_stack(self.meta))),  # what it was trained with
        )
        np.savez_compressed(path, allow_pickle=False, **arrays)

    @classmethod
    def load(cls, path: Path = MODEL_FILE) -> MLP:
        if not Path(path).exists():
            raise ConfigError(
                f"zero-shot model {Path(path).name} not found; train it with "
                "python -m ffgym.benchmarks.experiments.zero_shot_train"
            )
        z = np.load(path, allow_pickle=False)
        n_layers = sum(1 for k in z.files if k.startswith("W"))
        return cls(
            tuple(z[f"W{k}"] for k in range(n_layers)),
            tuple(z[f"b{k}"] for k in range(n_layers)),
            z["x_mean"],
            z["x_std"],
            float(z["y_std"]),
            json.loads(str(z["meta"])),
        )


def propose(
    model: MLP,
    reference: Reference,
    nominal: NominalModel,
    controller: ControllerConfig,
    interface: str,
) -> FeedforwardSignals:
    """The zero-shot feedforward of a path: unity velocity feedforward plus the predicted
    correction (knot values, linear between knots as the controller interpolates)."""
    if interface == "position":
        raise ConfigError(
            "zero-shot proposes velocity feedforward; the position interface has none"
        )
    x = features(reference, nominal, controller)
    y = model(x)  # (M, n) motor rad/s
    y[0] = 0.0
    knots = ipo_knots(reference.n_samples, controller.ipo_every)
    k = np.arange(reference.n_samples)
    c = np.stack([np.interp(k, knots, y[:, i]) for i in range(y.shape[1])], axis=1)
    v = reference.qd + c @ np.linalg.inv(nominal.G).T
    return for_interface(interface, reference, v_ff=v)  # type: ignore[arg-type]
