"""The oracle reference (ffgym.benchmarks.experiments.oracle): no tuner anyone can select, a
reference row of the report that is never ranked, and at or below flex-ilc on the same job."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from ffgym.baselines.registry import TUNERS, known_tuners, tuner_class
from ffgym.benchmarks import harness
from ffgym.benchmarks.analysis import ranking, reference
from ffgym.benchmarks.analysis.jobresult import JobResult
from ffgym.benchmarks.analysis.report import write_report
from ffgym.benchmarks.experiments.oracle import NOT_A_TUNER, Oracle, oracle_jobs
from ffgym.errors import ConfigError

BUDGET = 4  # plant runs: enough for the ILC to move, cheap on the linear task


def test_oracle_is_no_tuner() -> None:
    assert "oracle" not in TUNERS and "oracle" not in known_tuners()
    with pytest.raises(ConfigError, match="reference, not a tuner"):
        tuner_class("oracle")
    with pytest.raises(ConfigError, match="reference, not a tuner"):  # ffgym bench --tuners oracle
        harness.expand(harness.get_suite("smoke"), tuners=["oracle"])


@pytest.fixture(scope="module")
def jobs() -> dict[str, dict[str, Any]]:
    """flex-ilc and the oracle on the paper suite's linear task, seed 0, the same budget."""
    spec = oracle_jobs("paper", ["linear"], 1, BUDGET)[0]
    flex = harness.expand(
        harness.get_suite("paper"), tuners=["flex-ilc"], seeds=1, budget=BUDGET, tasks=["linear"]
    )[0]
    assert (spec.seed, spec.budget, spec.task) == (flex.seed, flex.budget, flex.task)
    return {
        "oracle": harness.run_job(spec, reference=Oracle).to_json(),
        "flex-ilc": harness.run_job(flex).to_json(),
    }


def test_oracle_at_or_below_flex_ilc(jobs: dict[str, dict[str, Any]]) -> None:
    orc, flex = jobs["oracle"], jobs["flex-ilc"]
    assert orc["status"] == "ok" and flex["status"] == "ok"
    assert orc["reference"] is True and "reference" not in flex
    assert orc["n_runs"] == BUDGET and flex["n_runs"] <= BUDGET  # the oracle: the whole budget
    # the same plant and evaluation noise: the paired standard runs are identical
    assert orc["plant"]["draw"] == flex["plant"]["draw"]
    assert orc["evals"][0]["standard"]["rmse"] == flex["evals"][0]["standard"]["rmse"]
    assert orc["evals"][0]["tuned"]["rmse"] <= flex["evals"][0]["tuned"]["rmse"]


def test_oracle_refuses_to_run_as_a_tuner() -> None:
    """Given to a job by its class path, nobody hands it the truth: the job fails, one line."""
    spec = oracle_jobs("paper", ["linear"], 1, 1)[0]
    out = harness.run_job(spec).to_json()  # no reference: the harness treats it as any tuner
    assert out["status"] == "error" and NOT_A_TUNER in out["error"]
    assert "reference" not in out


def test_report_shows_the_oracle_unranked(jobs: dict[str, dict[str, Any]], tmp_path: Path) -> None:
    results = [JobResult.from_json(j) for j in jobs.values()]
    rk = ranking.build(results)
    assert rk.matrix is not None
    assert [r.tuner for r in rk.matrix.rows] == ["flex-ilc"]  # the oracle is no row
    assert rk.matrix.reference is not None and rk.matrix.reference.n_ranked == 0
    cond = rk.sections[0].conditions[0]
    assert [r.tuner for r in cond.rows] == ["flex-ilc"]
    assert [r.tuner for r in cond.reference] == ["oracle"]
    assert all(s.tuners and all(t.tuner != "oracle" for t in s.tuners) for *_, s in rk.suites)
    # the ratio is the tuner's error over the oracle's on the same seed
    key = ("paper", rk.sections[0].robot, "linear", BUDGET, "train")
    want = (
        jobs["flex-ilc"]["evals"][0]["tuned"]["rmse"] / jobs["oracle"]["evals"][0]["tuned"]["rmse"]
    )
    got = rk.floor.ratio(key, cond.rows[0].cell.errors)
    assert got == pytest.approx(want)
    text = write_report(results, tmp_path, html=True).read_text()
    assert reference.REFERENCE_LABEL in text and "not ranked" in text
    assert f"{want:.1f}× oracle" in text and "÷ oracle" in text
    page = (tmp_path / "index.html").read_text()
    assert reference.REFERENCE_LABEL in page and f"{want:.1f}× oracle" in page
