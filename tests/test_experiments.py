"""Every registered experiment runs: each one's quick mode (``Experiment.quick``, a small run
of the whole command) exits 0 and prints or writes something; ``ffgym experiment`` lists them
all."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from ffgym.benchmarks.experiments.registry import EXPERIMENTS, Experiment
from ffgym.cliutil import EXTRAS

ROOT = Path(__file__).resolve().parents[1]


def _param(e: Experiment) -> object:
    marks = [pytest.mark.slow] if e.quick_is_slow else []
    return pytest.param(e, id=e.name, marks=marks)


def _has_extra(extra: str | None) -> bool:
    return extra is None or all(importlib.util.find_spec(m) for m in EXTRAS[extra])


@pytest.mark.parametrize("exp", [_param(e) for e in EXPERIMENTS.values()])
def test_every_registered_experiment_runs_quick(
    exp: Experiment,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    if not _has_extra(exp.extra):
        pytest.skip(f"needs the {exp.extra} extra")
    monkeypatch.chdir(ROOT)  # quick runs may read committed results by their repository path
    code = exp.load()(exp.quick_argv(str(tmp_path)))
    out, err = capsys.readouterr()
    assert code == 0, out + err
    assert (out + err).strip() or any(tmp_path.iterdir()), f"{exp.name} left no output"


def test_every_experiment_declares_a_quick_run() -> None:
    assert all(e.quick for e in EXPERIMENTS.values())


def test_ffgym_experiment_lists_every_experiment(capsys: pytest.CaptureFixture[str]) -> None:
    from ffgym.cli import main

    assert main(["experiment"]) == 0
    names = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert names == list(EXPERIMENTS)
    assert {"orientation", "placement"} <= set(names)


def test_a_study_runs_its_jobs_resumes_and_tables_their_records(tmp_path: Path) -> None:
    """The declarative form: a study's jobs run once into the folder (a rerun resumes, runs
    nothing) and its table gets exactly its jobs' records."""
    from ffgym.benchmarks.harness import Study, expand, get_suite, run_study

    jobs = tuple(expand(get_suite("smoke"), ["standard"], seeds=1, budget=1, tasks=["linear"]))
    seen: list[list[str]] = []

    def table(records) -> str:  # type: ignore[no-untyped-def]
        seen.append([r.job_id for r in records])
        return f"{len(records)} jobs, {sum(r.ok for r in records)} ok"

    study = Study("tiny", jobs, table)
    assert run_study(study, tmp_path) == "1 jobs, 1 ok"
    mtime = next((tmp_path / "jobs").glob("*.json")).stat().st_mtime_ns
    assert run_study(study, tmp_path) == "1 jobs, 1 ok"
    assert next((tmp_path / "jobs").glob("*.json")).stat().st_mtime_ns == mtime  # resumed
    assert seen == [[jobs[0].job_id]] * 2
