"""Generate ``ffh210.urdf``, a heavy-payload 6-axis arm of the 210 kg class
(run: ``python -m ffgym.robots.ffh210.generate``).

FFH210 has KUKA KR 210 R2700-class kinematics (the data sheet's reach of 2696 mm): shoulder
offset a1 = 0.35 m at a shoulder height of 0.675 m, upper arm a2 = 1.15 m, elbow offset
0.041 m, elbow to wrist centre d4 = 1.20 m, wrist centre to flange 0.215 m, a spherical wrist,
the same joint layout as FFR14 (zero pose: upper arm vertical, forearm along +x). Link masses
follow the class's ~1070 kg total (base 250 kg, rotating column 330 kg, link arm 170 kg, arm
with the hand-axis motors 210 kg, wrist 75 + 25 + 8 kg); the hand-axis motors sit at the back
of the arm, so its COM lies behind the elbow axis, as on arms of this class. The mass
counterbalance of axis 2 (a hydro-pneumatic spring on real arms of this class) is not modelled:
axis 2 carries the full gravity load, so its drive is sized for it (drives.toml). Inertias are
those of the solid boxes used as render geometry (the FFR14 generator, with this arm's data).
"""

from __future__ import annotations

from pathlib import Path

from ffgym.robots.urdf import DEG, Joint, Link, urdf_text

HERE = Path(__file__).resolve().parent

LINKS = [
    Link("link1", 330.0, (0.10, 0.0, 0.22), (0.90, 0.80, 0.60), (0.10, 0.0, 0.20)),
    Link("link2", 170.0, (0.0, -0.05, 0.50), (0.30, 0.35, 1.30), (0.0, -0.05, 0.55)),
    Link("link3", 210.0, (-0.10, 0.0, 0.04), (0.80, 0.45, 0.45), (0.0, 0.0, 0.04)),
    Link("link4", 75.0, (0.35, 0.0, 0.0), (0.70, 0.28, 0.28), (0.35, 0.0, 0.0)),
    Link("link5", 25.0, (0.05, 0.0, 0.0), (0.25, 0.25, 0.25), (0.05, 0.0, 0.0)),
    Link("link6", 8.0, (0.02, 0.0, 0.0), (0.05, 0.25, 0.25), (0.02, 0.0, 0.0)),
]
# joint speeds: KR 210 R2700-class data sheet (123, 115, 112, 179, 172, 219 deg/s); peak
# torques: peak motor torque x gear (drives.toml)
JOINTS = [
    Joint(
        "joint1",
        "base_link",
        "link1",
        (0.0, 0.0, 0.30),
        (0, 0, 1),
        -185 * DEG,
        185 * DEG,
        2.147,
        13500.0,
    ),
    Joint(
        "joint2",
        "link1",
        "link2",
        (0.35, 0.0, 0.375),
        (0, 1, 0),
        -45 * DEG,
        140 * DEG,
        2.007,
        17490.0,
    ),
    Joint(
        "joint3",
        "link2",
        "link3",
        (0.0, 0.0, 1.15),
        (0, 1, 0),
        -120 * DEG,
        155 * DEG,
        1.955,
        13500.0,
    ),
    Joint(
        "joint4",
        "link3",
        "link4",
        (0.50, 0.0, 0.041),
        (1, 0, 0),
        -350 * DEG,
        350 * DEG,
        3.124,
        3240.0,
    ),
    Joint(
        "joint5",
        "link4",
        "link5",
        (0.70, 0.0, 0.0),
        (0, 1, 0),
        -122.5 * DEG,
        122.5 * DEG,
        3.002,
        3240.0,
    ),
    Joint(
        "joint6",
        "link5",
        "link6",
        (0.215, 0.0, 0.0),
        (1, 0, 0),
        -350 * DEG,
        350 * DEG,
        3.822,
        1440.0,
    ),
]
# tool centre point 0.25 m beyond the flange (a spot-welding-gun / gripper-like tool)
TCP_OFFSET = (0.25, 0.0, 0.0)


def urdf() -> str:
    return urdf_text(
        "ffh210", LINKS, JOINTS, TCP_OFFSET, "ffgym/robots/ffh210/generate.py", base_mass=250.0
    )


def main() -> None:
    (HERE / "ffh210.urdf").write_text(urdf())
    print(f"wrote {HERE / 'ffh210.urdf'}")


if __name__ == "__main__":
    main()
