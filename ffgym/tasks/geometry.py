"""Cartesian path geometry: line, arc and spline segments, their chains, the TCP orientation
along a path and sampled TCP paths read from CSV files.

A :class:`CartesianPath` is a chain of line, arc and spline segments. A spline passes through waypoints
(a C2 cubic, as robot languages' spline motions) or through the samples of a TCP path read
from a CSV file (:func:`read_path_csv`); it is parametrised by arc length, so the speed profile
(:mod:`ffgym.tasks.profile`) applies to it as to a line. The TCP orientation is constant (the
robot's tool orientation or ``Task.rotation``) unless the task has an :class:`Orientation`:
keyframes along the path, interpolated by a rotation spline (slerp between two keyframes).

Blends are circular arcs (tangent-continuous, G1): where a line meets an arc the lateral
acceleration steps, which shows as a one-sample jerk spike in the joint reference, as on a real
controller without spline blending.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation, RotationSpline

from ffgym.errors import TaskError

Vec = tuple[float, float, float]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _vec3(x: Sequence[float] | np.ndarray) -> Vec:
    """A 3-vector as a tuple of three floats."""
    a = np.asarray(x, float).reshape(3)
    return (float(a[0]), float(a[1]), float(a[2]))


# --------------------------------------------------------------------------- geometry


@dataclass(frozen=True)
class Line:
    p0: Vec
    p1: Vec

    @property
    def length(self) -> float:
        return float(np.linalg.norm(np.subtract(self.p1, self.p0)))

    def sample(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        d = _unit(np.subtract(self.p1, self.p0))
        pts = np.asarray(self.p0) + u[:, None] * d
        return pts, np.tile(d, (len(u), 1)), np.zeros(len(u))


@dataclass(frozen=True)
class Arc:
    """Arc of ``radius`` around ``center``; starts at center + r*u heading along v (u ⊥ v)."""

    center: Vec
    radius: float
    u: Vec
    v: Vec
    angle: float  # rad swept

    @property
    def length(self) -> float:
        return self.radius * self.angle

    def sample(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        phi = s / self.radius
        u, v = np.asarray(self.u), np.asarray(self.v)
        c, sn = np.cos(phi)[:, None], np.sin(phi)[:, None]
        pts = np.asarray(self.center) + self.radius * (c * u + sn * v)
        tan = -sn * u + c * v
        return pts, tan, np.full(len(s), 1.0 / self.radius)


@dataclass(frozen=True)
class Spline:
    """C2 cubic spline through ``points`` (chord-length knots, not-a-knot ends), sampled by arc
    length: position, tangent and curvature are continuous, so are the joint reference's
    derivatives up to the acceleration (the jerk stays bounded)."""

    points: tuple[Vec, ...]

    def __post_init__(self) -> None:
        p = np.asarray(self.points, float)
        if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2:
            raise TaskError("a spline needs at least two waypoints of three coordinates")
        if not np.all(np.isfinite(p)):
            raise TaskError("spline waypoints must be finite numbers")
        gaps = np.linalg.norm(np.diff(p, axis=0), axis=1)
        if gaps.min() < 1e-9:
            i = int(np.argmin(gaps))
            raise TaskError(f"waypoints {i} and {i + 1} coincide at {tuple(p[i])}")

    @cached_property
    def _curve(self) -> tuple[CubicSpline, CubicSpline, float]:
        p = np.asarray(self.points, float)
        knots = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
        curve = CubicSpline(knots, p, axis=0)
        # arc length as a function of the knot parameter, inverted by a smooth interpolant
        u = np.concatenate(
            [np.linspace(a, b, 64, endpoint=False) for a, b in zip(knots[:-1], knots[1:])]
            + [knots[-1:]]
        )
        speed = np.linalg.norm(curve(u, 1), axis=1)
        if speed.min() < 1e-6 * speed.max():
            raise TaskError("the spline through these waypoints has a cusp; spread them out")
        s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(u))])
        return curve, CubicSpline(s, u), float(s[-1])

    @property
    def length(self) -> float:
        return self._curve[2]

    def sample(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        curve, u_of_s, _ = self._curve
        u = u_of_s(np.asarray(s, float))
        d1, d2 = curve(u, 1), curve(u, 2)
        n1 = np.linalg.norm(d1, axis=1)
        kap = np.linalg.norm(np.cross(d1, d2), axis=1) / n1**3
        return curve(u), d1 / n1[:, None], kap


Segment = Line | Arc | Spline


@dataclass(frozen=True)
class CartesianPath:
    segments: tuple[Segment, ...]

    @property
    def length(self) -> float:
        return float(sum(s.length for s in self.segments))

    def sample(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points, unit tangents and curvature at arc lengths ``s`` (m)."""
        s = np.clip(np.asarray(s, float), 0.0, self.length)
        pts, tan, kap = np.empty((len(s), 3)), np.empty((len(s), 3)), np.empty(len(s))
        start = 0.0
        for i, seg in enumerate(self.segments):
            end = start + seg.length
            last = i == len(self.segments) - 1
            mask = (s >= start) & ((s < end) | last)
            if mask.any():
                pts[mask], tan[mask], kap[mask] = seg.sample(s[mask] - start)
            start = end
        return pts, tan, kap

    def corners(self) -> list[float]:
        """Arc lengths of tangent discontinuities (the robot must stop there)."""
        out, start = [], 0.0
        for a, b in zip(self.segments[:-1], self.segments[1:]):
            start += a.length
            _, ta, _ = a.sample(np.array([a.length]))
            _, tb, _ = b.sample(np.array([0.0]))
            if float(ta[0] @ tb[0]) < 1.0 - 1e-6:
                out.append(start)
        return out


def line(p0: Vec, p1: Vec) -> CartesianPath:
    return CartesianPath((Line(_vec3(p0), _vec3(p1)),))


def circle(
    center: Vec, radius: float, normal: Vec = (0, 0, 1), start: Vec | None = None
) -> CartesianPath:
    """Full circle around ``normal``; starts at center + r*start (default: +x, or -z if vertical)."""
    n = _unit(np.asarray(normal, float))
    if start is None:
        start = (1.0, 0.0, 0.0) if abs(n[0]) < 0.9 else (0.0, 0.0, -1.0)
    u = np.asarray(start, float)
    u = _unit(u - (u @ n) * n)
    v = np.cross(n, u)
    return CartesianPath((Arc(_vec3(center), float(radius), tuple(u), tuple(v), 2 * math.pi),))


def polyline(points: list[Vec], blend: float = 0.0) -> CartesianPath:
    """Straight segments through waypoints with circular blends of radius ``blend`` (m) at the
    corners; ``blend=0`` gives sharp edges where the robot stops."""
    p = [np.asarray(x, float) for x in points]
    if len(p) < 2:
        raise TaskError("a polyline needs at least two waypoints")
    for i in range(len(p) - 1):
        if np.linalg.norm(p[i + 1] - p[i]) < 1e-9:
            raise TaskError(f"waypoints {i} and {i + 1} coincide at {tuple(p[i])}")
    segs: list[Segment] = []
    cur = p[0]
    for i in range(1, len(p) - 1):
        a, b = _unit(p[i] - p[i - 1]), _unit(p[i + 1] - p[i])
        theta = math.acos(float(np.clip(a @ b, -1.0, 1.0)))
        if blend <= 0 or theta < 1e-6 or theta > math.pi - 1e-3:
            segs.append(Line(tuple(cur), tuple(p[i])))
            cur = p[i]
            continue
        d = blend * math.tan(theta / 2)
        room = 0.5 * float(min(np.linalg.norm(p[i] - p[i - 1]), np.linalg.norm(p[i + 1] - p[i])))
        r = blend if d <= room else room / math.tan(theta / 2)
        d = r * math.tan(theta / 2)
        t1, t2 = p[i] - a * d, p[i] + b * d
        nrm = _unit(b - (a @ b) * a)
        center = t1 + r * nrm
        segs.append(Line(tuple(cur), tuple(t1)))
        segs.append(Arc(tuple(center), r, tuple(-nrm), tuple(a), theta))
        cur = t2
    segs.append(Line(tuple(cur), tuple(p[-1])))
    return CartesianPath(tuple(s for s in segs if s.length > 1e-12))


def spline(points: list[Vec]) -> CartesianPath:
    """A C2 cubic spline through ``points`` (m), as robot languages' spline motions."""
    if any(len(p) != 3 for p in points):
        raise TaskError("spline waypoints need three coordinates (x, y, z in m)")
    return CartesianPath((Spline(tuple((float(p[0]), float(p[1]), float(p[2])) for p in points)),))


def chain(*paths: CartesianPath) -> CartesianPath:
    return CartesianPath(tuple(s for p in paths for s in p.segments))


# --------------------------------------------------------------------------- orientation


@dataclass(frozen=True)
class Orientation:
    """TCP orientation that changes along the path (welding, gluing).

    Keyframes at fractions ``at`` of the path length (first 0, last 1), each a rotation
    ``rpy_deg`` (extrinsic rotations about the world x, y, z axes, degrees) applied to the
    task's base orientation (``Task.rotation``, else the robot's tool orientation). Between
    keyframes a rotation spline (scipy ``RotationSpline``: continuous angular rate and
    acceleration) interpolates; between two keyframes it is slerp at a constant rate.
    """

    at: tuple[float, ...]
    rpy_deg: tuple[Vec, ...]

    def __post_init__(self) -> None:
        a = np.asarray(self.at, float)
        if len(a) == 0 or len(a) != len(self.rpy_deg):
            raise TaskError("orientation keyframes need one 'at' per rotation, at least one")
        if np.asarray(self.rpy_deg, float).shape != (len(a), 3):
            raise TaskError("each orientation keyframe needs rpy_deg = [roll, pitch, yaw]")
        if len(a) > 1 and (a[0] != 0.0 or a[-1] != 1.0 or np.any(np.diff(a) <= 0)):
            raise TaskError(
                f"orientation keyframes 'at' must rise from 0 to 1 (fractions of the path "
                f"length), got {list(self.at)}"
            )

    @cached_property
    def _spline(self) -> RotationSpline | None:
        if len(self.at) == 1:
            return None
        return RotationSpline(
            np.asarray(self.at), Rotation.from_euler("xyz", self.rpy_deg, degrees=True)
        )

    def evaluate(self, frac: np.ndarray, base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World rotation matrices (N, 3, 3) at path fractions ``frac`` and the world angular
        rate per unit fraction (N, 3), rad."""
        frac = np.clip(np.asarray(frac, float), 0.0, 1.0)
        sp = self._spline
        if sp is None:
            rel = Rotation.from_euler("xyz", [self.rpy_deg[0]] * len(frac), degrees=True)
            rate = np.zeros((len(frac), 3))
        else:
            rel = sp(frac)
            rate = rel.apply(sp(frac, 1))  # body rate -> world rate (right factor is constant)
        return rel.as_matrix() @ np.asarray(base, float), rate


def read_path_csv(file: str | Path) -> tuple[list[Vec], Orientation | None]:
    """Sampled TCP path from a CSV file: a header naming the columns ``x,y,z`` (m) and
    optionally ``roll,pitch,yaw`` (deg, as :class:`Orientation` keyframes), then one sample
    per row; lines starting with ``#`` are comments. Repeated samples (the robot at rest) are
    dropped. Errors name the file, line and column."""
    f = Path(file)
    try:
        text = f.read_text(encoding="utf-8-sig")
    except OSError as e:
        raise TaskError(f"cannot read path file {f}: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise TaskError(f"{f}: not a UTF-8 text file") from None
    reader = csv.reader(text.splitlines())
    header: list[str] | None = None
    rows: list[tuple[int, list[float]]] = []
    for row in reader:
        line = reader.line_num
        if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
            continue
        if header is None:
            header = [h.strip().lower() for h in row]
            if header not in (["x", "y", "z"], ["x", "y", "z", "roll", "pitch", "yaw"]):
                raise TaskError(
                    f"{f}:{line}:1: the header must be x,y,z or x,y,z,roll,pitch,yaw "
                    f"(m, deg), got {','.join(header)}"
                )
            continue
        if len(row) != len(header):
            col = min(len(row), len(header)) + 1
            raise TaskError(
                f"{f}:{line}:{col}: expected {len(header)} values ({','.join(header)}), "
                f"got {len(row)}"
            )
        vals = []
        for c, (name, cell) in enumerate(zip(header, row), start=1):
            try:
                v = float(cell)
            except ValueError:
                v = math.nan
            if not math.isfinite(v):
                raise TaskError(f"{f}:{line}:{c}: {name} = {cell.strip()!r} is not a finite number")
            vals.append(v)
        if rows and np.allclose(vals, rows[-1][1], rtol=0, atol=1e-9):
            continue
        if rows and np.linalg.norm(np.subtract(vals[:3], rows[-1][1][:3])) < 1e-9:
            raise TaskError(
                f"{f}:{line}:1: the orientation changes while the position stays at "
                f"line {rows[-1][0]}; a path must move"
            )
        rows.append((line, vals))
    if header is None or len(rows) < 2:
        raise TaskError(f"{f}: needs a header and at least two distinct samples")
    points = [(v[0], v[1], v[2]) for _, v in rows]
    if len(header) == 3:
        return points, None
    p = np.asarray(points)
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    at = tuple(float(x) for x in cum / cum[-1])
    at = (*at[:-1], 1.0)
    return points, Orientation(at, tuple((v[3], v[4], v[5]) for _, v in rows))
