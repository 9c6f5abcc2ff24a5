"""Generate ``kr6.urdf``, a KR 6-class arm, the second paper's robot
(run: ``python -m ffgym.robots.kr6.generate``).

The second paper (Lange and Hirzinger, ECC 1999) ran on a KUKA KR 6/1 with the KRC1
controller: a 6-axis arm of the 6 kg payload class with an offset shoulder, a small elbow
offset and a spherical wrist whose hand axes are driven from motors at the back of the arm.
Its own data sheet was not at hand; the kinematics are those of the data sheets of KUKA's
6-16 kg arm family of the KRC1/KRC2 era (KR 6/2, KR 16/2: reach 1611 mm to the wrist centre,
shoulder offset a1 = 260 mm at a shoulder height of 675 mm, upper arm a2 = 680 mm, elbow offset
35 mm, elbow to wrist centre d4 = 670 mm, wrist centre to flange 158 mm; estimated to be the
KR 6/1's). Zero pose and joint conventions as FFR14 (upper arm vertical, forearm along +x;
positive rotations of joints 2, 3, 5 tilt the arm down).

Link masses (estimated, every value a judgement on the class, not a weighed part): the
family's ~235 kg total (data sheet) with the carousel and the link arm as on FFR14's class and
a light forearm: the 6 kg wrist and its small hand-axis motors make the arm + wrist 27 kg
(FFR14: 41 kg with its 14 kg-class wrist), its COM close to the elbow axis (the hand-axis motors
at the back of the arm balance the forearm tube). Inertias are those of the solid boxes used as
render geometry (the FFR14 generator with this arm's data).
"""

from __future__ import annotations

from pathlib import Path

from ffgym.robots.urdf import DEG, Joint, Link, urdf_text

HERE = Path(__file__).resolve().parent

LINKS = [
    Link("link1", 65.0, (0.08, 0.0, 0.25), (0.45, 0.36, 0.42), (0.10, 0.0, 0.21)),
    Link("link2", 40.0, (0.0, -0.02, 0.32), (0.14, 0.18, 0.80), (0.0, -0.02, 0.34)),
    Link("link3", 20.0, (-0.02, 0.0, 0.035), (0.40, 0.18, 0.18), (0.02, 0.0, 0.035)),
    Link("link4", 4.5, (0.22, 0.0, 0.0), (0.38, 0.10, 0.10), (0.21, 0.0, 0.0)),
    Link("link5", 2.0, (0.04, 0.0, 0.0), (0.09, 0.09, 0.09), (0.04, 0.0, 0.0)),
    Link("link6", 0.4, (0.01, 0.0, 0.0), (0.02, 0.10, 0.10), (0.01, 0.0, 0.0)),
]
# joint speeds: the KR 6/2-class data sheet's 156, 156, 156, 335, 355, 647 deg/s (estimated for
# the KR 6/1); ranges: the data sheet's A1 +-185, A2 190 deg, A3 284 deg, A4 +-350, A5 +-130,
# A6 +-350 deg, in this zero-pose convention; peak torques: peak motor torque x gear
# (drives.toml)
JOINTS = [
    Joint(
        "joint1",
        "base_link",
        "link1",
        (0.0, 0.0, 0.20),
        (0, 0, 1),
        -185 * DEG,
        185 * DEG,
        2.723,
        2700.0,
    ),
    Joint(
        "joint2",
        "link1",
        "link2",
        (0.26, 0.0, 0.475),
        (0, 1, 0),
        -65 * DEG,
        125 * DEG,
        2.723,
        2700.0,
    ),
    Joint(
        "joint3",
        "link2",
        "link3",
        (0.0, 0.0, 0.68),
        (0, 1, 0),
        -150 * DEG,
        134 * DEG,
        2.723,
        1440.0,
    ),
    Joint(
        "joint4",
        "link3",
        "link4",
        (0.25, 0.0, 0.035),
        (1, 0, 0),
        -350 * DEG,
        350 * DEG,
        5.847,
        240.0,
    ),
    Joint(
        "joint5", "link4", "link5", (0.42, 0.0, 0.0), (0, 1, 0), -130 * DEG, 130 * DEG, 6.196, 228.0
    ),
    Joint(
        "joint6", "link5", "link6", (0.158, 0.0, 0.0), (1, 0, 0), -350 * DEG, 350 * DEG, 11.29, 82.5
    ),
]
# tool centre point 0.10 m beyond the flange (a light gripper / measuring tool)
TCP_OFFSET = (0.10, 0.0, 0.0)


def urdf() -> str:
    return urdf_text("kr6", LINKS, JOINTS, TCP_OFFSET, "ffgym/robots/kr6/generate.py")


def main() -> None:
    (HERE / "kr6.urdf").write_text(urdf())
    print(f"wrote {HERE / 'kr6.urdf'}")


if __name__ == "__main__":
    main()
