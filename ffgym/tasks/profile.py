"""The speed profile along a path.

:func:`plan_motion` limits the path speed by the task speed, by the lateral acceleration on
curves and to rest at sharp corners, with a path-acceleration limit, then makes it
jerk-limited by a moving-average filter (an S-curve).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ffgym.errors import TaskError
from ffgym.tasks.geometry import CartesianPath


@dataclass(frozen=True)
class Motion:
    t: np.ndarray  # s
    s: np.ndarray  # m
    sd: np.ndarray  # m/s


def _plan_piece(
    length: float, v_lim: np.ndarray, ds: float, a: float, dt: float, t_j: float
) -> np.ndarray:
    """Arc length on the time grid for one rest-to-rest piece."""
    v = v_lim.copy()
    v[0] = v[-1] = 0.0
    for i in range(1, len(v)):  # forward: accelerate at most a
        v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2 * a * ds))
    for i in range(len(v) - 2, -1, -1):  # backward: brake at most a
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2 * a * ds))
    s_grid = np.linspace(0.0, length, len(v))
    dts = 2 * ds / np.maximum(v[1:] + v[:-1], 1e-12)
    t_of_s = np.concatenate([[0.0], np.cumsum(dts)])
    n_t = max(int(math.ceil(t_of_s[-1] / dt)), 1)
    t = np.arange(n_t + 1) * dt
    s_trap = np.interp(t, t_of_s, s_grid)
    v_t = np.diff(s_trap) / dt
    w = max(int(round(t_j / dt)), 1)
    # moving average over t_j: trapezoidal acceleration, jerk <= a / t_j (S-curve)
    v_s = np.convolve(np.concatenate([np.zeros(w), v_t, np.zeros(w)]), np.ones(w) / w, "full")
    nz = np.nonzero(v_s > 1e-12)[0]
    v_s = v_s[nz[0] : nz[-1] + 1] if len(nz) else v_s[:1]
    s = np.concatenate([[0.0], np.cumsum(v_s) * dt])
    return s * (length / s[-1])


def plan_motion(
    path: CartesianPath, speed: float, accel: float, jerk: float, lateral_accel: float, dt: float
) -> Motion:
    """Jerk-limited speed profile along ``path`` sampled every ``dt`` seconds."""
    if not (speed > 0 and accel > 0 and jerk > 0 and lateral_accel > 0):
        raise TaskError("speed, accel, jerk and lateral_accel must be positive")
    stops = [0.0, *path.corners(), path.length]
    s_all: list[np.ndarray] = []
    offset = 0.0
    for a0, a1 in zip(stops[:-1], stops[1:]):
        length = a1 - a0
        n = max(int(math.ceil(length / 2e-4)), 2)
        grid = np.linspace(a0, a1, n + 1)
        _, _, kap = path.sample(grid)
        v_lim = np.minimum(speed, np.sqrt(lateral_accel / np.maximum(kap, 1e-12)))
        piece = _plan_piece(length, v_lim, length / n, accel, dt, accel / jerk) + a0
        s_all.append(piece if not s_all else piece[1:])
        offset = a1
    s = np.concatenate(s_all)
    s[-1] = offset
    t = np.arange(len(s)) * dt
    return Motion(t=t, s=s, sd=np.gradient(s, dt))
