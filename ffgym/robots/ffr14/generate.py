"""Generate ``ffr14.urdf``, the ffgym reference robot (run: ``python -m ffgym.robots.ffr14.generate``).

FFR14 is a 6-axis industrial arm of the 14 kg payload class (the first paper's SIASUN T12B:
14 kg rated load, 1465 mm reach), with KUKA KR16-class kinematics: an offset shoulder (a1), an
elbow offset (a3) and a spherical wrist. Zero pose: upper arm vertical, forearm horizontal along
+x, tool pointing +x (ABB convention). Positive rotations of joints 2, 3, 5 tilt the arm down.

Every number below is the *nominal* (identified / CAD) value; the true plant's deviations are a
named scenario in ``ffgym.config``. Link masses follow the KR16's 235 kg total: carousel and
base motors are the heaviest, the arm gets lighter towards the wrist. Inertias are those of the
solid boxes/cylinders used as collision-free render geometry, so render and dynamics agree.
The URDF is committed; a test checks that it matches this script's output.
"""

from __future__ import annotations

from pathlib import Path

from ffgym.robots.urdf import DEG, Joint, Link
from ffgym.robots.urdf import urdf_text as shared_urdf_text

HERE = Path(__file__).resolve().parent


# Geometry (m): a1 = 0.25 shoulder offset, d1 = 0.65 shoulder height, a2 = 0.60 upper arm,
# a3 = 0.12 elbow offset, d4 = 0.62 elbow to wrist centre, d6 = 0.10 wrist centre to flange.
# Wrist-centre reach from axis 1 = 0.25 + 0.60 + hypot(0.62, 0.12) = 1.48 m (T12B: 1.465 m).
LINKS = [
    Link("link1", 62.0, (0.08, 0.0, 0.28), (0.45, 0.36, 0.45), (0.10, 0.0, 0.225)),
    Link("link2", 38.0, (0.0, -0.02, 0.30), (0.14, 0.18, 0.72), (0.0, -0.02, 0.30)),
    Link("link3", 30.0, (0.02, 0.0, 0.10), (0.42, 0.20, 0.20), (0.04, 0.0, 0.11)),
    Link("link4", 7.0, (0.20, 0.0, 0.0), (0.34, 0.13, 0.13), (0.19, 0.0, 0.0)),
    Link("link5", 3.0, (0.03, 0.0, 0.0), (0.10, 0.10, 0.10), (0.03, 0.0, 0.0)),
    Link("link6", 0.6, (0.01, 0.0, 0.0), (0.02, 0.12, 0.12), (0.01, 0.0, 0.0)),
]
JOINTS = [
    Joint(
        "joint1",
        "base_link",
        "link1",
        (0.0, 0.0, 0.20),
        (0, 0, 1),
        -185 * DEG,
        185 * DEG,
        3.05,
        3360.0,
    ),
    Joint(
        "joint2", "link1", "link2", (0.25, 0.0, 0.45), (0, 1, 0), -65 * DEG, 145 * DEG, 3.05, 3780.0
    ),
    Joint(
        "joint3", "link2", "link3", (0.0, 0.0, 0.60), (0, 1, 0), -150 * DEG, 120 * DEG, 3.05, 1800.0
    ),
    Joint(
        "joint4", "link3", "link4", (0.25, 0.0, 0.12), (1, 0, 0), -350 * DEG, 350 * DEG, 6.28, 390.0
    ),
    Joint(
        "joint5", "link4", "link5", (0.37, 0.0, 0.0), (0, 1, 0), -125 * DEG, 125 * DEG, 6.28, 390.0
    ),
    Joint(
        "joint6", "link5", "link6", (0.10, 0.0, 0.0), (1, 0, 0), -350 * DEG, 350 * DEG, 7.50, 144.0
    ),
]
# Tool centre point: 0.15 m beyond the flange along the flange x axis (a welding-torch-like tool).
TCP_OFFSET = (0.15, 0.0, 0.0)


def urdf_text() -> str:
    """FFR14's URDF."""
    return shared_urdf_text("ffr14", LINKS, JOINTS, TCP_OFFSET, "ffgym/robots/ffr14/generate.py")


def main() -> None:
    (HERE / "ffr14.urdf").write_text(urdf_text())
    print(f"wrote {HERE / 'ffr14.urdf'}")


if __name__ == "__main__":
    main()
