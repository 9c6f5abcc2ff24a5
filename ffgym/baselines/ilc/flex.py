"""The flexible-joint model a user can build from the nominal model and the gear datasheet.

Spong's reduced model of a robot with elastic gears ("Modeling and control of elastic joint
robots", ASME J. Dyn. Syst. Meas. Control 109, 1987), per joint ``i``, joint side:

    M(q) q'' + c(q, q') + g(q) + f(q') = tau_s              (links, payload, joint friction)
    J_m phi'' + tau_s = tau_m                               (rotors, gear input stage)
    tau_s = K (phi - q) + D (phi' - q')                     (the reducer: spring and damper)

with ``phi`` the motor angle in joint units (``theta = G phi`` is what the encoders read),
``K``, ``D`` the datasheet stiffness and damping (:class:`~ffgym.config.GearDatasheet`) and
``J_m = G^T diag(J_rotor) G`` the reflected rotor inertia.

**The inverse** (:func:`flexible_inverse`): given the link reference ``q_d`` the link equation
gives the gear torque ``tau_s`` along it (needs ``q_d''``), the spring the motor angle
``phi_d = q_d + (tau_s - D delta') / K`` (``delta = phi - q``), and the rotor equation the motor
torque ``tau_m = J_m phi_d'' + tau_s``; ``phi_d''`` needs ``tau_s''``, i.e. ``q_d`` up to its
fourth derivative. The reference is jerk-limited (its fourth derivative has impulses where the
jerk steps), so ``tau_s''`` is smoothed over one interpolation cycle: the controller cannot
carry more. The controller compensates the static gravity deflection its own model predicts
and reports its encoder positions without it (``docs/fidelity.md``); the motor target as the
encoders report it is therefore ``phi_d - g(q_d) / K``: only the dynamic part of the
deflection is left to the feedforward, and an error of ``K`` matters only on that part.

**The two-mass loop** (:class:`TwoMassLoop`): the lifted model of
:mod:`~ffgym.baselines.ilc.lifted` with each motor's rigid inertia split into the rotor and
the link, coupled by the datasheet spring and damper (motor side, per motor, decoupled): it
predicts both what the encoders measure and where the link goes for a correction on any
channel, so ILC can learn on the link error while only the motors are measured.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.signal import lfilter

from ffgym.baselines.ilc.lifted import Channel, LoopModel, ModelConditionError, hat_basis
from ffgym.config import ControllerConfig, GearDatasheet
from ffgym.feedforward import Limits, for_interface
from ffgym.feedforward import within_joint_speed as speed_bounded
from ffgym.nominal import NominalModel
from ffgym.parametrizations.precomp import joint_gains, pi_inverse
from ffgym.parametrizations.sequence import ipo_knots
from ffgym.record import FeedforwardSignals, Reference


def _smooth(x: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average over ``width`` samples along axis 0 (edges held)."""
    if width <= 1:
        return x
    pad = np.concatenate([np.repeat(x[:1], width, 0), x, np.repeat(x[-1:], width, 0)])
    c = np.cumsum(pad, axis=0)
    out = (c[width:] - c[:-width]) / width
    start = width - width // 2
    return out[start : start + len(x)]


@dataclass(frozen=True)
class FlexInverse:
    """The flexible-joint inverse along one reference (joint side, servo grid, (N, n))."""

    tau_gear: np.ndarray  # N m, what the gears transmit (link inverse dynamics + friction)
    deflection: np.ndarray  # rad, phi - q the gears need
    motor: np.ndarray  # rad, phi_d (motor angle in joint units)
    motor_vel: np.ndarray  # rad/s
    motor_acc: np.ndarray  # rad/s^2
    tau_motor: np.ndarray  # N m, J_m phi_d'' + tau_gear
    comp: np.ndarray  # rad, the controller's static gravity-deflection compensation g / K

    @property
    def reported(self) -> np.ndarray:
        """The motor target as the controller reports its encoders (without ``comp``)."""
        return self.motor - self.comp

    @property
    def offset(self) -> np.ndarray:
        """``reported - q_d``: the dynamic deflection the encoders should lead the links by."""
        return self.deflection - self.comp


def flexible_inverse(
    reference: Reference,
    nominal: NominalModel,
    gears: GearDatasheet | None,
    ipo_every: int = 1,
    tau_gear: np.ndarray | None = None,
) -> FlexInverse:
    """Spong's inverse along ``reference`` with the datasheet ``gears`` (None: rigid gears,
    the rigid inverse). ``tau_gear``: the gear torque to use instead of the nominal model's
    (e.g. corrected by measurements); ``ipo_every``: servo cycles per interpolation cycle (the
    smoothing of the fourth derivative)."""
    r = reference
    dt = r.dt
    tau = nominal.gear_torque(r.q, r.qd, r.qdd) if tau_gear is None else np.asarray(tau_gear)
    n = r.n_joints
    if gears is None:
        zero = np.zeros_like(r.q)
        tau_m = tau + r.qdd @ nominal.motor_inertia_joint.T
        return FlexInverse(tau, zero, r.q, r.qd, r.qdd, tau_m, zero)
    k = np.asarray(gears.stiffness, float)
    d = np.asarray(gears.damping, float)
    tau_d = _smooth(np.gradient(tau, dt, axis=0), ipo_every)
    tau_dd = _smooth(np.gradient(tau_d, dt, axis=0), ipo_every)
    # delta = (tau - D delta') / K with delta' ~ tau' / K: the damper takes a little of the load
    defl = (tau - d * tau_d / k) / k
    defl_d = (tau_d - d * tau_dd / k) / k
    motor = r.q + defl
    motor_vel = r.qd + defl_d
    motor_acc = r.qdd + tau_dd / k
    tau_m = tau + motor_acc @ nominal.motor_inertia_joint.T
    zeros = np.zeros(n)
    grav = np.array([nominal.rigid_body_torque(q, zeros, zeros) for q in r.q])
    return FlexInverse(tau, defl, motor, motor_vel, motor_acc, tau_m, grav / k)


def flex_start(
    reference: Reference,
    nominal: NominalModel,
    controller: ControllerConfig,
    interface: str,
    gears: GearDatasheet | None,
    inv: FlexInverse | None = None,
) -> FeedforwardSignals:
    """The feedforward of the flexible-joint inverse on what each interface accepts.

    ``torque+velocity``: the motor target as command, its speed as velocity feedforward, the
    motor torque as torque feedforward. ``velocity``: the motor torque through the inverse of
    the velocity PI added to the speed (the third paper's pre-compensation of the flexible
    model). ``position``: the command leads the motor target by what makes the position and
    velocity loops produce that torque (the controller derives the velocity feedforward from
    the command)."""
    r = reference
    inv = inv or flexible_inverse(r, nominal, gears, controller.ipo_every)
    if interface == "torque+velocity":
        return for_interface(
            "torque+velocity", r, q_c=inv.reported, v_ff=inv.motor_vel, tau_ff=inv.tau_motor
        )
    kv, ki = joint_gains(nominal, controller)
    # the integrator held the static torque before the motion: only changes need a speed error
    x = pi_inverse(inv.tau_motor, kv, ki, r.dt)
    if interface == "velocity":
        return for_interface("velocity", r, q_c=inv.reported, v_ff=inv.motor_vel + x)
    # position, the drive feeding forward g of the command's speed: kp c + g c' = x + comp' +
    # (1 - g) reported' (the derived v_ff lacks the compensation's speed and 1 - g of the rest)
    from ffgym.plant.servo import derive_gains

    G = nominal.G
    kp = np.abs(np.diag(np.linalg.inv(G) @ np.diag(derive_gains(nominal, controller).kp) @ G))
    g = controller.position_vff_gain
    drive = x + np.gradient(inv.comp, r.dt, axis=0)
    if g != 1.0:
        drive = drive + (1.0 - g) * np.gradient(inv.reported, r.dt, axis=0)
    if g == 0.0:
        q_c = inv.reported + drive / kp
    else:
        a = np.exp(-kp / g * r.dt)
        c = np.empty_like(drive)
        for j in range(r.n_joints):  # g c' = drive - kp c, zero-order hold, c(0) = 0
            u = np.concatenate([[0.0], drive[:-1, j]]) * (1.0 - a[j]) / kp[j]
            c[:, j] = lfilter([1.0], [1.0, -a[j]], u)
        q_c = inv.reported + c
    return for_interface("position", r, q_c=within_joint_speed(r, nominal, q_c))


def within_joint_speed(
    r: Reference, nominal: NominalModel, q_c: np.ndarray, margin: float = 0.9
) -> np.ndarray:
    """``q_c`` with each joint's offset from the reference scaled down, only where needed, so
    that the speed the position interface derives from it stays within ``margin`` of the
    datasheet joint speed (:func:`ffgym.feedforward.within_joint_speed`): a lead of 1 / kp on
    a position loop without velocity feedforward asks for more at a sharp corner
    (``lange-path1``'s)."""
    return np.array(speed_bounded(r, q_c, margin * Limits.of(nominal).joint_speed), float)


# --------------------------------------------------------------------------- lifted model

#: largest step of the explicit gear terms: w_k dt and d mu dt (stable below 2 and 4 - 2 a; see
#: :func:`stable_inner`); 0.5 keeps them accurate too
GEAR_STEP = 0.5


def stable_inner(
    k: np.ndarray, d: np.ndarray, j_motor: np.ndarray, link: np.ndarray, dts: float
) -> int:
    """Inner steps per physics step ``dts`` that keep the two-mass model's explicit gear terms
    stable and accurate, from all of them: per motor, with ``mu = 1/J_m + 1/J_l`` (the link's
    smallest inertia along the path), the relative motion under the semi-implicit step ``h``
    is stable iff ``a = h mu d < 2`` and ``(w h)^2 + 2 a < 4`` (``w^2 = mu k``); both the
    spring's ``w h`` and the damper's ``a`` are kept within :data:`GEAR_STEP`. A soft wrist
    (UR10's axis 6: ``d mu dts`` = 36) needs the damper's bound, a stiff one the spring's.
    ``ModelConditionError`` where the terms are not finite and positive."""
    jl = np.min(link, axis=0)
    if not (np.all(np.isfinite(jl)) and np.all(jl > 0) and np.all(j_motor > 0)):
        raise ModelConditionError(
            "two-mass model: a link or rotor inertia along the path is not positive "
            f"(link {np.min(jl):.3g} kg m^2, rotor {np.min(j_motor):.3g} kg m^2)"
        )
    mu = 1.0 / j_motor + 1.0 / jl
    w = np.sqrt(np.maximum(k, 0.0) * mu)
    a = np.maximum(d, 0.0) * mu
    worst = max(float(np.max(w)), float(np.max(a))) * dts / GEAR_STEP
    if not np.isfinite(worst):
        raise ModelConditionError("two-mass model: gear stiffness or damping is not finite")
    return max(1, int(np.ceil(worst)))


@dataclass(frozen=True)
class TwoMassLoop(LoopModel):
    """:class:`LoopModel` with elastic gears: per motor the rotor (``j_motor``) and the link
    (``inertia``, now the link's share only) coupled by ``k`` and ``d`` (motor side, from
    the datasheet), the viscous friction on the link. :meth:`simulate` returns the encoder
    response, :meth:`simulate_link` the link's (motor units); ``inner`` substeps per physics
    step keep the explicit spring and damper stable (:func:`stable_inner`)."""

    j_motor: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (n,) kg m^2
    k: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (n,) N m/rad, motor side
    d: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (n,) N m s/rad, motor side
    inner: int = 1

    @classmethod
    def build_elastic(
        cls,
        reference: Reference,
        nominal: NominalModel,
        controller: ControllerConfig,
        gears: GearDatasheet,
        delay_cycles: int = 1,
    ) -> TwoMassLoop:
        base = LoopModel.build(reference, nominal, controller, delay_cycles)
        G = nominal.G
        Ginv = np.linalg.inv(G)
        jm = np.asarray(nominal.params.motor_inertia, float)
        idx = ipo_knots(reference.n_samples, controller.ipo_every)
        Jl = np.empty((len(idx), G.shape[0]))
        for m, kk in enumerate(idx):
            M = nominal.mass_matrix(reference.q[kk]) - nominal.motor_inertia_joint
            Jl[m] = np.diag(Ginv.T @ M @ Ginv)
        ks = np.arange(reference.n_samples)
        link = np.stack([np.interp(ks, idx, Jl[:, i]) for i in range(Jl.shape[1])], axis=1)
        k = np.diag(Ginv.T @ np.diag(np.asarray(gears.stiffness, float)) @ Ginv).copy()
        d = np.diag(Ginv.T @ np.diag(np.asarray(gears.damping, float)) @ Ginv).copy()
        fields = {f: getattr(base, f) for f in base.__dataclass_fields__}
        fields["inertia"] = link
        dts = controller.servo_dt / controller.substeps
        return cls(**fields, j_motor=jm, k=k, d=d, inner=stable_inner(k, d, jm, link, dts))

    def simulate(
        self,
        pos: np.ndarray | None,
        vel: np.ndarray | None,
        tau: np.ndarray | None,
        out_idx: np.ndarray,
    ) -> np.ndarray:
        return self._run(pos, vel, tau, out_idx)[0]

    def simulate_link(
        self,
        pos: np.ndarray | None,
        vel: np.ndarray | None,
        tau: np.ndarray | None,
        out_idx: np.ndarray,
    ) -> np.ndarray:
        return self._run(pos, vel, tau, out_idx)[1]

    def _run(
        self,
        pos: np.ndarray | None,
        vel: np.ndarray | None,
        tau: np.ndarray | None,
        out_idx: np.ndarray,
        load: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(encoder, link) responses (len(out_idx), n, B) to drive-side inputs (N, B) and a
        torque ``load`` (N, B) on the links (motor units, opposing the motion when > 0)."""
        N, n = self.inertia.shape
        B = next(x.shape[1] for x in (pos, vel, tau, load) if x is not None)
        shape = (n, B)
        th, w, thl, wl = (np.zeros(shape) for _ in range(4))
        wf, th_prev, integ, pending, act = (np.zeros(shape) for _ in range(5))
        kp, kv, ki = (a[:, None] for a in (self.kp, self.kv, self.ki))
        b, jm = self.viscous[:, None], self.j_motor[:, None]
        ks, ds = self.k[:, None], self.d[:, None]
        dts = self.dt / self.substeps
        dti = dts / self.inner
        ca = 1.0 - np.exp(-self.current_bw * dts)
        out = np.empty((len(out_idx), n, B))
        out_l = np.empty((len(out_idx), n, B))
        pos_out = np.full(N, -1)
        pos_out[out_idx] = np.arange(len(out_idx))
        for k in range(N):
            wf += self.alpha * ((th - th_prev) / self.dt - wf)
            th_prev[...] = th
            if pos_out[k] >= 0:
                out[pos_out[k]] = th
                out_l[pos_out[k]] = thl
            e = -th if pos is None else pos[k][None, :] - th
            ctrl = pending
            ev = kp * e - wf
            if vel is not None:
                ev = ev + vel[min(max(k + self.vff_shift, 0), N - 1)][None, :]
            integ = integ + ki * self.dt * ev
            pending = kv * ev + integ
            if tau is not None:
                pending = pending + tau[min(max(k + self.tff_shift, 0), N - 1)][None, :]
            jl = self.inertia[k][:, None]
            fl = 0.0 if load is None else load[k][None, :]
            for _ in range(self.substeps):
                act += ca * (ctrl - act)
                for _ in range(self.inner):
                    fs = ks * (th - thl) + ds * (w - wl)
                    w = w + dti * (act - fs) / jm
                    wl = (wl + dti * (fs - fl) / jl) / (1.0 + dti * b / jl)
                    th = th + dti * w
                    thl = thl + dti * wl
        return out, out_l

    def lifted_pair(
        self, channel: Channel, out_idx: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """(P_motor, P_link), each (n, N_out, M): the encoders' and the links' response per
        unit correction at each knot (first knot fixed: zero column)."""
        knots = self.knots
        out_idx = self.output_grid() if out_idx is None else out_idx
        H = hat_basis(self.n_samples, knots)
        pos, vel, tau = self.drive_inputs(channel, H)
        om, ol = self._run(pos, vel, tau, out_idx)
        Pm = np.transpose(om, (1, 0, 2)).copy()
        Pl = np.transpose(ol, (1, 0, 2)).copy()
        Pm[:, :, 0] = 0.0
        Pl[:, :, 0] = 0.0
        return Pm, Pl

    def load_error(self, load: np.ndarray, out_idx: np.ndarray) -> np.ndarray:
        """Link error (len(out_idx), n) that an unmodelled link-side torque ``load`` (N, n,
        motor units) causes with the feedforward unchanged."""
        # column b of the input drives every motor: motor i's own load is column i
        _, ol = self._run(None, None, None, out_idx, load=np.asarray(load, float))
        return -np.einsum("mii->mi", ol)
