"""The true plant: MuJoCo robot + drive train + the standard servo, one path execution per run.

:class:`Plant` compiles the MuJoCo model once (:mod:`ffgym.plant.mjcf`), tunes the servo on the
nominal model (:mod:`ffgym.plant.servo`) and builds every per-plant constant of the kernel
(:mod:`ffgym.plant.kernel`) at construction. A run then only does per-run work: interpolate and
delay the commands, draw the run's noise and non-repeatability (:meth:`Plant.run_variation`:
friction factor (gear temperature), payload mass factor, a low-frequency disturbance torque),
bring the robot to rest at the start, and call the kernel.
The plant knows nothing of rewards: it returns a :class:`~ffgym.record.RunRecord`.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from ffgym.config import ControllerConfig, RobotSpec, Scenario, nominal_params, true_params
from ffgym.nominal import NominalModel
from ffgym.plant.kernel import (
    FAULTS,
    EffectArgs,
    MjBuffers,
    Outputs,
    ServoArgs,
    Signals,
    _mj_kinematics,
    _mj_step,
    _servo_kernel,
    check_kernel_inputs,
)
from ffgym.plant.mjcf import build_mjmodel
from ffgym.plant.servo import ServoGains, delay, derive_gains, ipo_interpolate, lowpass_alpha
from ffgym.record import FeedforwardSignals, Reference, RunRecord


class RunVariation(NamedTuple):
    """What changes from one run to the next besides sensor noise (:meth:`Plant.run_variation`)."""

    friction: np.ndarray  # factor on Coulomb, static and viscous friction, per joint
    payload: float  # factor on the payload mass and inertia
    disturbance: np.ndarray  # (n_samples, n) N m, joint side


def band_limited_noise(
    rng: np.random.Generator, n_samples: int, n: int, dt: float, f_hi: float
) -> np.ndarray:
    """Unit-RMS noise per column with a flat spectrum between f_hi / 10 and f_hi (Hz): a sum of
    sinusoids at the FFT bins in the band with random phases (exactly unit RMS over a period)."""
    n_fft = max(n_samples, int(np.ceil(10.0 / (f_hi * dt))))  # at least one lowest period
    f = np.fft.rfftfreq(n_fft, dt)
    band = (f >= 0.1 * f_hi) & (f <= f_hi)
    if not band.any():
        band[1] = True
    spec = np.zeros((len(f), n), complex)
    phase = rng.uniform(0.0, 2 * np.pi, (int(band.sum()), n))
    spec[band] = np.exp(1j * phase)
    x = np.fft.irfft(spec, n_fft, axis=0)[:n_samples]
    return x / np.sqrt(np.mean(x**2, axis=0, keepdims=True))


@dataclass
class _Workspace:
    """One thread's copy of model and data, and the kernel's views of them (fixed addresses:
    MuJoCo never reallocates a model or data it has compiled)."""

    model: mujoco.MjModel
    data: mujoco.MjData
    mj: MjBuffers


class Plant:
    """The true robot cell: ``Plant(robot, scenario, controller).run(reference, feedforward, seed)``.

    ``nominal`` is the model the servo engineer tuned the gains on: the cell's nominal model
    for ``(robot, scenario, plant_seed)`` (built here if not given).
    Immutable after construction (the compiled model is a template); each thread runs on its
    own copy of model and data, so runs may execute concurrently (the kernel releases the GIL).
    Same seed and same feedforward give the same record, bit for bit.
    """

    def __init__(
        self,
        robot: RobotSpec,
        scenario: Scenario,
        controller: ControllerConfig,
        plant_seed: int | None = None,
        nominal: NominalModel | None = None,
    ) -> None:
        self.robot = robot
        self.scenario = scenario
        self.controller = controller
        self.plant_seed = plant_seed
        self.true = true_params(robot, scenario, plant_seed)
        self.model, self.tcp_body = build_mjmodel(robot, self.true, controller)
        if nominal is None:
            nominal = NominalModel.for_scenario(robot, scenario, plant_seed)
        elif nominal.params != nominal_params(robot, scenario, plant_seed):
            raise ValueError("nominal model is not the one of this robot, scenario and plant seed")
        # the servo engineer tuned the gains on the nominal model, not on the true plant
        self.nominal = nominal
        self.gains: ServoGains = derive_gains(self.nominal, controller)
        # elastic gears: the controller compensates the static gravity deflection its model
        # predicts (the maker's gear stiffness, nominal gravity), as accuracy options of
        # industrial controllers do; the true deflection differs by the model errors (payload,
        # links) and by the dynamics
        self.stiffness_nominal = (
            np.asarray(self.true.stiffness, float) if self.true.stiffness is not None else None
        )
        self.G = robot.drives.motor_matrix()
        self.Ginv = np.linalg.inv(self.G)
        n = self.G.shape[0]
        self.cog_phase = np.asarray(self.true.cogging_phase, float)
        self.tau_max = robot.drives.peak_motor_torque()
        self.speed_limit = controller.overspeed_factor * np.asarray(robot.drives.joint_speed)
        # index of the first motor-side dof in qpos: 0 with rigid gears, n with elastic ones
        self.motor_offset = n if self.true.stiffness is not None else 0
        self.payload_body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "payload")
        self._constants()
        self._local = threading.local()

    def _constants(self) -> None:
        """The true values a run scales or copies, and the kernel arguments every run shares
        (``integ0``, ``coulomb`` and ``static`` are placeholders: each run sets its own)."""
        cfg, tp = self.controller, self.true
        n = self.G.shape[0]
        self._coulomb = np.asarray(tp.coulomb, float)
        self._static = np.asarray(tp.static, float)
        self._viscous = np.asarray(tp.viscous, float)
        self._payload_inertia = np.asarray(tp.payload.inertia)
        self._stiffness = np.asarray(tp.stiffness) if tp.stiffness is not None else None
        self._torque_noise = np.asarray(tp.torque_noise)
        self._servo = ServoArgs(
            G=self.G,
            Ginv=self.Ginv,
            kp=self.gains.kp,
            kv=self.gains.kv,
            ki=self.gains.ki,
            tau_max=self.tau_max,
            integ0=np.zeros(n),
            speed_lim=self.speed_limit,
            dt=float(cfg.servo_dt),
            alpha=float(lowpass_alpha(cfg.velocity_filter_hz, cfg.servo_dt)),
            ferr_lim=float(cfg.following_error_limit),
            substeps=int(cfg.substeps),
            vff_shift=-int(cfg.vff_delay_cycles),
            tff_shift=int(cfg.tff_lead_cycles),
            motor_offset=int(self.motor_offset),
        )
        enc = tp.encoder_resolution if tp.encoder_resolution else np.zeros(n)
        self._effects = EffectArgs(
            enc_res=np.asarray(enc, float),
            coulomb=self._coulomb,
            static=self._static,
            v_s=np.asarray(tp.stribeck_velocity, float),
            load_friction=float(tp.load_friction),
            cog_amp=np.asarray(tp.cogging_amplitude, float),
            cog_per=np.asarray(self.robot.drives.cogging_periods, float),
            cog_phase=self.cog_phase,
        )

    def run_variation(self, seed: int, n_samples: int) -> RunVariation:
        """This run's share of the non-repeatability, from its noise seed (a stream apart from
        the sensor noise): friction factor per joint (gear temperature: a part common to all
        joints and a part per joint), payload mass factor, low-frequency disturbance torque."""
        tp = self.true
        n = self.G.shape[0]
        friction = np.ones(n)
        payload = 1.0
        dist = np.zeros((n_samples, n))
        if tp.friction_drift <= 0 and tp.payload_variation <= 0 and not tp.disturbance:
            return RunVariation(friction, payload, dist)
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x5EED]))
        z = rng.standard_normal(n + 2)
        if tp.friction_drift > 0:
            friction = np.maximum(1.0 + tp.friction_drift * (z[0] + z[2:]) / np.sqrt(2.0), 0.2)
        if tp.payload_variation > 0:
            payload = max(1.0 + tp.payload_variation * z[1], 0.0)
        if tp.disturbance:
            dist = band_limited_noise(
                rng, n_samples, n, self.controller.servo_dt, tp.disturbance_hz
            ) * np.asarray(tp.disturbance)
        return RunVariation(friction, payload, dist)

    def _workspace(self) -> _Workspace:
        ws = getattr(self._local, "ws", None)
        if ws is None:
            m = self.model.__copy__()
            d = mujoco.MjData(m)
            mj = MjBuffers(
                model=m._address,
                data=d._address,
                qpos=d.qpos,
                qvel=d.qvel,
                ctrl=d.ctrl,
                act_force=d.actuator_force,
                tcp_pos=d.xpos[self.tcp_body],
                frictionloss=m.dof_frictionloss,
                qfrc_applied=d.qfrc_applied,
            )
            ws = self._local.ws = _Workspace(m, d, mj)
        return ws

    def deflection_compensation(self, q_c: np.ndarray) -> np.ndarray:
        """(N, n) rad added to the joint command: the static gear deflection tau_g / k that the
        controller's model predicts, evaluated at the interpolation knots (the controller's
        cycle) and interpolated like the command. Zero for rigid gears."""
        comp = np.zeros_like(q_c)
        if self.stiffness_nominal is None:
            return comp
        every = self.controller.ipo_every
        idx = np.unique(np.append(np.arange(0, len(q_c), every), len(q_c) - 1))
        zero = np.zeros(q_c.shape[1])
        for k in idx:
            comp[k] = self.nominal.rigid_body_torque(q_c[k], zero, zero) / self.stiffness_nominal
        return ipo_interpolate(comp, every)

    def command_signals(
        self, ff: FeedforwardSignals
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """What the drives receive: interpolated, delayed, in motor coordinates (per-run work),
        and the (delayed) deflection compensation contained in the position command."""
        cfg, d = self.controller, self.true.delay_cycles
        every = cfg.ipo_every
        comp = delay(self.deflection_compensation(ff.q_c), d)
        q_c = delay(ipo_interpolate(ff.q_c, every), d) + comp
        v_ff = delay(ipo_interpolate(ff.v_ff, every), d)
        if cfg.interface == "position":  # the drive's own feedforward of the command's speed
            v_ff = v_ff * cfg.position_vff_gain
        tau_ff = delay(ipo_interpolate(ff.tau_ff, every), d)
        return q_c @ self.G.T, v_ff @ self.G.T, tau_ff @ self.Ginv, comp

    def run(self, reference: Reference, ff: FeedforwardSignals, seed: int = 0) -> RunRecord:
        cfg = self.controller
        if abs(reference.dt - cfg.servo_dt) > 1e-12:
            raise ValueError(
                f"reference sampled every {reference.dt} s but the servo runs every "
                f"{cfg.servo_dt} s; build the reference with this controller"
            )
        n_samples, n = reference.q.shape
        th_c, w_ff, tau_ff, comp = (np.ascontiguousarray(a) for a in self.command_signals(ff))
        var = self.run_variation(seed, n_samples)
        rng = np.random.default_rng(seed)
        sig = Signals(
            th_c=th_c,
            w_ff=w_ff,
            tau_ff=tau_ff,
            vel_noise=self.true.velocity_noise * rng.standard_normal((n_samples, n)),
            tau_noise=self._torque_noise * rng.standard_normal((n_samples, n)),
            disturbance=var.disturbance,
        )
        ws = self._workspace()
        coulomb = self._apply_variation(ws, var)
        hold = self._hold_still(ws, self.Ginv @ th_c[0])
        # before the motion the controller has held the robot still: its integrator carries
        # the holding torque not provided by the feedforward, the current loop is settled
        ws.data.act[:] = hold
        ws.data.ctrl[:] = hold
        servo = self._servo._replace(integ0=hold - tau_ff[0])
        fx = self._effects._replace(coulomb=coulomb, static=self._static * var.friction)
        out = _outputs(n_samples, n)
        check_kernel_inputs(ws.mj, servo, fx, sig, out)
        k_done, code, joint = _servo_kernel(_mj_step, _mj_kinematics, ws.mj, servo, fx, sig, out)
        return self._record(reference, ff, seed, out, comp, int(k_done), int(code), int(joint))

    def _apply_variation(self, ws: _Workspace, var: RunVariation) -> np.ndarray:
        """Reset the workspace and give its model this run's friction and payload; returns the
        run's Coulomb friction."""
        m, d = ws.model, ws.data
        n = self.G.shape[0]
        mujoco.mj_resetData(m, d)
        coulomb = self._coulomb * var.friction
        m.dof_frictionloss[:n] = coulomb
        m.dof_damping[:n] = self._viscous * var.friction
        if self.payload_body >= 0 and self.true.payload_variation > 0:
            m.body_mass[self.payload_body] = self.true.payload.mass * var.payload
            m.body_inertia[self.payload_body] = self._payload_inertia * var.payload
        return coulomb

    def _hold_still(self, ws: _Workspace, q0: np.ndarray) -> np.ndarray:
        """Put the robot at rest at ``q0`` and return the motor torques that hold it there."""
        m, d = ws.model, ws.data
        n = len(q0)
        d.qpos[:n] = q0
        mujoco.mj_forward(m, d)
        gravity = d.qfrc_bias[:n].copy()
        if self._stiffness is not None:
            # elastic gears carry the gravity load: the servo has held the motors at the
            # command (zero position error at rest), the links hang below it by tau_g / k
            d.qpos[n:] = q0
            for _ in range(4):  # fixed point: the sag changes the gravity torque a little
                d.qpos[:n] = q0 - gravity / self._stiffness
                mujoco.mj_forward(m, d)
                gravity = d.qfrc_bias[:n].copy()
        return self.Ginv.T @ gravity

    def _record(
        self,
        reference: Reference,
        ff: FeedforwardSignals,
        seed: int,
        out: Outputs,
        comp: np.ndarray,
        k: int,
        code: int,
        joint: int,
    ) -> RunRecord:
        """The record of the first ``k`` samples; ``code`` a key of :data:`FAULTS` (0: none)."""
        cfg = self.controller
        fault = fault_time = None
        if code:
            fault_time = float(reference.t[min(k, len(reference.q)) - 1])
            fault = f"{FAULTS[code]} on joint {joint + 1} at t = {fault_time:.3f} s"
            if code == 1:
                fault += f" (limit {cfg.following_error_limit} rad)"
        return RunRecord(
            reference=reference,
            feedforward=ff,
            scenario=self.scenario.name,
            controller=cfg.name,
            interface=cfg.interface,
            seed=int(seed),
            q=out.q[:k],
            qd=out.qd[:k],
            tcp=out.tcp[:k],
            # the controller reports its joint positions without the compensation it added
            q_meas=out.th[:k] @ self.Ginv.T - comp[:k],
            qd_meas=out.w[:k] @ self.Ginv.T,
            tau_motor_cmd=out.tau_cmd[:k],
            tau_motor_meas=out.tau[:k],
            tau_joint_meas=out.tau[:k] @ self.G,
            fault=fault,
            fault_time=fault_time,
        )


def _outputs(n_samples: int, n: int) -> Outputs:
    """Fresh output buffers: a record keeps views of them, so every run gets its own."""
    return Outputs(
        q=np.empty((n_samples, n)),
        qd=np.empty((n_samples, n)),
        tcp=np.empty((n_samples, 3)),
        th=np.empty((n_samples, n)),
        w=np.empty((n_samples, n)),
        tau_cmd=np.empty((n_samples, n)),
        tau=np.empty((n_samples, n)),
    )
