"""Iterative learning control on the knot grid of the interpolator: a plain P-type (Arimoto)
ILC (``p-ilc``) and a norm-optimal, lifted ILC (``no-ilc``).

Both learn one correction value per interpolation instant ("knot") and motor on the signal the
interface accepts (:data:`~ffgym.baselines.ilc.lifted.CHANNEL_OF_INTERFACE`): the command path
``q_c`` on ``position`` (its derivative joins the velocity feedforward, as the controller derives
it), the velocity feedforward ``v_ff`` on ``velocity``, the torque feedforward ``tau_ff`` on
``torque+velocity``. Learning happens in motor coordinates ``theta = G q``, where the servo
loops close and decouple; the error is what the encoders measure, ``e = theta_d - theta_meas``
at the knots. Every trial sends signals (no parametrisation is decoded by the harness).

* P-type (Arimoto et al. 1984; Bristow, Tharayil and Alleyne, IEEE Control Systems Magazine
  2006, Sec. "Design"): ``u+ = Q (u + gamma L e(. + lead))``, with ``L`` the low-frequency
  inverse of the loop on the channel (1 on ``q_c``, ``kp`` on ``v_ff``, ``kv kp`` on ``tau_ff``),
  a time lead and a zero-phase Butterworth Q-filter.
* Norm-optimal (Amann, Owens and Rogers, IEE Proc. Control Theory Appl. 1996; on industrial
  robots Gunnarsson and Norrlöf): ``du = argmin |e - P du|_Q^2 + |du|_S^2 + |u + du|_R^2`` per
  motor with the lifted model ``P`` of :class:`~ffgym.baselines.ilc.lifted.LoopModel`, then the
  Q-filter. ``S`` and ``R`` are given relative to ``mean(diag(P^T P))`` (dimensionless).

Safeguard (both): a trial that faults or scores worse than ``1 + tol`` times the best is
rejected; learning restarts from the best correction with half the step. Stop rule (both):
``patience`` runs (default 5; 0: never stop) in a row without a 1 % improvement of the best
score end the tuning before the budget.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.linalg import LinAlgError, cho_factor, cho_solve
from scipy.signal import butter, filtfilt

from ffgym.baselines.ilc.lifted import (
    CHANNEL_OF_INTERFACE,
    Channel,
    LoopModel,
    ModelConditionError,
)
from ffgym.config import ControllerConfig
from ffgym.errors import ConfigError
from ffgym.feedforward import Limits, for_interface, within_limits
from ffgym.nominal import NominalModel
from ffgym.parametrizations.sequence import apply_correction, ipo_knots
from ffgym.plant.servo import derive_gains
from ffgym.record import FeedforwardSignals, MeasuredRun, Reference, RunRecord
from ffgym.tuning import Trial, Tuner, TuningContext


def controller_of(obj: Any) -> ControllerConfig:
    """The controller's published settings (rates, gains) of a tuning context or task view."""
    c = obj.controller
    if not isinstance(c, ControllerConfig):
        raise ConfigError(f"{type(obj).__name__} carries no controller settings")
    return c


def interface_of(obj: Any) -> str:
    """The interface of a tuning context or task view."""
    return str(obj.interface)


def same_reference(a: Reference, b: Reference) -> bool:
    return a.n_samples == b.n_samples and a.dt == b.dt and np.array_equal(a.q, b.q)


class KnotSignals:
    """Corrections on the knot grid (motor side) <-> feedforward signals of one task."""

    def __init__(
        self,
        reference: Reference,
        nominal: NominalModel,
        controller: ControllerConfig,
        interface: str,
        channel: Channel | None = None,
        base: FeedforwardSignals | None = None,
        limits: Limits | None = None,
    ) -> None:
        self.reference = reference
        # every signal stays within the published limits with a margin (within_limits)
        self.limits = Limits.published(nominal, controller) if limits is None else limits
        self.interface = interface
        self.channel: Channel = channel or CHANNEL_OF_INTERFACE[interface]
        if self.channel == "tau_ff" and interface != "torque+velocity":
            raise ConfigError(f"the {interface} interface has no torque feedforward")
        if self.channel == "q_c" and interface != "position":
            raise ConfigError(f"the {interface} interface executes q_c = q_d")
        if self.channel == "v_ff" and interface == "position":
            raise ConfigError("the position interface derives v_ff from q_c; learn q_c")
        self.G = np.asarray(nominal.G, float)
        self.Ginv = np.linalg.inv(self.G)
        self.knots = ipo_knots(reference.n_samples, controller.ipo_every)
        self.ipo_dt = controller.ipo_dt
        self.base = base if base is not None else for_interface(interface, reference)  # type: ignore[arg-type]
        self._k = np.arange(reference.n_samples)
        # elastic gears (``deflection`` on): the link lags the motor by tau_gear / k
        self.stiffness: np.ndarray | None = None
        self._target_offset: np.ndarray | None = None

    def use_deflection(self, nominal: NominalModel, on: bool) -> None:
        """Elastic gears: the motors must lead the links by the gear deflection tau_gear / k,
        with tau_gear the nominal torque the gears transmit along the reference (inverse
        dynamics without the rotors' share) and k the datasheet stiffness (``nominal.gears``).
        The controller compensates the static gravity deflection g / k itself and reports its
        encoders without it, so the encoder target is q_d + (tau_gear - g) / k. A fixed target
        keeps the lifted (motor-side) model exact. No datasheet: the target stays q_d."""
        k = None if nominal.gears is None else np.asarray(nominal.gears.stiffness, float)
        if not on or k is None:
            self.stiffness = None
            self._target_offset = None
            return
        self.stiffness = k
        r = self.reference
        zero = np.zeros(r.n_joints)
        grav = np.array([nominal.rigid_body_torque(q, zero, zero) for q in r.q])
        self._target_offset = (nominal.gear_torque(r.q, r.qd, r.qdd) - grav) / k[None, :]

    @property
    def n_knots(self) -> int:
        return len(self.knots)

    def to_joint(self, u: np.ndarray) -> np.ndarray:
        """Motor-side knot values (M, n) -> joint-side servo-grid correction (N, n)."""
        c = np.stack([np.interp(self._k, self.knots, u[:, i]) for i in range(u.shape[1])], axis=1)
        return c @ self.G if self.channel == "tau_ff" else c @ self.Ginv.T

    def from_joint(self, c: np.ndarray) -> np.ndarray:
        """Joint-side servo-grid correction (N, n) -> motor-side knot values (M, n)."""
        ck = c[self.knots]
        return ck @ self.Ginv if self.channel == "tau_ff" else ck @ self.G.T

    def raw_signals(self, u: np.ndarray) -> FeedforwardSignals:
        """The start signals plus the correction ``u``, limits not applied."""
        if not np.any(u):
            return self.base
        c = self.to_joint(u)
        b = self.base
        if self.channel == "tau_ff":
            return FeedforwardSignals(q_c=b.q_c, v_ff=b.v_ff, tau_ff=b.tau_ff + c)
        return apply_correction(b, self.interface, c, self.reference.dt)  # type: ignore[arg-type]

    def signals(self, u: np.ndarray) -> FeedforwardSignals:
        """The signals of correction ``u``, within the published limits by construction
        (:func:`~ffgym.feedforward.within_limits`)."""
        return self._within(self.raw_signals(u))

    def _within(self, ff: FeedforwardSignals) -> FeedforwardSignals:
        return within_limits(self.interface, self.reference, self.limits, ff)  # type: ignore[arg-type]

    def project(self, u: np.ndarray) -> np.ndarray:
        """``u`` with its correction at the knots cut back to what the limits let through: the
        ILC's iterate stays on the box its signals are projected onto (no wind-up where a
        limit holds the signal); ``u`` itself where nothing is cut."""
        raw = self.raw_signals(u)
        held = self._within(raw)
        if held is raw:
            return u
        c = getattr(held, self.channel) - getattr(self.base, self.channel)
        out = self.from_joint(c)
        out[0] = u[0]
        return out

    def error(self, rec: RunRecord | MeasuredRun, idx: np.ndarray | None = None) -> np.ndarray:
        """Measured motor error theta_d - theta_meas (len(idx), n) at servo samples ``idx``
        (default: the knots); zero after a fault."""
        idx = self.knots if idx is None else idx
        target = self.reference.q[: rec.n_samples]
        if self._target_offset is not None:
            target = target + self._target_offset[: rec.n_samples]
        e = (target - rec.q_meas) @ self.G.T
        out = np.zeros((len(idx), self.G.shape[0]))
        ok = idx < rec.n_samples
        out[ok] = e[idx[ok]]
        return out


class ModelFallbackWarning(UserWarning):
    """A model-based tuner met a model it cannot use on this robot and fell back."""


def rigid_model(
    reference: Reference, nominal: NominalModel, controller: ControllerConfig, delay_cycles: int
) -> LoopModel:
    """The rigid lifted loop model of one task (``no-ilc``'s and ``twin-ilc``'s)."""
    return LoopModel.build(reference, nominal, controller, delay_cycles)


def q_filter(u: np.ndarray, cutoff_hz: float | None, ipo_dt: float) -> np.ndarray:
    """Zero-phase 2nd-order Butterworth low-pass along the knots (None: no filter)."""
    if cutoff_hz is None:
        return u
    nyq = 0.5 / ipo_dt
    if cutoff_hz >= nyq or len(u) < 16:
        return u
    b, a = butter(2, cutoff_hz / nyq)
    out = filtfilt(b, a, u, axis=0, padlen=min(3 * max(len(a), len(b)), len(u) - 1))
    out[0] = 0.0
    return out


class _KnotILC(Tuner):
    """Shared machinery: start signals, correction state, safeguard, best so far."""

    parametrization = "sequence"
    needs_parametrization = False  # trials carry signals

    def __init__(
        self,
        channel: Channel | None = None,
        q_cutoff_hz: float | None = None,
        tol: float = 0.02,
        step: float = 1.0,
        patience: int = 5,
    ) -> None:
        if channel is not None and channel not in ("q_c", "v_ff", "tau_ff"):
            raise ConfigError(f"unknown ILC channel {channel!r}; known: q_c, v_ff, tau_ff")
        if not (0 < step <= 2):
            raise ConfigError(f"ILC step must be in (0, 2], got {step}")
        self.channel_opt = channel
        self.q_cutoff_hz = q_cutoff_hz
        self.tol = float(tol)
        self.step0 = float(step)
        self.patience = int(patience)
        self.notes: list[str] = []  # why a model was not used (NormOptimalILC.use_model)

    # hooks ---------------------------------------------------------------
    def start_signals(self) -> FeedforwardSignals | None:
        """The feedforward learning starts from (None: the interface's standard signals)."""
        return None

    def initial_correction(self) -> np.ndarray | None:
        return None

    def update(self, u: np.ndarray, e: np.ndarray, step: float) -> np.ndarray:
        raise NotImplementedError

    def error(self, rec: RunRecord | MeasuredRun) -> np.ndarray:
        """The error the update learns from (default: at the knots)."""
        return self.ks.error(rec)

    # contract ------------------------------------------------------------
    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        self.controller = controller_of(ctx)
        self.interface = interface_of(ctx)
        self.ref = ctx.reference
        self.nom = ctx.nominal
        self.ks = KnotSignals(
            self.ref,
            self.nom,
            self.controller,
            self.interface,
            self.channel_opt,
            base=self.start_signals(),
            limits=ctx.view.limits,
        )
        n = self.ref.n_joints
        u0 = self.initial_correction()
        self.u = np.zeros((self.ks.n_knots, n)) if u0 is None else np.asarray(u0, float)
        self.best_u = self.u.copy()
        self.best_score = np.inf
        self.best_e: np.ndarray | None = None
        self.step = self.step0
        self.history: list[dict[str, Any]] = []
        self._stale = 0  # runs since the best score last improved by more than 1 %
        self.notes = []

    def ask(self) -> Trial:
        return Trial(
            signals=self.ks.signals(self.u),
            purpose="tune",
            info={"iteration": len(self.history), "step": self.step}
            | ({"notes": list(self.notes)} if self.notes else {}),
        )

    def done(self) -> bool:
        """Converged: ``patience`` runs in a row without a 1 % improvement of the best score
        (the noise and non-repeatability floor); the remaining budget is not spent."""
        return self.patience > 0 and self._stale >= self.patience

    def tell(self, trial: Trial, record: MeasuredRun, score: float) -> None:
        ok = record.fault is None and bool(np.isfinite(score))
        self.history.append({"score": float(score), "fault": record.fault, "step": self.step})
        improved = ok and score < 0.99 * self.best_score
        self._stale = 0 if improved else self._stale + 1
        if ok and score <= self.best_score * (1.0 + self.tol):
            e = self.error(record)
            if score < self.best_score:
                self.best_score, self.best_u, self.best_e = float(score), self.u.copy(), e
            self.u = self.ks.project(self.update(self.u, e, self.step))
            return
        # rejected: learn again from the best correction with half the step
        self.step *= 0.5
        if self.best_e is None:
            self.u = 0.5 * self.u
        else:
            self.u = self.ks.project(self.update(self.best_u, self.best_e, self.step))

    def best(self) -> np.ndarray:
        return self.best_u.reshape(-1).copy()

    def feedforward(self, cell: Any) -> FeedforwardSignals:
        """The learned signals on the training task; elsewhere the start signals (a learned
        sequence belongs to one path)."""
        if same_reference(cell.reference, self.ref):
            return self.ks.signals(self.best_u)
        return self.transfer(cell)

    def transfer(self, cell: Any) -> FeedforwardSignals:
        return for_interface(interface_of(cell), cell.reference)  # type: ignore[arg-type]


class PILC(_KnotILC):
    """P-type ILC with time lead and Q-filter (the classic reference). ``gamma``: learning gain
    (-, on the channel's low-frequency loop inverse), ``lead_s``: time lead (s),
    ``q_cutoff_hz``: Q-filter corner (Hz)."""

    name = "p-ilc"

    def __init__(
        self,
        gamma: float = 0.5,
        lead_s: float = 0.02,
        q_cutoff_hz: float | None = 10.0,
        channel: Channel | None = None,
        tol: float = 0.02,
        patience: int = 5,
    ) -> None:
        super().__init__(channel, q_cutoff_hz, tol, 1.0, patience)
        self.gamma = float(gamma)
        self.lead_s = float(lead_s)

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        g = derive_gains(self.nom, self.controller)
        self._L = {"q_c": np.ones_like(g.kp), "v_ff": g.kp, "tau_ff": g.kv * g.kp}[self.ks.channel]
        self._lead = int(round(self.lead_s / self.controller.ipo_dt))

    def update(self, u: np.ndarray, e: np.ndarray, step: float) -> np.ndarray:
        sh = np.zeros_like(e)
        L = self._lead
        sh[: len(e) - L] = e[L:]
        new = u + step * self.gamma * self._L[None, :] * sh
        return q_filter(new, self.q_cutoff_hz, self.controller.ipo_dt)


class NormOptimalILC(_KnotILC):
    """Norm-optimal ILC on the lifted loop model. ``s_rel``, ``r_rel``: weights S and R relative
    to ``mean(diag(P^T P))`` per motor (Q = I); ``q_cutoff_hz``: Q-filter corner (Hz), None
    (default): no filter. The S weight alone keeps the steps robust on the plants measured here;
    a Q-filter at 8-20 Hz cost 5x in final error on the second paper's paths, whose corners
    need the high frequencies (docs/tuners.md). Turn it on for plants whose resonances the
    model misses. ``delay_cycles``: the transport delay the model assumes (servo cycles)."""

    name = "no-ilc"

    def __init__(
        self,
        s_rel: float = 0.05,
        r_rel: float = 0.0,
        q_cutoff_hz: float | None = None,
        delay_cycles: int = 1,
        channel: Channel | None = None,
        tol: float = 0.02,
        step: float = 1.0,
        patience: int = 5,
    ) -> None:
        super().__init__(channel, q_cutoff_hz, tol, step, patience)
        if s_rel < 0 or r_rel < 0 or s_rel + r_rel == 0:
            raise ConfigError("no-ilc: need s_rel >= 0, r_rel >= 0 and s_rel + r_rel > 0")
        self.s_rel, self.r_rel = float(s_rel), float(r_rel)
        self.delay_cycles = int(delay_cycles)
        self.P: np.ndarray | None = None  # the lifted model per motor, first knot dropped
        self._chol: list[Any] = []
        self._r: list[float] = []

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        self.use_model(
            lambda: rigid_model(self.ref, self.nom, self.controller, self.delay_cycles),
            self.ks.channel,
            self.ref.n_samples,
        )

    def error(self, rec: RunRecord | MeasuredRun) -> np.ndarray:
        return self.ks.error(rec, self.out_idx)

    def use_model(
        self,
        build: Callable[[], LoopModel],
        channel: Channel,
        n_samples: int,
        lifted: Callable[[LoopModel, Channel, np.ndarray], np.ndarray] | None = None,
    ) -> bool:
        """Learn with the lifted model ``build`` makes; False where it cannot be built or
        factored on this robot (:class:`ModelConditionError`); ``lifted``: the response
        learnt with (default :meth:`_lifted`, the encoders'). False: the reason is recorded
        (:meth:`fall_back`), and the update takes no step (the signals stay where they are)
        until a model is given."""
        try:
            loop = build()
            out_idx = loop.output_grid()
            self._factor((lifted or self._lifted)(loop, channel, out_idx))
        except ModelConditionError as e:
            self.fall_back(str(e))
            self.P, self._chol, self._r = None, [], []
            self.out_idx = ipo_knots(n_samples, self.controller.ipo_every)
            return False
        self.loop, self.out_idx = loop, out_idx
        return True

    @staticmethod
    def _lifted(loop: LoopModel, channel: Channel, out_idx: np.ndarray) -> np.ndarray:
        """The response the update learns with (the encoders')."""
        return loop.lifted(channel, out_idx)

    def fall_back(self, why: str) -> None:
        """Record (``notes``, every later trial's ``info``) and warn why a model is not used."""
        self.notes.append(why)
        warnings.warn(f"{type(self).__name__}: {why}", ModelFallbackWarning, stacklevel=3)

    def _factor(self, P: np.ndarray) -> None:
        if not np.all(np.isfinite(P)):
            raise ModelConditionError("the lifted model is not finite")
        chol, rs = [], []
        for i, Pi in enumerate(P[:, :, 1:]):
            A = Pi.T @ Pi
            scale = float(np.mean(np.diag(A)))
            s, r = self.s_rel * scale, self.r_rel * scale
            try:
                chol.append(cho_factor(A + (s + r) * np.eye(len(A))))
            except LinAlgError as e:
                raise ModelConditionError(
                    f"the lifted model of motor {i + 1} is not factorable ({e})"
                ) from None
            rs.append(r)
        self.P = P[:, :, 1:]  # the first knot is fixed (the run starts at rest on it)
        self._chol, self._r = chol, rs

    def delta(self, u: np.ndarray, e: np.ndarray) -> np.ndarray:
        """The norm-optimal step (M, n) for error ``e`` (N_out, n) at correction ``u`` (zero
        without a model)."""
        du = np.zeros_like(u)
        if self.P is None:
            return du
        for i, (Pi, ch, r) in enumerate(zip(self.P, self._chol, self._r)):
            rhs = Pi.T @ e[:, i] - r * u[1:, i]
            du[1:, i] = cho_solve(ch, rhs)
        return du

    def update(self, u: np.ndarray, e: np.ndarray, step: float) -> np.ndarray:
        new = u + step * self.delta(u, e)
        return q_filter(new, self.q_cutoff_hz, self.controller.ipo_dt)
