"""The plant on two MuJoCo releases, with today's model and the candidate wrist model.

    python -m tools.engine_table [--json] [--engine 4.2.0] [--quiet]

Four fingerprints (:mod:`tools.fingerprint`: the standard run of every paper task on its robot
and of ``circle-h40-0.6`` on every other shipped robot), each in a fresh interpreter:

* ``current`` model on the locked engine and on ``--engine`` (installed with
  ``pip install --no-deps --target`` into a temporary folder that shadows the locked one);
* ``chained`` model (:func:`chained_elastic_gears`, the candidate for the next plant version) on
  both engines.

Why a candidate: the plant's motor tendons carry the rotor inertia as armature, and on the
coupled wrist (rows of G with several entries) a tendon spans several rotor bodies that hang
from the world on their own. MuJoCo keeps the inertia matrix in the sparsity of the kinematic
tree, so the coupling entries G^T J G between those rotors have no place in it: MuJoCo 4.2
says so in a warning, 4.1 drops them silently (its mass matrix lacks them too; the test of the
candidate shows it). Chaining the coupled rotors puts them on one branch, where the coupling
is exact on both releases. It moves every coupled robot's numbers, so it lands with the next
plant version (docs/fidelity.md, "MuJoCo releases").

Output: per number, the four values and the relative moves engine-to-engine and
model-to-model; with ``--json`` the same as a JSON object (``docs/results/engine-table.json``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MODELS = ("current", "chained")


def chained_elastic_gears(spec, tp, names):  # type: ignore[no-untyped-def]
    """The candidate of ``ffgym.plant.mjcf._elastic_gears``: the rotors of coupled axes in one
    chain (each the child of the previous one, all on the world's origin and axis), so that a
    motor tendon spans one kinematic branch. The rotor bodies' own inertia stays the 1e-9 kg m^2
    regularisation; everything else is today's model."""
    import mujoco

    from ffgym.config import load_robot

    G = load_robot(_ROBOT[0]).drives.motor_matrix()
    off = (G != 0.0) & ~np.eye(len(names), dtype=bool)
    coupled = off.any(axis=0) | off.any(axis=1)
    motor_side = []
    parent = None
    for i, jn in enumerate(names):
        holder = parent if (coupled[i] and parent is not None) else spec.worldbody
        rotor = holder.add_body(name=f"rotor{i + 1}")
        if coupled[i]:
            parent = rotor
        rotor.mass, rotor.inertia, rotor.explicitinertial = 1e-6, [1e-9] * 3, True
        jr = rotor.add_joint(name=f"{jn}_motor", type=mujoco.mjtJoint.mjJNT_HINGE)
        jr.armature = 1e-6
        motor_side.append(jr.name)
        gear = spec.add_tendon(name=f"gear{i + 1}")
        gear.wrap_joint(jr.name, 1.0)
        gear.wrap_joint(jn, -1.0)
        gear.stiffness = np.array([tp.stiffness[i], 0.0, 0.0])
        gear.damping = np.array([tp.stiffness_damping[i], 0.0, 0.0])
        if tp.hysteresis is not None:
            gear.frictionloss = tp.hysteresis[i]
        gear.springlength = np.array([0.0, 0.0])
    return motor_side


_ROBOT = ["ffr14"]  # the robot being built (the candidate needs its G)


def _install_candidate() -> None:
    """Swap the candidate into the plant builder of this process."""
    from ffgym.plant import mjcf

    build = mjcf.build_mjmodel

    def build_with_robot(robot, tp, cfg):  # type: ignore[no-untyped-def]
        _ROBOT[0] = robot.name
        return build(robot, tp, cfg)

    mjcf._elastic_gears = chained_elastic_gears  # type: ignore[assignment]
    mjcf.build_mjmodel = build_with_robot  # type: ignore[assignment]
    import ffgym.plant.plant as plant_mod

    if hasattr(plant_mod, "build_mjmodel"):
        plant_mod.build_mjmodel = build_with_robot  # type: ignore[attr-defined]


def _fingerprint(model: str, extra_path: str | None, quiet: bool) -> dict[str, object]:
    code = (
        "import json, sys, warnings\n"
        "sys.path.insert(0, sys.argv[1])\n"
        "from tools import engine_table, fingerprint\n"
        "if sys.argv[2] == 'chained': engine_table._install_candidate()\n"
        "with warnings.catch_warnings():\n"
        "    warnings.simplefilter('ignore')\n"
        "    fp = fingerprint.fingerprint(quiet=sys.argv[3] == '1')\n"
        "print(json.dumps(fp))\n"
    )
    env = dict(os.environ)
    paths = [p for p in (extra_path, str(ROOT), env.get("PYTHONPATH")) if p]
    env["PYTHONPATH"] = os.pathsep.join(paths)
    p = subprocess.run(
        [sys.executable, "-c", code, str(ROOT), model, "1" if quiet else "0"],
        env=env,
        stdout=subprocess.PIPE,
        text=True,
        check=True,
    )
    out: dict[str, object] = json.loads(p.stdout.splitlines()[-1])
    return out


def table(engine: str, quiet: bool = False) -> dict[str, object]:
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(
            [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", tmp,
             f"mujoco-core=={engine}"],
            check=True,
        )  # fmt: skip
        fps = {
            (m, e): _fingerprint(m, path, quiet)
            for m in MODELS
            for e, path in (("locked", None), ("other", tmp))
        }
    engines = {e: fp["stack"]["mujoco"] for (m, e), fp in fps.items() if m == "current"}  # type: ignore[index]
    rows = []
    ref = fps[("current", "locked")]["numbers"]
    for key in ref:  # type: ignore[attr-defined]
        v = {f"{m}@{engines[e]}": fps[(m, e)]["numbers"][key] for (m, e) in fps}  # type: ignore[index]
        rows.append({"number": key, **v})
    return {"engines": engines, "models": list(MODELS), "rows": rows}


def rel(a: float, b: float) -> float:
    return (b - a) / a if a else float("nan")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--engine", default="4.2.0", help="the other MuJoCo release (default 4.2.0)")
    ap.add_argument("--json", action="store_true", help="print JSON")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    args = ap.parse_args(argv)
    t = table(args.engine, args.quiet)
    if args.json:
        print(json.dumps(t, indent=1))
        return 0
    lo, hi = t["engines"]["locked"], t["engines"]["other"]  # type: ignore[index]
    for r in t["rows"]:  # type: ignore[attr-defined]
        c0, c1 = r[f"current@{lo}"], r[f"current@{hi}"]
        n0, n1 = r[f"chained@{lo}"], r[f"chained@{hi}"]
        print(
            f"{r['number']:48s} {c0:10.5f}  engine {rel(c0, c1):+.2e} (chained {rel(n0, n1):+.2e})"
            f"  model {rel(c0, n0):+.2e}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
