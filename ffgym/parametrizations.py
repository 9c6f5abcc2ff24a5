"""Feedforward parametrisations: a parameter vector <-> the signals the controller receives.

Every parametrisation has a physical view (``default``, ``low``, ``high`` in the units of its
``names``) and a normalised view in ``[-1, 1]^dim`` for RL, piecewise linear per entry with the
default at 0 (so the normalised zero vector is the standard controller). It acts on top of a
``base`` :class:`~ffgym.record.FeedforwardSignals` (the interface's factory default unless a
tuner supplies e.g. a learned torque feedforward).

Registry: :data:`PARAMETRIZATIONS`; build one with :func:`make_parametrization`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Callable

import numpy as np

from ffgym.config import Interface
from ffgym.errors import ConfigError
from ffgym.feedforward import for_interface, nominal_torque
from ffgym.nominal import NominalModel
from ffgym.record import FeedforwardSignals, Reference


class Parametrization(ABC):
    """Base class. Subclasses set ``name``, ``interfaces`` and fill ``names``, ``default``,
    ``low``, ``high`` in ``__init__``, and implement :meth:`decode`."""

    name: str = ""
    interfaces: tuple[Interface, ...] = ()
    names: list[str]
    default: np.ndarray
    low: np.ndarray
    high: np.ndarray

    def __init__(self, reference: Reference, nominal: NominalModel, interface: Interface,
                 base: FeedforwardSignals | None = None) -> None:
        if interface not in self.interfaces:
            raise ConfigError(f"parametrization {self.name!r} needs one of the interfaces "
                              f"{', '.join(self.interfaces)}; the task's controller has {interface!r}")
        self.reference = reference
        self.nominal = nominal
        self.interface = interface
        self.base = base if base is not None else for_interface(interface, reference)

    @property
    def dim(self) -> int:
        return len(self.default)

    @abstractmethod
    def decode(self, params: np.ndarray) -> FeedforwardSignals:
        """Physical parameters -> signals on the servo grid."""

    # ---------------------------------------------------------------- views
    def check(self, params: np.ndarray) -> np.ndarray:
        p = np.asarray(params, dtype=float).reshape(-1)
        if p.shape != (self.dim,):
            raise ValueError(f"{self.name}: expected {self.dim} parameters, got {p.size}")
        bad = ~np.isfinite(p)
        if bad.any():
            which = ", ".join(f"{i} ({self.names[i]})" for i in np.flatnonzero(bad)[:8])
            raise ValueError(f"{self.name}: non-finite parameter(s) at index {which}")
        return p

    def clip(self, params: np.ndarray) -> tuple[np.ndarray, bool]:
        p = self.check(params)
        c = np.clip(p, self.low, self.high)
        return c, bool(np.any(c != p))

    def normalize(self, params: np.ndarray) -> np.ndarray:
        p = self.check(params)
        up = np.where(self.high > self.default, self.high - self.default, 1.0)
        dn = np.where(self.default > self.low, self.default - self.low, 1.0)
        return np.where(p >= self.default, (p - self.default) / up, (p - self.default) / dn)

    def denormalize(self, u: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float).reshape(-1)
        return np.where(u >= 0, self.default + u * (self.high - self.default),
                        self.default + u * (self.default - self.low))

    def decode_normalized(self, u: np.ndarray) -> FeedforwardSignals:
        return self.decode(self.denormalize(u))


class VffPoly(Parametrization):
    """First paper, Eq. 10-12: per joint v_ff = sum_l u_l q_d^(l), l = 0..3.

    Parameters per joint: u0 (1/s), u1 (-), u2 (s), u3 (s^2); default (0, 1, 0, 0) = unity
    velocity feedforward. Torque feedforward comes from ``base``.
    """

    name = "vff-poly"
    interfaces = ("velocity", "torque+velocity")
    SPAN = np.array([0.05, 0.5, 0.05, 2e-3])

    def __init__(self, reference: Reference, nominal: NominalModel, interface: Interface,
                 base: FeedforwardSignals | None = None) -> None:
        super().__init__(reference, nominal, interface, base)
        n = reference.n_joints
        self.names = [f"u{l}_j{j + 1}" for j in range(n) for l in range(4)]
        self.default = np.tile([0.0, 1.0, 0.0, 0.0], n)
        self.low = self.default - np.tile(self.SPAN, n)
        self.high = self.default + np.tile(self.SPAN, n)
        r = reference
        self._derivs = np.stack([r.q, r.qd, r.qdd, r.qddd], axis=2)  # (N, n, 4)

    def decode(self, params: np.ndarray) -> FeedforwardSignals:
        u = self.check(params).reshape(-1, 4)
        v = np.einsum("knl,nl->kn", self._derivs, u)
        return FeedforwardSignals(q_c=self.base.q_c, v_ff=v, tau_ff=self.base.tau_ff)


class TffGain(Parametrization):
    """Per joint gain g (-) and offset b (N m) on the nominal inverse-dynamics torque:
    tau_ff = tau_base + g * tau_nominal + b. Default g = 0, b = 0 (the standard controller);
    g = 1 is the ``model`` controller."""

    name = "tff-gain"
    interfaces = ("torque+velocity",)

    def __init__(self, reference: Reference, nominal: NominalModel, interface: Interface,
                 base: FeedforwardSignals | None = None) -> None:
        super().__init__(reference, nominal, interface, base)
        n = reference.n_joints
        self.names = [f"g_j{j + 1}" for j in range(n)] + [f"b_j{j + 1}" for j in range(n)]
        peak = nominal.robot.drives.peak_motor_torque() * np.asarray(nominal.robot.drives.gear)
        self.default = np.zeros(2 * n)
        self.low = np.concatenate([np.full(n, -1.0), -0.05 * peak])
        self.high = np.concatenate([np.full(n, 2.0), 0.05 * peak])
        self._tau = nominal_torque(reference, nominal)

    def decode(self, params: np.ndarray) -> FeedforwardSignals:
        p = self.check(params)
        n = self.reference.n_joints
        tau = self.base.tau_ff + self._tau * p[:n] + p[n:]
        return FeedforwardSignals(q_c=self.base.q_c, v_ff=self.base.v_ff, tau_ff=tau)


PARAMETRIZATIONS: dict[str, Callable[..., Parametrization]] = {
    VffPoly.name: VffPoly,
    TffGain.name: TffGain,
}


def make_parametrization(name: str, reference: Reference, nominal: NominalModel,
                         interface: Interface, base: FeedforwardSignals | None = None) -> Parametrization:
    try:
        cls = PARAMETRIZATIONS[name]
    except KeyError:
        raise ConfigError(f"unknown parametrization {name!r}; known: {', '.join(PARAMETRIZATIONS)}") from None
    return cls(reference, nominal, interface, base)
