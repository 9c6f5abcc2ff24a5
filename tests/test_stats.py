"""Report statistics on one measurement (issue 23 item 4) and the ranking records (issue 24), on
the committed smoke results and on records derived from them (no job is run)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from ffgym.benchmarks.analysis import ranking, stats, tables
from ffgym.benchmarks.analysis.jobresult import JobResult
from ffgym.benchmarks.analysis.report import write_report
from ffgym.benchmarks.analysis.results import load_results

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "leaderboard" / "results" / "smoke"


@pytest.fixture(scope="module")
def smoke() -> list[JobResult]:
    if not SMOKE.is_dir():
        pytest.skip("no committed smoke results")
    return load_results([SMOKE])


def _of(jobs: list[JobResult], tuner: str) -> list[JobResult]:
    return sorted((j for j in jobs if j.job.tuner == tuner), key=lambda j: j.job.seed)


def test_no_ci_at_one_seed() -> None:
    one = stats.stratified_bootstrap_ci(np.array([14.2]))
    assert one.point == pytest.approx(14.2) and not one.has_ci
    assert one.fmt(1) == "14.2 [n/a]" and "[14.2, 14.2]" not in one.fmt(1)
    two = stats.stratified_bootstrap_ci(np.array([14.2, 15.0]), reps=200)
    assert two.has_ci and two.low <= two.point <= two.high
    p = stats.probability_of_improvement(np.array([2.0]), np.array([1.0]), reps=10)
    assert p.point == 1.0 and p.fmt(2) == "1.00 [n/a]"
    assert stats.Interval(float("nan"), 0, 0).fmt() == "n/a"


def test_trials_to_target_is_measured_against_measured(smoke: list[JobResult]) -> None:
    """Random search's first run is the standard controller: measured against the standard's
    measured evaluation it is no 2 % better (against the true evaluation it looked 12 % better:
    the measured error is lower than the true one)."""
    for j in _of(smoke, "random-search"):
        first = j.trials[0]
        assert first.task == j.job.task and first.measured is not None
        std_meas = tables.standard_measured(j)
        assert std_meas is not None
        scores = tables.training_scores(j)
        assert scores[0] == pytest.approx(first.score)  # the score told = the measured metric
        assert scores[0] > 0.98 * std_meas  # run 1 does not reach -2 %
        assert tables.trials_to_target(j, 0.02) != 1
        e = j.evaluation("train")
        assert e is not None and e.standard["rmse"] > std_meas  # the true error is larger
    # the whole of random search: 0.0 % improvement and not "solved" at -2 % by run 1
    hits = [tables.trials_to_target(j, 0.02) for j in _of(smoke, "random-search")]
    assert all(h is None or h > 1 for h in hits)


def test_training_scores_skip_other_tasks(smoke: list[JobResult]) -> None:
    j = _of(smoke, "cma-es")[0]
    other = replace(j.trials[0], task="circle")
    k = replace(j, trials=(other, *j.trials[1:]))
    s = tables.training_scores(k)
    assert s[0] is None and s[1:] == tables.training_scores(j)[1:]


def test_matrix_and_ranking_of_smoke(smoke: list[JobResult]) -> None:
    m = ranking.matrix(smoke)
    assert m is not None and m.suite == "smoke"
    assert [c.task for c in m.columns] == ["linear"]
    assert {r.tuner for r in m.rows} == {"none", "standard", "random-search", "cma-es"}
    # the top row is the largest improvement of the column, the only one marked best (which
    # tuner it is depends on the committed seeds: the black-box tuners are close at 6 runs)
    scored = {r.tuner: c.imp.point for r in m.rows if (c := r.cells[0]) and c.status == "ok"}
    assert m.rows[0].tuner == max(scored, key=scored.__getitem__) and m.rows[0].best == (True,)
    assert sum(r.best[0] for r in m.rows) == 1 and m.rows[-1].tuner == "none"
    rows = ranking.rank_rows(smoke, "train")
    imps = [r.cell.imp.point for r in rows]
    assert imps == sorted(imps, reverse=True)
    assert rows[0].vs_next is not None and rows[-1].vs_next is None
    assert all(r.standard > 0 and r.tuned > 0 for r in rows)


def test_not_applicable_and_faulted_cells_say_so(smoke: list[JobResult]) -> None:
    def na(j: JobResult) -> JobResult:
        e = j.evaluation("circle")
        assert e is not None
        nulls = {k: None for k in e.improvement_pct}
        gone = replace(
            e, tuned={**nulls, "fault": None}, improvement_pct=nulls, status="n/a", reason="why"
        )
        return replace(j, evals=tuple(gone if x is e else x for x in j.evals))

    jobs = [na(j) if j.job.tuner == "cma-es" else j for j in smoke]
    rows = {r.tuner: r for r in ranking.rank_rows(jobs, "circle")}
    c = rows["cma-es"].cell
    assert c.status == "n/a" and c.reason == "why" and c.not_applicable == 2
    assert list(rows)[-1] == "cma-es"  # rows without a number go last

    def faulted(j: JobResult) -> JobResult:
        e = j.evaluation("train")
        assert e is not None
        bad = replace(
            e,
            tuned={**e.tuned, "rmse": None, "fault": "limit"},
            improvement_pct={**e.improvement_pct, "rmse": None},
        )
        return replace(j, evals=tuple(bad if x is e else x for x in j.evals))

    jobs = [faulted(j) if j.job.tuner == "random-search" else j for j in smoke]
    m = ranking.matrix(jobs)
    assert m is not None
    row = next(r for r in m.rows if r.tuner == "random-search")
    assert row.cells[0] is not None and row.cells[0].status == "faulted"
    assert row.n_ranked == 0 and m.rows[-1].tuner == "random-search"


def test_seed_set_warning_printed_and_in_report(
    smoke: list[JobResult], tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    jobs = [j for j in smoke if not (j.job.tuner == "cma-es" and j.job.seed == 1)]
    (w,) = ranking.seed_warnings(jobs)
    assert "different seed sets" in w and "seeds 0: cma-es" in w
    assert ranking.seed_warnings(smoke) == []
    write_report(jobs, tmp_path / "rep")
    md = (tmp_path / "rep" / "README.md").read_text()
    assert "**Warning:**" in md and "seeds 0: cma-es" in md
    assert "ffgym report: warning:" in capsys.readouterr().err
    # one seed: no CI, "n/a" instead of a repeated point
    assert "[n/a]" in md
    # the report opens with the matrix, and names the measurement of each statistic
    assert md.split("\n## ")[1].startswith("Ranking: the `smoke` suite")
    assert "encoder-measured evaluation" in md and "## Glossary" in md
