"""The named tasks of the three papers (:data:`TASKS`, :func:`get_task`).

Each paper's tasks are written for its paper's robot (``Task.robot``): the first paper's
``linear`` and ``circle`` for ``ffr14`` (its 14 kg class), the second paper's ``lange-path*``
for ``kr6`` (its KUKA KR 6/1), the third paper's ``circle-*`` for ``ir361`` (its KUKA IR 361).
The FFR14 versions of the second and third papers' tasks (the only robot they ran on before
the robot became part of a task) stay available as ``NAME-ffr14``; the second paper's paths
in their earlier definition (CHANGELOG.md) (full speed, ``krc1-vff``) as ``lange-path*-vff``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ffgym.config import DEFAULT_ROBOT, tool_rotation
from ffgym.errors import TaskError
from ffgym.tasks.geometry import CartesianPath, chain, circle, line, polyline
from ffgym.tasks.task import Task


def _lange_path1() -> CartesianPath:
    edges = polyline([(0.85, -0.35, 0.5), (0.85, 0.0, 0.5), (1.05, 0.0, 0.5)], blend=0.01)
    loop = circle((1.05, 0.12, 0.5), 0.12, (0, 0, 1), start=(0, -1, 0))
    return chain(edges, loop, line((1.05, 0.0, 0.5), (1.25, 0.0, 0.5)))


def _lange_path2() -> CartesianPath:
    p = (1.0, 0.0, 0.6)
    horizontal = circle((0.85, 0.0, 0.6), 0.15, (0, 0, 1), start=(1, 0, 0))
    vertical = circle((1.0, 0.0, 0.75), 0.15, (1, 0, 0), start=(0, 0, -1))
    assert np.allclose(horizontal.sample(np.array([0.0]))[0][0], p)
    return chain(horizontal, vertical)


#: the third paper's circles run periodically ("periodic and continuous joint trajectories",
#: measurements "averaged over all the measured periods"): the circle is driven this many times
#: and the paper metrics cover the middle revolution, away from the start and the stop
PERIODS = 3
PERIODIC_MEASURE = (1.0 / PERIODS, 1.0 - 1.0 / PERIODS)


#: the first paper's paths in their earlier definition (CHANGELOG.md) (the ``-v2`` envs; the tasks
#: ``linear-v2`` and ``circle-v2``): the path profile set from its Table 4 at the robot's tool
#: orientation, the circle at (0.9, 0, 0.7) at the programmed 1.5 m/s (lateral acceleration 25
#: m/s^2)
EARLIER_FIRST_ACCEL, EARLIER_FIRST_JERK = 12.5, 125.0

#: the first paper's unknowns, calibrated to its numbers (docs/xgboost_ilc.md, "Calibrated in
#: ffgym 0.5"); the paper gives the line's length, the circle's radius and the 1.5 m/s speed:
#: - the line's tool orientation (tilt about world x, pitch about world y, deg,
#:   :func:`~ffgym.config.tool_rotation`): the orientation of the grid that brings the most of the
#:   line's six starting points (nominal-feedforward joint RMSE / Table 3's) into the window
#:   (``python -m ffgym.benchmarks.experiments.orientation``);
#: - the path acceleration (m/s^2) and jerk (m/s^3), one pair for both paths (one robot, one
#:   controller): the line's Cartesian maximum before optimisation (nominal feedforward, encoder
#:   view, reference draw) is its Table 4's 2.36 mm, an error the paper says "mainly originates
#:   from the tracking deviation in the start and end segments";
#: - the circle's lateral acceleration (m/s^2, its speed) and centre (m): the fastest circle of
#:   the grid at which all six of its starting points can be in the window (the paper's circle
#:   "has fewer high-speed segments on the joint side" than its line), placed where the most
#:   are (``python -m ffgym.benchmarks.experiments.placement``)
FIRST_LINE_TOOL = (-20.0, -25.0)
FIRST_ACCEL, FIRST_JERK = 16.0, 160.0
FIRST_CIRCLE_LATERAL = 15.0
FIRST_CIRCLE_CENTER = (0.8, 0.0, 0.7)
#: the circle's radius, m (the paper's 100 mm)
FIRST_CIRCLE_RADIUS = 0.1


#: the second paper's paths run at this fraction of the profile we first gave them (1.2 and
#: 1.0 m/s, 8 m/s^2, 80 m/s^3, 12 m/s^2 lateral), in time (:meth:`Task.time_scaled`): the paper
#: gives no speed ("full speed according to the path planning algorithm of the KRC1"), and at
#: this one the KRC1's standard controller on path 1 has the paper's maximal error (Table 1,
#: 5.369 mm), the rule the first paper's profile follows (docs/lange.md, "The paths' speed")
LANGE_TIME_SCALE = 0.37


def _periodic(one: CartesianPath) -> CartesianPath:
    return chain(*([one] * PERIODS))


#: the second paper's paths in their earlier definition (CHANGELOG.md) (the ``-vff`` tasks below)
_LANGE_EARLIER = (
    Task(
        "lange-path1",
        _lange_path1(),
        speed=1.2,
        accel=8.0,
        jerk=80.0,
        lateral_accel=12.0,
        controller="krc1-vff",
        kind="composite",
        size=0.6,
        plane="horizontal",
        description="straight segments, an edge and a circle",
        source="paper 2, Fig. 8 (test path)",
        robot="kr6",
    ),
    Task(
        "lange-path2",
        _lange_path2(),
        speed=1.0,
        accel=8.0,
        jerk=80.0,
        lateral_accel=12.0,
        controller="krc1-vff",
        kind="composite",
        size=0.3,
        plane="other",
        description="a horizontal and a vertical circle, r = 150 mm (training path)",
        source="paper 2, Sec. 4 (training path)",
        robot="kr6",
    ),
)

#: the first paper's paths in their earlier definition (CHANGELOG.md) (what the ``-v2`` envs keep)
_FIRST_EARLIER = (
    Task(
        "linear-v2",
        line((1.0, -0.7, 0.6), (1.0, 0.7, 0.6)),
        speed=1.5,
        accel=EARLIER_FIRST_ACCEL,
        jerk=EARLIER_FIRST_JERK,
        kind="line",
        size=1.4,
        plane="horizontal",
        description="line 1400 mm at 1.5 m/s (ffgym 0.4)",
        source="paper 1, Sec. 5",
        robot=DEFAULT_ROBOT,
    ),
    Task(
        "circle-v2",
        circle((0.9, 0.0, 0.7), FIRST_CIRCLE_RADIUS),
        speed=1.5,
        accel=EARLIER_FIRST_ACCEL,
        jerk=EARLIER_FIRST_JERK,
        kind="circle",
        size=0.2,
        plane="horizontal",
        description="circle r = 100 mm at 1.5 m/s (ffgym 0.4)",
        source="paper 1, Sec. 5",
        robot=DEFAULT_ROBOT,
    ),
)

TASKS: dict[str, Task] = {
    t.name: t
    for t in [
        dataclasses.replace(
            _FIRST_EARLIER[0],
            name="linear",
            accel=FIRST_ACCEL,
            jerk=FIRST_JERK,
            rotation=tool_rotation(*FIRST_LINE_TOOL),
            description="line 1400 mm at 1.5 m/s",
        ),
        dataclasses.replace(
            _FIRST_EARLIER[1],
            name="circle",
            path=circle(FIRST_CIRCLE_CENTER, FIRST_CIRCLE_RADIUS),
            accel=FIRST_ACCEL,
            jerk=FIRST_JERK,
            lateral_accel=FIRST_CIRCLE_LATERAL,
            description="circle r = 100 mm, 1.5 m/s programmed (the curve at "
            f"{FIRST_CIRCLE_LATERAL:g} m/s^2 lateral: {math.sqrt(FIRST_CIRCLE_LATERAL * FIRST_CIRCLE_RADIUS):.2f} m/s)",
        ),
        *_FIRST_EARLIER,
        Task(
            "circle-h40-0.6",
            _periodic(circle((1.0, 0.0, 0.55), 0.2)),
            speed=0.6,
            accel=3.0,
            jerk=30.0,
            controller="comrade",
            kind="circle",
            size=0.4,
            plane="horizontal",
            description="horizontal circle, diameter 40 cm at 0.6 m/s, driven 3 times; metrics over the middle revolution",
            source="paper 3, Table 2",
            measure=PERIODIC_MEASURE,
            robot="ir361",
        ),
        Task(
            "circle-v30-0.6",
            _periodic(circle((1.05, 0.0, 0.8), 0.15, (1, 0, 0))),
            speed=0.6,
            accel=3.0,
            jerk=30.0,
            controller="comrade",
            kind="circle",
            size=0.3,
            plane="vertical",
            description="vertical circle, diameter 30 cm at 0.6 m/s, driven 3 times; metrics over the middle revolution",
            source="paper 3, Table 3",
            measure=PERIODIC_MEASURE,
            robot="ir361",
        ),
        Task(
            "circle-v40-0.3",
            _periodic(circle((1.05, 0.0, 0.8), 0.2, (1, 0, 0))),
            speed=0.3,
            accel=3.0,
            jerk=30.0,
            controller="comrade",
            kind="circle",
            size=0.4,
            plane="vertical",
            description="vertical circle, diameter 40 cm at 0.3 m/s, driven 3 times; metrics over the middle revolution",
            source="paper 3, Table 3",
            measure=PERIODIC_MEASURE,
            robot="ir361",
        ),
        *(t.time_scaled(LANGE_TIME_SCALE, controller="krc1") for t in _LANGE_EARLIER),
    ]
}


#: the second and third papers' tasks on FFR14, the robot they ran on before each paper had its own
#: (today's definitions; the second paper's earlier ones are the ``-vff`` tasks below)
FFR14_VERSIONS: tuple[str, ...] = tuple(n for n, t in TASKS.items() if t.robot != DEFAULT_ROBOT)
TASKS.update(
    {
        f"{n}-ffr14": dataclasses.replace(
            TASKS[n],
            name=f"{n}-ffr14",
            robot=DEFAULT_ROBOT,
            description=f"{TASKS[n].description} (on FFR14)",
        )
        for n in FFR14_VERSIONS
    }
)

#: the first paper's paths on the profile they had before it was set from the paper's Table 4 (the
#: task defaults), otherwise in their earlier definition (CHANGELOG.md): what results written before
#: ran, and what the -v0/-v1 env ids keep
EARLIER_PROFILE: tuple[str, ...] = ("linear", "circle")
TASKS.update(
    {
        f"{n}-a10": dataclasses.replace(
            TASKS[f"{n}-v2"],
            name=f"{n}-a10",
            accel=10.0,
            jerk=100.0,
            description=(
                f"{TASKS[n + '-v2'].description.removesuffix(' (ffgym 0.4)')}"
                " (earlier profile: 10 m/s^2, 100 m/s^3)"
            ),
        )
        for n in EARLIER_PROFILE
    }
)
#: the first paper's paths in their earlier definition (CHANGELOG.md) (the ``-v2`` envs)
EARLIER_FIRST: tuple[str, ...] = tuple(t.name for t in _FIRST_EARLIER)


#: the second paper's paths in their earlier definition (CHANGELOG.md): the profile above at full
#: scale on the KRC1 with full velocity feedforward (``krc1-vff``); what results written before ran
EARLIER_LANGE: tuple[str, ...] = tuple(t.name for t in _LANGE_EARLIER)
TASKS.update(
    {
        f"{t.name}-vff": dataclasses.replace(
            t,
            name=f"{t.name}-vff",
            description=f"{t.description} (earlier: full speed, the KRC1 with velocity feedforward)",
        )
        for t in _LANGE_EARLIER
    }
)


def get_task(name: str) -> Task:
    try:
        return TASKS[name]
    except KeyError:
        raise TaskError(f"unknown task {name!r}; known: {', '.join(TASKS)}") from None
