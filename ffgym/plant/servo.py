"""The standard industrial servo: cascaded position P / velocity PI / current-loop lag.

Per motor (the loops close on motor coordinates, theta = G q):

* interpolation: commands arrive every ``ipo_dt`` and are linearly interpolated to the servo
  grid (:func:`ipo_interpolate`), then reach the drive ``delay_cycles`` servo cycles late;
* position loop: ``w_cmd = Kp (theta_c - theta_meas) + w_ff``;
* velocity loop: ``tau_cmd = Kv (w_cmd - w_meas) + Ki * integral(...) + tau_ff``, with
  conditional integration (anti-windup) and saturation at the peak motor torque;
* current loop: a first-order lag of bandwidth ``current_bandwidth_hz``, simulated exactly by
  MuJoCo's ``filterexact`` actuator dynamics at the physics rate;
* measurement: quantised encoder, speed from the differentiated encoder through a first-order
  low-pass, one servo cycle of measurement delay.

Gains are derived as a servo engineer tunes an LTI loop: for the nominal motor-side inertia at
the robot's home pose (:func:`derive_gains`). That configuration dependence is why
feedforward is needed at all. The loop itself runs in the compiled kernel of
:mod:`ffgym.plant.kernel`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ffgym.config import ControllerConfig, DriveTrain
from ffgym.errors import ConfigError
from ffgym.nominal import NominalModel


@dataclass(frozen=True)
class ServoGains:
    """Motor-side gains: kp (1/s), kv (N m s/rad), ki (N m/rad), and the inertia they assume."""

    kp: np.ndarray
    kv: np.ndarray
    ki: np.ndarray
    inertia: np.ndarray  # kg m^2, nominal motor-side inertia at the home pose


def derive_gains(nominal: NominalModel, cfg: ControllerConfig) -> ServoGains:
    q_home = np.asarray(nominal.robot.home, float)
    G = nominal.G
    Ginv = np.linalg.inv(G)
    # joint-space inertia (links + reflected rotors) seen from the motors
    M_motor = Ginv.T @ nominal.mass_matrix(q_home) @ Ginv
    inertia = np.diag(M_motor).copy()
    bw, kp = axis_tuning(cfg, nominal.robot.drives)
    w = 2 * np.pi * bw
    kv = inertia * w
    ki = kv * w * cfg.integral_corner_ratio
    return ServoGains(kp=kp, kv=kv, ki=ki, inertia=inertia)


def axis_tuning(cfg: ControllerConfig, drives: DriveTrain) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis velocity bandwidth (Hz) and position gain (1/s) of a robot on a controller.

    A controller's gain tuples have one entry per axis of the arms it is written for (the
    shipped ones: six, main axes then hand axes). Axis i of the robot uses entry
    ``drives.servo_axis[i]`` (default: entry i), times ``drives.bandwidth_scale[i]`` (default
    1): the robot's drive file says which of its axes are hand axes and how far its gear
    resonances let the loops be tuned. An axis whose entry the tables lack is a ConfigError
    (never a silently reused value).
    """
    n = drives.n
    idx = np.asarray(drives.servo_axis if drives.servo_axis else range(n), int)
    scale = np.asarray(drives.bandwidth_scale if drives.bandwidth_scale else np.ones(n), float)
    bw = np.asarray(cfg.velocity_bandwidth_hz, float)
    kp = np.asarray(cfg.kp, float)
    for field, table in (("velocity_bandwidth_hz", bw), ("kp", kp)):
        missing = [i + 1 for i, k in enumerate(idx) if k >= len(table)]
        if missing:
            raise ConfigError(
                f"controller {cfg.name!r}: {field} has {len(table)} entries, axis "
                f"{missing[0]} of this {n}-axis robot needs entry {idx[missing[0] - 1] + 1}; "
                "give the controller a value per axis or map the axis with servo_axis in the "
                "robot's drive file"
            )
    return bw[idx] * scale, kp[idx] * scale


def ipo_interpolate(x: np.ndarray, every: int) -> np.ndarray:
    """Sample a servo-grid signal (N, n) at the interpolation cycle and interpolate linearly.

    This is what the controller does with commands that arrive every ``every`` servo cycles;
    the result differs from ``x`` between interpolation instants (chord error).
    """
    if every == 1:
        return np.array(x, float)
    n_samples = len(x)
    idx = np.arange(0, n_samples, every)
    if idx[-1] != n_samples - 1:
        idx = np.append(idx, n_samples - 1)
    k = np.arange(n_samples)
    return np.stack([np.interp(k, idx, x[idx, j]) for j in range(x.shape[1])], axis=1)


def delay(x: np.ndarray, cycles: int) -> np.ndarray:
    """Transport delay: the drive sees sample k - cycles (the first sample is held)."""
    if cycles <= 0:
        return x
    return np.concatenate([np.repeat(x[:1], cycles, axis=0), x[:-cycles]], axis=0)


def lowpass_alpha(cutoff_hz: float, dt: float) -> float:
    """Coefficient of the discrete first-order low-pass y += alpha (x - y)."""
    wdt = 2 * np.pi * cutoff_hz * dt
    return wdt / (1.0 + wdt)
