"""What a number was made with: the lock, recorded versions, the drift warning (issue 34)."""

from __future__ import annotations

import re
import subprocess
import sys
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest

from ffgym import provenance
from ffgym.envs.common import plant_mismatch, plant_version

ROOT = Path(__file__).resolve().parents[1]


def _lock_pins() -> dict[str, str]:
    pins = {}
    for line in (ROOT / "requirements/lock.txt").read_text().splitlines():
        m = re.match(r"^([A-Za-z0-9_.-]+)==([^\s;]+)", line)
        if m:
            pins[m.group(1).lower()] = m.group(2)
    return pins


def test_locked_stack_is_the_lock_files() -> None:
    pins = _lock_pins()
    for key, dist in provenance.STACK.items():
        assert pins[dist] == provenance.LOCKED[key], (key, pins.get(dist))


def test_the_lock_pins_every_dependency_of_the_project() -> None:
    """Every runtime and test requirement of pyproject.toml is pinned by the lock."""
    import tomllib

    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = meta["dependencies"] + meta["optional-dependencies"]["test"]
    pins = _lock_pins()
    for req in reqs:
        name = re.match(r"^([A-Za-z0-9_.-]+)", req).group(1).lower()  # type: ignore[union-attr]
        assert name == "ffgym" or name in pins, name  # ffgym[extra]: the project's own extras


def test_the_lock_stays_within_the_declared_ranges() -> None:
    import tomllib

    from packaging.requirements import Requirement

    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    pins = _lock_pins()
    for req in map(Requirement, meta["dependencies"]):
        assert req.specifier.contains(pins[req.name.lower()], prereleases=True), req


def test_stack_versions_name_the_engine_and_the_interpreter() -> None:
    v = provenance.stack_versions()
    assert v["mujoco"] == mujoco.__version__
    assert v["numpy"] == np.__version__
    assert {"python", "platform", "scipy", "pin", "numba"} <= set(v)


def test_drift_names_what_moved_in_one_line() -> None:
    now = dict(provenance.LOCKED, mujoco="4.2.0", python="3.11.9")
    moved = provenance.drift(now)
    assert moved == {"mujoco": ("4.2.0", provenance.LOCKED["mujoco"])}
    msg = provenance.drift_message(moved)
    assert "\n" not in msg and "mujoco 4.2.0 (locked " in msg
    assert provenance.drift(dict(provenance.LOCKED)) == {}


def test_check_stack_warns_once(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(provenance, "_checked", False)
    monkeypatch.setattr(provenance, "LOCKED", dict(provenance.LOCKED, numba="0.0.1"))
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        provenance.check_stack()
        provenance.check_stack()
    drifts = [x for x in w if issubclass(x.category, provenance.StackDriftWarning)]
    assert len(drifts) == 1 and "numba" in str(drifts[0].message)


def test_plant_version_names_the_engine_and_a_model_from_another_engine_is_stale() -> None:
    now = plant_version("default", "ffr14")
    assert now["engine"] == mujoco.__version__
    assert plant_mismatch(now, "default", "ffr14", "retrain") is None
    old = {k: v for k, v in now.items() if k != "engine"}  # files from before the engine key
    assert plant_mismatch(old, "default", "ffr14", "retrain") is None
    other = dict(now, engine="0.1.0")
    msg = plant_mismatch(other, "default", "ffr14", "retrain")
    assert msg is not None and "MuJoCo 0.1.0" in msg


def test_ffgym_run_prints_no_engine_warning() -> None:
    """On the locked stack the default plant builds without any warning."""
    p = subprocess.run(
        [str(Path(sys.executable).parent / "ffgym"), "run", "linear"],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    assert "Warning" not in p.stderr, p.stderr


def _motor_block(robot, tp):  # type: ignore[no-untyped-def]
    """The motor-side block of the default plant's mass matrix at the home pose."""
    from ffgym.config import get_controller
    from ffgym.plant import build_mjmodel

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # 4.2's warning about the coupling is an error here
        warnings.simplefilter("ignore", provenance.StackDriftWarning)  # not what is tested
        model, _ = build_mjmodel(robot, tp, get_controller("siasun"))
    data = mujoco.MjData(model)
    data.qpos[: robot.n] = robot.home
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    links = [model.joint(i).name for i in range(robot.n)]
    motor = [model.joint(f"{j}_motor").dofadr[0] for j in links]
    return M[np.ix_(motor, motor)]


def test_the_chained_wrist_model_has_the_hand_computed_reflected_inertia(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """docs/fidelity.md, "MuJoCo releases": the motor-side block of the mass matrix against the
    hand computation sum_i J_i g_i g_i^T + 1e-6 I (g_i: row i of G, J_i: rotor inertia, 1e-6:
    the motor-side joints' regularisation). The candidate (tools/engine_table.py) matches it to
    the rotor bodies' own 1e-9 kg m^2, with the wrist's coupling; today's model lacks the
    coupling entries (what the docs say; when an engine stores them, the docs must change)."""
    import importlib.util

    from ffgym.config import get_scenario, load_robot, true_params
    from ffgym.plant import mjcf

    spec = importlib.util.spec_from_file_location("engine_table", ROOT / "tools/engine_table.py")
    assert spec is not None and spec.loader is not None
    engine_table = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(engine_table)

    robot = load_robot("ffr14")
    tp = true_params(robot, get_scenario("default"))
    G = robot.drives.motor_matrix()
    hand = (G.T * np.asarray(tp.motor_inertia)) @ G + 1e-6 * np.eye(robot.n)
    coupling = hand - np.diag(np.diag(hand))
    assert np.abs(coupling).max() > 1e-2  # the wrist's gear train couples the rotors

    today = _motor_block(robot, tp)
    assert np.abs(np.diag(today) - np.diag(hand)).max() < 1e-8
    assert np.abs(today - np.diag(np.diag(today))).max() == 0.0  # the coupling is missing

    monkeypatch.setattr(engine_table, "_ROBOT", [robot.name])
    monkeypatch.setattr(mjcf, "_elastic_gears", engine_table.chained_elastic_gears)
    chained = _motor_block(robot, tp)
    assert np.abs(chained - hand).max() < 1e-8, chained - hand
