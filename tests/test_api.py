"""The Python API (ffgym.api): Problem as one job with the caller as tuner, bench in one call,
the Optuna example of docs/api.md, and that `import ffgym` stays light."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import ffgym
from ffgym.benchmarks import harness
from ffgym.benchmarks.harness.suites import JobSpec
from ffgym.errors import FFGymError

ROOT = Path(__file__).resolve().parents[1]


def test_problem_scores_three_runs_and_refuses_a_fourth() -> None:
    p = ffgym.Problem("linear", budget=3)
    lo, hi = p.bounds
    assert p.dim == len(p.x0) == len(lo) == len(hi) == len(p.names) and p.dim > 0
    assert np.all(lo <= p.x0) and np.all(p.x0 <= hi)
    scores = [p(p.x0) for _ in range(3)]
    assert all(np.isfinite(s) and s > 0 for s in scores)
    assert len(set(scores)) == 3  # every run draws fresh noise
    assert p.runs_used == 3 and len(p.trials) == 3
    with pytest.raises(ffgym.BudgetExhausted, match="budget of 3 plant runs") as e:
        p(p.x0)
    assert isinstance(e.value, FFGymError) and p.runs_used == 3


def test_problem_is_the_harness_job_bit_for_bit() -> None:
    """p(x0) is the first trial of a random-search job with the same seed (its first run is
    the default), and p.evaluate(x0) is that job's training evaluation."""
    r = harness.run_job(JobSpec("t", "linear", "random-search", 0, 1, "rmse")).to_json()
    p = ffgym.Problem("linear", budget=1, seed=0)
    assert p(p.x0) == r["trials"][0]["score"]
    ev = p.evaluate(p.x0)
    train = r["evals"][0]
    for k in ("tuned", "standard", "improvement_pct", "measured", "seed"):
        assert ev[k] == train[k], k
    assert ev["tuned"]["rmse"] != ev["measured"]["tuned"]["rmse"]  # true vs encoders
    assert p.evaluate(p.x0)["seed"] != ev["seed"]  # each evaluation: fresh noise


def test_problem_bad_input_is_one_line() -> None:
    for kw, needle in (
        ({"task": "nope"}, "unknown task 'nope'"),
        ({"task": "linear", "objective": "rmsee"}, "rmsee"),
        ({"task": "linear", "budget": 0}, "budget must be an integer >= 1"),
    ):
        with pytest.raises(FFGymError, match=needle) as e:
            ffgym.Problem(**kw)  # type: ignore[arg-type]
        assert "\n" not in str(e.value)


def test_bench_returns_the_summary(tmp_path: Path) -> None:
    df = ffgym.bench(
        "smoke",
        tuners=["standard", {"name": "rs", "tuner": "random-search", "args": {"sigma": 0.05}}],
        seeds=1,
        budget=2,
        out=tmp_path / "res",
    )
    assert isinstance(df, pd.DataFrame)
    assert sorted(df["tuner"].unique()) == ["rs", "standard"]
    assert set(df["condition"]) == {"train", "circle"} and len(df) == 4
    assert {"imp_rmse", "rmse", "std_rmse", "meas_rmse"} <= set(df.columns)
    assert (tmp_path / "res" / "summary.csv").is_file()
    assert len(list((tmp_path / "res" / "jobs").glob("*.json"))) == 2


def _optuna_example() -> str:
    text = (ROOT / "docs" / "api.md").read_text()
    m = re.search(r"<!-- example: optuna -->\s*```python\n(.*?)```", text, re.S)
    assert m, "docs/api.md lost its Optuna example"
    return m.group(1)


def test_the_optuna_example_of_the_docs_runs(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("optuna")
    code = _optuna_example()
    assert "budget=30" in code
    exec(compile(code.replace("budget=30", "budget=3"), "docs/api.md", "exec"), {})
    out = capsys.readouterr().out
    assert "runs 3" in out and "improvement" in out


def test_import_ffgym_stays_light() -> None:
    code = "import sys, ffgym; print('ffgym.benchmarks.harness.sweep' in sys.modules, ffgym.bench)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    light, _ = r.stdout.split(" ", 1)
    assert light == "False" and "function bench" in r.stdout
    with pytest.raises(AttributeError):
        _ = ffgym.no_such_thing  # type: ignore[attr-defined]
