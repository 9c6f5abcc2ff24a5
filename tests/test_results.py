"""Job result files and their typed record (:mod:`ffgym.benchmarks.analysis.jobresult`)."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from ffgym.benchmarks.analysis import results
from ffgym.benchmarks.analysis.jobresult import JobResult
from ffgym.errors import ResultsError

ROOT = Path(__file__).resolve().parents[1]
JOB_FILES = sorted((ROOT / "leaderboard" / "results").glob("*/jobs/*.json"))


def _text(d: object) -> str:
    """A job file's bytes as :func:`results.write_json` writes them."""
    return json.dumps(results._clean(d), indent=1, allow_nan=False) + "\n"


@pytest.fixture(scope="module")
def committed() -> list[tuple[Path, dict]]:
    if not JOB_FILES:
        pytest.skip("no committed job results")
    return [(p, json.loads(p.read_text())) for p in JOB_FILES]


def test_every_committed_job_file_round_trips(committed: list[tuple[Path, dict]]) -> None:
    for path, d in committed:
        r = JobResult.from_json(copy.deepcopy(d))
        assert r.to_json() == d, path.name
        assert _text(r.to_json()) == path.read_text(), path.name  # same keys, same order
        assert JobResult.load(path) == r
        assert r.job_id == path.stem and r.schema == results.JOB_SCHEMA


def test_round_trip_covers_every_optional_part(committed: list[tuple[Path, dict]]) -> None:
    """Each optional key present and absent: in the committed files, or made up here (a failed
    job, a refused trial, a job on suite-file tasks)."""
    rs = [JobResult.from_json(d) for _, d in committed]
    assert False in {r.job.tracker is None for r in rs}  # absent: a job file from before it, below
    assert {r.train_runs is None for r in rs} == {True, False}
    assert {r.best_params is None for r in rs} == {True, False}
    assert any(r.tasks_sha256 for r in rs)  # absent: a job file from before the digests, below
    _, d = next((p, d) for p, d in committed if d["trials"])
    made = copy.deepcopy(d)
    made["job"] = {**made["job"], "task_defs": {"mine": {"path": [[0.0, 1.0]]}}}
    made["job"] = {k: made["job"].pop(k) for k in [*d["job"]][:12] + ["task_defs"]} | made["job"]
    t = made["trials"][0]
    del t["measured"]
    t["fault"], t["score"] = "refused: not finite", None
    failed = copy.deepcopy(d)
    failed.update(status="error", error="RuntimeError: boom (x.py:1)", plant=None, evals=[])
    failed.update(objective_source=None, best_params=None)
    old = copy.deepcopy(d)
    old["job"].pop("tracker", None)  # job files written before the tracker option
    old.pop("tasks_sha256", None)  # ... and before the task digests
    assert JobResult.from_json(copy.deepcopy(old)).job.tracker is None
    for x in (made, failed, old):
        r = JobResult.from_json(copy.deepcopy(x))
        assert r.to_json() == x and _text(r.to_json()) == _text(x)
    assert not JobResult.from_json(failed).ok


def test_the_record_is_typed_and_does_not_share_the_dict(
    committed: list[tuple[Path, dict]],
) -> None:
    _, d = committed[0]
    d = copy.deepcopy(d)
    r = JobResult.from_json(d)
    assert r.job.suite == d["job"]["suite"] and r.n_runs == len(r.trials)
    e = r.evaluation("train")
    assert e is not None and e.tuned == d["evals"][0]["tuned"]
    d["evals"][0]["tuned"]["rmse"] = -1.0
    d["job"]["heldout"].append({"name": "x"})
    assert e.tuned["rmse"] != -1.0 and r.to_json() != d
    with pytest.raises(AttributeError):
        r.n_runs = 0  # type: ignore[misc]
    out = r.to_json()
    out["trials"].clear()
    assert r.trials and r.to_json()["trials"]


def test_load_results_gives_the_files_json() -> None:
    dirs = sorted({p.parents[1] for p in JOB_FILES})[:2]
    if not dirs:
        pytest.skip("no committed job results")
    typed = results.load_results(dirs)
    raw = [results.read_json(p) for d in dirs for p in sorted((d / "jobs").glob("*.json"))]
    assert sorted((r.to_json() for r in typed), key=lambda d: d["job"]["job_id"]) == sorted(
        raw, key=lambda d: d["job"]["job_id"]
    )


def test_older_files_are_normalised_as_before(committed: list[tuple[Path, dict]]) -> None:
    """A file from before the robot field ran on ffr14; a legacy (schema 1) file has none of
    the rules' keys and writes none back."""
    _, d = next((p, d) for p, d in committed if d["evals"])
    old = copy.deepcopy(d)
    del old["job"]["robot"]
    for e in old["evals"]:
        del e["robot"]
    r = JobResult.from_json(old)
    assert r.job.robot == "ffr14" and {e.robot for e in r.evals} == {"ffr14"}
    legacy = copy.deepcopy(d)
    legacy["schema"] = results.LEGACY_JOB_SCHEMAS[0]
    for k in ("plant", "objective_source", "n_refused"):
        del legacy[k]
    for k in ("trial_tasks", "plant_salt"):
        del legacy["job"][k]
    for e in legacy["evals"]:
        del e["measured"]
    r = JobResult.from_json(legacy)
    assert r.is_legacy and r.plant is None
    assert r.to_json() == legacy and list(r.to_json()) == list(legacy)


def test_malformed_job_json_is_an_error_naming_it(committed: list[tuple[Path, dict]]) -> None:
    _, d = committed[0]
    for path, change, match in (
        ((), lambda x: x.pop("n_runs"), "lacks field.*n_runs"),
        (("job",), lambda x: x.pop("suite"), "job lacks field.*suite"),
        ((), lambda x: x.update(extra=1), "unknown field.*extra"),
        (("evals", 0), lambda x: x.pop("tuned"), "evaluation 0 lacks field.*tuned"),
        (("trials", 0), lambda x: x.pop("fault"), "trial 0 lacks field.*fault"),
        ((), lambda x: x.update(schema="something/else"), "schema"),
    ):
        bad = copy.deepcopy(d)
        part = bad
        for k in path:
            part = part[k]
        change(part)
        with pytest.raises(ResultsError, match=match):
            JobResult.from_json(bad, "results file F")


def test_write_job_writes_the_record(tmp_path: Path, committed: list[tuple[Path, dict]]) -> None:
    path, d = committed[0]
    shuffled = dict(reversed(list(copy.deepcopy(d).items())))  # a dict in another key order
    p = results.write_job(tmp_path, JobResult.from_json(shuffled))
    assert p.name == path.name and p.read_text() == path.read_text()
    assert JobResult.load(p).to_json() == d and results.finished_ids(tmp_path) == {path.stem}
    misnamed = tmp_path / "other" / "jobs" / "x.json"
    misnamed.parent.mkdir(parents=True)
    misnamed.write_text(path.read_text())
    with pytest.raises(ResultsError, match="not the job its name says"):
        JobResult.load(misnamed)
