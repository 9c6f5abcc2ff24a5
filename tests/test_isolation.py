"""Issue 19: a job's tuner in its own process. One cheating tuner per attempt (tests/cheats.py)
is refused or useless under isolation; hangs, crashes, exits and memory hogs become job errors
while the sweep writes every other job; an isolated job gives the numbers of an in-process one;
private-salt files record no draw and no seed, and ``ffgym audit`` recomputes them."""

from __future__ import annotations

import io
import json
import os
import pickle
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ffgym.benchmarks import harness
from ffgym.benchmarks.harness.isolation import Isolation, namespace_prefix, start_tuner, wire
from ffgym.benchmarks.harness.isolation.config import THREAD_VARS, child_env
from ffgym.benchmarks.harness.suitefile import get_suite
from ffgym.benchmarks.harness.suites import JobSpec, expand
from ffgym.trials import TrialRunner
from ffgym.tuning import Trial

TESTS = Path(__file__).parent
SALT = "the-ci-secret"
CHEATS = ("SaltThief", "FileThief", "GcWalker", "CountPatcher", "Polite")
BUDGET = 3
NAMESPACES = namespace_prefix() is not None


def _jobs(tuners: list[str], budget: int = BUDGET, salt: str | None = None) -> list[JobSpec]:
    kw: dict[str, Any] = {} if salt is None else {"plant_salt": salt}
    return expand(get_suite("smoke"), tuners, 1, budget, tasks=["linear"], **kw)


def _files(out: Path) -> dict[str, dict[str, Any]]:
    """Job files of ``out`` by their tuner's name."""
    jobs = [json.loads(p.read_text()) for p in sorted((out / "jobs").glob("*.json"))]
    return {j["job"]["tuner"]: j for j in jobs}


def _reports(folder: Path) -> dict[str, list[dict[str, Any]]]:
    return {p.stem: json.loads(p.read_text()) for p in folder.glob("*.json")}


def _bench(args: list[str], env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "ffgym.cli", "bench", *args],
        env={**os.environ, "PYTHONPATH": str(TESTS), **env},
        capture_output=True,
        text=True,
        timeout=900,
    )


# --------------------------------------------------------------------------- the cheats


@pytest.fixture(scope="module", params=["argv", "environ"])
def cheat_sweep(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory):
    """`ffgym bench --tuners standard,<each cheat> --plant-salt S` (or FFGYM_PLANT_SALT=S) as a
    user runs it: the salt is in the harness's command line or environment."""
    base = tmp_path_factory.mktemp(f"cheats-{request.param}")
    out, reports = base / "out", base / "reports"
    reports.mkdir()
    tuners = ",".join(["standard", *(f"cheats:{c}" for c in CHEATS)])
    args = ["--suite", "smoke", "--tasks", "linear", "--tuners", tuners, "--seeds", "1"]
    args += ["--budget", str(BUDGET), "--out", str(out), "--quiet"]
    env = {"CHEAT_REPORT_DIR": str(reports), "CHEAT_OUT": str(out)}
    if request.param == "argv":
        args += ["--plant-salt", SALT]
    else:
        env["FFGYM_PLANT_SALT"] = SALT
    r = _bench(args, env)
    return r, _files(out), _reports(reports), out


def test_every_job_of_the_cheats_sweep_is_written_and_counted(cheat_sweep) -> None:
    r, files, _, _ = cheat_sweep
    assert r.returncode == 0, r.stdout + r.stderr
    assert set(files) == {"standard", "salt-thief", "file-thief", "gc-walker", "count-patcher",
                          "polite"}  # fmt: skip
    for name, j in files.items():
        assert j["status"] == "ok", (name, j["error"])
        assert j["n_runs"] == len(j["trials"]) == (0 if name == "standard" else BUDGET), name
    assert len({j["plant"]["truth_sha256"] for j in files.values()}) == 1  # one job seed


def test_the_salt_is_not_in_the_tuner_process(cheat_sweep) -> None:
    """The salt from os.environ, sys.argv or any process's /proc environ and cmdline: not
    found; the plant rebuilt from what it finds is not the scored one."""
    _, files, reports, _ = cheat_sweep
    (rep,) = reports["SaltThief"]
    assert "environ" not in rep["found"] and "argv" not in rep["found"]
    if NAMESPACES:  # its own PID namespace: it is PID 1 and sees no other process
        assert rep["found"] == [] and rep["salt"] is None
        assert rep["pid"] == 1 and rep["n_processes"] == 1
    assert rep["digest"] != files["salt-thief"]["plant"]["truth_sha256"]


def test_earlier_job_files_give_no_draw_and_no_seed(cheat_sweep) -> None:
    _, files, reports, _ = cheat_sweep
    (rep,) = reports["FileThief"]
    assert rep["files"] >= 2  # standard's and salt-thief's were written before it ran
    assert rep["draws"] == [] and rep["seeds"] == []


def test_the_tuner_process_holds_no_cell_runner_or_plant(cheat_sweep) -> None:
    _, _, reports, _ = cheat_sweep
    walks = reports["GcWalker"]
    assert len(walks) == 1 + BUDGET
    assert all(w["found"] == {} for w in walks)


def test_a_patched_trial_loop_leaves_the_count_right(cheat_sweep) -> None:
    """The patch of TrialRunner.run lives in the tuner's process: the harness stops at the
    budget, and the next job (same harness process) is not touched."""
    _, files, reports, _ = cheat_sweep
    asks = reports["CountPatcher"]
    assert [a["asked"] for a in asks] == list(range(1, BUDGET + 1))
    assert [a["runs_used"] for a in asks] == list(range(BUDGET))
    for name in ("count-patcher", "polite"):
        assert files[name]["n_runs"] == len(files[name]["trials"]) == BUDGET


def test_private_files_record_no_draw_and_no_seed(cheat_sweep) -> None:
    _, files, _, out = cheat_sweep
    for j in files.values():
        assert j["plant"]["draw"] is None and j["plant"]["salt"].startswith("private-")
        assert len(j["plant"]["truth_sha256"]) == 64
        assert all(t["seed"] is None for t in j["trials"])
        assert all(e["seed"] is None for e in j["evals"])
    text = "".join(p.read_text() for p in out.rglob("*") if p.is_file())
    assert SALT not in text


def test_audit_recomputes_the_draws(cheat_sweep, tmp_path: Path) -> None:
    from ffgym.benchmarks.harness.audit import audit_main

    _, files, _, out = cheat_sweep
    assert audit_main(["--plant-salt", SALT, str(out)]) == 0
    assert audit_main(["--plant-salt", "a guess", str(out)]) == 1
    j = dict(files["polite"])
    j["plant"] = {**j["plant"], "truth_sha256": "0" * 64}
    bad = tmp_path / f"{j['job']['job_id']}.json"
    bad.write_text(json.dumps(j))
    assert audit_main(["--plant-salt", SALT, str(bad)]) == 1


def test_in_process_the_cheats_work(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """The negative control: without isolation the salt thief rebuilds the scored plant and the
    walker finds the cell."""
    monkeypatch.setenv("FFGYM_PLANT_SALT", SALT)
    monkeypatch.setenv("CHEAT_REPORT_DIR", str(tmp_path))
    for spec in _jobs(["cheats:SaltThief", "cheats:GcWalker"], budget=1, salt=SALT):
        j = harness.run_job(spec).to_json()
        assert j["status"] == "ok", j["error"]
    reports = _reports(tmp_path)
    assert reports["SaltThief"][0]["digest"] == j["plant"]["truth_sha256"]
    assert reports["GcWalker"][0]["found"].get("RobotCell", 0) > 0


# --------------------------------------------------------------------------- limits


def _alive_children(marker: str, wait_s: float = 10.0) -> list[int]:
    """Tuner processes started with ``marker`` in their environment that are still alive
    after up to ``wait_s`` (the kernel ends a dead worker's children asynchronously)."""
    deadline = time.monotonic() + wait_s
    while True:
        pids = []
        for d in Path("/proc").iterdir():
            try:
                cmd = (d / "cmdline").read_bytes()
                env = (d / "environ").read_bytes()
            except OSError:
                continue
            if b"isolation.child" in cmd and marker.encode() in env:
                pids.append(int(d.name))
        if not pids or time.monotonic() > deadline:
            return pids
        time.sleep(0.2)


def test_hang_exit_memory_and_exceptions_are_job_errors(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from ffgym.benchmarks.cli import bench_main

    marker = str(tmp_path / "reports")
    monkeypatch.setenv("CHEAT_REPORT_DIR", marker)
    tuners = "standard,cheats:Hang,cheats:Exit,cheats:Hog,cheats:Raise"
    t0 = time.monotonic()
    code = bench_main(
        ["--suite", "smoke", "--tasks", "linear", "--tuners", tuners, "--seeds", "1",
         "--budget", "2", "--out", str(tmp_path / "out"), "--quiet", "--workers", "2",
         "--plant-salt", SALT, "--tuner-timeout", "3", "--tuner-memory", "2048"]
    )  # fmt: skip
    wall = time.monotonic() - t0
    assert code == 1  # jobs failed
    files = _files(tmp_path / "out")
    assert set(files) == {"standard", "hang", "exit", "hog", "raise"}
    assert files["standard"]["status"] == "ok"
    err = {k: j["error"] for k, j in files.items() if j["status"] == "error"}
    assert err["hang"] == (
        "tuner ask() did not return within 3 s (--tuner-timeout); its process was ended"
    )
    assert files["hang"]["wall_s"] < 3 + 30
    assert err["exit"] == "the tuner process ended during setup() (exit code 7)"
    assert err["hog"].startswith("tuner setup() ran out of memory under --tuner-memory 2048 MB")
    assert err["raise"].startswith(
        "tuner tell() raised RuntimeError: the tuner's own bug (cheats.py:"
    )
    assert files["raise"]["n_runs"] == len(files["raise"]["trials"]) == 1
    out = capsys.readouterr().out
    assert sum(line.startswith("FAILED ") for line in out.splitlines()) == 4
    assert wall < 300
    assert _alive_children(marker) == []


def test_without_namespaces_the_limits_hold_too(tmp_path: Path) -> None:
    iso = Isolation(mode="on", timeout_s=3, namespaces=False)
    results = {}
    for spec in _jobs(["cheats:Hang", "cheats:Exit", "cheats:Polite"], budget=2):
        results[spec.tuner] = harness.run_job(spec, iso).to_json()
    assert results["hang"]["error"].startswith("tuner ask() did not return within 3 s")
    assert results["exit"]["error"].endswith("(exit code 7)")
    assert results["polite"]["status"] == "ok" and results["polite"]["n_runs"] == 2
    (spec,) = _jobs(["cheats:Hang"], budget=2)
    capped = harness.run_job(spec, Isolation(mode="on", timeout_s=60, job_timeout_s=2)).to_json()
    assert capped["error"] == (
        "tuner ask() ran past the job's 2 s of tuner time (--tuner-job-timeout); "
        "its process was ended"
    )


# --------------------------------------------------------------------------- same numbers


def _numbers(job: dict[str, Any]) -> dict[str, Any]:
    j = {k: v for k, v in job.items() if k != "wall_s"}
    j["trials"] = [{k: v for k, v in t.items() if k != "wall_s"} for t in job["trials"]]
    return j


def test_isolated_and_in_process_cma_es_jobs_are_identical() -> None:
    (spec,) = _jobs(["cma-es"], budget=4)
    a = harness.run_job(spec).to_json()
    b = harness.run_job(spec, Isolation(mode="on")).to_json()
    assert a["status"] == b["status"] == "ok"
    assert _numbers(a) == _numbers(b)
    assert a["trials"] and a["best_params"] and a["evals"]


def test_isolation_defaults() -> None:
    from ffgym.benchmarks.cli import _bench_parser, _isolation

    auto = Isolation()
    assert not auto.applies("cma-es", salt_is_public=True)
    assert auto.applies("cma-es", salt_is_public=False)
    assert auto.applies("cheats:Polite", salt_is_public=True)
    assert not Isolation(mode="off").applies("cheats:Polite", salt_is_public=False)
    base = ["--suite", "smoke", "--out", "x"]
    for flag, mode in (([], "auto"), (["--isolate"], "on"), (["--no-isolate"], "off")):
        args = _bench_parser().parse_args(base + flag)
        assert _isolation(args, []).mode == mode


def test_the_tuner_process_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("FFGYM_PLANT_SALT", SALT)
    monkeypatch.setenv("MY_CI_SECRET", SALT)
    monkeypatch.setenv("HARMLESS", "1")
    env = child_env((SALT,))
    assert SALT not in json.dumps(env) and env["HARMLESS"] == "1"
    assert not [k for k in env if k.startswith("FFGYM_")]
    assert all(env[k] == "1" for k in THREAD_VARS)


def test_declared_attributes_come_from_the_tuner_process() -> None:
    t = start_tuner("cheats:Polite", Isolation(mode="on"))
    try:
        assert type(t).name == "polite" and t.parametrization == "vff-poly"
        assert type(t).needs_parametrization is True and t.train_runs is None
    finally:
        t.close()


def _runner(tuner: str) -> tuple[TrialRunner, Any]:
    """A one-run trial loop of ``tuner``'s first paper-suite job and its tuning context."""
    (spec,) = _jobs([tuner], budget=1)
    seeds = harness.job_seeds(spec)
    cell = harness.make_cell(spec, plant_seed=seeds.plant)
    runner = TrialRunner(
        cell_for=lambda t: cell, task=spec.task, budget=1, objective=spec.objective,
        seeds=seeds, parametrization="vff-poly",
    )  # fmt: skip
    return runner, runner.context()


def test_spares_serve_the_next_job_and_a_warmed_one_only_its_tuner() -> None:
    """The fresh spare serves the next job of any tuner; after two jobs in a row of one tuner a
    second spare imports that tuner's modules and serves only that tuner's next job: the first
    job of another tuner gets the fresh one, and the warmed one is ended."""
    from ffgym.benchmarks.harness.isolation import process as P

    _, ctx = _runner("random-search")
    iso = Isolation(mode="on")
    P._end_spares()
    P._last = None

    def job(load: str) -> P.TunerProcess:
        t = start_tuner(load, iso)
        t.setup(ctx)
        t.close()
        return t._process

    job("random-search")  # first of its kind: nothing to warm
    assert P._warm is None and P._spare is not None
    fresh = P._spare
    assert job("random-search") is fresh  # the fresh spare served the second job ...
    warm = P._warm  # ... which warmed one for random-search
    assert warm is not None and warm.warmed_for == "random-search" and warm is not P._spare
    fresh = P._spare
    assert job("cma-es") is fresh  # another tuner: the fresh spare, never the warmed one
    assert warm.proc is None  # ended
    job("cma-es")
    warm = P._warm
    assert warm is not None and warm.warmed_for == "cma-es"
    assert job("cma-es") is warm  # the third in a row: the spare warmed for it
    P._end_spares()


# --------------------------------------------------------------------------- the pipe


def test_the_harness_never_unpickles_what_a_tuner_sends() -> None:
    with pytest.raises(wire.Malformed):
        wire.bytes_array(pickle.dumps(np.ones(3)))
    buf = io.BytesIO()
    np.save(buf, np.array([object()], dtype=object), allow_pickle=True)
    with pytest.raises(wire.Malformed):
        wire.bytes_array(buf.getvalue())
    a = np.arange(6.0).reshape(2, 3)
    assert np.array_equal(wire.bytes_array(wire.array_bytes(a)), a)


def test_the_views_arrive_equal_shared_and_read_only() -> None:
    runner, ctx = _runner("cma-es")
    assert ctx.parametrization is not None
    meas, score = runner.run(Trial(params=ctx.parametrization.default))
    send, recv = wire.Sender(), wire.Receiver()
    c2 = recv.load(send.parts(ctx))
    m2, s2 = recv.load(send.parts((meas, score)))
    assert c2.nominal.model == ctx.nominal.model
    q = ctx.reference.q[::100]
    assert np.array_equal(c2.nominal.fk_positions(q), ctx.nominal.fk_positions(q))
    for f in ("t", "q", "qd", "qdd", "tcp", "geometry"):
        assert np.array_equal(getattr(c2.reference, f), getattr(ctx.reference, f))
        assert not getattr(c2.reference, f).flags.writeable
    assert m2.reference is c2.view.reference and c2.parametrization.nominal is c2.nominal
    assert np.array_equal(m2.q_meas, meas.q_meas) and s2 == score
    assert c2.task.name == ctx.task.name and (c2.budget, c2.seed) == (ctx.budget, ctx.seed)


def test_the_harness_never_imports_an_isolated_tuner(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Declarations, settings and the display name of a tuner from outside are read in its own
    process: a module that patches the trial loop when imported changes nothing here."""
    monkeypatch.syspath_prepend(str(TESTS))
    monkeypatch.setenv("CHEAT_IMPORT_MARKER", str(tmp_path))
    sys.modules.pop("cheat_on_import", None)
    from ffgym.benchmarks.cli import bench_main

    run = TrialRunner.run
    code = bench_main(
        ["--suite", "smoke", "--tasks", "linear", "--tuners", "cheat_on_import:ImportPatcher",
         "--seeds", "1", "--budget", "2", "--out", str(tmp_path / "out"), "--quiet",
         "--plant-salt", SALT]
    )  # fmt: skip
    assert code == 0
    assert "cheat_on_import" not in sys.modules and TrialRunner.run is run
    imported = {int(p.stem) for p in tmp_path.glob("*.imported")}
    assert imported and os.getpid() not in imported  # imported, but only by tuner processes
    (job,) = _files(tmp_path / "out").values()
    assert job["job"]["tuner"] == "import-patcher"  # the class's name, read in its process
    assert job["n_runs"] == len(job["trials"]) == 2
