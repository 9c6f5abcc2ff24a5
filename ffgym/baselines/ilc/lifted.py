"""Lifted (trial-domain) models of the cascaded servo for iterative learning control.

One trial maps a correction ``u`` (one value per interpolation instant, "knot", and motor) to
the measured position error on an output grid (every knot and samples between them).
Linearised along the reference, per motor ``i``

    e_i^{next} = e_i - P_i du_i,      P_i in R^{N_out x M},  M = number of knots,

with ``e = theta_d - theta_meas`` (motor side, rad; ``theta = G q``) and ``P_i`` the lifted
response of the measured motor angle to a unit hat-shaped correction at each knot. ``P_i`` comes
from a linear time-varying simulation of the loop the user knows from their own controller
settings (:class:`LoopModel`):

* interpolation: the correction is linear between knots, as the controller interpolates
  commands (and on the ``position`` interface its derivative is the velocity feedforward);
* transport delay ``delay_cycles`` (servo cycles, an assumption: the drive's documented value);
* position P (``kp``), velocity PI (``kv``, ``ki`` from :func:`ffgym.plant.servo.derive_gains`, i.e.
  the gains the servo engineer derived from the nominal model), the feedforward alignment
  (velocity feedforward delayed, torque feedforward taken ahead), one cycle of computation delay;
* current loop as a first-order lag, the rigid motor-side inertia ``J_i(t)`` =
  ``diag(G^-T M(q_d(t)) G^-1)`` of the nominal model along the reference, nominal viscous
  friction; encoder and low-pass-filtered differentiated speed.

What the model leaves out (the model-error analysis of the docs): coupling between motors
(off-diagonal inertia, a few % on the wrist), Coulomb/Stribeck friction (nonlinear, acts at
speed reversals), inertia and payload errors of the identification, gear elasticity, noise.

The simulation runs all ``M`` basis inputs of all motors at once as an ``(n, M)`` state: one
pass over the ``N`` servo samples (``N`` = 1000-5000), a fraction of a second per task; the
lifted matrices are ``n`` dense ``N_out x M`` blocks (``M`` = ``N`` / interpolation ratio,
150-750; ``N_out`` about 3 ``M``), at most 8 million entries in all (64 MB).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ffgym.config import ControllerConfig
from ffgym.nominal import NominalModel
from ffgym.parametrizations.sequence import ipo_knots
from ffgym.plant.servo import delay, derive_gains, ipo_interpolate, lowpass_alpha
from ffgym.record import Reference

Channel = Literal["q_c", "v_ff", "tau_ff"]
#: the signal each interface lets a tuner correct (torque+velocity: the torque input)
CHANNEL_OF_INTERFACE: dict[str, Channel] = {
    "position": "q_c",
    "velocity": "v_ff",
    "torque+velocity": "tau_ff",
}


class ModelConditionError(ValueError):
    """A lifted model that cannot be built or factored on this robot (non-finite or
    non-positive terms): the tuner falls back and records why."""


#: unit of a correction value on each channel (motor side)
UNIT: dict[str, str] = {"q_c": "rad", "v_ff": "rad/s", "tau_ff": "N m"}


def hat_basis(n_samples: int, knots: np.ndarray) -> np.ndarray:
    """(N, M): column m is the linear interpolation of the unit vector at knot m."""
    k = np.arange(n_samples)
    eye = np.eye(len(knots))
    return np.stack([np.interp(k, knots, eye[m]) for m in range(len(knots))], axis=1)


@dataclass(frozen=True)
class LoopModel:
    """What the linear model of the loop needs (all motor side, per motor arrays (n,))."""

    dt: float  # servo period, s
    substeps: int  # physics steps per servo period
    every: int  # servo cycles per interpolation cycle
    kp: np.ndarray  # 1/s
    kv: np.ndarray  # N m s/rad
    ki: np.ndarray  # N m/rad
    alpha: float  # speed low-pass coefficient per servo cycle
    current_bw: float  # rad/s
    vff_shift: int  # servo cycles (velocity feedforward taken this much later, <= 0)
    tff_shift: int  # servo cycles (torque feedforward taken ahead, >= 0)
    delay_cycles: int  # transport delay of the commands, servo cycles (assumed)
    inertia: np.ndarray  # (N, n) kg m^2 motor side along the reference
    viscous: np.ndarray  # (n,) N m s/rad motor side
    position_vff_gain: float = 1.0  # the position interface's feedforward of the command speed

    @classmethod
    def build(
        cls,
        reference: Reference,
        nominal: NominalModel,
        controller: ControllerConfig,
        delay_cycles: int = 1,
        inertia_scale: float | np.ndarray = 1.0,
    ) -> LoopModel:
        g = derive_gains(nominal, controller)
        G = nominal.G
        Ginv = np.linalg.inv(G)
        n_s = reference.n_samples
        every = controller.ipo_every
        idx = ipo_knots(n_s, every)
        J = np.empty((len(idx), G.shape[0]))
        for m, k in enumerate(idx):
            J[m] = np.diag(Ginv.T @ nominal.mass_matrix(reference.q[k]) @ Ginv)
        kk = np.arange(n_s)
        inertia = np.stack([np.interp(kk, idx, J[:, i]) for i in range(J.shape[1])], axis=1)
        inertia = inertia * np.asarray(inertia_scale, float)
        b = np.diag(Ginv.T @ np.diag(np.asarray(nominal.viscous, float)) @ Ginv).copy()
        return cls(
            dt=controller.servo_dt,
            substeps=controller.substeps,
            every=every,
            kp=np.asarray(g.kp, float),
            kv=np.asarray(g.kv, float),
            ki=np.asarray(g.ki, float),
            alpha=lowpass_alpha(controller.velocity_filter_hz, controller.servo_dt),
            current_bw=2 * np.pi * controller.current_bandwidth_hz,
            vff_shift=-int(controller.vff_delay_cycles),
            tff_shift=int(controller.tff_lead_cycles),
            delay_cycles=int(delay_cycles),
            inertia=inertia,
            viscous=b,
            position_vff_gain=controller.position_vff_gain,
        )

    @property
    def n_samples(self) -> int:
        return self.inertia.shape[0]

    @property
    def knots(self) -> np.ndarray:
        return ipo_knots(self.n_samples, self.every)

    def drive_inputs(
        self, channel: Channel, corr: np.ndarray
    ) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray | None]:
        """What the drives receive from a servo-grid correction ``corr`` (N, B) on ``channel``:
        (position command, velocity feedforward, torque feedforward), interpolated and delayed
        as :meth:`ffgym.plant.Plant.command_signals` does."""
        d = self.delay_cycles
        if channel == "q_c":
            v = np.gradient(corr, self.dt, axis=0) * self.position_vff_gain
            return (
                delay(ipo_interpolate(corr, self.every), d),
                delay(ipo_interpolate(v, self.every), d),
                None,
            )
        x = delay(ipo_interpolate(corr, self.every), d)
        return (None, x, None) if channel == "v_ff" else (None, None, x)

    def simulate(
        self,
        pos: np.ndarray | None,
        vel: np.ndarray | None,
        tau: np.ndarray | None,
        out_idx: np.ndarray,
    ) -> np.ndarray:
        """Measured motor-angle response (len(out_idx), n, B) of the linear loop to drive-side
        inputs (N, B) (the same input on every motor; the motors are decoupled)."""
        N, n = self.inertia.shape
        B = next(x.shape[1] for x in (pos, vel, tau) if x is not None)
        shape = (n, B)
        th = np.zeros(shape)
        w = np.zeros(shape)
        wf = np.zeros(shape)
        th_prev = np.zeros(shape)
        integ = np.zeros(shape)
        pending = np.zeros(shape)
        act = np.zeros(shape)
        kp, kv, ki = (a[:, None] for a in (self.kp, self.kv, self.ki))
        b = self.viscous[:, None]
        dts = self.dt / self.substeps
        ca = 1.0 - np.exp(-self.current_bw * dts)
        out = np.empty((len(out_idx), n, B))
        pos_out = np.full(N, -1)
        pos_out[out_idx] = np.arange(len(out_idx))
        for k in range(N):
            wf += self.alpha * ((th - th_prev) / self.dt - wf)
            th_prev[...] = th
            if pos_out[k] >= 0:
                out[pos_out[k]] = th
            e = -th if pos is None else pos[k][None, :] - th
            ctrl = pending
            ev = kp * e - wf
            if vel is not None:
                ev = ev + vel[min(max(k + self.vff_shift, 0), N - 1)][None, :]
            integ = integ + ki * self.dt * ev
            pending = kv * ev + integ
            if tau is not None:
                pending = pending + tau[min(max(k + self.tff_shift, 0), N - 1)][None, :]
            Jk = self.inertia[k][:, None]
            for _ in range(self.substeps):
                act += ca * (ctrl - act)
                w = (w + dts * act / Jk) / (1.0 + dts * b / Jk)  # implicit viscous damping
                th = th + dts * w
        return out

    def output_grid(self, max_entries: float = 8e6) -> np.ndarray:
        """Servo samples at which the lifted model predicts the error: every
        ``round(every / 3)``-th sample (so the error between two knots is seen too), coarser
        where ``n * N_out * M`` would exceed ``max_entries`` (memory)."""
        N, n = self.inertia.shape
        M = len(self.knots)
        stride = max(1, round(self.every / 3))
        while n * (N // stride) * M > max_entries:
            stride += 1
        idx = np.arange(0, N, stride)
        return idx if idx[-1] == N - 1 else np.append(idx, N - 1)

    def lifted(self, channel: Channel, out_idx: np.ndarray | None = None) -> np.ndarray:
        """(n, N_out, M): P[i, k, m] = measured angle of motor i at output sample
        ``out_idx[k]`` (default :meth:`output_grid`) per unit correction at knot m. The first
        knot is not a decision variable (the run starts at rest on the commanded pose): its
        column is zero."""
        knots = self.knots
        out_idx = self.output_grid() if out_idx is None else out_idx
        H = hat_basis(self.n_samples, knots)
        pos, vel, tau = self.drive_inputs(channel, H)
        out = self.simulate(pos, vel, tau, out_idx)  # (N_out, n, M)
        P = np.transpose(out, (1, 0, 2)).copy()
        P[:, :, 0] = 0.0
        return P
