"""The ISO 9283 test geometry: the test cube, its diagonal test plane and the four test paths
in it, as :class:`~ffgym.tasks.Task` objects at a given speed."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ffgym.config import DEFAULT_ROBOT
from ffgym.errors import TaskError
from ffgym.tasks import CartesianPath, Task, circle, custom_task, line, polyline

MM = 1e3
RATED_SPEED = 1.5  # m/s: the first paper's path speed; every test path is within the joint
# speed limits at this speed (worst: joint 2 at 79 % of its limit, large circle and corners)
SPEED_FRACTIONS: tuple[float, ...] = (1.0, 0.5, 0.1)
CORNER_BLEND = 0.005  # m: blend radius of the corner path (blend = 0 would stop at the corners)
PATH_NAMES: tuple[str, ...] = ("line", "circle-large", "circle-small", "corners")


# --------------------------------------------------------------------------- cube and plane


@dataclass(frozen=True)
class IsoPlane:
    """A rectangle in the test plane: ``center`` (m), unit in-plane axes ``u`` (across the two
    cube edges, length ``width_u``) and ``w`` (along the edges, length ``width_w``)."""

    center: tuple[float, float, float]
    u: tuple[float, float, float]
    w: tuple[float, float, float]
    width_u: float  # m
    width_w: float  # m

    @property
    def normal(self) -> np.ndarray:
        return np.cross(self.u, self.w)

    def point(self, a: float, b: float) -> tuple[float, float, float]:
        """The point center + a u + b w (a, b in m)."""
        p = np.asarray(self.center) + a * np.asarray(self.u) + b * np.asarray(self.w)
        return (float(p[0]), float(p[1]), float(p[2]))

    def corners(self) -> dict[str, tuple[float, float, float]]:
        """The plane's four vertices with ISO-style labels: C1, C2 on the near top edge and
        C7, C8 on the far bottom edge (C1-C8 and C2-C7 are the plane's diagonals)."""
        hu, hw = self.width_u / 2, self.width_w / 2
        return {
            "C1": self.point(-hu, -hw),
            "C2": self.point(-hu, hw),
            "C7": self.point(hu, hw),
            "C8": self.point(hu, -hw),
        }

    @property
    def diagonal(self) -> float:
        return math.hypot(self.width_u, self.width_w)


@dataclass(frozen=True)
class IsoCube:
    """The ISO 9283 test cube: axis-aligned, ``center`` (m) and ``edge`` (m).

    The test plane passes through the cube's near top edge (x = x_c - e/2, z = z_c + e/2) and
    its far bottom edge (x = x_c + e/2, z = z_c - e/2), both parallel to y: the plane falls
    away from the robot, with normal (1, 0, 1)/sqrt 2. (The other diagonal plane, rising away
    from the robot, drives joint 3 beyond its speed limit on the corner path at 1.5 m/s.)
    """

    center: tuple[float, float, float] = (1.0, 0.0, 0.7)
    edge: float = 0.4

    def vertices(self) -> np.ndarray:
        """The eight vertices (8, 3), m."""
        c, h = np.asarray(self.center), self.edge / 2
        return np.array(
            [c + h * np.array([sx, sy, sz]) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
        )

    def plane(self) -> IsoPlane:
        s = 1 / math.sqrt(2)
        return IsoPlane(
            center=self.center,
            u=(s, 0.0, -s),
            w=(0.0, 1.0, 0.0),
            width_u=self.edge * math.sqrt(2),
            width_w=self.edge,
        )


DEFAULT_CUBE = IsoCube()


# --------------------------------------------------------------------------- test paths


@dataclass(frozen=True)
class Corner:
    """A programmed (sharp) corner point ``point`` (m) between the unit directions ``incoming``
    and ``outgoing``; ``leg_out`` (m) is the length of the leg after it."""

    point: tuple[float, float, float]
    incoming: tuple[float, float, float]
    outgoing: tuple[float, float, float]
    leg_out: float


@dataclass(frozen=True)
class IsoPath:
    """One ISO test path: ``name``, geometry, the programmed corners it passes (empty for lines
    and circles) and a one-line description."""

    name: str
    path: CartesianPath
    corners: tuple[Corner, ...] = ()
    description: str = ""


def _t(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def iso_paths(cube: IsoCube = DEFAULT_CUBE) -> dict[str, IsoPath]:
    """The four test paths in the cube's test plane, by name (:data:`PATH_NAMES`)."""
    pl = cube.plane()
    c = np.asarray(pl.center)
    corners = pl.corners()
    diag = np.subtract(corners["C7"], corners["C1"])  # C1 -> C7: a diagonal of the plane
    half = 0.4 * diag  # 80 % of the diagonal, centred
    d_large = 0.8 * cube.edge
    d_small = 0.1 * d_large
    n = _t(pl.normal)
    start = pl.u  # circles start on the plane's u axis, at the far-bottom side
    # corner path: rectangle with sides 80 % of the plane's, from the middle of its near side
    a, b = 0.4 * pl.width_u, 0.4 * pl.width_w
    pts = [
        pl.point(-a, 0.0),
        pl.point(-a, b),
        pl.point(a, b),
        pl.point(a, -b),
        pl.point(-a, -b),
        pl.point(-a, 0.0),
    ]
    rect: list[Corner] = []
    for k in range(1, 5):
        p0, p1, p2 = (np.asarray(pts[k + i]) for i in (-1, 0, 1))
        rect.append(
            Corner(
                point=_t(p1),
                incoming=_t((p1 - p0) / np.linalg.norm(p1 - p0)),
                outgoing=_t((p2 - p1) / np.linalg.norm(p2 - p1)),
                leg_out=float(np.linalg.norm(p2 - p1)),
            )
        )
    return {
        "line": IsoPath(
            "line",
            line(_t(c - half), _t(c + half)),
            description=f"straight line along C1-C7, {np.linalg.norm(2 * half) * MM:.0f} mm"
            " (80 % of the plane diagonal)",
        ),
        "circle-large": IsoPath(
            "circle-large",
            circle(_t(c), d_large / 2, n, start),
            description=f"circle, diameter {d_large * MM:.0f} mm (80 % of the edge)",
        ),
        "circle-small": IsoPath(
            "circle-small",
            circle(_t(c), d_small / 2, n, start),
            description=f"circle, diameter {d_small * MM:.0f} mm (10 % of the large)",
        ),
        "corners": IsoPath(
            "corners",
            polyline(pts, blend=CORNER_BLEND),
            tuple(rect),
            description=f"rectangle {2 * a * MM:.0f} x {2 * b * MM:.0f} mm, 4 right-angle "
            f"corners, blend {CORNER_BLEND * MM:.0f} mm",
        ),
    }


def iso_task(p: IsoPath, speed: float) -> Task:
    """The :class:`~ffgym.tasks.Task` of test path ``p`` at programmed path speed ``speed``
    (m/s), on the default (``siasun``) controller and the default tool orientation. Curves are
    slowed to the default lateral acceleration (25 m/s^2): the small circle (r = 16 mm) runs at
    most at 0.63 m/s."""
    return custom_task(
        p.path,
        speed=speed,
        name=f"iso9283-{p.name}-{speed:.3g}",
        kind="circle"
        if p.name.startswith("circle")
        else ("line" if p.name == "line" else "polyline"),
        size=p.path.length,
        description=p.description,
        source="ISO 9283",
    )


def check_reachable(
    cube: IsoCube = DEFAULT_CUBE,
    scenario: str = "default",
    speeds: Sequence[float] | None = None,
    robot: str = DEFAULT_ROBOT,
) -> None:
    """Build the reference of every test path at every speed (m/s); raises a
    :class:`~ffgym.errors.TaskError` naming the cube, the path and the point otherwise."""
    from ffgym.cell import RobotCell

    for p in iso_paths(cube).values():
        for v in speeds or [f * RATED_SPEED for f in SPEED_FRACTIONS]:
            try:
                _ = RobotCell.make(iso_task(p, v), scenario, robot=robot).reference
            except TaskError as e:
                raise TaskError(
                    f"ISO 9283 cube centre {cube.center} m, edge {cube.edge} m, robot {robot}: path "
                    f"{p.name!r} at {v:g} m/s: {e}"
                ) from None
