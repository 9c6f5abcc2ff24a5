"""Tuners as plugins with settings, and sweeps that fail early and recover: `ffgym tuners`,
entry points, file.py:Class, suite-file and command-line settings (job ids hashed over them,
unchanged without), declared needs checked before any job, n/a held-out conditions, tracebacks
of failed jobs, --resume --retry-failed, and a different sweep into a results folder."""

from __future__ import annotations

import json
import os
from importlib.metadata import EntryPoint
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ffgym.baselines import registry
from ffgym.baselines.blackbox.search import CMAES
from ffgym.baselines.ilc.zero_shot import ZeroShot
from ffgym.baselines.lange.tuner import LangeAdapted, LangeCommands
from ffgym.benchmarks import harness
from ffgym.benchmarks.analysis import results as res
from ffgym.benchmarks.harness.suitefile import get_suite, load_suite_file
from ffgym.benchmarks.harness.suites import JobSpec, expand
from ffgym.cli import main
from ffgym.errors import ConfigError, TaskError
from ffgym.record import MeasuredRun
from ffgym.tuning import Trial, Tuner

ROOT = Path(__file__).resolve().parents[1]
MY_TUNER = ROOT / "examples" / "my_tuner.py"


def _main(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def _suite(tmp: Path, tuners: str, extra: str = "", budget: int = 2) -> Path:
    f = tmp / "s.toml"
    f.write_text(
        f'[suite]\nname = "s"\ntuners = {tuners}\nseeds = 1\nbudget = {budget}\n\n'
        f'[[entries]]\ntask = "linear"\nobjective = "rmse"\n{extra}'
    )
    return f


# --------------------------------------------------------------------------- listing


def test_ffgym_tuners_lists_every_tuner_with_a_description(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = _main(capsys, "tuners")
    assert code == 0
    lines = {ln.split()[0]: ln for ln in out.splitlines()[1:]}
    assert set(registry.TUNERS) <= set(lines)
    for name in registry.TUNERS:
        info = registry.describe(name)
        assert len(info.description) > 10 and "cannot be loaded" not in info.description, name
        assert info.description in lines[name]
    assert "velocity,torque+velocity" in lines["zero-shot"] and " rl " in lines["sac"]
    code, out, _ = _main(capsys, "tuners", "--json")
    rows = {r["name"]: r for r in json.loads(out)}
    assert rows["lange-adapted"]["needs_trial_tasks"] == ["lange-path2"]
    assert rows["lange-commands"]["serves_heldout_tasks"] is False
    assert rows["xgboost-ilc"]["extra"] == "ml"


def test_shipped_declarations() -> None:
    assert LangeCommands.serves_heldout_tasks is False
    assert LangeAdapted.needs_trial_tasks == ("lange-path2",)
    assert "position" not in ZeroShot.interfaces and ZeroShot.interfaces


class EntryTuner(Tuner):
    """A tuner an installed package would register."""

    name = "entry-tuner"

    def ask(self) -> Trial:
        return Trial(signals=self.ctx.view.signals("standard"))

    def tell(self, trial: Trial, record: MeasuredRun, score: float) -> None:
        pass

    def best(self) -> np.ndarray:
        return np.zeros(0)


def test_entry_points_beside_the_registry(monkeypatch: pytest.MonkeyPatch) -> None:
    eps = [
        EntryPoint("entry-tuner", "test_plugins:EntryTuner", registry.ENTRY_POINT_GROUP),
        EntryPoint("cma-es", "test_plugins:EntryTuner", registry.ENTRY_POINT_GROUP),
    ]
    monkeypatch.setattr(registry, "entry_points", lambda group: eps)
    assert registry.tuner_class("entry-tuner") is EntryTuner
    assert registry.tuner_class("cma-es") is CMAES  # a registered name wins
    listed = {t.name: t for t in registry.list_tuners()}
    assert listed["entry-tuner"].source == "entry point"
    assert listed["entry-tuner"].description == "A tuner an installed package would register"


# --------------------------------------------------------------------------- settings


def test_suite_file_tuner_with_settings_runs_that_tuner(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    seen: list[int] = []
    init = CMAES.__init__

    def spy(self: CMAES, *a: Any, **kw: Any) -> None:
        init(self, *a, **kw)
        seen.append(self.popsize)

    monkeypatch.setattr(CMAES, "__init__", spy)
    tuners = '["standard", { name = "cma-small", tuner = "cma-es", args = { popsize = 4 } }]'
    f = _suite(tmp_path, tuners, budget=6)
    code, out, err = _main(
        capsys, "bench", "--suite", str(f), "--out", str(tmp_path / "o"), "--quiet"
    )
    assert code == 0, err
    assert seen == [4, 4] and "cma-small" in out  # built before the sweep, then for its job
    (job,) = [j for j in res.load_results([tmp_path / "o"]) if j.job.tuner == "cma-small"]
    assert job.job.tuner_path == "cma-es" and job.job.tuner_args == {"popsize": 4}
    assert len(job.trials) == 6
    # the command line's equivalent is the same job; other settings are another job
    suite = load_suite_file(f)
    (a,) = [j for j in expand(suite) if j.tuner == "cma-small"]
    (b,) = expand(suite, ["cma-small=cma-es"], tuner_args={"cma-small": {"popsize": 4}})
    (c,) = expand(suite, ["cma-small=cma-es"], tuner_args={"cma-small": {"popsize": 6}})
    assert a.job_id == b.job_id != c.job_id and "cma-small" in a.job_id
    assert JobSpec.from_dict(a.to_dict()) == a


def test_job_ids_without_settings_are_unchanged() -> None:
    committed = ROOT / "leaderboard" / "results" / "smoke" / "jobs"
    if not committed.is_dir():
        pytest.skip("no committed smoke results")
    ids = {j.job_id for j in expand(get_suite("smoke"))}
    assert ids == {p.stem for p in committed.glob("*.json")}
    assert all("tuner_path" not in j.to_dict() for j in expand(get_suite("smoke")))


def test_bad_settings_and_tuners_are_one_line_before_any_job(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "o"
    for argv, needle in (
        (["--tuners", "cma-es", "--tuner-arg", "cma-es.popsiz=4"], "takes no setting(s) popsiz"),
        (["--tuners", "cma-es", "--tuner-arg", "bo.sigma=1"], "not in the sweep"),
        (["--tuners", "cma-es", "--tuner-arg", "cma-es:popsize"], "NAME.KEY=VALUE"),
        (["--tuners", "nope.py:X"], "no such file nope.py"),
        (["--tuners", f"{MY_TUNER}:Nope"], "has no class 'Nope'"),
        (["--tuners", "mymodule:MyTuner"], "No module named 'mymodule'"),
        (["--tuners", "nope"], "unknown tuner 'nope'"),
        (["--tuners", "x=test_plugins:EntryTuner,x=cma-es"], "listed twice"),
    ):
        code, _, err = _main(capsys, "bench", "--suite", "smoke", "--out", str(out), *argv)
        assert code == 2 and needle in err, (argv, err)
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


def test_a_tuner_from_a_file_is_named_by_its_class(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(ROOT)  # a relative file is recorded absolute (workers, isolated tuners)
    (rel,) = expand(get_suite("smoke"), ["examples/my_tuner.py:CoordinateSearch"], seeds=1)
    assert rel.tuner_path == f"{MY_TUNER}:CoordinateSearch"
    (spec,) = expand(get_suite("smoke"), [f"{MY_TUNER}:CoordinateSearch"], seeds=1, budget=3)
    assert spec.tuner == "coordinate-search" and spec.tuner_path == f"{MY_TUNER}:CoordinateSearch"
    assert spec.job_id.startswith("smoke__linear__coordinate-search__s0__")
    r = harness.run_job(spec).to_json()
    assert r["status"] == "ok" and r["n_runs"] == 3, r["error"]
    assert r["job"]["tuner"] == "coordinate-search"
    # a suite file names it relative to itself, with settings
    (tmp_path / "my_tuner.py").write_text(MY_TUNER.read_text())
    t = '[{ name = "coord", tuner = "my_tuner.py:CoordinateSearch", args = { step = 0.1 } }]'
    (job,) = expand(load_suite_file(_suite(tmp_path, t)))
    assert job.tuner == "coord" and job.tuner_args == (("step", 0.1),)
    assert job.tuner_path == f"{(tmp_path / 'my_tuner.py').resolve()}:CoordinateSearch"


# --------------------------------------------------------------------------- found early


def test_bench_interface_torque_exits_2_before_any_job(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "o"
    code, _, err = _main(
        capsys, "bench", "--suite", "smoke", "--out", str(out), "--interface", "torque"
    )
    assert code == 2 and "invalid choice: 'torque'" in err and "torque+velocity" in err
    assert len(err.strip().splitlines()) == 1 and not out.exists()
    with pytest.raises(SystemExit):
        main(["bench", "--help"])
    assert "{position,velocity,torque+velocity}" in capsys.readouterr().out


def test_declared_needs_and_unreachable_paths_before_any_job(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "o"
    bench = ["bench", "--out", str(out), "--seeds", "1", "--budget", "1"]
    for argv, needle in (
        (
            ["--suite", "generalization", "--tuners", "zero-shot", "--interface", "position"],
            "it tunes the velocity or torque+velocity interface",
        ),
        (["--suite", "smoke", "--tuners", "lange-adapted"], "runs trials on lange-path2"),
        (
            ["--suite", "smoke", "--tuners", "cma-es", "--interface", "position"],
            "parametrisation 'vff-poly' needs",
        ),
    ):
        code, _, err = _main(capsys, *bench, *argv)
        assert code == 2 and needle in err, (argv, err)
        assert len(err.strip().splitlines()) == 1
    far = (
        '[tasks.far]\nspeed = 0.3\npath = { kind = "line", from = [5, 0, 0.6], to = [6, 0, 0.6] }\n'
        '[[entries]]\ntask = "far"\nobjective = "rmse"\n'
    )
    f = _suite(tmp_path, '["standard"]', far)
    code, _, err = _main(capsys, "bench", "--suite", str(f), "--out", str(out))
    assert code == 2 and "task 'far' on robot ffr14" in err and "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1 and not out.exists()
    with pytest.raises(TaskError):
        harness.validate(expand(load_suite_file(f)))


class OnePath(Tuner):
    """Learns the training path only (as lange-commands): its held-out paths are n/a."""

    name = "one-path"
    needs_parametrization = False
    serves_heldout_tasks = False

    def ask(self) -> Trial:
        return Trial(signals=self.ctx.view.signals("standard"))

    def tell(self, trial: Trial, record: MeasuredRun, score: float) -> None:
        pass

    def best(self) -> np.ndarray:
        return np.zeros(0)

    def feedforward(self, view: Any) -> Any:
        if view.task.name != self.ctx.task.name:
            raise ConfigError("one-path cannot execute another path")
        return view.signals("standard")


def test_a_heldout_path_the_tuner_cannot_serve_is_na_and_the_job_keeps_its_train_result(
    tmp_path: Path,
) -> None:
    extra = (
        'heldout = [{ name = "circle", task = "circle" }, '
        '{ name = "delay", task = "linear", scenario = { delay_cycles = 2 } }]\n'
    )
    (spec,) = expand(load_suite_file(_suite(tmp_path, '["test_plugins:OnePath"]', extra)), budget=1)
    job = harness.run_job(spec)
    r = job.to_json()
    assert r["status"] == "ok", r["error"]
    train, circle, delay = r["evals"]
    assert train["condition"] == "train" and train["tuned"]["rmse"] > 0
    assert circle["status"] == "n/a" and "cannot serve 'circle'" in circle["reason"]
    assert circle["tuned"]["rmse"] is None and circle["improvement_pct"]["rmse"] is None
    assert "status" not in delay and delay["tuned"]["rmse"] > 0  # same path, other plant
    res.write_job(tmp_path / "o", job)  # the record keeps the n/a entry
    (back,) = res.load_results([tmp_path / "o"])
    assert back.evals[1].status == "n/a" and back.evals[1].reason == circle["reason"]
    res.write_tables(tmp_path / "o", [back])


# --------------------------------------------------------------------------- failures


class Flaky(Tuner):
    """Fails while the file $FLAKY_MARKER exists (a bug fixed between two sweeps; a file, so
    that a tuner run in its own process sees it too)."""

    name = "flaky"
    needs_parametrization = False

    def ask(self) -> Trial:
        if Path(os.environ["FLAKY_MARKER"]).exists():
            raise RuntimeError("flaky bug")
        return Trial(signals=self.ctx.view.signals("standard"))

    def tell(self, trial: Trial, record: MeasuredRun, score: float) -> None:
        pass

    def best(self) -> np.ndarray:
        return np.zeros(0)

    def feedforward(self, view: Any) -> Any:
        return view.signals("standard")


def test_failed_job_keeps_its_traceback_and_retry_failed_reruns_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    f = _suite(tmp_path, '["test_plugins:Flaky"]', budget=1)
    out = tmp_path / "o"
    # in the harness's process: a sealed tuner sees no file outside its scratch (the marker)
    bench = ["bench", "--suite", str(f), "--out", str(out), "--quiet", "--no-isolate"]
    marker = tmp_path / "bug"
    marker.touch()
    monkeypatch.setenv("FLAKY_MARKER", str(marker))
    code, stdout, _ = _main(capsys, *bench)
    assert code == 1 and "1 failed" in stdout
    (job,) = res.load_results([out])
    assert job.status == "error" and job.error and "flaky bug" in job.error
    assert "\n" not in job.error and job.traceback
    assert "Traceback (most recent call last)" in job.traceback and "flaky bug" in job.traceback
    code, stdout, _ = _main(capsys, *bench, "--resume")  # resume alone keeps it failed
    assert code == 1 and "(0 run, 1 already finished), 1 failed" in stdout
    marker.unlink()  # the bug is fixed
    code, stdout, err = _main(capsys, *bench, "--resume", "--retry-failed")
    assert code == 0, stdout + err
    assert "(1 run, 0 already finished), 0 failed" in stdout
    (job,) = res.load_results([out])
    assert job.ok and job.traceback is None and job.n_runs == 1


def test_a_different_sweep_into_a_results_folder_is_refused_unless_mixed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "o"
    f = _suite(tmp_path, '["none", "standard"]', budget=1)
    bench = ["bench", "--suite", str(f), "--out", str(out), "--quiet"]
    assert _main(capsys, *bench, "--tuners", "none")[0] == 0
    code, _, err = _main(capsys, *bench, "--tuners", "standard", "--resume")
    assert code == 2 and "holds another sweep" in err and "--mix" in err
    code, stdout, err = _main(capsys, *bench, "--tuners", "standard", "--mix")
    assert code == 0, err
    manifest = json.loads((out / "sweep.json").read_text())
    assert len(manifest["jobs"]) == len(manifest["specs"]) == 2
    assert _main(capsys, *bench, "--resume")[0] == 0  # the mixed folder is now both sweeps


# --------------------------------------------------------------------------- your own robot


def _erd(path: str) -> Path:
    cmeel = pytest.importorskip("cmeel")  # example-robot-data ships through cmeel
    f = Path(cmeel.__file__).parents[1] / "cmeel.prefix/share/example-robot-data/robots" / path
    if not f.is_file():
        pytest.skip("example-robot-data not installed")
    return f


def test_a_description_package_arm_locks_its_fingers_and_finds_its_tool_frame() -> None:
    from ffgym.cell import RobotCell
    from ffgym.config import load_robot
    from ffgym.config.urdf import arm_of
    from ffgym.tasks import custom_task, line

    panda = _erd("panda_description/urdf/panda.urdf")
    arm = arm_of(panda)
    assert arm.joints == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert set(arm.locked) == {"panda_finger_joint1", "panda_finger_joint2"}
    robot = load_robot(str(panda))
    assert robot.n == 7 and robot.tcp_frame == "panda_hand_tcp" and robot.name == "panda"
    # the tool axis (the last joint's, z of the hand's TCP) points down in the tasks
    assert np.allclose(np.asarray(robot.tool_rotation)[:, 2], [0, 0, -1], atol=1e-9)
    cell = RobotCell.make("linear", robot=robot)
    p0, _ = cell.nominal.fk(np.asarray(robot.home))
    task = custom_task(line(tuple(p0), tuple(p0 + [0.0, 0.15, 0.0])), speed=0.3)
    rec = RobotCell.make(task, robot=robot).run("standard", seed=0)
    assert rec.fault is None and rec.q_meas.shape[1] == 7
    six = load_robot(str(panda), joints=[f"panda_joint{i}" for i in range(1, 7)])
    assert six.n == 6
    with pytest.raises(ConfigError, match="no movable joint 'nope'") as e:
        load_robot(str(panda), joints=["nope"])
    assert "\n" not in str(e.value)


def test_a_urdf_home_is_away_from_singularities() -> None:
    from ffgym.config import load_robot
    from ffgym.nominal import NominalModel

    robot = load_robot(str(_erd("ur_description/urdf/ur5_robot.urdf")))
    nominal = NominalModel.for_scenario(robot, "default")
    lo, hi = nominal.lower, nominal.upper
    midpoints = 0.5 * (lo + hi)  # the old home: UR's are all 0, a singular pose
    assert nominal.min_singular_value(np.asarray(robot.home)) > 0.1
    assert nominal.min_singular_value(midpoints) < 0.01
    assert robot.tcp_frame == "tool0"
    assert np.allclose(np.asarray(robot.tool_rotation)[:, 2], [0, 0, -1], atol=1e-9)


def test_the_registry_index_says_what_the_classes_declare() -> None:
    """Each registered name is its class's ``name``; the paper-method index is the classes'
    ``paper`` and ``our_variant``; every tuner class of the shipped packages is registered."""
    import importlib
    import inspect
    import pkgutil

    import ffgym.baselines
    from ffgym.baselines.registry import PAPER_METHODS, TUNERS
    from ffgym.errors import ConfigError
    from ffgym.tuning import Tuner

    classes = {}
    for name in TUNERS:
        try:
            classes[name] = registry.tuner_class(name)
        except ConfigError:  # a missing extra: its module cannot be imported here
            continue
    assert classes, "no registered tuner could be loaded"
    for name, cls in classes.items():
        assert cls.name == name, (name, cls)
    declared = {n: (c.paper, c.our_variant) for n, c in classes.items() if c.paper}
    assert declared == {n: v for n, v in PAPER_METHODS.items() if n in classes}
    shipped = set()
    for mod in pkgutil.walk_packages(ffgym.baselines.__path__, "ffgym.baselines."):
        try:
            m = importlib.import_module(mod.name)
        except ImportError:  # a missing extra
            continue
        for _, c in inspect.getmembers(m, inspect.isclass):
            if issubclass(c, Tuner) and c.__module__ == m.__name__ and c.name:
                shipped.add(c.name)
    assert shipped <= set(TUNERS), sorted(shipped - set(TUNERS))
