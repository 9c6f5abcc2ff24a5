"""Tasks: one path execution (geometry, speed profile, controller) and its joint reference.

A :class:`Task` turns its motion (:func:`~ffgym.tasks.profile.plan_motion`) into a joint
:class:`~ffgym.record.Reference` by IK on the nominal model, sampled on the servo grid, with a
short rest before and a settling tail after the motion. :func:`measure_error` is the one check
of a task's metric window (``Task.measure``); task files use it too.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ffgym.config import DEFAULT_ROBOT, ControllerConfig, get_controller
from ffgym.errors import TaskError, apart
from ffgym.nominal import NominalModel
from ffgym.record import Reference
from ffgym.tasks.geometry import CartesianPath, Orientation
from ffgym.tasks.profile import Motion, plan_motion


def measure_error(measure: tuple[float, float]) -> str | None:
    """Why ``measure`` (fractions of the path length) is not a window of the path, or None."""
    lo, hi = measure
    if not 0.0 <= lo < hi <= 1.0:
        return f"expected 0 <= from < to <= 1, got [{lo:g}, {hi:g}]"
    return None


PathKind = Literal["line", "circle", "polyline", "spline", "sampled", "composite"]
Plane = Literal["horizontal", "vertical", "other"]


@dataclass(frozen=True)
class Task:
    """One path execution: geometry, speed profile and the controller it runs on.

    ``speed`` (m/s) is the programmed path speed; curves are slowed to ``lateral_accel``
    (m/s^2), the path acceleration is limited to ``accel`` (m/s^2) and the jerk to ``jerk``
    (m/s^3). ``kind``, ``size`` (m) and ``plane`` describe the path to a tuner. The TCP
    orientation is ``rotation`` (default: the robot's tool orientation), changed along the path
    by ``orientation`` keyframes if given. ``robot``: the robot the task is written for (its
    paper's; a shipped robot name): where a cell, an env, a suite entry or a reproduce command
    is given no robot, the task runs on this one.
    """

    name: str
    path: CartesianPath
    speed: float
    accel: float = 10.0
    jerk: float = 100.0
    lateral_accel: float = 25.0
    controller: str = "siasun"
    kind: PathKind = "composite"
    size: float = 0.0
    plane: Plane = "other"
    lead: float = 0.05  # s at rest before the motion
    settle: float = 0.5  # s settling tail after the motion
    # the part of the path (fractions of its length) the paper metrics cover: a periodic task
    # (a circle driven several times) measures its steady revolutions, not the start and stop
    measure: tuple[float, float] = (0.0, 1.0)
    description: str = ""
    source: str = ""
    robot: str = DEFAULT_ROBOT
    rotation: tuple[tuple[float, ...], ...] | None = field(default=None, repr=False)
    orientation: Orientation | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        why = measure_error(self.measure)
        if why is not None:
            raise TaskError(f"task {self.name!r}: measure: {why}")

    def controller_config(self) -> ControllerConfig:
        return get_controller(self.controller)

    def time_scaled(self, f: float, **changes: Any) -> Task:
        """The same path with its motion ``f`` times as fast in time: speed x f, acceleration
        and lateral acceleration x f^2, jerk x f^3 (``changes``: other fields to set)."""
        if f == 1.0 and not changes:
            return self
        return dataclasses.replace(
            self,
            speed=self.speed * f,
            accel=self.accel * f**2,
            jerk=self.jerk * f**3,
            lateral_accel=self.lateral_accel * f**2,
            **changes,
        )

    def digest(self) -> str:
        """SHA-256 of what the task makes the robot do (every field but the prose:
        ``description``, ``source``): a job file records it, so a result stays tied to the
        definition it ran on when a named task changes."""
        import hashlib
        import json

        d = dataclasses.asdict(self)
        d.pop("description")
        d.pop("source")
        text = json.dumps(
            d, sort_keys=True, default=lambda o: o.tolist() if isinstance(o, np.ndarray) else str(o)
        )
        return hashlib.sha256(text.encode()).hexdigest()

    def motion(self, dt: float) -> Motion:
        return plan_motion(self.path, self.speed, self.accel, self.jerk, self.lateral_accel, dt)

    def duration(self, dt: float = 0.001) -> float:
        return self.lead + float(self.motion(dt).t[-1]) + self.settle

    def reference(
        self, nominal: NominalModel, controller: ControllerConfig | None = None
    ) -> Reference:
        cfg = controller or self.controller_config()
        return _reference(self, nominal, cfg.servo_dt)


def _reference(task: Task, nominal: NominalModel, dt: float) -> Reference:
    # IK along a path costs ~0.1-0.4 s: callers that need one reference often keep it
    # (:attr:`ffgym.cell.RobotCell.reference` is cached per task, robot, scenario, controller
    # and plant draw)
    return _build_reference(task, nominal, dt)


def _build_reference(task: Task, nominal: NominalModel, dt: float) -> Reference:
    mo = task.motion(dt)
    n_lead = int(round(task.lead / dt))
    n_tail = int(round(task.settle / dt))
    s = np.concatenate([np.zeros(n_lead), mo.s, np.full(n_tail, mo.s[-1])])
    sd = np.concatenate([np.zeros(n_lead), mo.sd, np.zeros(n_tail)])
    sd[np.abs(sd) < 1e-12] = 0.0
    pts, tan, _ = task.path.sample(s)
    rot = np.asarray(task.rotation or nominal.robot.tool_rotation, float)
    omega = np.zeros((len(s), 3))  # TCP angular velocity (world), rad/s
    if task.orientation is not None:
        length = task.path.length
        rot, rate = task.orientation.evaluate(s / length, rot)
        omega = rate * (sd / length)[:, None]
    q = nominal.ik_path(pts, rot, np.asarray(nominal.robot.home, float))
    # joint velocity from the Jacobian (exact), higher derivatives by differentiation
    qd = np.empty_like(q)
    for k in range(len(q)):
        J = nominal.jacobian(q[k])
        twist = np.concatenate([sd[k] * tan[k], omega[k]])
        # square Jacobian: the exact solve; other axis counts: the least-norm joint speeds
        qd[k] = (
            np.linalg.solve(J, twist)
            if J.shape[1] == 6
            else np.linalg.lstsq(J, twist, rcond=None)[0]
        )
        sv = nominal.min_singular_value(q[k]) if k % 25 == 0 else 1.0
        if sv < 2e-3:
            raise TaskError(
                f"path point {k} at ({pts[k, 0]:.3f}, {pts[k, 1]:.3f}, {pts[k, 2]:.3f}) m "
                f"is (near) singular for the robot (smallest Jacobian singular value {sv:.2g})"
            )
    qdd = np.gradient(qd, dt, axis=0)
    qddd = np.gradient(qdd, dt, axis=0)
    speed_lim = np.asarray(nominal.robot.drives.joint_speed)
    over = np.abs(qd) > speed_lim
    if over.any():
        k, j = np.argwhere(over)[0]
        need, limit = apart(abs(qd[k, j]), speed_lim[j])
        raise TaskError(
            f"task {task.name!r} needs joint {j + 1} speed {need} rad/s at "
            f"t = {k * dt:.3f} s (limit {limit}); lower the path speed"
        )
    moving = sd > 0
    tangent = tan.copy()
    first = int(np.argmax(moving)) if moving.any() else 0
    tangent[:first] = tan[first]
    geometry, _, _ = task.path.sample(
        np.linspace(0, task.path.length, max(int(task.path.length / 5e-4), 2))
    )
    t = np.arange(len(s)) * dt
    span: dict[str, float] = {}
    if tuple(task.measure) != (0.0, 1.0):
        lo, hi = task.measure
        length = float(mo.s[-1])
        k0 = int(np.searchsorted(mo.s, lo * length - 1e-9))
        k1 = int(np.searchsorted(mo.s, hi * length - 1e-9))
        span = {"measure_start": (n_lead + k0) * dt, "measure_end": (n_lead + k1) * dt}
    return Reference(
        task=task.name,
        dt=dt,
        t=t,
        q=q,
        qd=qd,
        qdd=qdd,
        qddd=qddd,
        tcp=pts,
        tangent=tangent,
        geometry=geometry,
        motion_end=float((n_lead + len(mo.s)) * dt),
        motion_start=float(n_lead * dt),
        **span,
    )


def custom_task(path: CartesianPath, speed: float, name: str = "custom", **kw: object) -> Task:
    """A user path on the default controller; ``kw`` sets any :class:`Task` field."""
    return Task(name=name, path=path, speed=speed, **kw)  # type: ignore[arg-type]
