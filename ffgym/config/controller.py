"""The industrial controller: interface, rates, servo tuning, and the named controllers of the
papers (:data:`CONTROLLERS`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Literal

import numpy as np

from ffgym.errors import ConfigError

Interface = Literal["position", "velocity", "torque+velocity"]
INTERFACES: tuple[Interface, ...] = ("position", "velocity", "torque+velocity")


@dataclass(frozen=True)
class ControllerConfig:
    """The industrial controller: interface, rates and servo tuning.

    Rates: ``physics_dt`` divides ``servo_dt`` divides ``ipo_dt``. The servo (position P,
    velocity PI) runs every ``servo_dt``; commands arrive every ``ipo_dt`` and are linearly
    interpolated; the current loop is a first-order lag simulated at ``physics_dt``.
    Gains are derived by :mod:`ffgym.plant.servo` the way a servo engineer tunes an LTI loop:
    for the nominal inertia at the robot's home pose.
    """

    name: str = "siasun"
    interface: Interface = "torque+velocity"
    ipo_dt: float = 0.004  # s, interpolation cycle
    servo_dt: float = 0.001  # s, position + velocity loop
    physics_dt: float = 0.00025  # s, MuJoCo step (current loop simulated exactly at this rate)
    # Tuning: velocity-loop bandwidth at the low end of the typical 10-40 Hz (heavy arm, first
    # resonance ~15-25 Hz), position gain ~ bandwidth / 4. Calibrated so that the standard
    # controller's errors sit where the papers measured them (README, "Calibration").
    velocity_bandwidth_hz: tuple[float, ...] = (10.0, 10.0, 10.0, 12.0, 12.0, 12.0)
    integral_corner_ratio: float = 0.25  # PI zero at this fraction of the velocity bandwidth
    kp: tuple[float, ...] = (15.0, 15.0, 15.0, 18.0, 18.0, 18.0)  # 1/s, position loop
    # Setpoint alignment (drive "symmetrisation"): the speed measurement (backward difference +
    # low-pass) lags ~1 cycle, so the velocity feedforward is delayed to match; the torque
    # command acts one cycle after it is computed, so the torque feedforward is taken ahead.
    vff_delay_cycles: int = 1
    # Position interface only: the fraction of the command's speed the drive feeds forward to
    # its velocity loop (1: full velocity feedforward; 0: the position loop alone acts on the
    # command, which then lags it by about 1 / kp).
    position_vff_gain: float = 1.0
    tff_lead_cycles: int = 1
    current_bandwidth_hz: float = 1000.0
    velocity_filter_hz: float = 400.0  # low-pass on the differentiated encoder
    following_error_limit: float = 0.15  # rad (joint), the drive's following-error window
    overspeed_factor: float = 1.3  # fault when |qd| exceeds this times the joint speed limit

    def __post_init__(self) -> None:
        if self.interface not in INTERFACES:
            raise ConfigError(
                f"unknown interface {self.interface!r}; known: {', '.join(INTERFACES)}"
            )
        for name, v in (
            ("physics_dt", self.physics_dt),
            ("servo_dt", self.servo_dt),
            ("ipo_dt", self.ipo_dt),
        ):
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(f"{name} must be a positive number of seconds, got {v!r}")
        if not (np.isfinite(self.position_vff_gain) and 0.0 <= self.position_vff_gain <= 1.0):
            raise ConfigError(
                f"position_vff_gain must be within [0, 1], got {self.position_vff_gain!r}"
            )
        self.ratio("servo_dt", "physics_dt")
        self.ratio("ipo_dt", "servo_dt")

    def ratio(self, coarse: str, fine: str) -> int:
        a, b = getattr(self, coarse), getattr(self, fine)
        r = a / b
        if abs(r - round(r)) > 1e-6 * r or round(r) < 1:
            raise ConfigError(
                f"rates do not divide: {coarse}={a:g} s is not an integer multiple "
                f"of {fine}={b:g} s (ratio {r:.6g})"
            )
        return int(round(r))

    @property
    def substeps(self) -> int:
        return self.ratio("servo_dt", "physics_dt")

    @property
    def ipo_every(self) -> int:
        return self.ratio("ipo_dt", "servo_dt")

    def digest(self) -> str:
        """SHA-256 of every field: a job file records it beside its tasks' digests, so a
        result stays tied to the servo it ran on when a named controller changes."""
        import hashlib
        import json

        text = json.dumps(dataclasses.asdict(self), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()

    def replace(self, **changes: Any) -> ControllerConfig:
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise ConfigError(f"unknown controller field(s): {', '.join(sorted(unknown))}")
        return dataclasses.replace(self, **changes)


def exact_seconds(x: float) -> float:
    """``x`` rounded to the nearest simple fraction (1/150 s stays 1/150 s exactly)."""
    return float(Fraction(x).limit_denominator(100000))


_exact = exact_seconds


_KRC1 = ControllerConfig(
    name="krc1",
    interface="position",
    ipo_dt=0.012,
    velocity_bandwidth_hz=(12.0, 12.0, 12.0, 15.0, 15.0, 15.0),
    kp=(18.0, 18.0, 18.0, 21.0, 21.0, 21.0),
    position_vff_gain=0.0,
)

CONTROLLERS: dict[str, ControllerConfig] = {
    # first paper: SIASUN controller, torque and velocity feedforward, 4 ms interpolation
    "siasun": ControllerConfig(),
    # second paper: KUKA KRC1, only a (fictive) joint path can be commanded, every 12 ms; a
    # position loop around the velocity loop with no velocity feedforward, as the paper
    # describes its servo (docs/lange.md, "The servo the paper describes")
    "krc1": _KRC1,
    # the KRC1 as shipped before (CHANGELOG.md): the command's full speed fed forward to the
    # velocity loop; the earlier second-paper tasks (``lange-path*-vff``) run on it
    "krc1-vff": dataclasses.replace(_KRC1, name="krc1-vff", position_vff_gain=1.0),
    # third paper: KUKA IR 361 + COMRADE, velocity feedforward, 150 Hz position loop
    # (an older analog velocity loop: lower position gain)
    "comrade": ControllerConfig(
        name="comrade",
        interface="velocity",
        ipo_dt=_exact(1 / 150),
        servo_dt=_exact(1 / 900),
        physics_dt=_exact(1 / 3600),
        velocity_bandwidth_hz=(10.0, 10.0, 10.0, 12.0, 12.0, 12.0),
        kp=(10.0, 10.0, 10.0, 12.0, 12.0, 12.0),
    ),
}


def get_controller(name: str) -> ControllerConfig:
    try:
        return CONTROLLERS[name]
    except KeyError:
        raise ConfigError(f"unknown controller {name!r}; known: {', '.join(CONTROLLERS)}") from None
