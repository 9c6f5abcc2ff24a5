"""``flex-ilc``: learning past the elastic floor with the flexible-joint model a user has.

The encoders sit on the motors: an ILC on the encoder error drives the motors onto the path and
leaves the links' deflection about the gears (``twin-ilc``'s floor, docs/tuners.md). This tuner
learns on an *estimate of the link error* instead, from the nominal model, the gears'
datasheet (:class:`~ffgym.config.GearDatasheet`) and what is measured:

1. Start (0 plant runs): the flexible-joint inverse (Spong's reduced model,
   :func:`~ffgym.baselines.ilc.flex.flexible_inverse`): the motor target ``q_d + tau_s / K``
   and the motor torque from the link reference and its derivatives up to the fourth, on the
   signals the interface accepts (:func:`~ffgym.baselines.ilc.flex.flex_start`); then
   ``twin_iterations`` norm-optimal ILC iterations on an elastic digital twin (datasheet gears)
   on the twin's own link error, with the two-mass lifted model
   (:class:`~ffgym.baselines.ilc.flex.TwoMassLoop`) that predicts the link's response.
2. Plant runs: norm-optimal ILC on the estimated link error ``q_d - q_link``, ``q_link`` =
   encoder position + the controller's gravity-deflection compensation - the gear deflection;
   the deflection from the measured motor torques (``deflection="measured"``: the gear torque
   is the measured motor torque minus the rotors' inertia torque, low-pass filtered, over the
   datasheet stiffness) or from the model along the reference (``"model"``). Trials are
   accepted and ranked by the objective of that estimate, not by the encoders' (which get
   *worse* as the links get better). Where a suite grants a laser tracker, the tracker's TCP
   corrects the estimate: per sample the joint correction of least norm (weighted by the
   deflection's uncertainty) that explains the measured TCP error (``tracker_fusion``).
3. Other paths (0 runs on them): the same start and twin learning on that path, plus the
   torque residual the training runs measured (as ``twin-ilc``), applied to the links.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from scipy.signal import butter, filtfilt

from ffgym.baselines.ilc.flex import FlexInverse, TwoMassLoop, flex_start, flexible_inverse
from ffgym.baselines.ilc.lifted import Channel, LoopModel
from ffgym.baselines.ilc.tuner import (
    KnotSignals,
    NormOptimalILC,
    _KnotILC,
    controller_of,
    interface_of,
    same_reference,
)
from ffgym.baselines.ilc.twin import digital_twin
from ffgym.baselines.ilc.twin_ilc import TwinILC
from ffgym.config import ControllerConfig, GearDatasheet
from ffgym.errors import ConfigError
from ffgym.metrics import objective
from ffgym.nominal import NominalModel
from ffgym.record import FeedforwardSignals, MeasuredRun, Reference, RunRecord
from ffgym.tuning import TuningContext


def zero_phase(x: np.ndarray, cutoff_hz: float | None, dt: float) -> np.ndarray:
    """Zero-phase 2nd-order Butterworth low-pass along axis 0 (None: unfiltered)."""
    if cutoff_hz is None or cutoff_hz >= 0.5 / dt or len(x) < 16:
        return x
    b, a = butter(2, cutoff_hz * 2 * dt)
    return filtfilt(b, a, x, axis=0)


class FlexILC(TwinILC):
    """Flexible-joint inverse + elastic twin + ILC on the estimated link error (module doc).

    ``deflection``: ``"measured"`` (motor torques) or ``"model"``; ``torque_cutoff_hz``: the
    low-pass of the measured gear torque; ``tracker_fusion``: use a granted tracker's TCP;
    ``twin_iterations``, ``residual``, ``s_rel``, ``r_rel``, ``q_cutoff_hz``,
    ``delay_cycles``, ``tol``, ``patience``, ``channel`` as :class:`TwinILC`."""

    name = "flex-ilc"
    description = (
        "Flexible-joint inverse with the gear datasheet, refined on an elastic twin, then ILC "
        "on the link error estimated from encoders and motor torques (tracker where granted)"
    )

    def __init__(
        self,
        twin_iterations: int = 6,
        s_rel: float = 0.05,
        r_rel: float = 0.0,
        q_cutoff_hz: float | None = None,
        delay_cycles: int = 1,
        tol: float = 0.02,
        residual: bool = True,
        deflection: str = "measured",
        torque_cutoff_hz: float | None = 30.0,
        tracker_fusion: bool = True,
        channel: Channel | None = None,
        patience: int = 5,
    ) -> None:
        super().__init__(
            twin_iterations,
            s_rel,
            r_rel,
            q_cutoff_hz,
            delay_cycles,
            tol,
            residual,
            "rigid",
            channel,
            patience,
        )
        if deflection not in ("measured", "model"):
            raise ConfigError(
                f"flex-ilc: deflection must be 'measured' or 'model', not {deflection!r}"
            )
        self.deflection = deflection
        self.torque_cutoff_hz = torque_cutoff_hz
        self.tracker_fusion = bool(tracker_fusion)

    # ------------------------------------------------------------------ setup
    def start_signals(self) -> FeedforwardSignals | None:
        self.sheet: GearDatasheet | None = self.ctx.view.gears
        self.inv: FlexInverse = flexible_inverse(
            self.ref, self.nom, self.sheet, self.controller.ipo_every
        )
        return flex_start(self.ref, self.nom, self.controller, self.interface, self.sheet, self.inv)

    def setup(self, ctx: TuningContext) -> None:
        _KnotILC.setup(self, ctx)  # signals and state; the lifted model is the two-mass one
        self.learn_with_model(
            self, self.ref, self.nom, self.controller, self.sheet, self.ks.channel
        )
        self.records: list[RunRecord | MeasuredRun] = []
        self._theta: np.ndarray | None = None
        self._score_of = objective(ctx.objective)
        self._cartesian = ctx.objective not in ("rmse",) and not ctx.objective.startswith("joint")
        self._prior_var = self._estimate_variance()
        self.u = self.twin_learn(self.ref, self.ks, self.controller, self)
        self.best_u = self.u.copy()

    #: the tracker's error after smoothing (m std per axis; MPE 15 um + 6 um/m, two sigma)
    tracker_std = 1.0e-5
    tracker_cutoff_hz = 30.0
    #: rad, the link estimate's uncertainty beyond the stiffness tolerance (see below)
    estimate_floor = 1.0e-4

    @property
    def tracker_var(self) -> float:
        return self.tracker_std**2

    def _estimate_variance(self) -> np.ndarray:
        """(n,) rad^2: the prior variance of each joint's link estimate (the tracker fusion's
        weights): the share of its dynamic deflection the stiffness tolerance leaves (one
        standard deviation: half the tolerance) and a floor of 0.1 mrad for what the datasheet
        does not give (gear hysteresis, h / K = 0.02-0.09 mrad on the shipped robots; the
        rotors' gearbox inertia; damping; noise)."""
        floor = self.estimate_floor**2
        if self.sheet is None:
            return np.full(self.ref.n_joints, floor)
        w = self.ref.motion_window()
        rms = np.sqrt(np.mean(self.inv.offset[w] ** 2, axis=0))
        return (0.5 * self.sheet.stiffness_tolerance * rms) ** 2 + floor

    def learn_with_model(
        self,
        ilc: NormOptimalILC,
        reference: Reference,
        nominal: NominalModel,
        controller: ControllerConfig,
        gears: GearDatasheet | None,
        channel: Channel,
    ) -> None:
        """Give ``ilc`` the two-mass lifted model (rigid without a datasheet); where that
        model is ill-conditioned on this robot, the rigid one (``twin-ilc``'s, on the encoder
        response) with the reason recorded; where that fails too, no learning step (the
        start feedforward)."""
        n_s = reference.n_samples
        if ilc.use_model(
            lambda: self._loop(reference, nominal, controller, gears), channel, n_s, self._lifted
        ):
            return
        ilc.fall_back("learning with the rigid lifted model instead (twin-ilc's)")
        ilc.use_model(
            lambda: LoopModel.build(reference, nominal, controller, self.delay_cycles),
            channel,
            n_s,
            self._lifted,
        )

    def _loop(
        self,
        reference: Reference,
        nominal: NominalModel,
        controller: ControllerConfig,
        gears: GearDatasheet | None,
    ) -> LoopModel:
        if gears is None:
            return LoopModel.build(reference, nominal, controller, self.delay_cycles)
        return TwoMassLoop.build_elastic(reference, nominal, controller, gears, self.delay_cycles)

    @staticmethod
    def _lifted(loop: LoopModel, channel: Channel, out_idx: np.ndarray) -> np.ndarray:
        """The response the ILC learns with: the links' where the gears are elastic."""
        if isinstance(loop, TwoMassLoop):
            return loop.lifted_pair(channel, out_idx)[1]
        return loop.lifted(channel, out_idx)

    def twin_learn(
        self,
        reference: Reference,
        ks: KnotSignals,
        controller: ControllerConfig,
        ilc: NormOptimalILC,
        load: np.ndarray | None = None,
        nominal: NominalModel | None = None,
    ) -> np.ndarray:
        """``twin_iterations`` ILC iterations on the elastic twin of ``nominal`` (default: the
        training task's) on its *link* error (the twin is the user's simulation: its link
        motion is theirs to look at); ``load``: a predicted link error (len(out_idx), n) of
        what the plant has beyond the twin."""
        nom = self.nom if nominal is None else nominal
        twin = digital_twin(nom, controller, self.delay_cycles, elastic=True)
        u = np.zeros((ks.n_knots, reference.n_joints))
        extra = 0.0 if load is None else load
        for _ in range(self.twin_iterations):
            rec = twin.run(reference, ks.signals(u), seed=0)
            if rec.fault is not None:
                break
            u = ks.project(
                ilc.update(u, self._true_error(reference, ks, rec, ilc.out_idx) + extra, 1.0)
            )
        return u

    @staticmethod
    def _true_error(
        reference: Reference, ks: KnotSignals, rec: RunRecord, idx: np.ndarray
    ) -> np.ndarray:
        """The twin's link error, motor units, at servo samples ``idx``."""
        e = (reference.q[: rec.n_samples] - rec.q) @ ks.G.T
        out = np.zeros((len(idx), ks.G.shape[0]))
        ok = idx < rec.n_samples
        out[ok] = e[idx[ok]]
        return out

    # ------------------------------------------------------------------ the link estimate
    def link_estimate(self, rec: MeasuredRun) -> np.ndarray:
        """Where the links were (N, n, joint side): encoders + the controller's compensation -
        the gear deflection (see module doc); a granted tracker corrects it."""
        n_s = rec.n_samples
        inv = self.inv
        if self.sheet is None:
            q = np.asarray(rec.q_meas)
        elif self.deflection == "model":
            q = rec.q_meas - inv.offset[:n_s]
        else:
            dt = self.ref.dt
            phi = rec.q_meas + inv.comp[:n_s]
            acc = np.gradient(np.gradient(phi, dt, axis=0), dt, axis=0)
            tau_s = rec.tau_joint_meas - acc @ self.nom.motor_inertia_joint.T
            tau_s = zero_phase(tau_s, self.torque_cutoff_hz, dt)
            k = np.asarray(self.sheet.stiffness)
            d = np.asarray(self.sheet.damping)
            defl = (tau_s - d * np.gradient(tau_s, dt, axis=0) / k) / k
            q = phi - defl
        if rec.tracker is not None and self.tracker_fusion and len(rec.tracker.t):
            q = self._fuse_tracker(rec, q)
        return q

    def _fuse_tracker(self, rec: MeasuredRun, q: np.ndarray) -> np.ndarray:
        """Per sample the smallest joint correction (weighted by how uncertain each joint's
        deflection estimate is) that explains the tracker's TCP error of the estimate."""
        tr = rec.tracker
        assert tr is not None
        ref = self.ref
        t = ref.t[: rec.n_samples]
        inside = (t >= tr.t[0]) & (t <= tr.t[-1])
        if not inside.any():
            return q
        k = np.nonzero(inside)[0]
        tcp = np.stack([np.interp(t[k], tr.t, tr.tcp[:, i]) for i in range(3)], axis=1)
        # the TCP error of the estimate, smoothed: the tracker's noise is white, the
        # deflection's error is not
        r = zero_phase(tcp - self.nom.fk_positions(q[k]), self.tracker_cutoff_hz, ref.dt)
        J = np.stack([self.nom.jacobian(qk)[:3] for qk in q[k]])  # (K, 3, n)
        s2 = self._prior_var[None, :]  # (1, n): how uncertain each joint's estimate is
        A = np.einsum("kin,kjn->kij", J * s2[:, None, :], J) + self.tracker_var * np.eye(3)
        x = np.linalg.solve(A, r[:, :, None])[:, :, 0]
        out = np.array(q, float)
        out[k] += s2 * np.einsum("kin,ki->kn", J, x)
        return out

    def estimated_record(self, rec: MeasuredRun) -> MeasuredRun:
        """``rec`` with the link estimate in place of the encoder positions."""
        q = self.link_estimate(rec)
        return dataclasses.replace(rec, q_meas=q, tcp_encoder=self.nom.fk_positions(q))

    def estimated_score(self, rec: MeasuredRun, told: float) -> float:
        """The objective of the link estimate; a tracker's Cartesian score as told."""
        if rec.fault is not None or not np.isfinite(told):
            return told
        if rec.tracker is not None and self._cartesian:
            return told
        return float(self._score_of(self.estimated_record(rec)))

    def error(self, rec: RunRecord | MeasuredRun) -> np.ndarray:
        assert isinstance(rec, MeasuredRun)
        idx = self.out_idx
        n_s = rec.n_samples
        e = (self.ref.q[:n_s] - self.link_estimate(rec)) @ self.ks.G.T
        out = np.zeros((len(idx), self.ks.G.shape[0]))
        ok = idx < n_s
        out[ok] = e[idx[ok]]
        return out

    def tell(self, trial: Any, record: MeasuredRun, score: float) -> None:
        super().tell(trial, record, self.estimated_score(record, score))

    # ------------------------------------------------------------------ other paths
    def transfer(self, cell: Any) -> FeedforwardSignals:
        ref = cell.reference
        controller = controller_of(cell)
        iface = interface_of(cell)
        nom = cell.nominal
        gears = getattr(cell, "gears", None)
        inv = flexible_inverse(ref, nom, gears, controller.ipo_every)
        base = flex_start(ref, nom, controller, iface, gears, inv)
        ks = KnotSignals(
            ref, nom, controller, iface, self.channel_opt, base, getattr(cell, "limits", None)
        )
        ilc = NormOptimalILC(self.s_rel, self.r_rel, None, self.delay_cycles, ks.channel)
        ilc.controller = controller
        self.learn_with_model(ilc, ref, nom, controller, gears, ks.channel)
        self.notes.extend(n for n in ilc.notes if n not in self.notes)
        loop = getattr(ilc, "loop", None) if ilc.P is not None else None
        theta = self.residual_params()
        extra = None
        if theta is not None:
            load = np.einsum("knf,nf->kn", self._features(nom, ref), theta)
            load_m = load @ np.linalg.inv(ks.G)  # joint torque rows -> motor torque rows
            if isinstance(loop, TwoMassLoop):
                extra = loop.load_error(load_m, ilc.out_idx)
            else:
                extra = self._load_error(ref, ks, controller, load, ilc.out_idx)
        return ks.signals(self.twin_learn(ref, ks, controller, ilc, extra, nom))

    def feedforward(self, cell: Any) -> FeedforwardSignals:
        if same_reference(cell.reference, self.ref):
            return self.ks.signals(self.best_u)
        return self.transfer(cell)
