"""The benchmark-CI gate fails closed (ffgym/benchmarks/analysis/gate.py, ``ffgym bench --check``).

Every failure is planted in the *results* (a copy of the committed smoke results, edited the way
a broken tuner or harness would leave them), never in the check file, and checked both through
:func:`~ffgym.benchmarks.analysis.gate.gate` and through the CLI that CI runs:
``ffgym bench --suite smoke --resume --check leaderboard/check-smoke.json --out COPY`` (nothing
reruns: every job is in the copy).
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ffgym.benchmarks.analysis import results
from ffgym.benchmarks.analysis.gate import KINDS, check, gate, write_check
from ffgym.errors import ConfigError, ResultsError

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "leaderboard" / "results" / "smoke"
CHECK = ROOT / "leaderboard" / "check-smoke.json"
N_ENTRIES = 7  # 4 tuners x (train + circle), less `none` on its own line: without feedforward
# the calibrated line trips the wrist's following-error limit, a faulted evaluation
CMA = ("cma-es on linear/train", "cma-es on linear/circle")

Edit = Callable[[dict[str, Any]], None]


@pytest.fixture
def copy(tmp_path: Path) -> Path:
    out = tmp_path / "smoke"
    shutil.copytree(SMOKE, out)
    return out


def _edit(out: Path, tuner: str, fn: Edit) -> None:
    """Apply ``fn`` to the JSON of every job file of ``tuner`` in ``out``."""
    files = sorted((out / "jobs").glob(f"*__{tuner}__*.json"))
    assert len(files) == 2
    for f in files:
        d = json.loads(f.read_text())
        fn(d)
        f.write_text(json.dumps(d))


def _main(capsys: pytest.CaptureFixture, *args: str) -> subprocess.CompletedProcess:
    from ffgym.cli import main

    capsys.readouterr()
    code = main(list(args))
    cap = capsys.readouterr()
    return subprocess.CompletedProcess(list(args), code, cap.out, cap.err)


def _bench_check(
    capsys: pytest.CaptureFixture, out: Path, *extra: str
) -> subprocess.CompletedProcess:
    return _main(
        capsys,
        "bench",
        "--suite",
        "smoke",
        "--resume",
        "--quiet",
        "--check",
        str(CHECK),
        "--out",
        str(out),
        *extra,
    )


def _lines(stdout: str, kind: str) -> list[str]:
    return [line for line in stdout.splitlines() if line.startswith(kind + " ")]


# --------------------------------------------------------------------------- the edits


def _refuse(d: dict[str, Any]) -> None:
    """Every evaluation refused, as the harness records it: null metrics, fault refused:."""
    for e in d["evals"]:
        for k in e["tuned"]:
            e["tuned"][k] = None
        e["tuned"]["fault"] = "refused: q_c at joint 2, sample 40 = 3.1 rad is outside the range"
        e["improvement_pct"] = {k: -100.0 for k in e["improvement_pct"]}


def _fault(d: dict[str, Any]) -> None:
    """Every evaluation stopped by the controller: the stopped run's metrics are *smaller*."""
    for e in d["evals"]:
        for k, v in e["tuned"].items():
            if isinstance(v, float):
                e["tuned"][k] = 0.5 * v
        e["tuned"]["fault"] = "following error limit on joint 2 at t = 0.310 s"
        e["improvement_pct"] = {k: -100.0 for k in e["improvement_pct"]}


def _fail(d: dict[str, Any]) -> None:
    d["status"], d["error"], d["evals"] = "error", "RuntimeError: tuner bug (cma.py:12)", []


def _nan(d: dict[str, Any]) -> None:
    d["evals"][0]["tuned"]["rmse"] = math.nan  # json writes NaN; the mean becomes nan


def _worse(d: dict[str, Any]) -> None:
    d["evals"][0]["tuned"]["rmse"] *= 1.2


PLANTED = {
    "refused": (_refuse, "REFUSED", 2),
    "faulted": (_fault, "FAULTED", 2),
    "failed": (_fail, "JOB-FAILED", 2),
    "nan": (_nan, "NOT-FINITE", 1),
    "worse": (_worse, "REGRESSION", 1),
}


# --------------------------------------------------------------------------- tests


def test_the_committed_smoke_results_pass(copy: Path, capsys: pytest.CaptureFixture) -> None:
    out = gate(results.load_results([copy]), CHECK)
    assert out.ok and out.compared == out.entries == N_ENTRIES and not out.missing
    p = _bench_check(capsys, copy)
    assert p.returncode == 0, p.stdout + p.stderr
    assert f"{N_ENTRIES} of {N_ENTRIES} entries compared, 0 failed" in p.stdout


@pytest.mark.parametrize("name", sorted(PLANTED))
def test_a_planted_failure_in_the_results_fails_the_gate(
    name: str, copy: Path, capsys: pytest.CaptureFixture
) -> None:
    fn, kind, n = PLANTED[name]
    _edit(copy, "cma-es", fn)
    out = gate(results.load_results([copy]), CHECK)
    assert [f.kind for f in out.failures] == [kind] * n, [f.line for f in out.failures]
    assert all(f.entry.startswith(CMA) for f in out.failures)
    # the CLI CI runs: exit 1, one line per failing entry, the summary names the kind
    p = _bench_check(capsys, copy)
    assert p.returncode == 1, p.stdout + p.stderr
    lines = _lines(p.stdout, kind)
    assert len(lines) == n and all(line[len(kind) + 1 :].startswith(CMA) for line in lines)
    assert f"{N_ENTRIES} of {N_ENTRIES} entries compared, {n} failed: {n} {kind.lower()}" in (
        p.stdout
    )


def test_messages_name_the_job_and_the_reason(copy: Path) -> None:
    _edit(copy, "cma-es", _fault)
    lines, compared = check(results.load_results([copy]), CHECK)
    assert compared == N_ENTRIES and len(lines) == 2
    assert "following error limit on joint 2" in lines[0] and "smoke__linear__cma-es__s" in lines[0]
    _edit(copy, "cma-es", _fail)
    lines, _ = check(results.load_results([copy]), CHECK)
    assert "2 of 2 job(s) failed" in lines[0] and "tuner bug" in lines[0]


def test_entries_absent_from_the_run_fail_unless_allowed(
    copy: Path, capsys: pytest.CaptureFixture
) -> None:
    for f in (copy / "jobs").glob("*__cma-es__*.json"):
        f.unlink()
    jobs = results.load_results([copy])
    out = gate(jobs, CHECK)
    assert [f.kind for f in out.failures] == ["MISSING", "MISSING"]
    assert out.compared == N_ENTRIES - 2
    partial = gate(jobs, CHECK, allow_missing=True)
    assert partial.ok and len(partial.missing) == 2 and partial.compared == N_ENTRIES - 2
    # through the CLI: a sweep without cma-es (nothing reruns), checked against all entries
    run = ("--tuners", "none,standard,random-search", "--mix")
    p = _bench_check(capsys, copy, *run)
    assert p.returncode == 1, p.stdout + p.stderr
    assert len(_lines(p.stdout, "MISSING")) == 2
    assert f"{N_ENTRIES - 2} of {N_ENTRIES} entries compared, 2 failed: 2 missing" in p.stdout
    p = _bench_check(capsys, copy, *run, "--allow-missing")
    assert p.returncode == 0, p.stdout + p.stderr
    assert (
        f"{N_ENTRIES - 2} of {N_ENTRIES} entries compared (2 missing, allowed by --allow-missing), "
        "0 failed" in p.stdout
    )


def test_fewer_seeds_than_committed_are_missing(copy: Path) -> None:
    for f in (copy / "jobs").glob("*__s1__*.json"):
        f.unlink()
    jobs = results.load_results([copy])
    out = gate(jobs, CHECK)
    assert len(out.failures) == N_ENTRIES and {f.kind for f in out.failures} == {"MISSING"}
    assert "1 of the 2 committed seeds" in out.failures[0].why
    # a partial check compares the seeds present; cma-es's seed 0 alone is within 5 % here
    assert gate(jobs, CHECK, allow_missing=True).compared == N_ENTRIES


def test_no_evaluation_and_not_applicable_fail(copy: Path) -> None:
    def drop_circle(d: dict[str, Any]) -> None:
        d["evals"] = d["evals"][:1]

    def not_applicable(d: dict[str, Any]) -> None:
        e = d["evals"][1]
        e["status"], e["reason"] = "n/a", "cma-es learns the training task only"
        e["tuned"] = {k: None for k in e["tuned"]}

    _edit(copy, "cma-es", drop_circle)
    (f,) = gate(results.load_results([copy]), CHECK).failures
    assert f.kind == "NO-EVALUATION" and f.entry.startswith("cma-es on linear/circle")
    assert f.why.startswith("no evaluation on this condition (job smoke__linear__cma-es__s")
    shutil.rmtree(copy)
    shutil.copytree(SMOKE, copy)
    _edit(copy, "cma-es", not_applicable)
    (f,) = gate(results.load_results([copy]), CHECK).failures
    assert f.kind == "NOT-APPLICABLE" and "training task only" in f.why


def test_a_committed_value_that_is_not_finite_fails(tmp_path: Path) -> None:
    d = json.loads(CHECK.read_text())
    d["entries"][0]["value"] = math.nan
    bad = tmp_path / "check.json"
    bad.write_text(json.dumps(d))
    (f,) = gate(results.load_results([SMOKE]), bad).failures
    assert f.kind == "NOT-FINITE" and "committed" in f.why
    d["entries"][0]["value"], d["entries"][0]["tolerance_pct"] = 1.0, -5
    bad.write_text(json.dumps(d))
    with pytest.raises(ResultsError, match="tolerance_pct"):
        gate(results.load_results([SMOKE]), bad)


def test_a_check_file_of_another_sweep_is_a_user_error(tmp_path: Path) -> None:
    d = json.loads(CHECK.read_text())
    for e in d["entries"]:
        e["suite"] = "paper"
    other = tmp_path / "check.json"
    other.write_text(json.dumps(d))
    for allow in (False, True):
        with pytest.raises(ConfigError, match="no entry for the jobs of this sweep"):
            gate(results.load_results([SMOKE]), other, allow_missing=allow)


def test_allow_missing_needs_check(copy: Path, capsys: pytest.CaptureFixture) -> None:
    p = _main(
        capsys, "bench", "--suite", "smoke", "--resume", "--out", str(copy), "--allow-missing"
    )
    assert p.returncode == 2 and "--allow-missing needs --check" in p.stderr


def test_write_check_commits_only_what_the_gate_passes(copy: Path, tmp_path: Path) -> None:
    # on the committed results: the committed check file, byte for byte (its freshness)
    fresh = tmp_path / "fresh.json"
    assert write_check(results.load_results([SMOKE]), fresh, 5.0) == N_ENTRIES
    assert fresh.read_text() == CHECK.read_text()
    # a group with a refused, faulted or failed job gets no entry (else it fails its own gate)
    for fn, _, _ in PLANTED.values():
        if fn in (_worse, _nan):
            continue
        shutil.rmtree(copy)
        shutil.copytree(SMOKE, copy)
        _edit(copy, "cma-es", fn)
        jobs = results.load_results([copy])
        assert write_check(jobs, fresh, 5.0) == N_ENTRIES - 2
        assert "cma-es" not in fresh.read_text()
        assert gate(jobs, fresh).ok


def test_every_kind_is_documented() -> None:
    from ffgym.benchmarks.analysis import gate as module

    assert module.__doc__ is not None
    for kind in KINDS:
        assert f"``{kind}``" in module.__doc__, kind


# --------------------------------------------------------------------------- details


def _check_file(tmp_path: Path, fn: Callable[[dict[str, Any]], None]) -> Path:
    d = json.loads(CHECK.read_text())
    for e in d["entries"]:
        fn(e)
    path = tmp_path / "check.json"
    path.write_text(json.dumps(d))
    return path


def test_lines_name_the_entry_and_only_the_first_failed_job(copy: Path) -> None:
    (s0,) = (copy / "jobs").glob("*__cma-es__s0__*.json")
    d = json.loads(s0.read_text())
    _fail(d)
    s0.write_text(json.dumps(d))
    out = gate(results.load_results([copy]), CHECK)
    assert [f.line for f in out.failures] == [
        f"JOB-FAILED cma-es on linear/{c} (smoke, ffr14, budget 6): 1 of 2 job(s) failed, e.g. "
        f"{s0.stem}: RuntimeError: tuner bug (cma.py:12)"
        for c in ("circle", "train")
    ]
    lines, compared = check(results.load_results([copy]), CHECK)  # the same, as lines
    assert lines == [f.line for f in out.failures] and compared == N_ENTRIES


def test_the_summary_counts_each_kind(copy: Path) -> None:
    def train_refused_circle_faulted(d: dict[str, Any]) -> None:
        _refuse(d)
        d["evals"][1]["tuned"]["fault"] = "following error limit on joint 2 at t = 0.310 s"

    _edit(copy, "cma-es", train_refused_circle_faulted)
    out = gate(results.load_results([copy]), CHECK)
    assert out.summary("F") == "check F: 7 of 7 entries compared, 2 failed: 1 refused, 1 faulted"
    assert not out.ok


def test_a_null_metric_without_a_fault_is_not_finite(copy: Path) -> None:
    def null(d: dict[str, Any]) -> None:
        d["evals"][0]["tuned"]["rmse"] = None

    _edit(copy, "cma-es", null)
    (f,) = gate(results.load_results([copy]), CHECK).failures
    assert f.kind == "NOT-FINITE" and f.why.startswith("rmse = None (job smoke__linear__cma-es__")


def test_a_mean_that_overflows_is_not_finite(copy: Path) -> None:
    def huge(d: dict[str, Any]) -> None:
        d["evals"][0]["tuned"]["rmse"] = 1.7e308  # finite; the sum of two is not

    _edit(copy, "cma-es", huge)
    with np.errstate(over="ignore"):
        (f,) = gate(results.load_results([copy]), CHECK).failures
    assert f.kind == "NOT-FINITE" and f.why == "rmse mean = inf"


def test_the_tolerance_is_relative_and_inclusive(tmp_path: Path) -> None:
    jobs = results.load_results([SMOKE])
    now = {
        (e["tuner"], e["condition"]): e["value"] for e in json.loads(CHECK.read_text())["entries"]
    }

    def committed(factor: float, tol: float) -> Path:
        def fn(e: dict[str, Any]) -> None:
            e["value"] = now[(e["tuner"], e["condition"])] * factor
            e["tolerance_pct"] = tol

        return _check_file(tmp_path, fn)

    assert gate(jobs, committed(1.0, 0.0)).ok  # equal to the committed value: passes
    assert gate(jobs, committed(1 / 1.0499, 5.0)).ok  # 4.99 % worse: within 5 %
    out = gate(jobs, committed(1 / 1.0501, 5.0))  # 5.01 % worse: every entry fails
    assert len(out.failures) == N_ENTRIES and {f.kind for f in out.failures} == {"REGRESSION"}


def test_old_check_files_without_robot_or_seeds_still_check(tmp_path: Path) -> None:
    def old(e: dict[str, Any]) -> None:
        del e["robot"], e["seeds"]

    out = gate(results.load_results([SMOKE]), _check_file(tmp_path, old))
    assert out.ok and out.compared == N_ENTRIES


def test_malformed_check_files_are_named(tmp_path: Path) -> None:
    jobs = results.load_results([SMOKE])
    bad = tmp_path / "bad.json"
    for content in (
        {"schema": "something/else", "entries": []},
        {"schema": "ffgym.bench.check/1"},
        [1, 2],
    ):
        bad.write_text(json.dumps(content))
        with pytest.raises(ResultsError, match=f"check file {bad} is not of schema"):
            gate(jobs, bad)

    def no_value(e: dict[str, Any]) -> None:
        del e["value"]

    with pytest.raises(ResultsError, match="malformed entry"):
        gate(jobs, _check_file(tmp_path, no_value))
    for tol in (0.0, 12.5):

        def tolerance(e: dict[str, Any], tol: float = tol) -> None:
            e["tolerance_pct"] = tol

        assert gate(jobs, _check_file(tmp_path, tolerance)).compared == N_ENTRIES
    with pytest.raises(ConfigError, match=r" \(suite, robot, task, tuner and budget must match\)$"):
        gate(jobs, _check_file(tmp_path, lambda e: e.update(budget=7)))
    with pytest.raises(ConfigError, match="no entry for the jobs of this sweep"):  # its robot
        gate(jobs, _check_file(tmp_path, lambda e: e.update(robot="kr6")))


def test_missing_entries_are_listed_and_check_fails_closed_by_default(copy: Path) -> None:
    for f in (copy / "jobs").glob("*__cma-es__*.json"):
        f.unlink()
    jobs = results.load_results([copy])
    names = ("cma-es on linear/circle (smoke, ffr14, budget 6)",) + (
        "cma-es on linear/train (smoke, ffr14, budget 6)",
    )
    assert gate(jobs, CHECK, allow_missing=True).missing == names
    lines, compared = check(jobs, CHECK)
    assert lines == [f"MISSING {n}: no job of this entry is in the run" for n in names]
    assert compared == N_ENTRIES - 2
    assert check(jobs, CHECK, allow_missing=True) == ([], N_ENTRIES - 2)


def test_a_partial_check_of_fewer_seeds_passes(copy: Path) -> None:
    for f in (copy / "jobs").glob("*__s1__*.json"):
        f.unlink()
    assert gate(results.load_results([copy]), CHECK, allow_missing=True).ok


def test_write_check_tolerance_and_conditions(copy: Path, tmp_path: Path) -> None:
    jobs = results.load_results([SMOKE])
    for tol in (-1.0, math.nan, math.inf):
        with pytest.raises(ConfigError, match="--tolerance must be a percentage >= 0, got"):
            write_check(jobs, tmp_path / "c.json", tol)
    assert write_check(jobs, tmp_path / "c.json", 0.0) == N_ENTRIES
    one_seed = [j for j in jobs if j.job.seed == 0]
    assert write_check(one_seed, tmp_path / "c.json", 5.0) == N_ENTRIES
    assert gate(one_seed, tmp_path / "c.json").ok

    def train_faulted(d: dict[str, Any]) -> None:
        d["evals"][0]["tuned"]["fault"] = "following error limit on joint 2 at t = 0.310 s"

    _edit(copy, "cma-es", train_faulted)  # the held-out condition stays committed
    assert write_check(results.load_results([copy]), tmp_path / "c.json", 5.0) == N_ENTRIES - 1
    kept = json.loads((tmp_path / "c.json").read_text())["entries"]
    assert [e["condition"] for e in kept if e["tuner"] == "cma-es"] == ["circle"]
