"""Benchmark harness: smoke suite through the CLI, resume after SIGKILL, corrupt results,
benchmark-CI check (failures planted in the results: tests/test_gate.py), Ray executor,
statistics, reference tuners. No timed assertion: the smoke suite's CI budget is checked by
``python -m tools.speed_checks``."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ffgym.benchmarks import harness
from ffgym.benchmarks.analysis import results, stats
from ffgym.benchmarks.analysis.jobresult import JobResult
from ffgym.benchmarks.harness.suitefile import get_suite
from ffgym.benchmarks.harness.suites import JobSpec, expand
from ffgym.errors import ResultsError
from ffgym.tuning import Trial, Tuner

FFGYM = [sys.executable, "-m", "ffgym.cli"]
ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}


def _ffgym(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*FFGYM, *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT, env=ENV
    )


def _main(capsys: pytest.CaptureFixture, *args: str) -> subprocess.CompletedProcess:
    """``ffgym ARGS`` in this process (saves a process start per call)."""
    from ffgym.cli import main

    capsys.readouterr()
    code = main(list(args))
    cap = capsys.readouterr()
    return subprocess.CompletedProcess(list(args), code, cap.out, cap.err)


@pytest.fixture(scope="module")
def smoke(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, subprocess.CompletedProcess]:
    out = tmp_path_factory.mktemp("smoke") / "res"
    p = _ffgym("bench", "--suite", "smoke", "--out", str(out))
    assert p.returncode == 0, p.stderr[-2000:]
    return out, p


def test_smoke_output(smoke: tuple[Path, subprocess.CompletedProcess]) -> None:
    out, p = smoke
    assert "suite smoke: 8 jobs (8 run, 0 already finished), 0 failed" in p.stdout
    jobs = results.load_results([out])
    assert len(jobs) == 8 and all(j.ok for j in jobs)
    summary = pd.read_csv(out / "summary.csv")
    assert len(summary) == 16  # 8 jobs x (train + held-out circle)
    assert set(summary.condition) == {"train", "circle"}
    by = summary.groupby("tuner")
    # standard vs standard on the same noise is exactly no change; no feedforward is far worse:
    # on the circle its error is several times the standard's, on the line (its wrist moves
    # fast with the calibrated tool orientation) it trips the following-error limit, which
    # scores as the fault score
    assert (by.get_group("standard").imp_rmse == 0.0).all()
    none = by.get_group("none")
    assert (none[none.condition == "circle"].imp_rmse < -100).all()
    line = none[none.condition == "train"]
    assert (line.imp_rmse == -100.0).all() and line.fault.str.contains("following error").all()
    trials = pd.read_csv(out / "trials.csv")
    train = summary[summary.condition == "train"].set_index("job_id")
    for tuner in ("random-search", "cma-es"):
        t = trials[trials.tuner == tuner]
        assert len(t) == 2 * 6  # the whole budget, counted and logged
        assert t.seed.nunique() == 12  # a fresh noise seed per trial and job seed ...
        for job_id, g in t.groupby("job_id"):
            assert list(g.trial) == list(range(6))
            # the evaluated feedforward is the best trial's: the default (trial 0, no change
            # against the standard controller on the same noise) exactly when none beat it
            best_is_default = int(np.argmin(g.score.to_numpy())) == 0
            assert best_is_default == (train.loc[job_id, "imp_rmse"] == 0.0), job_id
        assert (summary[summary.tuner == tuner].parametrization == "vff-poly").all()
    # both tuners' first trial is the default: the same score on the same noise
    first = trials[trials.trial == 0].assign(s=trials.job_id.str.extract(r"__(s\d+)__")[0])
    for _, g in first[first.tuner.isin(["random-search", "cma-es"])].groupby("s"):
        assert len(g) == 2 and g.score.nunique() == 1
    # ... the same for every tuner of a seed (common random numbers)
    s0 = trials[trials.job_id.str.contains("__s0__")]
    assert s0.groupby("trial").seed.nunique().max() == 1
    # the printed summary lists every tuner and condition
    for tuner in ("none", "standard", "random-search", "cma-es"):
        assert sum(tuner in line.split() for line in p.stdout.splitlines()) == 2


def test_rerun_bit_identical(smoke: tuple[Path, subprocess.CompletedProcess]) -> None:
    out, _ = smoke
    spec = next(j for j in expand(get_suite("smoke")) if j.tuner == "cma-es" and j.seed == 1)
    again = json.loads(json.dumps(results._clean(harness.run_job(spec).to_json())))
    saved = JobResult.load(results.job_path(out, spec.job_id)).to_json()
    assert results._numbers(again) == results._numbers(saved)


def test_sigkill_resume_same_numbers(
    smoke: tuple[Path, subprocess.CompletedProcess], tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    ref_out, _ = smoke
    out = tmp_path / "killed"
    proc = subprocess.Popen(
        [*FFGYM, "bench", "--suite", "smoke", "--out", str(out), "--quiet"],
        cwd=ROOT,
        env=ENV,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.time() + 120
        while time.time() < deadline and len(list((out / "jobs").glob("[!.]*.json"))) < 3:
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # our own process group, by id
        proc.wait()
    n_before = len(list((out / "jobs").glob("[!.]*.json")))
    assert 3 <= n_before < 8, "the sweep must be killed mid-run"
    p = _main(capsys, "bench", "--suite", "smoke", "--out", str(out), "--resume", "--quiet")
    assert p.returncode == 0, p.stderr
    assert f"({8 - n_before} run, {n_before} already finished)" in p.stdout
    files = sorted(x.name for x in (out / "jobs").glob("*.json"))
    assert files == sorted(x.name for x in (ref_out / "jobs").glob("*.json"))  # each job once
    for f in files:
        assert results._numbers(JobResult.load(out / "jobs" / f).to_json()) == results._numbers(
            JobResult.load(ref_out / "jobs" / f).to_json()
        )
    trials = pd.read_csv(out / "trials.csv")
    assert not trials.duplicated(["job_id", "trial"]).any()
    # without --resume the existing results are not silently mixed
    p = _main(capsys, "bench", "--suite", "smoke", "--out", str(out))
    assert p.returncode == 2 and "--resume" in p.stderr


def test_corrupt_results_named(
    smoke: tuple[Path, subprocess.CompletedProcess], tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "res"
    shutil.copytree(smoke[0], out)
    victim = sorted((out / "jobs").glob("*.json"))[3]
    text = victim.read_text()
    victim.write_text(text[: len(text) // 2])  # truncated
    with pytest.raises(ResultsError, match=victim.name):
        results.load_results([out])
    for args in (
        ("report", str(out), "--out", str(tmp_path / "rep")),
        ("bench", "--suite", "smoke", "--out", str(out), "--resume", "--quiet"),
    ):
        p = _main(capsys, *args)
        assert p.returncode == 2
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and victim.name in lines[0] and "Traceback" not in p.stderr
    victim.write_text(json.dumps({"schema": "something/else"}))
    with pytest.raises(ResultsError, match="schema"):
        results.load_results([out])


def test_report_and_check(
    smoke: tuple[Path, subprocess.CompletedProcess], tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out, _ = smoke
    check = tmp_path / "check.json"
    p = _main(
        capsys,
        "report",
        str(out),
        "--out",
        str(tmp_path / "rep"),
        "--write-check",
        str(check),
        "--tolerance",
        "2",
    )
    assert p.returncode == 0, p.stderr
    md = (tmp_path / "rep" / "README.md").read_text()
    assert "| cma-es |" in md and "P(X > Y)" in md and "ERT" in md
    for png in ("convergence_smoke_linear.png", "ecdf_smoke.png"):
        assert (tmp_path / "rep" / "plots" / png).stat().st_size > 1000
    # passes on its own numbers (nothing is rerun: every job is finished)
    p = _main(
        capsys,
        "bench",
        "--suite",
        "smoke",
        "--out",
        str(out),
        "--resume",
        "--quiet",
        "--check",
        str(check),
    )
    assert p.returncode == 0, p.stdout + p.stderr
    assert "7 of 7 entries compared, 0 failed" in p.stdout  # none on the line: faulted
    # planted regression: the committed cma-es number is 10 % better than what the code does
    d = json.loads(check.read_text())
    for e in d["entries"]:
        if e["tuner"] == "cma-es" and e["condition"] == "train":
            e["value"] *= 0.9
    check.write_text(json.dumps(d))
    p = _main(
        capsys,
        "bench",
        "--suite",
        "smoke",
        "--out",
        str(out),
        "--resume",
        "--quiet",
        "--check",
        str(check),
    )
    assert p.returncode == 1
    assert "REGRESSION cma-es on linear/train" in p.stdout
    assert "7 of 7 entries compared, 1 failed: 1 regression" in p.stdout


def test_committed_leaderboard_check(tmp_path: Path) -> None:
    """The committed leaderboard numbers pass their own check, every entry present (nothing
    rerun: the folders leaderboard/regenerate.sh writes the check file from), and the check
    file is what those results give (its freshness)."""
    from ffgym.benchmarks.analysis.gate import gate, write_check

    lb = ROOT / "leaderboard"
    if not (lb / "check-paper.json").is_file():
        pytest.skip("no committed paper results")
    # the folders the leaderboard report writes the check file from: all but the smoke suite's
    # (its own check file) and the held-out tables' (leaderboard/regenerate.sh)
    dirs = [d for d in sorted((lb / "results").iterdir()) if d.name not in ("smoke", "heldout")]
    jobs = results.load_results(dirs)
    out = gate(jobs, lb / "check-paper.json")
    assert out.compared == out.entries > 0 and out.failures == () and out.missing == ()
    write_check(jobs, tmp_path / "check.json", 5.0)
    assert (tmp_path / "check.json").read_text() == (lb / "check-paper.json").read_text()


class Boom(Tuner):
    name = "boom"

    def ask(self) -> Trial:
        return Trial(params=self.ctx.parametrization.default)

    def tell(self, trial: Trial, record: object, score: float) -> None:
        raise RuntimeError("tuner bug")

    def best(self) -> np.ndarray:
        return self.ctx.parametrization.default


def test_failing_tuner_recorded_and_counted() -> None:
    spec = JobSpec("t", "linear", "test_harness:Boom", 0, 3, "rmse")
    r = harness.run_job(spec)
    assert r.status == "error" and r.error is not None and "tuner bug" in r.error
    assert r.n_runs == 1 and len(r.trials) == 1  # the run it caused is still logged


# Ray is in the CI install (extra "ray"); the test skips where it is not installed
def test_ray_executor_matches_local(
    smoke: tuple[Path, subprocess.CompletedProcess], tmp_path: Path
) -> None:
    pytest.importorskip("ray")
    # Ray 2.60 dropped local mode: a one-CPU local cluster started by this process instead
    jobs = [
        j for j in expand(get_suite("smoke")) if j.tuner in ("standard", "cma-es") and j.seed == 1
    ]
    out = tmp_path / "ray"
    outcome = harness.run_sweep(jobs, out, executor="ray", workers=1, progress=False)
    assert outcome.ran == 2 and not outcome.failed
    for j in jobs:
        assert results._numbers(
            JobResult.load(results.job_path(out, j.job_id)).to_json()
        ) == results._numbers(JobResult.load(results.job_path(smoke[0], j.job_id)).to_json())


# --------------------------------------------------------------------------- units


def test_seeds_distinct_and_stable() -> None:
    from ffgym.trials import Seeds

    a = Seeds(3)
    s = [a.trial(i) for i in range(50)]
    assert len(set(s)) == 50 and s == [Seeds(3).trial(i) for i in range(50)]
    assert a.trial(0) != Seeds(4).trial(0)
    assert a.eval(0) not in s and a.plant not in s
    # the salt changes every stream: a tuner that knows the job seed cannot predict them
    b = Seeds(3, "another salt")
    assert b.trial(0) != a.trial(0) and b.eval(0) != a.eval(0) and b.plant != a.plant


def test_seeds_reproduce_the_committed_files() -> None:
    """The seed scheme is pinned by the committed results: every public job's plant draw, trial
    noise and evaluation noise seeds are Seeds(job seed) of their index (bit-identical reruns
    of committed files depend on it)."""
    from ffgym.trials import Seeds

    for j in results.load_results([ROOT / "leaderboard" / "results" / "smoke"]):
        s = Seeds(j.job.seed)
        assert j.plant is not None and j.plant.draw == s.plant
        assert [t.seed for t in j.trials] == [s.trial(i) for i in range(len(j.trials))]
        assert [e.seed for e in j.evals] == [s.eval(k) for k in range(len(j.evals))]


def test_salt_ids() -> None:
    import hashlib

    from ffgym.seeds import PUBLIC_SALT, salt_id

    assert salt_id(PUBLIC_SALT) == "public"
    want = "private-" + hashlib.sha256(b"ci secret").hexdigest()[:12]
    assert salt_id("ci secret") == want and len(want) == len("private-") + 12
    assert salt_id(want) == want  # an id read back from a result file stays itself


def test_stats() -> None:
    assert stats.iqm([1, 2, 3, 4, 100, -100, 5, 6]) == pytest.approx(3.5)
    assert stats.improvement_pct(0.5, 2.0) == pytest.approx(75.0)
    # COCO ERT: runs to target of the successful + all runs of the unsuccessful / successes
    assert stats.expected_running_time([3, None, 5], [10, 30, 10]) == pytest.approx(19.0)
    assert stats.expected_running_time([None], [10]) == float("inf")
    assert stats.trials_to_target([5, 4, 3, 2], 3.0) == 3
    k, f = stats.ecdf([1, 3, None, 3], 4)
    assert list(f) == [0, 0.25, 0.25, 0.75, 0.75]
    rng = np.random.default_rng(0)
    a, b = rng.normal(1, 1, (10, 3)), rng.normal(0, 1, (10, 3))
    ci = stats.stratified_bootstrap_ci(a, reps=500)
    assert ci.low < ci.point < ci.high
    p = stats.probability_of_improvement(a, b, reps=300)
    assert 0.6 < p.point < 0.95 and p.low < p.point < p.high
    assert stats.probability_of_improvement(a, a, reps=10).point == pytest.approx(0.5)
    assert list(stats.best_so_far([3, 4, 1, 2])) == [3, 3, 1, 1]
