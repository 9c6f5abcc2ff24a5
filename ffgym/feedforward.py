"""Feedforward signals of the three controller interfaces and the fixed feedforward modes.

What a tuner may change depends on the interface (DESIGN 3, "Controller interfaces"):

* ``position``: only the commanded joint path ``q_c``; the controller derives its own velocity
  feedforward from it (:func:`position_vff`, unity gain) and has no torque input;
* ``velocity``: ``q_c`` (default ``q_d``) and ``v_ff``;
* ``torque+velocity``: ``q_c``, ``v_ff`` and ``tau_ff``.

:func:`check_signals` is the rule the benchmark applies to every trial and every evaluated
feedforward: the signals an interface does not accept must be its defaults, and every signal
must be finite and within the published :class:`Limits`.

Parametrisations (parameter vector <-> signals) live in :mod:`ffgym.parametrizations`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ffgym.config import ControllerConfig, Interface
from ffgym.errors import ConfigError, apart
from ffgym.nominal import NominalModel
from ffgym.record import FeedforwardSignals, Reference

#: the fixed feedforward modes of ``ffgym run --feedforward`` (see :func:`fixed_feedforward`)
FeedforwardMode = Literal["none", "standard", "model"]
FEEDFORWARD_MODES: tuple[FeedforwardMode, ...] = ("none", "standard", "model")
# former names, kept for code written against them
FixedController = FeedforwardMode
FIXED_CONTROLLERS = FEEDFORWARD_MODES


@dataclass(frozen=True, eq=False)
class Limits:
    """Published signal limits of the robot and its controller: ``joint_speed`` (rad/s, the
    largest speed command the controller accepts: its overspeed window, ``overspeed_factor``
    times the datasheet joint speed, as the drive would trip beyond it), ``peak_torque`` (N m,
    joint side: gear ratio times the peak motor torque), ``q_low`` / ``q_high`` (rad, the joint
    range). Arrays of one entry per joint."""

    joint_speed: np.ndarray
    peak_torque: np.ndarray
    q_low: np.ndarray
    q_high: np.ndarray

    @classmethod
    def of(cls, nominal: NominalModel, overspeed_factor: float = 1.0) -> Limits:
        d = nominal.robot.drives
        return cls(
            joint_speed=overspeed_factor * np.asarray(d.joint_speed, float),
            peak_torque=np.asarray(d.gear, float) * d.peak_motor_torque(),
            q_low=np.asarray(nominal.lower, float),
            q_high=np.asarray(nominal.upper, float),
        )

    @classmethod
    def published(cls, nominal: NominalModel, controller: ControllerConfig) -> Limits:
        """The limits the controller publishes and :func:`check_signals` holds every trial
        to (its overspeed window on the joint speed)."""
        return cls.of(nominal, controller.overspeed_factor)


#: share of each published limit a model-based tuner's signals keep within
#: (:func:`within_limits`): the rest is left to the feedback and to the noise
LIMIT_MARGIN = 0.95


def within_limits(
    interface: Interface,
    ref: Reference,
    limits: Limits,
    ff: FeedforwardSignals,
    margin: float = LIMIT_MARGIN,
) -> FeedforwardSignals:
    """``ff`` projected onto the box of the published ``limits`` shrunk by ``margin``: what
    :func:`check_signals` accepts, with room to spare. ``q_c`` is clipped into the joint
    range less ``(1 - margin) / 2`` of its span at each end (never tighter than ``q_d``,
    which the range holds); ``v_ff`` and ``tau_ff`` into ``margin`` times the joint speed and
    the peak torque. On ``position`` the derived speed is kept by scaling each joint's
    offset from ``q_d`` (:func:`within_joint_speed`). Signals already within come back as
    they are (the same object)."""
    lo, hi = _range_box(ref, limits, margin)
    q_c = np.asarray(ff.q_c, float)
    if interface == "position":
        q = np.clip(q_c, lo, hi) if np.any((q_c < lo) | (q_c > hi)) else q_c
        q = within_joint_speed(ref, q, margin * limits.joint_speed)
        if q is ff.q_c:
            return ff
        return for_interface("position", ref, q_c=q)
    vmax, tmax = margin * limits.joint_speed, margin * limits.peak_torque
    out = (
        np.any((q_c < lo) | (q_c > hi))
        or np.any(np.abs(ff.v_ff) > vmax)
        or np.any(np.abs(ff.tau_ff) > tmax)
    )
    if not out:
        return ff
    return FeedforwardSignals(
        q_c=np.clip(q_c, lo, hi),
        v_ff=np.clip(ff.v_ff, -vmax, vmax),
        tau_ff=np.clip(ff.tau_ff, -tmax, tmax),
    )


def _range_box(ref: Reference, limits: Limits, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """(N, n) bounds of ``q_c``: the joint range less the margin, widened to hold ``q_d``."""
    edge = 0.5 * (1.0 - margin) * (limits.q_high - limits.q_low)
    lo = np.minimum(limits.q_low + edge, ref.q)
    hi = np.maximum(limits.q_high - edge, ref.q)
    return lo, hi


def within_joint_speed(ref: Reference, q_c: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """``q_c`` with each joint's offset from the reference scaled down, only where needed, so
    that the speed the position interface derives from it (:func:`position_vff`) stays within
    ``speed`` (rad/s per joint); ``q_c`` itself (the same object) where it does already."""
    d = q_c - ref.q
    grad = np.gradient(d, ref.dt, axis=0)  # the derived speed is qd + grad, linear in the offset
    out: np.ndarray | None = None
    for j in range(ref.n_joints):
        over = np.abs(ref.qd[:, j] + grad[:, j]) > speed[j]
        if over.any():  # |qd + s grad| <= lim at every sample: s <= (lim - sign(grad) qd) / |grad|
            gk, vk = grad[over, j], ref.qd[over, j]
            s = float(np.min((speed[j] - np.sign(gk) * vk) / np.abs(gk)))
            out = np.array(q_c, float) if out is None else out
            out[:, j] = ref.q[:, j] + max(s, 0.0) * d[:, j]
    return q_c if out is None else out


def position_vff(ref: Reference, q_c: np.ndarray) -> np.ndarray:
    """The velocity feedforward a position-interface controller derives from its command path:
    the reference speed plus the derivative of the command's offset from the reference (so the
    standard command ``q_c = q_d`` gives exactly ``q_d'``)."""
    dq = np.asarray(q_c, float) - ref.q
    if not dq.any():
        return ref.qd
    return ref.qd + np.gradient(dq, ref.dt, axis=0)


#: relative tolerance of the signal checks (the float round-off of a rebuilt signal)
_TOL = 1e-9


def _first(mask: np.ndarray) -> tuple[int, int]:
    k, j = np.argwhere(mask)[0]
    return int(k), int(j)


def check_signals(
    interface: Interface, ref: Reference, limits: Limits, ff: FeedforwardSignals
) -> str | None:
    """None if the interface accepts ``ff``, else one line naming the signal, joint and sample.

    ``position``: ``v_ff`` must be the controller's own (:func:`position_vff` of ``q_c``) and
    ``tau_ff`` zero; ``velocity``: ``tau_ff`` zero; every interface: finite signals of the
    reference's shape, ``q_c`` within the joint range, ``|v_ff|`` within the joint speed,
    ``|tau_ff|`` within the peak torque."""
    shape = ref.q.shape
    for name in ("q_c", "v_ff", "tau_ff"):
        a = np.asarray(getattr(ff, name))
        if a.shape != shape:
            return f"{name} has shape {a.shape}, the task needs {shape} (samples, joints)"
        bad = ~np.isfinite(a)
        if bad.any():
            k, j = _first(bad)
            return f"{name} is not finite at joint {j + 1}, sample {k}"
    if interface == "position":
        own = position_vff(ref, ff.q_c)
        off = np.abs(ff.v_ff - own) > _TOL * (1.0 + np.abs(own))
        if off.any():
            k, j = _first(off)
            return (
                f"v_ff at joint {j + 1}, sample {k} is not the controller's own: the position "
                "interface accepts q_c only and derives its velocity feedforward from it"
            )
    if interface in ("position", "velocity"):
        off = ff.tau_ff != 0.0
        if off.any():
            k, j = _first(off)
            return f"tau_ff at joint {j + 1}, sample {k}: the {interface} interface has no torque input"
    lo, hi = limits.q_low - 1e-9, limits.q_high + 1e-9
    out = (ff.q_c < lo) | (ff.q_c > hi)
    if out.any():
        k, j = _first(out)
        q, below = ff.q_c[k, j], ff.q_c[k, j] < lo[j]
        shown, edge = apart(q, (limits.q_low if below else limits.q_high)[j], 4, "g")
        other = f"{(limits.q_high if below else limits.q_low)[j]:.4g}"
        low, high = (edge, other) if below else (other, edge)
        return (
            f"q_c at joint {j + 1}, sample {k} = {shown} rad is outside the joint "
            f"range [{low}, {high}]"
        )
    out = np.abs(ff.v_ff) > limits.joint_speed * (1.0 + _TOL)
    if out.any():
        k, j = _first(out)
        shown, limit = apart(ff.v_ff[k, j], limits.joint_speed[j], 4, "g")
        return (
            f"v_ff at joint {j + 1}, sample {k} = {shown} rad/s exceeds the joint "
            f"speed {limit} rad/s"
        )
    out = np.abs(ff.tau_ff) > limits.peak_torque * (1.0 + _TOL)
    if out.any():
        k, j = _first(out)
        shown, limit = apart(ff.tau_ff[k, j], limits.peak_torque[j], 4, "g")
        return (
            f"tau_ff at joint {j + 1}, sample {k} = {shown} N m exceeds the peak torque {limit} N m"
        )
    return None


def for_interface(
    interface: Interface,
    ref: Reference,
    q_c: np.ndarray | None = None,
    v_ff: np.ndarray | None = None,
    tau_ff: np.ndarray | None = None,
) -> FeedforwardSignals:
    """Assemble the signals an interface accepts; anything it does not expose is an error.
    Defaults: ``q_c = q_d``, ``v_ff = q_d'`` (position: :func:`position_vff`), ``tau_ff = 0``."""
    zero = np.zeros_like(ref.q)
    if interface == "position":
        if v_ff is not None or tau_ff is not None:
            raise ConfigError(
                "the position interface accepts only a commanded path q_c; "
                "its velocity feedforward is derived from q_c"
            )
        q_c = ref.q if q_c is None else np.asarray(q_c)
        return FeedforwardSignals(q_c=q_c, v_ff=position_vff(ref, q_c), tau_ff=zero)
    if interface == "velocity" and tau_ff is not None:
        raise ConfigError("the velocity interface has no torque feedforward input")
    return FeedforwardSignals(
        q_c=ref.q if q_c is None else np.asarray(q_c),
        v_ff=ref.qd if v_ff is None else np.asarray(v_ff),
        tau_ff=zero if tau_ff is None else np.asarray(tau_ff),
    )


def nominal_torque(ref: Reference, nominal: NominalModel) -> np.ndarray:
    """Nominal inverse dynamics (RNEA + reflected rotors + identified friction) of q_d, N m."""
    return nominal.inverse_dynamics(ref.q, ref.qd, ref.qdd)


def fixed_feedforward(
    mode: str, interface: Interface, ref: Reference, nominal: NominalModel
) -> FeedforwardSignals:
    """``none``: no feedforward; ``standard``: the interface's factory default (unity velocity
    feedforward); ``model``: nominal inverse-dynamics torque plus unity velocity feedforward."""
    if mode == "standard":
        return for_interface(interface, ref)
    if mode == "none":
        # the controller's own velocity feedforward switched off, whatever the interface
        zero = np.zeros_like(ref.q)
        return FeedforwardSignals(q_c=ref.q, v_ff=zero, tau_ff=zero)
    if mode == "model":
        if interface != "torque+velocity":
            raise ConfigError(
                f"feedforward 'model' needs torque feedforward, which the {interface} "
                "interface does not have; use --interface torque+velocity"
            )
        return for_interface(interface, ref, tau_ff=nominal_torque(ref, nominal))
    raise ConfigError(f"unknown feedforward mode {mode!r}; known: {', '.join(FEEDFORWARD_MODES)}")
