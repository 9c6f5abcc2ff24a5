"""Frozen configuration dataclasses: the one source of defaults in ffgym.

Three kinds of configuration, kept apart on purpose, one module each:

* :mod:`ffgym.config.robot`: :class:`RobotSpec`, the robot as its datasheet and CAD say
  (URDF + drive train), and :func:`load_robot` for the shipped robots or any URDF.
* :mod:`ffgym.config.scenario`: :class:`Scenario` names the gap between the true plant and what
  a user identified: which effects the true plant has and how large they are
  (:data:`SCENARIOS`, :data:`EFFECTS`, :func:`get_scenario`).
* :mod:`ffgym.config.params`: :func:`true_params` and :func:`nominal_params` turn robot +
  scenario into two *different types*, :class:`TrueParams` (what MuJoCo simulates) and
  :class:`NominalParams` (what Pinocchio knows), so the gap is always a named config, never an
  accident.
* :mod:`ffgym.config.controller`: :class:`ControllerConfig` is the industrial controller:
  interface, rates, servo tuning (:data:`CONTROLLERS`, :func:`get_controller`).

Every name is re-exported here: ``from ffgym.config import X`` is the import to use.
Units are SI throughout (m, kg, s, rad, N m); joint-side unless a name says ``motor``.
"""

from ffgym.config.controller import (
    CONTROLLERS,
    INTERFACES,
    ControllerConfig,
    Interface,
    exact_seconds,
    get_controller,
)
from ffgym.config.params import (
    GearDatasheet,
    NominalParams,
    TrueParams,
    draw_rng,
    gear_datasheet,
    nominal_params,
    true_params,
)
from ffgym.config.robot import (
    DEFAULT_ROBOT,
    ROBOTS_DIR,
    DriveTrain,
    Payload,
    RobotSpec,
    coupling_matrix,
    generic_drives,
    load_robot,
    robot_label,
    robot_urdf,
    shipped_robots,
    tool_rotation,
)
from ffgym.config.scenario import EFFECTS, SCENARIOS, Scenario, ablate, get_scenario

__all__ = [
    "CONTROLLERS",
    "DEFAULT_ROBOT",
    "EFFECTS",
    "INTERFACES",
    "ROBOTS_DIR",
    "SCENARIOS",
    "ControllerConfig",
    "DriveTrain",
    "GearDatasheet",
    "Interface",
    "NominalParams",
    "Payload",
    "RobotSpec",
    "Scenario",
    "TrueParams",
    "ablate",
    "coupling_matrix",
    "draw_rng",
    "exact_seconds",
    "gear_datasheet",
    "generic_drives",
    "get_controller",
    "get_scenario",
    "load_robot",
    "robot_label",
    "nominal_params",
    "robot_urdf",
    "shipped_robots",
    "tool_rotation",
    "true_params",
]
