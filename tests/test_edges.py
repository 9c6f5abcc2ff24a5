"""The edges, tried as a new user would: the newcomer's bad-input table of docs/testing.md.

Every row of that table (its ``case`` column) is a check of :data:`CASES` below and every check
is a row (:func:`test_the_table_of_the_docs_is_this_table`), so the page and the tests cannot
drift. A bad input on the command line gives one line (``ffgym: error: ...``) and exit code 2,
in the API a ValueError, before any plant run or job is spent, and nothing is lost; each check
has its positive control (the good input next to the bad one is accepted).
"""

from __future__ import annotations

import dataclasses
import json
import re
import sys
from collections.abc import Callable
from functools import cache
from pathlib import Path

import numpy as np
import pytest

import ffgym
from ffgym.cli import main
from ffgym.errors import ConfigError, TaskError

ROOT = Path(__file__).resolve().parents[1]
TESTING_MD = ROOT / "docs" / "testing.md"


@dataclasses.dataclass(frozen=True)
class Kit:
    """The fixtures a check may need."""

    tmp: Path
    capfd: pytest.CaptureFixture[str]
    monkeypatch: pytest.MonkeyPatch


Check = Callable[[Kit], None]
CASES: dict[str, Check] = {}


def case(name: str) -> Callable[[Check], Check]:
    def register(fn: Check) -> Check:
        CASES[name] = fn
        return fn

    return register


def _one_line_exit_2(kit: Kit, argv: list[str], needle: str) -> None:
    """``ffgym ARGV`` exits 2 with one line on stderr naming ``needle``, nothing on stdout."""
    code = main(argv)
    out, err = kit.capfd.readouterr()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2, (code, out, err)
    assert "Traceback" not in err and len(lines) == 1, err
    assert lines[0].startswith("ffgym: error: ") and needle in lines[0], lines[0]
    assert not out.strip(), out


def _no_job_ran(out: Path) -> None:
    assert not list(out.rglob("*.json")), sorted(out.rglob("*"))


@cache
def _problem() -> ffgym.Problem:
    return ffgym.Problem("linear", budget=3, seed=0)


def _bench(out: Path, *extra: str) -> list[str]:
    return ["bench", "--suite", "smoke", "--seeds", "1", "--budget", "1", "--out", str(out),
            "--quiet", *extra]  # fmt: skip


# --------------------------------------------------------------------------- the API


@case("problem-bad-x")
def _problem_bad_x(kit: Kit) -> None:
    p = _problem()
    x = p.x0
    bad = {
        "nan": np.where(np.arange(x.size) == 1, np.nan, x),
        "inf": np.where(np.arange(x.size) == 0, np.inf, x),
        "short": x[:-1],
        "long": np.append(x, 0.0),
        "text": ["a"] * x.size,
    }
    for what, xb in bad.items():
        used, logged = p.runs_used, len(p.trials)
        with pytest.raises(ValueError, match="parameter"):
            p(xb)
        assert (p.runs_used, len(p.trials)) == (used, logged), what  # no run spent
        with pytest.raises(ValueError, match="parameter"):  # what evaluate says of it
            p.evaluate(xb)
    used = p.runs_used  # the positive control: a good x is one counted run
    score = p(x)
    assert np.isfinite(score) and score < ffgym.trials.FAULT_SCORE
    assert p.runs_used == used + 1


@case("problem-bad-count")
def _problem_bad_count(kit: Kit) -> None:
    for kw, needle in [
        ({"budget": "abc"}, "budget must be an integer >= 1, got 'abc'"),
        ({"budget": 0}, "budget must be an integer >= 1"),
        ({"budget": 2.5}, "budget must be an integer >= 1"),
        ({"budget": True}, "budget must be an integer >= 1"),
        ({"seed": "x"}, "seed must be an integer >= 0"),
        ({"seed": -1}, "seed must be an integer >= 0"),
    ]:
        with pytest.raises(ValueError, match=needle):
            ffgym.Problem("linear", **kw)  # type: ignore[arg-type]
    assert ffgym.Problem("linear", budget=1, seed=2).budget == 1  # the positive control


# --------------------------------------------------------------------------- URDFs


@case("urdf-syntax-error")
def _urdf_syntax_error(kit: Kit) -> None:
    f = kit.tmp / "broken.urdf"
    f.write_text('<robot name="broken"><link name="a">\n<joint')
    _one_line_exit_2(kit, ["run", "linear", "--robot", str(f)], f"{f}: not a readable URDF")
    with pytest.raises(ConfigError, match="not a readable URDF"):
        ffgym.Problem("linear", robot=str(f))
    assert main(["run", "linear", "--robot", "ffr14"]) == 0  # the positive control


def _b1_z1() -> Path:
    """b1-z1 of example-robot-data (the ``test`` extra): a URDF whose base inertia MuJoCo
    rejects."""
    from importlib.metadata import PackageNotFoundError, files

    try:
        found = [f for f in files("example-robot-data") or [] if f.name == "b1-z1.urdf"]
    except PackageNotFoundError:
        found = []
    if not found:
        pytest.skip("example-robot-data is not installed")
    return Path(str(found[0].locate()))


@case("urdf-mujoco-rejects")
def _urdf_mujoco_rejects(kit: Kit) -> None:
    urdf = _b1_z1()
    needle = "MuJoCo cannot compile this URDF: error 'inertia must have positive eigenvalues'"
    _one_line_exit_2(kit, ["run", "linear", "--robot", str(urdf)], needle)
    with pytest.raises(ConfigError, match="MuJoCo cannot compile"):
        ffgym.Problem("linear", robot=str(urdf))


# --------------------------------------------------------------------------- before the sweep


@case("out-is-a-file")
def _out_is_a_file(kit: Kit) -> None:
    f = kit.tmp / "notes.txt"
    f.write_text("mine")
    _one_line_exit_2(kit, _bench(f, "--tuners", "standard"), f"{f} is a file, not a folder")
    results = ROOT / "leaderboard" / "results" / "smoke"  # committed jobs, only read
    needle = f"report folder {f} is a file, not a folder"
    _one_line_exit_2(kit, ["report", str(results), "--out", str(f)], needle)
    with pytest.raises(ConfigError, match="is a file, not a folder"):
        ffgym.bench("smoke", tuners=["standard"], seeds=1, budget=1, out=f)
    assert f.read_text() == "mine"  # nothing lost
    # the positive control: a folder that does not exist yet is made (case bench-summary-*)


@case("tuner-arg-bad-value")
def _tuner_arg_bad_value(kit: Kit) -> None:
    out = kit.tmp / "out"
    for arg, needle in [
        ("cma-es.popsize=abc", "tuner 'cma-es': popsize must be an integer (its default: 8)"),
        ("cma-es.popsize=1", "cma-es: popsize must be >= 2, got 1"),
        ("cma-es.popsiz=4", "tuner 'cma-es' takes no setting(s) popsiz"),
    ]:
        _one_line_exit_2(kit, _bench(out, "--tuners", "cma-es", "--tuner-arg", arg), needle)
        _no_job_ran(out)
    from ffgym.benchmarks.harness import expand, get_suite, validate

    good = expand(get_suite("smoke"), ["cma-es"], 1, 1, tuner_args={"cma-es": {"popsize": 4}})
    validate(good)  # the positive control


@case("rl-model-missing")
def _rl_model_missing(kit: Kit) -> None:
    pytest.importorskip("stable_baselines3")
    out = kit.tmp / "out"
    argv = _bench(out, "--tuners", "sac", "--tuner-arg", "sac.model=nodir")
    _one_line_exit_2(kit, argv, "sac: no trained model at")
    _one_line_exit_2(kit, [*argv, "--isolate"], "sac: no trained model at")
    _no_job_ran(out)


@case("extra-missing")
def _extra_missing(kit: Kit) -> None:
    pytest.importorskip("optuna")  # the positive control needs it
    from ffgym.benchmarks.harness import expand, get_suite, validate

    validate(expand(get_suite("smoke"), ["bo"], 1, 1))
    kit.monkeypatch.setitem(sys.modules, "optuna", None)  # as after a plain `pip install ffgym`
    out = kit.tmp / "out"
    needle = "tuner 'bo' needs the Python package 'optuna', which is not installed"
    _one_line_exit_2(kit, _bench(out, "--tuners", "bo"), needle)
    _no_job_ran(out)


# --------------------------------------------------------------------------- messages


@case("limit-message")
def _limit_message(kit: Kit) -> None:
    from ffgym.cell import RobotCell
    from ffgym.errors import apart
    from ffgym.nominal import NominalModel

    cell = RobotCell.make("linear")
    qd = np.abs(cell.reference.qd).max(axis=0)
    j = int(np.argmax(qd / np.asarray(cell.robot.drives.joint_speed)))
    speeds = list(cell.robot.drives.joint_speed)
    speeds[j] = float(qd[j]) - 1e-4  # just below what the path needs: equal to 2 decimals
    drives = dataclasses.replace(cell.robot.drives, joint_speed=tuple(speeds))
    nominal = NominalModel(dataclasses.replace(cell.robot, drives=drives), cell.nominal.params)
    with pytest.raises(TaskError) as e:
        cell.task.reference(nominal, cell.controller)
    m = re.search(r"speed ([\d.]+) rad/s .* \(limit ([\d.]+)\)", str(e.value))
    assert m is not None, str(e.value)
    assert float(m.group(1)) > float(m.group(2)), str(e.value)
    # the helper every limit message formats with: more digits only where they are needed
    assert apart(0.7, 0.63) == ("0.70", "0.63")
    assert apart(0.62834, 0.62832) == ("0.62834", "0.62832")
    assert apart(1234.5, 1234.4, kind="g") == ("1234.5", "1234.4")
    assert apart(-2.00001, 2.0, 4, "g") == ("-2.00001", "2")


# --------------------------------------------------------------------------- the bench summary

LOUD = """
from ffgym.baselines.fixed import Standard


class Loud(Standard):
    name = "loud"

    def setup(self, ctx):
        print("LOUD-TUNER-PRINT")
        super().setup(ctx)
"""
LONG = "a-tuner-with-a-rather-long-name"


def _summary(kit: Kit, isolate: str) -> None:
    src = kit.tmp / "loud.py"
    src.write_text(LOUD)
    out = kit.tmp / "out"  # does not exist yet: made (the positive control of out-is-a-file)
    assert main(_bench(out, "--tuners", f"{LONG}={src}:Loud,standard", isolate)) == 0
    stdout, stderr = kit.capfd.readouterr()
    assert "LOUD-TUNER-PRINT" not in stdout and "LOUD-TUNER-PRINT" in stderr  # apart, kept
    lines = stdout.splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.startswith("robot "))
    table = lines[head:]
    assert len(table) == 5 and sum(LONG in ln for ln in table) == 2, table
    start = table[0].index("tuner")
    for ln in table[1:]:  # one width; the tuner column where its header is; a space before it
        assert len(ln) == len(table[0]), table
        assert ln[start - 1] == " " and ln[start:].split()[0] in (LONG, "standard"), table


@case("bench-summary-long-name")
def _summary_long_name(kit: Kit) -> None:
    _summary(kit, "--no-isolate")


@case("bench-summary-tuner-prints")
def _summary_tuner_prints(kit: Kit) -> None:
    _summary(kit, "--isolate")  # the tuner in its own process: its prints go to stderr too


# --------------------------------------------------------------------------- the page


@cache
def _matrix() -> object:
    """The matrix of a slice of the committed leaderboard (each cell's bootstrap takes
    seconds): the paper suite's linear and circle for standard and cma-es (which ran the
    generalization suite too, a column group of one column) and xgboost-ilc-loop (only those
    two): rows ranked over 3 and 2 columns (twin-ilc of the generalization suite is a rank of
    that column, no row)."""
    from ffgym.benchmarks.analysis import ranking
    from ffgym.benchmarks.analysis.results import load_results

    r = ROOT / "leaderboard" / "results"
    jobs = load_results([r / "paper", r / "paper-xgboost-ilc", r / "generalization"])
    keep = {
        "paper": ({"linear", "circle"}, {"standard", "cma-es", "xgboost-ilc-loop"}),
        "generalization": ({"lange-path2"}, {"standard", "cma-es", "twin-ilc"}),
    }
    return ranking.matrix(
        [
            j
            for j in jobs
            if j.job.task in keep[j.job.suite][0] and j.job.tuner in keep[j.job.suite][1]
        ]
    )


@case("page-group-header")
def _page_group_header(kit: Kit) -> None:
    from ffgym.benchmarks.analysis.webpage import CSS
    from ffgym.benchmarks.analysis.webpage_rank import matrix_html

    rule = re.search(r"th\.grp\{([^}]*)\}", CSS)
    assert rule is not None
    assert not re.search(r"ellipsis|overflow:hidden|nowrap", rule.group(1)), rule.group(1)
    html = matrix_html(_matrix())  # type: ignore[arg-type]
    groups = re.findall(r'<th colspan="\d+" class="grp" title="([^"]*)">([^<]*)</th>', html)
    assert groups and all(title == text for title, text in groups), groups
    assert "generalization" in {t for t, _ in groups}  # the header the issue saw cut


@case("mean-rank-columns")
def _mean_rank_columns(kit: Kit) -> None:
    from ffgym.benchmarks.analysis.webpage_rank import matrix_html

    m = _matrix()
    rows = [r for r in m.rows if r.n_ranked]  # type: ignore[attr-defined]
    # the case (1.0 over 15 columns above 1.9 over 19): here 1.0 over 2 against 3
    assert [(r.tuner, r.n_ranked) for r in rows][-1] == ("xgboost-ilc-loop", 2)
    assert {r.n_ranked for r in rows} == {3, 2} and rows[-1].mean_rank < rows[0].mean_rank
    assert [r.n_ranked for r in rows] == sorted((r.n_ranked for r in rows), reverse=True)
    for k in {r.ranked_over for r in rows}:  # within a group of the same columns: by rank
        ranks = [r.mean_rank for r in rows if r.ranked_over == k]
        assert ranks == sorted(ranks), (k, ranks)
    keys = [r.ranked_over for r in m.rows]  # type: ignore[attr-defined]
    seen: list[tuple[int, ...]] = []
    for k in keys:  # each group one block of rows
        if not seen or seen[-1] != k:
            assert k not in seen, keys
            seen.append(k)
    for r in m.rows:  # type: ignore[attr-defined]  # ranked over columns it has a number in
        have = {i for i, c in enumerate(r.cells) if c is not None and c.status == "ok"}
        assert set(r.ranked_over) <= have and len(r.ranked_over) == r.n_ranked
    html = matrix_html(m)  # type: ignore[arg-type]
    assert html.count('class="tier"') == len(seen) - 1  # a line above each group but the first


# --------------------------------------------------------------------------- the texts


@case("robots-md-rl-models")
def _robots_md(kit: Kit) -> None:
    models = ROOT / "ffgym" / "baselines" / "rl" / "models"
    trained = {json.loads(f.read_text())["env"]["robot"] for f in models.glob("*/meta.json")}
    text = " ".join((ROOT / "docs" / "robots.md").read_text().split())
    said = re.search(r"the committed RL models \(trained on ([^)]*)\)", text)
    assert said is not None, "docs/robots.md no longer says what the RL models were trained on"
    assert set(re.findall(r"`([^`]+)`", said.group(1))) == trained


@case("tuning-doc-settings")
def _tuning_doc(kit: Kit) -> None:
    import inspect

    import ffgym.tuning
    from ffgym.baselines.blackbox.search import CMAES

    doc = ffgym.tuning.__doc__ or ""
    assert "no arguments" not in doc and "tuner = Class(**settings)" in doc
    assert "popsize" in inspect.signature(CMAES).parameters  # what the line is about


@case("harness-md-ert")
def _harness_ert(kit: Kit) -> None:
    from ffgym.benchmarks.analysis import stats

    text = " ".join((ROOT / "docs" / "harness.md").read_text().split())
    assert "all runs of all jobs / jobs that reached the target" not in text
    said = "the runs of the successful jobs up to the target plus all runs of the others, / jobs"
    assert said in text
    # what the page says, on a known answer: successes at runs 3 and 5, a failure of 10 runs
    assert stats.expected_running_time([3, 5, None], [8, 9, 10]) == (3 + 5 + 10) / 2


# --------------------------------------------------------------------------- the table


def table_cases(text: str) -> list[str]:
    """The ``case`` column of the bad-input table of docs/testing.md, in order."""
    section = text.split("## The edges", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^\| `([a-z0-9-]+)` \|", section, flags=re.M)


def test_the_table_of_the_docs_is_this_table() -> None:
    listed = table_cases(TESTING_MD.read_text())
    assert len(listed) == len(set(listed)), listed
    assert listed == list(CASES), (
        f"docs/testing.md's bad-input table and tests/test_edges.py differ: only in the docs "
        f"{sorted(set(listed) - set(CASES))}, only in the tests {sorted(set(CASES) - set(listed))}"
        " (or in another order)"
    )
    assert len(listed) >= 13  # the newcomer found 13


@pytest.mark.parametrize("name", list(CASES))
def test_a_bad_input(
    name: str, tmp_path: Path, capfd: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    CASES[name](Kit(tmp_path, capfd, monkeypatch))
