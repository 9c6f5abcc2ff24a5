"""``twin-ilc``, the moonshot: a model-based start refined on a digital twin, then norm-optimal
ILC on the measured errors of the plant.

1. Start (0 plant runs): the nominal inverse dynamics on the channel the interface accepts
   (torque feedforward on ``torque+velocity``; on ``velocity`` the same torque through the
   inverse of the velocity PI, the third paper's pre-compensation with unit scales; nothing on
   ``position``), then ``twin_iterations`` norm-optimal ILC iterations on the digital twin
   (:mod:`~ffgym.baselines.ilc.twin`, nominal parameters). This learns what the nominal model
   knows but a feedforward formula misses: interpolation, delays, the filters of the loop, the
   friction as the controller meets it.
2. Plant runs: norm-optimal ILC (:class:`~ffgym.baselines.ilc.tuner.NormOptimalILC`) on the
   measured error, from the twin's correction.
3. Other paths (held out, 0 runs on them): the same twin learning on that path, plus a torque
   residual learnt on the training runs (measured motor torque minus nominal inverse dynamics,
   least squares per joint on the nominal rigid-body torque, its gravity part, Coulomb and
   viscous friction and the acceleration), fed to the twin learning as an extra load: what the
   plant told about itself on the training path transfers to paths it never ran.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ffgym.baselines.ilc.lifted import Channel, LoopModel
from ffgym.baselines.ilc.tuner import (
    KnotSignals,
    NormOptimalILC,
    controller_of,
    interface_of,
    rigid_model,
    same_reference,
)
from ffgym.baselines.ilc.twin import digital_twin
from ffgym.config import ControllerConfig
from ffgym.errors import ConfigError
from ffgym.feedforward import for_interface, nominal_torque
from ffgym.nominal import NominalModel
from ffgym.parametrizations.precomp import PreComp
from ffgym.record import FeedforwardSignals, MeasuredRun, Reference, RunRecord
from ffgym.tuning import TuningContext


def model_start(
    reference: Reference, nominal: NominalModel, controller: ControllerConfig, interface: str
) -> FeedforwardSignals:
    """The nominal-model feedforward each interface can carry (see module doc, step 1)."""
    if interface == "torque+velocity":
        return for_interface(
            "torque+velocity", reference, tau_ff=nominal_torque(reference, nominal)
        )
    if interface == "velocity":
        pc = PreComp(reference, nominal, "velocity", controller=controller)
        n = reference.n_joints
        return pc.decode(np.concatenate([np.ones(2 * n), [0.0]]))
    return for_interface("position", reference)


class TwinILC(NormOptimalILC):
    """Moonshot (see module doc). ``twin_iterations``: ILC iterations on the twin before the
    first plant run (and on every other path); ``gears``: ``"rigid"`` or ``"elastic"`` (learn
    toward the encoder target that leads the links by the nominal gear deflection with the
    datasheet stiffness, on an elastic twin; ``flex-ilc`` goes further);
    ``channel``: the signal learnt on torque+velocity (``tau_ff`` default, or ``v_ff``); other
    arguments as :class:`NormOptimalILC`."""

    name = "twin-ilc"
    description = (
        "Nominal-model start refined on a digital twin (0 runs), then norm-optimal ILC on the plant"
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
        gears: str = "rigid",
        channel: Channel | None = None,
        patience: int = 5,
    ) -> None:
        super().__init__(s_rel, r_rel, q_cutoff_hz, delay_cycles, channel, tol, 1.0, patience)
        if gears not in ("rigid", "elastic"):
            raise ConfigError(f"twin-ilc: gears must be 'rigid' or 'elastic', not {gears!r}")
        self.twin_iterations = int(twin_iterations)
        self.residual = bool(residual)
        self.gears = gears

    def start_signals(self) -> FeedforwardSignals | None:
        return model_start(self.ref, self.nom, self.controller, self.interface)

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        self.ks.use_deflection(self.nom, self.gears == "elastic")
        self.records: list[RunRecord | MeasuredRun] = []
        self._theta: np.ndarray | None = None
        self.u = self.twin_learn(self.ref, self.ks, self.controller, self)
        self.best_u = self.u.copy()

    def twin_learn(
        self,
        reference: Reference,
        ks: KnotSignals,
        controller: ControllerConfig,
        ilc: NormOptimalILC,
        load: np.ndarray | None = None,
    ) -> np.ndarray:
        """``twin_iterations`` ILC iterations on the twin; ``load``: an extra joint torque
        (N, n) the plant needs beyond the nominal model (its error response is added)."""
        twin = digital_twin(self.nom, controller, self.delay_cycles, self.gears == "elastic")
        u = np.zeros((ks.n_knots, reference.n_joints))
        extra = (
            0.0 if load is None else self._load_error(reference, ks, controller, load, ilc.out_idx)
        )
        for _ in range(self.twin_iterations):
            rec = twin.run(reference, ks.signals(u), seed=0)
            if rec.fault is not None:
                break
            u = ks.project(ilc.update(u, ks.error(rec, ilc.out_idx) + extra, 1.0))
        return u

    def _load_error(
        self,
        reference: Reference,
        ks: KnotSignals,
        controller: ControllerConfig,
        load: np.ndarray,
        idx: np.ndarray,
    ) -> np.ndarray:
        """Motor error (len(idx), n) that an unmodelled joint torque ``load`` causes."""
        lm = LoopModel.build(reference, self.nom, controller, self.delay_cycles)
        tau_m = load @ np.linalg.inv(ks.G)  # joint torque rows -> motor torque rows
        # the load acts like a negative torque feedforward: simulate it as an input per motor
        out = lm.simulate(None, None, -tau_m, idx)  # (N_out, n, n): input column per motor
        return -np.einsum("mii->mi", out)

    # ------------------------------------------------------------------ residual model
    def tell(self, trial: Any, record: MeasuredRun, score: float) -> None:
        if record.fault is None:
            self.records.append(record)
        super().tell(trial, record, score)

    @staticmethod
    def _features(nom: NominalModel, ref: Reference) -> np.ndarray:
        """(N, n, 5) per-joint regressors of the torque residual."""
        tau_rb = nom.inverse_dynamics(ref.q, ref.qd, ref.qdd) - nom.friction_torque(ref.qd)
        zero = np.zeros_like(ref.q)
        grav = nom.inverse_dynamics(ref.q, zero, zero) - nom.friction_torque(zero)
        coul = np.tanh(ref.qd / 1e-2)
        return np.stack([tau_rb, grav, coul, ref.qd, ref.qdd], axis=2)

    def residual_params(self) -> np.ndarray | None:
        """Least-squares torque-residual coefficients (n, 5) from the training runs."""
        if not self.residual or not self.records:
            return None
        if self._theta is not None:
            return self._theta
        F = self._features(self.nom, self.ref)
        tau_nom = nominal_torque(self.ref, self.nom)
        moving = np.any(np.abs(self.ref.qd) > 1e-6, axis=1)
        recs = self.records[-min(len(self.records), 5) :]
        meas = np.mean([r.tau_joint_meas for r in recs if r.n_samples == self.ref.n_samples], 0)
        res = meas - tau_nom
        n = self.ref.n_joints
        theta = np.zeros((n, F.shape[2]))
        for j in range(n):
            X = F[moving, j, :]
            y = res[moving, j]
            sc = np.sqrt(np.mean(X**2, axis=0)) + 1e-12
            A = X / sc
            c = np.linalg.solve(A.T @ A + 1e-2 * len(A) * np.eye(A.shape[1]), A.T @ y)
            theta[j] = c / sc
        self._theta = theta
        return theta

    def transfer(self, cell: Any) -> FeedforwardSignals:
        ref = cell.reference
        controller = controller_of(cell)
        iface = interface_of(cell)
        nom = cell.nominal
        ks = KnotSignals(
            ref,
            nom,
            controller,
            iface,
            base=model_start(ref, nom, controller, iface),
            limits=getattr(cell, "limits", None),
        )
        ilc = lifted_ilc(ref, nom, controller, ks, self.s_rel, self.r_rel, self.delay_cycles)
        self.notes.extend(n for n in ilc.notes if n not in self.notes)
        theta = self.residual_params()
        load = None
        if theta is not None:
            load = np.einsum("knf,nf->kn", self._features(nom, ref), theta)
        return ks.signals(self.twin_learn(ref, ks, controller, ilc, load))

    def feedforward(self, cell: Any) -> FeedforwardSignals:
        if same_reference(cell.reference, self.ref):
            return self.ks.signals(self.best_u)
        return self.transfer(cell)


def lifted_ilc(
    reference: Reference,
    nominal: NominalModel,
    controller: ControllerConfig,
    ks: KnotSignals,
    s_rel: float = 0.05,
    r_rel: float = 0.0,
    delay_cycles: int = 1,
) -> NormOptimalILC:
    """A norm-optimal ILC update law for one task (no tuning context needed)."""
    ilc = NormOptimalILC(s_rel, r_rel, None, delay_cycles, ks.channel)
    ilc.controller = controller
    ilc.use_model(
        lambda: rigid_model(reference, nominal, controller, delay_cycles),
        ks.channel,
        reference.n_samples,
    )
    return ilc


def twin_refine(
    reference: Reference,
    nominal: NominalModel,
    controller: ControllerConfig,
    interface: str,
    iterations: int = 6,
    channel: str | None = None,
    elastic: bool = False,
) -> FeedforwardSignals:
    """The nominal-model start refined by ``iterations`` norm-optimal ILC iterations on the
    digital twin: what :class:`TwinILC` proposes for a path before any plant run."""
    ks = KnotSignals(
        reference,
        nominal,
        controller,
        interface,
        channel,  # type: ignore[arg-type]
        base=model_start(reference, nominal, controller, interface),
    )
    ks.use_deflection(nominal, elastic)
    ilc = lifted_ilc(reference, nominal, controller, ks)
    twin = digital_twin(nominal, controller, ilc.delay_cycles, elastic)
    u = np.zeros((ks.n_knots, reference.n_joints))
    for _ in range(iterations):
        rec = twin.run(reference, ks.signals(u), seed=0)
        if rec.fault is not None:
            break
        u = ks.project(ilc.update(u, ks.error(rec, ilc.out_idx), 1.0))
    return ks.signals(u)
