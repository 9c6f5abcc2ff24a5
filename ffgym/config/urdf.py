"""The arm of a URDF from a robot-description package: its axes, tool frame, home and tool axis.

A description package's URDF is more than the arm: a gripper's finger joints (often one a
``<mimic>`` of the other), a tool changer, continuous joints. :func:`arm_of` finds

* the **tool frame**: the one given, else the first link named like a tool frame (``tool0``,
  ``tcp``, ``flange``, ``ee_link``, ``*_tcp``, ``*_eef``, ...), else the URDF's last link;
* the **axes**: the joints named (``joints=``), else the movable joints between the base and the
  tool frame that are not gripper or finger joints; every other movable joint is **locked** (at
  0, or the limit nearest to it) by turning it into a fixed joint;

and writes the arm's URDF (the same file with those joints fixed and continuous axes bounded to
+-2 pi) to a cache folder when anything changed, so MuJoCo and Pinocchio read the same arm.
:func:`home_pose` picks a home away from singularities and joint limits (the best of a fixed set
of poses by the smallest singular value of the tool Jacobian), :func:`tool_rotation_of` the
tool orientation of the tasks from the tool frame itself (the axis of the last joint, pointing
down), not FFR14's convention.
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ffgym.errors import ConfigError

MOVABLE = ("revolute", "continuous", "prismatic")
# tool frame names, most specific first (ROS-Industrial's tool0 before its ee_link)
TOOL_FRAMES = tuple(
    re.compile(p)
    for p in (
        r"^tool0$",
        r"_tool0$",
        r"^tcp$|_tcp$",
        r"^flange$|_flange$",
        r"^eef$|_eef$",
        r"^ee_link$|_ee_link$",
        r"^(ee|end_effector)$",
    )
)
GRIPPER = re.compile(r"finger|gripper|knuckle|jaw|claw", re.I)


@dataclass(frozen=True)
class Arm:
    urdf: Path  # the arm's URDF (the original file when nothing was locked)
    tcp_frame: str
    joints: tuple[str, ...]  # the axes, base to tool
    locked: tuple[str, ...]  # movable joints turned fixed


def _rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _matrix_rpy(m: np.ndarray) -> np.ndarray:
    p = np.arcsin(-np.clip(m[2, 0], -1.0, 1.0))
    if abs(np.cos(p)) < 1e-9:  # gimbal lock: put it all in yaw
        return np.array([0.0, p, np.arctan2(-m[0, 1], m[1, 1])])
    return np.array([np.arctan2(m[2, 1], m[2, 2]), p, np.arctan2(m[1, 0], m[0, 0])])


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def _vec(el: ET.Element | None, key: str, default: str) -> np.ndarray:
    return np.array(
        [float(x) for x in (el.get(key, default) if el is not None else default).split()]
    )


def _lock(joint: ET.Element) -> None:
    """Turn a movable joint into a fixed one at 0 (or its limit nearest to 0)."""
    lim = joint.find("limit")
    lo = float(lim.get("lower", "0")) if lim is not None else 0.0
    hi = float(lim.get("upper", "0")) if lim is not None else 0.0
    q = 0.0 if joint.get("type") == "continuous" or lo <= 0.0 <= hi else min((lo, hi), key=abs)
    if q != 0.0:  # fold the locked position into the joint's origin
        origin = joint.find("origin")
        if origin is None:
            origin = ET.SubElement(joint, "origin")
        xyz, rot = _vec(origin, "xyz", "0 0 0"), _rpy_matrix(_vec(origin, "rpy", "0 0 0"))
        axis = _vec(joint.find("axis"), "xyz", "1 0 0")
        if joint.get("type") == "prismatic":
            xyz = xyz + rot @ (axis * q)
        else:
            rot = rot @ _axis_rotation(axis, q)
        origin.set("xyz", " ".join(f"{v:.12g}" for v in xyz))
        origin.set("rpy", " ".join(f"{v:.12g}" for v in _matrix_rpy(rot)))
    joint.set("type", "fixed")
    for tag in ("axis", "limit", "mimic", "dynamics", "safety_controller", "calibration"):
        for el in joint.findall(tag):
            joint.remove(el)


def _link(joint: ET.Element, tag: str) -> str:
    el = joint.find(tag)
    return "" if el is None else el.get("link", "")


def read_urdf(urdf: str | os.PathLike[str]) -> ET.Element:
    """The root element of ``urdf``; a ConfigError (one line) if it is not readable XML."""
    try:
        return ET.parse(urdf).getroot()
    except (ET.ParseError, OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"{urdf}: not a readable URDF ({e})") from None


def without_geometry(urdf: str | os.PathLike[str]) -> str:
    """URDF text without visual/collision elements: the plant has no contacts and is not
    rendered by MuJoCo, and mesh files (package:// URIs of other robots) need not resolve."""
    root = read_urdf(urdf)
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    return ET.tostring(root, encoding="unicode")


def check_mujoco(urdf: str | os.PathLike[str], source: str | os.PathLike[str]) -> None:
    """ConfigError (one line, naming ``source``) if MuJoCo cannot compile the arm's URDF, e.g.
    an inertia that is not positive definite: found when the robot is loaded, not in a run."""
    import mujoco

    try:
        mujoco.MjSpec.from_string(without_geometry(urdf)).compile()
    except ValueError as e:
        why = " ".join(str(e).split()).removeprefix("Error: ")
        raise ConfigError(f"{source}: MuJoCo cannot compile this URDF: {why}") from None


def arm_of(
    urdf: str | Path, tcp_frame: str | None = None, joints: tuple[str, ...] | None = None
) -> Arm:
    """The arm of ``urdf`` (see the module docstring); ConfigError naming what is wrong."""
    urdf = Path(urdf)
    root = read_urdf(urdf)
    links = [lk.get("name", "") for lk in root.findall("link")]
    all_joints = root.findall("joint")
    movable = {j.get("name", ""): j for j in all_joints if j.get("type") in MOVABLE}
    parent_joint = {_link(j, "child"): j for j in all_joints}
    names = set(movable) | {j.get("name", "") for j in all_joints}
    usable = [n for n in links if n not in names]  # a link named like a joint is ambiguous
    if tcp_frame is None:
        tcp_frame = next((n for p in TOOL_FRAMES for n in usable if p.search(n)), None)
    if tcp_frame is None:  # the last link that no gripper joint moves

        def moved_by_gripper(link: str) -> bool:
            while link in parent_joint:
                j = parent_joint[link]
                if j.get("name", "") in movable and GRIPPER.search(j.get("name", "")):
                    return True
                link = _link(j, "parent")
            return False

        tcp_frame = next((n for n in reversed(usable) if not moved_by_gripper(n)), links[-1])
    if tcp_frame not in links:
        raise ConfigError(
            f"{urdf}: no link {tcp_frame!r} for the tool frame; links: {', '.join(links)}"
        )
    chain: list[str] = []
    link = tcp_frame
    while link in parent_joint:
        j = parent_joint[link]
        if j.get("name", "") in movable:
            chain.append(j.get("name", ""))
        link = _link(j, "parent")
    chain.reverse()
    if joints is None:
        axes = tuple(n for n in chain if not GRIPPER.search(n) and movable[n].find("mimic") is None)
    else:
        unknown = [n for n in joints if n not in movable]
        if unknown:
            raise ConfigError(
                f"{urdf}: no movable joint {', '.join(map(repr, unknown))}; movable: {', '.join(movable)}"
            )
        off = [n for n in joints if n not in chain]
        if off:
            raise ConfigError(
                f"{urdf}: joint(s) {', '.join(off)} do not move the tool frame {tcp_frame!r}"
            )
        axes = tuple(n for n in chain if n in joints)
    if not axes:
        raise ConfigError(f"{urdf}: no arm joint moves the tool frame {tcp_frame!r}")
    locked = tuple(n for n in movable if n not in axes)
    unbounded = [n for n in axes if movable[n].get("type") == "continuous"]
    if not locked and not unbounded:
        return Arm(urdf, tcp_frame, axes, ())
    for n in locked:
        _lock(movable[n])
    for n in unbounded:  # Pinocchio gives a continuous joint two coordinates: bound it instead
        j = movable[n]
        j.set("type", "revolute")
        lim = j.find("limit")
        if lim is None:
            lim = ET.SubElement(j, "limit", effort="0", velocity="0")
        lim.set("lower", f"{-2 * np.pi:.12g}")
        lim.set("upper", f"{2 * np.pi:.12g}")
    text = ET.tostring(root, encoding="unicode")
    return Arm(_cached(urdf, text), tcp_frame, axes, locked)


def _cached(urdf: Path, text: str) -> Path:
    """The arm's URDF in a per-user cache folder, named after its source and content (every
    process that loads the same robot finds the same file)."""
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    folder = Path(os.environ.get("XDG_CACHE_HOME") or tempfile.gettempdir()) / "ffgym-arms"
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / f"{urdf.stem}-{digest}.urdf"
    if not out.exists():
        tmp = folder / f".{out.name}.{os.getpid()}.tmp"
        tmp.write_text(text)
        os.replace(tmp, out)
    return out


def _model(urdf: Path, tcp_frame: str):
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    return pin, model, model.createData(), model.getFrameId(tcp_frame, pin.FrameType.BODY)


def home_pose(urdf: Path, tcp_frame: str, samples: int = 256) -> tuple[float, ...]:
    """A home away from singularities and joint limits: of the range midpoints and ``samples``
    fixed draws in the middle 70 % of every joint's range, the pose with the largest smallest
    singular value of the tool Jacobian, discounted near a limit and below the base."""
    pin, model, data, fid = _model(urdf, tcp_frame)
    lo = np.maximum(np.asarray(model.lowerPositionLimit), -np.pi)
    hi = np.minimum(np.asarray(model.upperPositionLimit), np.pi)
    mid = 0.5 * (lo + hi)
    rng = np.random.default_rng(0)  # fixed: the same home on every machine
    cands = np.vstack([mid, mid + 0.35 * (hi - lo) * rng.uniform(-1, 1, (samples, model.nq))])
    base = np.asarray(model.jointPlacements[1].translation)
    best, best_score = mid, -np.inf
    for q in cands:
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        sv = np.linalg.svd(J, compute_uv=False)[min(J.shape) - 1]
        margin = np.min(np.minimum(q - lo, hi - q) / np.maximum(hi - lo, 1e-9))
        above = data.oMf[fid].translation[2] > base[2]
        score = sv * min(1.0, margin / 0.15) * (1.0 if above else 0.5)
        if score > best_score:
            best, best_score = q, score
    return tuple(float(x) for x in best)


def tool_rotation_of(
    urdf: Path, tcp_frame: str, home: tuple[float, ...]
) -> tuple[tuple[float, ...], ...]:
    """The tasks' default tool orientation from the tool frame: its axis along the last joint's
    (the approach direction, pointing away from the wrist) turned to point down, by the smallest
    rotation from the tool frame's orientation at ``home``."""
    pin, model, data, fid = _model(urdf, tcp_frame)
    pin.forwardKinematics(model, data, np.asarray(home, float))
    pin.updateFramePlacements(model, data)
    tool = data.oMf[fid]
    last = data.oMi[model.njoints - 1]
    axis = last.rotation @ _joint_axis(model)  # the last joint's axis in the world
    cols = tool.rotation.T @ axis  # the tool frame's axes against it
    k = int(np.argmax(np.abs(cols)))
    a = tool.rotation[:, k] * np.sign(cols[k])
    if a @ (tool.translation - last.translation) < -1e-6:
        a = -a  # the approach points away from the wrist
    down = np.array([0.0, 0.0, -1.0])
    c = float(np.clip(a @ down, -1.0, 1.0))
    w = np.cross(a, down)
    if np.linalg.norm(w) < 1e-9:
        turn = np.eye(3) if c > 0 else _axis_rotation(np.array([1.0, 0.0, 0.0]), np.pi)
    else:
        turn = _axis_rotation(w, float(np.arccos(c)))
    return tuple(tuple(float(x) for x in row) for row in turn @ tool.rotation)


def _joint_axis(model) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The rotation axis of the model's last joint in its own frame."""
    import pinocchio as pin

    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    J = pin.getJointJacobian(model, data, model.njoints - 1, pin.LOCAL)
    w = np.asarray(J[3:, -1])
    return w / max(np.linalg.norm(w), 1e-12)
