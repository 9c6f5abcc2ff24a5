"""Generate ``ir361.urdf``, an IR 361-class arm, the third paper's robot
(run: ``python -m ffgym.robots.ir361.generate``).

The third paper ("Improving the Dynamic Accuracy of Industrial Robots by Trajectory
Pre-Compensation") ran on a KUKA IR 361 with its RC 22/42 controller's analogue velocity
loops (tachometer feedback) under a 150 Hz digital position loop; its dynamic model was
identified in earlier work it cites (Swevers et al.; as we recall it, Swevers, Ganseman, Tukel,
De Schutter and Van Brussel, "Optimal robot excitation and identification", IEEE Transactions
on Robotics and Automation, 1997, on the same robot; not re-checked). The paper states that "commercial robots have high transmission
stiffness", which is what this arm's drive file has (drives.toml). The IR 361's data sheet
was not at hand: its dimensions and masses here are estimated for a 6-axis arm of KUKA's
IR 36x generation of the 1980s (an arc-welding and handling arm of the 6-10 kg class with an
offset shoulder, an elbow offset and a wrist driven from motors at the back of the arm):
shoulder offset a1 = 0.20 m at a shoulder height of 0.70 m, upper arm a2 = 0.70 m, elbow
offset 0.10 m, elbow to wrist centre d4 = 0.70 m (reach 1.61 m to the wrist centre), wrist
centre to flange 0.12 m. The paper's circles (40 cm at 1.0 m from the base) lie in the middle
of that workspace. Zero pose and joint conventions as FFR14.

Link masses (estimated): the cast structure and the DC servo motors of that generation make
the arm heavier than a modern one of the same payload: rotating column 100 kg, link arm
50 kg, arm with the three hand-axis motors at its back 40 kg (COM close to the elbow axis),
wrist 8 + 3 + 0.8 kg. Inertias are those of the solid boxes used as render geometry (the FFR14
generator with this arm's data).
"""

from __future__ import annotations

from pathlib import Path

from ffgym.robots.urdf import DEG, Joint, Link, urdf_text

HERE = Path(__file__).resolve().parent

LINKS = [
    Link("link1", 100.0, (0.07, 0.0, 0.22), (0.50, 0.42, 0.45), (0.08, 0.0, 0.22)),
    Link("link2", 50.0, (0.0, -0.03, 0.33), (0.16, 0.20, 0.82), (0.0, -0.03, 0.35)),
    Link("link3", 40.0, (-0.02, 0.0, 0.10), (0.46, 0.22, 0.22), (0.03, 0.0, 0.10)),
    Link("link4", 8.0, (0.22, 0.0, 0.0), (0.40, 0.14, 0.14), (0.21, 0.0, 0.0)),
    Link("link5", 3.0, (0.04, 0.0, 0.0), (0.11, 0.11, 0.11), (0.04, 0.0, 0.0)),
    Link("link6", 0.8, (0.01, 0.0, 0.0), (0.02, 0.12, 0.12), (0.01, 0.0, 0.0)),
]
# joint speeds (estimated for an arm of that generation): 120, 120, 120, 240, 240, 300 deg/s;
# ranges: the usual ones of 6-axis arms of the class; peak torques: peak motor torque x gear
# (drives.toml)
JOINTS = [
    Joint(
        "joint1",
        "base_link",
        "link1",
        (0.0, 0.0, 0.25),
        (0, 0, 1),
        -160 * DEG,
        160 * DEG,
        2.094,
        3240.0,
    ),
    Joint(
        "joint2",
        "link1",
        "link2",
        (0.20, 0.0, 0.45),
        (0, 1, 0),
        -60 * DEG,
        120 * DEG,
        2.094,
        3240.0,
    ),
    Joint(
        "joint3",
        "link2",
        "link3",
        (0.0, 0.0, 0.70),
        (0, 1, 0),
        -140 * DEG,
        120 * DEG,
        2.094,
        1920.0,
    ),
    Joint(
        "joint4", "link3", "link4", (0.25, 0.0, 0.10), (1, 0, 0), -300 * DEG, 300 * DEG, 4.19, 360.0
    ),
    Joint(
        "joint5", "link4", "link5", (0.45, 0.0, 0.0), (0, 1, 0), -120 * DEG, 120 * DEG, 4.19, 360.0
    ),
    Joint(
        "joint6", "link5", "link6", (0.12, 0.0, 0.0), (1, 0, 0), -300 * DEG, 300 * DEG, 5.24, 168.0
    ),
]
# tool centre point 0.15 m beyond the flange (the paper gives no tool; a welding-torch-like one)
TCP_OFFSET = (0.15, 0.0, 0.0)


def urdf() -> str:
    return urdf_text(
        "ir361", LINKS, JOINTS, TCP_OFFSET, "ffgym/robots/ir361/generate.py", base_mass=120.0
    )


def main() -> None:
    (HERE / "ir361.urdf").write_text(urdf())
    print(f"wrote {HERE / 'ir361.urdf'}")


if __name__ == "__main__":
    main()
