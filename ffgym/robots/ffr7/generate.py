"""Generate ``ffr7.urdf``, a 7-axis variant of FFR14 (run: ``python -m ffgym.robots.ffr7.generate``).

FFR7 is FFR14 with a redundant axis: the upper arm is split in the middle by a roll joint
(axis along the upper arm), as on 7-axis industrial arms of the 10 kg class (Yaskawa SIA10-class:
shoulder pitch, upper-arm roll, elbow pitch, then a 3-axis wrist). Everything else (offset
shoulder, elbow offset, spherical wrist, tool, masses) is FFR14's, the upper arm's 38 kg shared
between its two halves, so the two robots reach the same cell and differ only in the extra axis.
It exists so that the code is tested on a robot that is not six-axis: couplings, gains,
observation and parametrisation sizes all come from its own files.
"""

from __future__ import annotations

from pathlib import Path

from ffgym.robots.ffr14.generate import JOINTS, LINKS, TCP_OFFSET  # FFR14 with a 7th axis
from ffgym.robots.urdf import DEG, Joint, Link, urdf_text

HERE = Path(__file__).resolve().parent

_l1, _l2, _l3, _l4, _l5, _l6 = LINKS
# the upper arm (FFR14 link2: 38 kg over 0.60 m) split at half height by the roll joint
LINKS7 = [
    Link("link1", _l1.mass, _l1.com, _l1.box, _l1.box_center),
    Link("link2", 22.0, (0.0, -0.02, 0.15), (0.14, 0.18, 0.36), (0.0, -0.02, 0.15)),
    Link("link3", 16.0, (0.0, 0.0, 0.15), (0.14, 0.14, 0.36), (0.0, 0.0, 0.15)),
    Link("link4", _l3.mass, _l3.com, _l3.box, _l3.box_center),
    Link("link5", _l4.mass, _l4.com, _l4.box, _l4.box_center),
    Link("link6", _l5.mass, _l5.com, _l5.box, _l5.box_center),
    Link("link7", _l6.mass, _l6.com, _l6.box, _l6.box_center),
]
_j1, _j2, _j3, _j4, _j5, _j6 = JOINTS
JOINTS7 = [
    _j1,
    Joint("joint2", "link1", "link2", _j2.xyz, _j2.axis, _j2.lower, _j2.upper, 3.05, 3780.0),
    # upper-arm roll: a 3-axis-class drive (gear 120, 4 N m motor: 1440 N m peak)
    Joint(
        "joint3", "link2", "link3", (0.0, 0.0, 0.30), (0, 0, 1), -170 * DEG, 170 * DEG, 3.05, 1440.0
    ),
    Joint(
        "joint4", "link3", "link4", (0.0, 0.0, 0.30), _j3.axis, _j3.lower, _j3.upper, 3.05, 1800.0
    ),
    Joint(
        "joint5",
        "link4",
        "link5",
        _j4.xyz,
        _j4.axis,
        _j4.lower,
        _j4.upper,
        _j4.velocity,
        _j4.effort,
    ),
    Joint(
        "joint6",
        "link5",
        "link6",
        _j5.xyz,
        _j5.axis,
        _j5.lower,
        _j5.upper,
        _j5.velocity,
        _j5.effort,
    ),
    Joint(
        "joint7",
        "link6",
        "link7",
        _j6.xyz,
        _j6.axis,
        _j6.lower,
        _j6.upper,
        _j6.velocity,
        _j6.effort,
    ),
]


def urdf() -> str:
    return urdf_text("ffr7", LINKS7, JOINTS7, TCP_OFFSET, "ffgym/robots/ffr7/generate.py")


def main() -> None:
    (HERE / "ffr7.urdf").write_text(urdf())
    print(f"wrote {HERE / 'ffr7.urdf'}")


if __name__ == "__main__":
    main()
