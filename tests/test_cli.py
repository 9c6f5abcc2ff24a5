"""The command line as a new user meets it: one-line errors with exit code 2, help texts, the
``--feedforward`` flag and its deprecated alias, progress bars on stderr, file permissions."""

from __future__ import annotations

import argparse
import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from ffgym.cli import DELEGATED, HELP, REPRODUCE


def _ffgym(*args: str, pre: str = "", timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """``ffgym ARGS`` in a fresh interpreter; ``pre`` runs first (e.g. to hide a package)."""
    code = f"import sys\n{pre}\nfrom ffgym.cli import main\nsys.exit(main(sys.argv[1:]))"
    return subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=timeout
    )


def _one_line_exit_2(code: int | None, stderr: str, needle: str) -> None:
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert code == 2, (code, stderr)
    assert "Traceback" not in stderr
    assert len(lines) == 1, stderr
    assert needle in lines[0], lines[0]
    assert lines[0].startswith("ffgym: error: ")


# (python run first, argv, what the one line says); a hidden module stays hidden for the
# cases after it, so those come last
BAD_INPUT: list[tuple[str, tuple[str, ...], str]] = [
    ("", ("run", "linear", "--seed", "-1"), "--seed: expected an integer >= 0, got -1"),
    ("", ("run", "linear", "--seed", "x"), "expected an integer, got 'x'"),
    ("", ("run", "linear", "--scenario", "nope"), "--scenario: unknown scenario 'nope'"),
    ("", ("run", "linear", "--feedforward", "nope"), "invalid choice: 'nope'"),
    ("", ("run", "no-such-task"), "unknown task 'no-such-task'"),
    ("", ("bench", "--suite", "smoke", "--out", "x", "--scenario", "nope"), "unknown scenario"),
    ("", ("bench", "--suite", "nope", "--out", "x"), "unknown suite 'nope'"),
    ("", ("bench", "--suite", "smoke", "--out", "x", "--budget", "0"), "integer >= 1"),
    ("", ("iso9283", "--scenario", "nope"), "unknown scenario 'nope'"),
    ("", ("iso9283", "--cycles", "1", "--quiet"), "at least 2 cycles"),
    ("", ("iso9283", "--cycles", "1", "--no-progress"), "at least 2 cycles"),
    ("", ("reproduce", "lange", "--scenario", "nope"), "unknown scenario 'nope'"),
    ("", ("reproduce", "xgboost-ilc", "--scenario", "x"), "unknown scenario 'x'"),
    ("", ("reproduce", "lange", "--stage-runs", "0"), "integer >= 1"),
    ("", ("reproduce", "lange", "--smooth-factor", "0"), "expected a finite number > 0, got 0"),
    ("", ("reproduce", "lange", "--smooth-factor", "nan"), "expected a finite number > 0"),
    ("", ("reproduce", "lange", "--smooth-factor", "x"), "expected a number, got 'x'"),
    ("", ("reproduce", "lange", "--servo", "kv=2"), "FIELD one of velocity_bandwidth_hz"),
    ("", ("reproduce", "lange", "--servo", "kp"), "expected FIELD=VALUE"),
    ("", ("reproduce", "lange", "--servo", "kp=18,0"), "expected a finite number > 0, got 0"),
    ("", ("reproduce", "lange", "--servo", "integral_corner_ratio=1,2"), "takes one number"),
    ("", ("reproduce", "lange", "--servo", "position_vff_gain=1.5"), "within [0, 1], got 1.5"),
    ("", ("reproduce", "lange", "--servo", "position_vff_gain=x"), "expected a number, got 'x'"),
    ("", ("reproduce", "lange", "--speed-scale", "0"), "expected a finite number > 0, got 0"),
    ("", ("reproduce", "lange", "--fir-fit", "--speed-scale", "0.5"), "not available with"),
    ("", ("reproduce", "xgboost-ilc", "--accel", "0"), "expected a finite number > 0, got 0"),
    ("", ("reproduce", "xgboost-ilc", "--lateral-accel", "-5"), "expected a finite number > 0"),
    ("", ("reproduce", "xgboost-ilc", "--tool", "arc=0,0"), "PATH must be linear or circle"),
    ("", ("reproduce", "xgboost-ilc", "--tool", "linear=95,0"), "within +-90 deg, got 95,0"),
    ("", ("reproduce", "xgboost-ilc", "--tool", "circle=5"), "expected PATH=TILT,PITCH"),
    ("", ("reproduce", "pre-compensation", "--seed", "-3"), "integer >= 0"),
    ("", ("reproduce", "xgboost-ilc", "--trees", "0"), "integer >= 1"),
    ("", ("reproduce", "lange", "--plant-seed", "-1"), "--plant-seed: expected an integer >= 0"),
    ("", ("reproduce", "pre-compensation", "--plant-seed", "x"), "expected an integer, got 'x'"),
    ("", ("reproduce", "nope"), "invalid choice: 'nope'"),
    ("", ("train", "sac", "--steps", "0"), "integer >= 1"),
    ("", ("train", "nope"), "invalid choice: 'nope'"),
    ("", ("report", "no-such-dir", "--out", "x"), "no-such-dir"),
    ("", ("nope",), "invalid choice: 'nope'"),
    # without the optional extras (as a plain `pip install ffgym`)
    (
        "sys.modules['stable_baselines3'] = None",
        ("train", "sac", "--steps", "5"),
        "ffgym train needs the Python package 'stable_baselines3', which is not installed: "
        'pip install "ffgym[rl]"',
    ),
    ("sys.modules['xgboost'] = None", ("reproduce", "xgboost-ilc"), 'pip install "ffgym[ml]"'),
]

_BATCH = """
import contextlib, io, json, sys, traceback
from ffgym.cli import main
out = []
for pre, argv in json.loads(sys.argv[1]):
    exec(pre)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except BaseException:
            code = None
            err.write(traceback.format_exc())
    out.append([code, err.getvalue()])
print(json.dumps(out))
"""


@pytest.fixture(scope="module")
def bad_input_results() -> list[tuple[int | None, str]]:
    """Every bad input of :data:`BAD_INPUT` through ``ffgym.cli.main`` in one fresh interpreter
    (one import of the package instead of one per case)."""
    cases = json.dumps([[pre, list(argv)] for pre, argv, _ in BAD_INPUT])
    p = subprocess.run(
        [sys.executable, "-c", _BATCH, cases], capture_output=True, text=True, timeout=600
    )
    assert p.returncode == 0, p.stderr
    return [(c, e) for c, e in json.loads(p.stdout.splitlines()[-1])]


@pytest.mark.parametrize("k", range(len(BAD_INPUT)), ids=[" ".join(c[1]) for c in BAD_INPUT])
def test_bad_input_is_one_line_exit_2(
    bad_input_results: list[tuple[int | None, str]], k: int
) -> None:
    code, stderr = bad_input_results[k]
    _one_line_exit_2(code, stderr, BAD_INPUT[k][2])


def test_the_ffgym_command_prints_one_line_and_exits_2() -> None:
    p = _ffgym("run", "linear", "--seed", "-1")
    _one_line_exit_2(p.returncode, p.stderr, "--seed: expected an integer >= 0, got -1")


def test_help_says_what_each_subcommand_does() -> None:
    p = _ffgym("--help")
    assert p.returncode == 0
    for name in ("tasks", "tuners", "run", "reproduce", "experiment", *DELEGATED):
        assert HELP[name] in " ".join(p.stdout.split()), name
    assert "see `ffgym" not in p.stdout
    assert set(HELP) == {"tasks", "tuners", "run", "reproduce", "experiment", *DELEGATED}


@pytest.mark.parametrize("cmd", [("run", "linear"), ("iso9283",), ("bench",)])
def test_scenario_has_help(cmd: tuple[str, ...]) -> None:
    p = _ffgym(*cmd, "--help")
    assert p.returncode == 0, p.stderr
    assert "--scenario NAME" in p.stdout
    assert "plant scenario: ideal (true plant = nominal model)" in " ".join(p.stdout.split())


def test_every_option_has_help() -> None:
    from ffgym.benchmarks.cli import _bench_parser, _report_parser
    from ffgym.benchmarks.experiments.rl.train import _parser as train_parser
    from ffgym.cli import build_parser

    top = build_parser()
    sub = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    parsers = [sub.choices["run"], sub.choices["tasks"], _bench_parser(), _report_parser()]
    parsers.append(train_parser())
    for parser in parsers:
        for action in parser._actions:
            assert action.help, f"{parser.prog}: {action.option_strings or action.dest} has no help"


def test_reproduce_names_every_paper_command() -> None:
    p = _ffgym("reproduce", "--help")
    assert p.returncode == 0
    for name in REPRODUCE:
        assert name in p.stdout


def test_feedforward_flag_and_deprecated_controller_alias() -> None:
    new = _ffgym("run", "linear", "--feedforward", "none", "--json")
    old = _ffgym("run", "linear", "--controller", "none", "--json")
    assert new.returncode == 0 and old.returncode == 0, (new.stderr, old.stderr)
    a, b = json.loads(new.stdout), json.loads(old.stdout)
    assert a["feedforward"] == b["feedforward"] == "none"
    # "controller" is the controller configuration (rates, gains, interface) of the task
    assert a["controller"] == "siasun" and a["interface"] == "torque+velocity"
    assert a["rmse"] == b["rmse"]
    assert new.stderr.strip() == ""
    warn = [ln for ln in old.stderr.splitlines() if ln.strip()]
    assert warn == ["ffgym run: warning: --controller is deprecated; use --feedforward"]


def test_no_progress_is_a_hidden_alias_of_quiet() -> None:
    p = _ffgym("iso9283", "--help")
    assert "--quiet" in p.stdout and "--no-progress" not in p.stdout  # works, see BAD_INPUT


def test_plot_title_names_task_feedforward_interface_scenario_seed() -> None:
    from ffgym.cell import RobotCell
    from ffgym.plots import run_figure

    rec = RobotCell.make("linear", "ideal").run("none", seed=3)
    fig = run_figure(rec, feedforward="none")
    title = fig.texts[0].get_text() if fig.texts else fig.get_suptitle()
    for word in ("linear", "feedforward none", "torque+velocity", "scenario ideal", "seed 3"):
        assert word in title, title


@pytest.mark.slow  # 15 s for a progress bar (test_quiet_switches_the_bar_off checks the bar)
def test_train_shows_a_progress_bar(tmp_path: Path) -> None:
    # one training path keeps it short (the relative reward measures each path once first)
    p = _ffgym(
        "train", "sac", "--steps", "50", "--tasks", "rl-line-h80-1.2", "--out", str(tmp_path)
    )
    assert p.returncode == 0, p.stderr
    assert "train sac" in p.stderr and "50/50" in p.stderr, p.stderr
    assert (tmp_path / "model.zip").exists()


def test_quiet_switches_the_bar_off(capsys: pytest.CaptureFixture[str]) -> None:
    from ffgym.cliutil import progress

    with progress(3, "demo") as bar:
        bar.update(3)
    assert "demo: 100%" in capsys.readouterr().err
    with progress(3, "demo", quiet=True) as bar:
        bar.update(3)
    assert capsys.readouterr().err == ""


def test_result_files_follow_the_umask(tmp_path: Path) -> None:
    from ffgym.benchmarks.analysis.report import write_check
    from ffgym.benchmarks.analysis.results import atomic_write_text, write_json

    old = os.umask(0o022)
    try:
        write_json(tmp_path / "a.json", {"x": 1})
        atomic_write_text(tmp_path / "sub" / "b.md", "text\n")
        write_check([], tmp_path / "check.json", 5.0)
    finally:
        os.umask(old)
    for f in ("a.json", "sub/b.md", "check.json"):
        assert stat.S_IMODE((tmp_path / f).stat().st_mode) == 0o644, f
    assert not list(tmp_path.glob(".*.tmp"))
    old = os.umask(0o077)
    try:
        write_json(tmp_path / "private.json", {"x": 1})
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "private.json").stat().st_mode) == 0o600


def test_experiment_lists_the_registry_and_runs_one() -> None:
    from ffgym.benchmarks.experiments.registry import EXPERIMENTS

    p = _ffgym("experiment")
    assert p.returncode == 0, p.stderr
    listed = [line.split()[0] for line in p.stdout.splitlines() if line.strip()]
    assert listed == list(EXPERIMENTS)
    for e in EXPERIMENTS.values():  # every entry point resolves to a main(argv)
        assert callable(e.load()), e.name
    p = _ffgym("experiment", "bands", "--papers", "nope")
    assert p.returncode == 2 and "unknown paper" in p.stderr
    p = _ffgym("experiment", "nope")
    assert p.returncode == 2 and "unknown experiment 'nope'" in p.stderr


def test_run_replays_a_recorded_plant_draw() -> None:
    """`ffgym run --plant-seed N` builds the draw N: its truth hash is the one a job records."""
    from ffgym.cell import RobotCell

    p = _ffgym("run", "linear", "--plant-seed", "7", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["plant_seed"] == 7
    assert out["truth_sha256"] == RobotCell.make("linear", plant_seed=7).plant.true.digest()
    assert out["truth_sha256"] != RobotCell.make("linear").plant.true.digest()
