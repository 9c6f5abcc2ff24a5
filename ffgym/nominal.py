"""The nominal model: what a user of the robot knows (Pinocchio).

Kinematics from the URDF, rigid-body dynamics with the nominal payload, the reflected motor
inertia of the coupled drive train (datasheet rotor inertia), an identified Coulomb +
viscous friction model and, on a robot with elastic gears, their datasheet stiffness and
damping (:class:`~ffgym.config.GearDatasheet`, with the catalogue's tolerance). The true plant
differs from this by the scenario's named effects.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffgym.config import NominalParams, RobotSpec, Scenario, get_scenario, nominal_params
from ffgym.errors import TaskError

# Coulomb friction sign() is smoothed over this joint speed (rad/s) for feedforward use.
FRICTION_SMOOTHING = 1e-3


@dataclass(frozen=True)
class IKResult:
    q: np.ndarray  # (N, n) joint positions
    residual: np.ndarray  # (N,) final pose error norm


def identified_robot(robot: RobotSpec, params: NominalParams) -> RobotSpec:
    """The robot as its user knows it: datasheet data (gears, coupling, rotor inertia, rated and
    peak torque, joint speeds, encoder resolution, the gears' datasheet stiffness and damping
    where ``params.gears`` has them), the identified friction and payload, and no value a user
    cannot know (Stribeck rise, cogging ripple, the unit's true gear stiffness: none). A plant
    built from it (a digital twin) is Coulomb + viscous, without ripple; its gears are rigid
    unless its scenario has elasticity, then they have the datasheet values.

    The true plant is built from the full :class:`~ffgym.config.RobotSpec` and the scenario;
    :class:`NominalModel` keeps only this view, so no object reachable from a nominal model
    carries a true value."""
    d = robot.drives
    n = d.n
    drives = dataclasses.replace(
        d,
        motor_inertia=tuple(params.motor_inertia),
        coulomb=tuple(params.coulomb),
        viscous=tuple(params.viscous),
        stribeck_ratio=(1.0,) * n,
        stribeck_velocity=(1.0,) * n,  # no Stribeck rise (ratio 1): a placeholder speed
        cogging=(0.0,) * n,
        stiffness=params.gears.stiffness if params.gears else (),
        stiffness_damping=params.gears.damping if params.gears else (),
    )
    return dataclasses.replace(robot, drives=drives, payload=params.payload)


class NominalModel:
    """Pinocchio model of the robot with nominal parameters.

    The model object is immutable after construction; scratch ``pin.Data`` lives alongside it.
    ``robot`` is the user's view of the robot (:func:`identified_robot`), not the plant's.
    """

    def __init__(self, robot: RobotSpec, params: NominalParams) -> None:
        self.robot = identified_robot(robot, params)
        self.params = params
        self.model = pin.buildModelFromUrdf(str(robot.urdf))
        if any(robot.mount):  # the robot stands at ``mount`` in the cell (world) frame
            shift = pin.SE3(np.eye(3), np.asarray(robot.mount, float))
            for j in range(1, self.model.njoints):
                if self.model.parents[j] == 0:
                    self.model.jointPlacements[j] = shift * self.model.jointPlacements[j]
        if robot.tcp_frame not in [f.name for f in self.model.frames]:
            raise TaskError(f"TCP frame {robot.tcp_frame!r} not in {robot.urdf.name}")
        self.tcp_id = self.model.getFrameId(robot.tcp_frame)
        pl = params.payload
        if pl.mass > 0:
            flange = self.model.frames[self.tcp_id].parentJoint
            self.model.inertias[flange] = self.model.inertias[flange] + pin.Inertia(
                pl.mass, np.asarray(pl.com, float), np.diag(pl.inertia)
            )
        self.data = self.model.createData()
        self.n = self.model.nv
        self.G = robot.drives.motor_matrix()  # motor angles = G @ q
        self.motor_inertia_joint = self.G.T @ np.diag(params.motor_inertia) @ self.G
        self.coulomb = np.asarray(params.coulomb)
        self.viscous = np.asarray(params.viscous)
        # elastic gears as the datasheet has them (None: the model's gears are rigid)
        self.gears = params.gears
        self.stiffness = None if params.gears is None else np.asarray(params.gears.stiffness)
        self.gear_damping = None if params.gears is None else np.asarray(params.gears.damping)
        self.lower = np.asarray(self.model.lowerPositionLimit)
        self.upper = np.asarray(self.model.upperPositionLimit)
        # one-coordinate revolute joints (RX/RY/RZ and arbitrary-axis ones): turns are equivalent
        self._revolute = [
            j.shortname().startswith("JointModelR") and j.nq == 1 for j in self.model.joints[1:]
        ]

    @classmethod
    def for_scenario(
        cls, robot: RobotSpec, scenario: Scenario | str = "default", plant_seed: int | None = None
    ) -> NominalModel:
        sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
        return cls(robot, nominal_params(robot, sc, plant_seed))

    # ------------------------------------------------------------------ kinematics
    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """TCP position (m) and rotation matrix in the world frame."""
        pin.framesForwardKinematics(self.model, self.data, q)
        oMf = self.data.oMf[self.tcp_id]
        return oMf.translation.copy(), oMf.rotation.copy()

    def fk_positions(self, qs: np.ndarray) -> np.ndarray:
        """TCP positions (N, 3) for joint positions (N, n)."""
        out = np.empty((len(qs), 3))
        for k, q in enumerate(qs):
            pin.framesForwardKinematics(self.model, self.data, q)
            out[k] = self.data.oMf[self.tcp_id].translation
        return out

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """6 x n TCP Jacobian, world-aligned (linear rows first)."""
        return pin.computeFrameJacobian(
            self.model, self.data, q, self.tcp_id, pin.LOCAL_WORLD_ALIGNED
        )

    def ik(
        self,
        pos: np.ndarray,
        rot: np.ndarray,
        q0: np.ndarray,
        *,
        tol: float = 1e-12,
        max_iter: int = 60,
    ) -> tuple[np.ndarray, float]:
        """Newton IK from ``q0`` (continuity along a path comes from warm starts)."""
        q = np.array(q0, float)
        target = pin.SE3(rot, pos)
        err = np.inf
        for _ in range(max_iter):
            pin.framesForwardKinematics(self.model, self.data, q)
            cur = self.data.oMf[self.tcp_id]
            # error in the world-aligned frame: position difference and rotation log
            e = np.concatenate(
                [target.translation - cur.translation, pin.log3(target.rotation @ cur.rotation.T)]
            )
            err = float(np.linalg.norm(e))
            if err < tol:
                break
            J = pin.computeFrameJacobian(
                self.model, self.data, q, self.tcp_id, pin.LOCAL_WORLD_ALIGNED
            )
            if self.n == 6:
                dq = np.linalg.solve(J.T @ J + 1e-12 * np.eye(self.n), J.T @ e)
            else:  # redundant (or deficient) arm: the least-norm step, SVD-conditioned
                dq = np.linalg.lstsq(J, e, rcond=None)[0]
            q = q + dq
        return q, err

    def ik_path(self, positions: np.ndarray, rot: np.ndarray, q0: np.ndarray) -> np.ndarray:
        """IK along a densely sampled path; ``rot`` is one TCP rotation (3, 3) or one per
        point (N, 3, 3). Raises :class:`TaskError` naming the bad point."""
        rots = np.broadcast_to(np.asarray(rot, float), (len(positions), 3, 3))
        q_prev, err0 = self.ik(positions[0], rots[0], q0, tol=1e-12, max_iter=200)
        q_prev = self._turns_into_limits(q_prev, np.asarray(q0, float))
        qs = np.empty((len(positions), self.n))
        for k, p in enumerate(positions):
            q, err = self.ik(p, rots[k], q_prev)
            step = np.abs(q - q_prev).max()
            if err > 1e-7 or step > 0.1:
                raise TaskError(
                    f"path point {k} at {_fmt(p)} m is unreachable for the robot "
                    f"(IK residual {err:.2g}, joint jump {step:.2g} rad)"
                )
            if np.any(q < self.lower - 1e-9) or np.any(q > self.upper + 1e-9):
                j = int(np.argmax((q < self.lower) | (q > self.upper)))
                raise TaskError(
                    f"path point {k} at {_fmt(p)} m needs joint {j + 1} = "
                    f"{q[j]:.3f} rad, outside its limits [{self.lower[j]:.3f}, "
                    f"{self.upper[j]:.3f}]"
                )
            qs[k] = q
            q_prev = q
        return qs

    def _turns_into_limits(self, q: np.ndarray, q0: np.ndarray) -> np.ndarray:
        """A revolute joint that Newton's iteration left outside its limits is moved by whole
        turns to the equivalent angle nearest ``q0``, when that one is within them (far from
        the start pose the iteration can wind a wrist joint by several turns); the TCP pose
        is unchanged and a solution within the limits is kept as it is."""
        out = q.copy()
        if len(self._revolute) != self.n:  # a joint with several coordinates: leave q as it is
            return out
        for j in range(self.n):
            if not self._revolute[j] or self.lower[j] <= q[j] <= self.upper[j]:
                continue
            turned = q0[j] + (q[j] - q0[j] + np.pi) % (2 * np.pi) - np.pi
            if self.lower[j] <= turned <= self.upper[j]:
                out[j] = turned
        return out

    def min_singular_value(self, q: np.ndarray) -> float:
        """Smallest singular value of the TCP Jacobian (linear rows in m, angular rows in rad:
        mixed units, used only as a singularity alarm with a small threshold)."""
        return float(np.linalg.svd(self.jacobian(q), compute_uv=False).min())

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        M = pin.crba(self.model, self.data, q)
        M = np.triu(M) + np.triu(M, 1).T
        return M + self.motor_inertia_joint

    def rigid_body_torque(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """RNEA (links + payload) plus reflected motor inertia; no friction."""
        return pin.rnea(self.model, self.data, q, qd, qdd) + self.motor_inertia_joint @ qdd

    def gear_torque(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """What the gears transmit to the links along trajectories (N, n): the links' and
        payload's inverse dynamics plus the joint friction (on the link side), without the
        rotors' share. With elastic gears the links lag the motors by this over the stiffness."""
        q, qd, qdd = (np.asarray(a, float) for a in (q, qd, qdd))
        return self.inverse_dynamics(q, qd, qdd) - qdd @ self.motor_inertia_joint.T

    def friction_torque(self, qd: np.ndarray) -> np.ndarray:
        return self.coulomb * np.tanh(qd / FRICTION_SMOOTHING) + self.viscous * qd

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Joint torques (N m) for trajectories (N, n) or single states (n,)."""
        q, qd, qdd = (np.asarray(a, float) for a in (q, qd, qdd))
        if q.ndim == 1:
            return self.rigid_body_torque(q, qd, qdd) + self.friction_torque(qd)
        out = np.empty_like(q)
        for k in range(len(q)):
            out[k] = pin.rnea(self.model, self.data, q[k], qd[k], qdd[k])
        return out + qdd @ self.motor_inertia_joint.T + self.friction_torque(qd)


def _fmt(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.3f}" for x in p) + ")"
