"""The robot as its datasheet and CAD say: URDF, drive train (``drives.toml``), payload, pose.

Units are SI throughout (m, kg, s, rad, N m); joint-side unless a name says ``motor``.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from ffgym.errors import ConfigError

# the shipped robots live in ffgym/robots, one level above this package
ROBOTS_DIR = Path(__file__).resolve().parent.parent / "robots"


#: the robot of a task, a job or an env that names none (the first paper's FFR14)
DEFAULT_ROBOT = "ffr14"


def robot_label(robot: str) -> str:
    """A robot's short name in ids and tables: the name, or a URDF path's file stem."""
    return Path(robot).stem if robot.lower().endswith(".urdf") else robot


@dataclass(frozen=True)
class Payload:
    mass: float = 0.0  # kg
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)  # m, in the flange link frame
    inertia: tuple[float, float, float] = (0.0, 0.0, 0.0)  # kg m^2, principal, about the COM


@dataclass(frozen=True)
class DriveTrain:
    """Per-axis drive data (tuples of length n_joints). See ``robots/ffr14/drives.toml``."""

    gear: tuple[float, ...]
    motor_inertia: tuple[float, ...]  # kg m^2, rotor + brake, motor side
    motor_rated_torque: tuple[float, ...]  # N m, motor side, S1 continuous
    joint_speed: tuple[float, ...]  # rad/s
    coulomb: tuple[float, ...]  # N m
    viscous: tuple[float, ...]  # N m s / rad
    stribeck_ratio: tuple[float, ...]  # static / Coulomb friction
    stribeck_velocity: tuple[float, ...]  # rad/s
    encoder_bits: tuple[int, ...]
    cogging: tuple[float, ...]  # ripple amplitude / rated motor torque
    cogging_periods: tuple[int, ...]  # ripple periods per motor revolution
    coupling: tuple[tuple[float, ...], ...]  # K: motor angle = gear * (K @ q)
    stiffness: tuple[float, ...] = ()  # N m/rad, gearbox torsional stiffness (joint side)
    stiffness_damping: tuple[float, ...] = ()  # N m s/rad
    peak_factor: float = 3.0  # peak / rated motor torque
    # servo tuning per axis: which entry of the controller's per-axis gain tuples this axis
    # uses (0-based; default the axis's own index, the last entry beyond the tuple) and a factor
    # on that entry's velocity bandwidth and position gain (below 1 where the gears' first
    # resonance is low, as on a heavy arm); see :func:`ffgym.plant.servo.derive_gains`
    servo_axis: tuple[int, ...] = ()
    bandwidth_scale: tuple[float, ...] = ()
    # gear hysteresis of this robot relative to the scenario's ``hysteresis`` (which is sized
    # for RV-class gears): per axis, default 1; strain-wave gears have a wider loop
    hysteresis_scale: tuple[float, ...] = ()

    @property
    def n(self) -> int:
        return len(self.gear)

    def motor_matrix(self) -> np.ndarray:
        """G with motor angles theta = G @ q (gear ratios times the coupling matrix)."""
        return np.asarray(self.gear)[:, None] * np.asarray(self.coupling)

    def peak_motor_torque(self) -> np.ndarray:
        return self.peak_factor * np.asarray(self.motor_rated_torque)


@dataclass(frozen=True)
class RobotSpec:
    name: str
    urdf: Path
    tcp_frame: str
    drives: DriveTrain
    payload: Payload
    home: tuple[float, ...]  # rad, a well-conditioned pose: servo tuning and IK seed
    tool_rotation: tuple[tuple[float, ...], ...]  # default constant TCP orientation (world)
    # where the robot base stands in the cell (world) frame, m: the named tasks are written in
    # the cell frame, so a robot of another size is placed where they lie in its workspace
    mount: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # rated path speed (m/s) of the ISO 9283 path test; None: the test's default (1.5 m/s)
    rated_speed: float | None = None

    @property
    def n(self) -> int:
        return self.drives.n


def coupling_matrix(data: dict[str, Any], n: int, source: str = "drives.toml") -> np.ndarray:
    """The coupling matrix K of a drive file (``[coupling] matrix``, n x n; identity if absent).

    Motor angles are ``gear * (K @ q)``: row i says which joints motor i turns (the hand-axis
    gear train of most industrial arms couples the wrist motors to the axes before them).
    """
    c = data.get("coupling", {})
    if "matrix" not in c:
        return np.eye(n)
    try:
        k = np.asarray(c["matrix"], dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(
            f"{source}: [coupling] matrix must be a list of rows of numbers"
        ) from None
    if k.shape != (n, n):
        raise ConfigError(
            f"{source}: [coupling] matrix is {'x'.join(map(str, k.shape))}, "
            f"the robot has {n} axes (need {n}x{n})"
        )
    if not np.all(np.isfinite(k)) or abs(np.linalg.det(k)) < 1e-9:
        raise ConfigError(f"{source}: [coupling] matrix must be finite and invertible")
    return k


def _drives_from_toml(data: dict[str, Any], source: str = "drives.toml") -> DriveTrain:
    axes = data.get("axis")
    if not axes:
        raise ConfigError(f"{source}: no [[axis]] tables")
    n = len(axes)
    k = coupling_matrix(data, n, source)

    def col(key: str, cast: type = float) -> tuple[Any, ...]:
        try:
            return tuple(cast(a[key]) for a in axes)
        except KeyError:
            i = next(i for i, a in enumerate(axes) if key not in a)
            raise ConfigError(f"{source}: [[axis]] {i + 1} lacks {key!r}") from None

    def optional(key: str, cast: type, default: Any) -> tuple[Any, ...]:
        if not any(key in a for a in axes):
            return ()
        return tuple(cast(a.get(key, default(i))) for i, a in enumerate(axes))

    return DriveTrain(
        gear=col("gear"),
        motor_inertia=col("motor_inertia"),
        motor_rated_torque=col("motor_rated_torque"),
        joint_speed=col("joint_speed"),
        coulomb=col("coulomb"),
        viscous=col("viscous"),
        stribeck_ratio=col("stribeck_ratio"),
        stribeck_velocity=col("stribeck_velocity"),
        encoder_bits=col("encoder_bits", int),
        cogging=col("cogging"),
        cogging_periods=col("cogging_periods", int),
        coupling=tuple(tuple(float(x) for x in row) for row in k),
        stiffness=col("stiffness") if all("stiffness" in a for a in axes) else (),
        stiffness_damping=(
            col("stiffness_damping") if all("stiffness_damping" in a for a in axes) else ()
        ),
        peak_factor=float(data.get("peak_factor", 3.0)),
        # 1-based in the file (as the axis numbers of a data sheet), 0-based here
        servo_axis=tuple(i - 1 for i in optional("servo_axis", int, lambda i: i + 1)),
        bandwidth_scale=optional("bandwidth_scale", float, lambda i: 1.0),
        hysteresis_scale=optional("hysteresis_scale", float, lambda i: 1.0),
    )


def generic_drives(effort: np.ndarray, velocity: np.ndarray) -> DriveTrain:
    """Plausible drive data for a URDF that ships none (e.g. UR5 from example-robot-data).

    Gear 100, rated motor torque = effort / (gear * peak factor), rotor inertia scaled with the
    rated torque as in servo-motor catalogues (~1.6e-4 kg m^2 per N m), 4 % Coulomb friction,
    gearbox stiffness 1000 N m/rad per N m of peak torque (lightly damped). An arm of more than
    six axes tunes its extra axes as hand axes (``servo_axis``: the gain tables' last entry).
    """
    n = len(effort)
    gear = np.full(n, 100.0)
    rated = np.asarray(effort, float) / (gear * 3.0)
    coulomb = 0.04 * rated * gear
    return DriveTrain(
        gear=tuple(gear),
        motor_inertia=tuple(1.6e-4 * np.maximum(rated, 0.3)),
        motor_rated_torque=tuple(rated),
        joint_speed=tuple(float(v) for v in velocity),
        coulomb=tuple(coulomb),
        viscous=tuple(coulomb / (0.6 * np.asarray(velocity))),
        stribeck_ratio=(1.4,) * n,
        stribeck_velocity=(0.05,) * n,
        encoder_bits=(20,) * n,
        cogging=(0.01,) * n,
        cogging_periods=(48,) * n,
        coupling=tuple(tuple(float(x) for x in row) for row in np.eye(n)),
        stiffness=tuple(1000.0 * np.asarray(effort, float)),
        stiffness_damping=tuple(1e-3 * 1000.0 * np.asarray(effort, float)),
        servo_axis=tuple(min(i, 5) for i in range(n)) if n > 6 else (),
    )


def tool_rotation(tilt_deg: float, pitch_deg: float = 0.0) -> tuple[tuple[float, ...], ...]:
    """TCP orientation with the tool axis (flange x) pointing down, R_y(+90 deg), then tilted
    by ``pitch_deg`` about the world y axis and by ``tilt_deg`` about the world x axis."""
    c, s = np.cos(np.radians(tilt_deg)), np.sin(np.radians(tilt_deg))
    cp, sp = np.cos(np.radians(pitch_deg)), np.sin(np.radians(pitch_deg))
    down = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    return tuple(tuple(float(x) for x in row) for row in rx @ ry @ down)


def shipped_robots() -> list[str]:
    """Names of the robots that ship with ffgym (``ffgym/robots/NAME/NAME.urdf``)."""
    return sorted(p.name for p in ROBOTS_DIR.iterdir() if (p / f"{p.name}.urdf").exists())


def robot_urdf(name_or_urdf: str) -> Path:
    """The URDF of a shipped robot name or of a URDF path; ConfigError (one line) otherwise."""
    candidate = ROBOTS_DIR / name_or_urdf / f"{name_or_urdf}.urdf"
    if candidate.exists():
        return candidate
    urdf = Path(name_or_urdf)
    if urdf.is_file():
        return urdf
    raise ConfigError(
        f"unknown robot {name_or_urdf!r}: not a shipped robot ({', '.join(shipped_robots())}) "
        "and no such URDF file"
    )


def load_robot(
    name_or_urdf: str = DEFAULT_ROBOT,
    *,
    tcp_frame: str | None = None,
    joints: tuple[str, ...] | list[str] | None = None,
) -> RobotSpec:
    """Load a shipped robot by name (``ffr14``, ``ffc10``, ...), or any URDF file by path.

    A URDF without a ``drives.toml`` next to it gets :func:`generic_drives`, no payload, a home
    away from singularities (:func:`ffgym.config.urdf.home_pose`) and the tool orientation of
    its tool frame (:func:`~ffgym.config.urdf.tool_rotation_of`). ``joints``: the axes (default:
    the drive file's ``joints``, else the joints between base and tool frame that are no gripper
    or finger joints); every other movable joint is locked (:func:`~ffgym.config.urdf.arm_of`).
    ``tcp_frame``: the tool frame (default: the drive file's ``tcp_frame``, else a link named
    like one, ``tool0``, ``*_tcp``, ...).
    """
    urdf = robot_urdf(name_or_urdf)
    return _load_robot(str(urdf.resolve()), tcp_frame, None if joints is None else tuple(joints))


@lru_cache(maxsize=32)
def _load_robot(urdf_path: str, tcp_frame: str | None, joints: tuple[str, ...] | None) -> RobotSpec:
    from ffgym.config.urdf import arm_of, check_mujoco, home_pose, tool_rotation_of

    source = Path(urdf_path)
    drives_file = source.parent / "drives.toml"
    mount: tuple[float, ...] = (0.0, 0.0, 0.0)
    rated_speed: float | None = None
    if drives_file.exists():
        try:
            data = tomllib.loads(drives_file.read_text())
        except tomllib.TOMLDecodeError as e:
            raise ConfigError(f"{drives_file}: {e}") from None
        listed = data.get("joints")
        arm = arm_of(
            source,
            tcp_frame or data.get("tcp_frame"),
            joints or (tuple(map(str, listed)) if listed is not None else None),
        )
        urdf = arm.urdf
        frame = arm.tcp_frame
        drives = _drives_from_toml(data, str(drives_file))
        if drives.n != len(arm.joints):
            raise ConfigError(
                f"{drives_file}: {drives.n} [[axis]] tables, the arm has {len(arm.joints)} axes "
                f"({', '.join(arm.joints)}); name the axes with joints = [...]"
            )
        p = data.get("payload", {})
        payload = Payload(
            float(p.get("mass", 0.0)),
            tuple(p.get("com", (0, 0, 0))),
            tuple(p.get("inertia", (0, 0, 0))),
        )
        pose = data.get("pose", {})
        home = tuple(float(x) for x in pose["home"]) if "home" in pose else home_pose(urdf, frame)
        if len(home) != drives.n:
            raise ConfigError(f"{drives_file}: [pose] home has {len(home)} entries, not {drives.n}")
        # tool_tilt_deg: FFR14's convention (flange x down, tilted); else the URDF's tool frame
        rotation = (
            tool_rotation(float(pose["tool_tilt_deg"]))
            if "tool_tilt_deg" in pose
            else tool_rotation_of(urdf, frame, home)
        )
        mount = tuple(float(x) for x in pose.get("mount", (0.0, 0.0, 0.0)))
        rated_speed = float(pose["rated_speed"]) if "rated_speed" in pose else None
    else:
        import pinocchio as pin

        arm = arm_of(source, tcp_frame, joints)
        urdf, frame = arm.urdf, arm.tcp_frame
        model = pin.buildModelFromUrdf(str(urdf))
        drives = generic_drives(np.asarray(model.effortLimit), np.asarray(model.velocityLimit))
        payload = Payload()
        home = home_pose(urdf, frame)
        rotation = tool_rotation_of(urdf, frame, home)
    check_mujoco(urdf, source)
    return RobotSpec(
        name=source.stem,
        urdf=urdf,
        tcp_frame=frame,
        drives=drives,
        payload=payload,
        home=home,
        tool_rotation=rotation,
        mount=(float(mount[0]), float(mount[1]), float(mount[2])),
        rated_speed=rated_speed,
    )
