"""The robots' blocks: per-robot calibration (``python -m ffgym.robots.info --calibration``)
and the ``robots`` suite of the leaderboard."""

from __future__ import annotations

from collections.abc import Callable
from typing import cast

import numpy as np

from ffgym.docfigures.common import Repo, fenced, improvements, is_train, value_range


def robots_block(repo: Repo) -> str:
    """Per-robot calibration (``python -m ffgym.robots.info --calibration --json``, committed
    as ``docs/results/robots-calibration.json``) and the ``robots`` suite's pre-compensation
    gains (committed leaderboard jobs)."""
    from ffgym.benchmarks.analysis import results as res

    cal = repo.load("robots-calibration")
    ratios = {
        n: [r["ratio_mean"] for r in rows if "ratio_mean" in r] for n, rows in cal["robots"].items()
    }
    all_jobs = [j for j in res.load_results([repo.leaderboard / "robots"]) if j.ok]

    def gains(tuner: str, cond: Callable[[str], bool]) -> list[float]:
        return improvements(all_jobs, "cart_mean_mm", tuner, cond)

    def other(c: str) -> bool:
        return c.startswith("robot-")

    own = gains("pre-compensation", is_train)
    path = gains("pre-compensation", lambda c: c == "path")
    moved = gains("pre-compensation", other)
    zs_own, zs_moved = gains("zero-shot", is_train), gains("zero-shot", other)
    n_jobs = sum(j.job.tuner == "pre-compensation" for j in all_jobs)
    cal_txt = ", ".join(f"{value_range(v)}x for `{n}`" for n, v in ratios.items() if v)
    txt = (
        "Standard controller, d_mean on the third paper's three circles against the paper's "
        f"standard controller (`python -m ffgym.robots.info --calibration`): {cal_txt}. In the "
        "`robots` suite the third paper's pre-compensation gains "
        f"{value_range(own, '{:.0f}')} % in d_mean on the robot it is tuned on and "
        f"{value_range(path, '{:.0f}')} % on another circle of that robot; moved to another robot "
        f"with its identified loop model it gains between {min(moved):.0f} % and "
        f"{max(moved):.0f} % (negative: the error grows; {n_jobs} jobs per tuner, committed "
        "leaderboard results)."
    )
    if zs_own and zs_moved:
        txt += (
            " The zero-shot tuner, whose network proposes the feedforward from each robot's own "
            f"nominal model, gains {value_range(zs_own, '{:.0f}')} % on the robot it is tuned on and "
            f"between {min(zs_moved):.0f} % and {max(zs_moved):.0f} % on the others."
        )
    return txt


def robots_calibration_block(repo: Repo) -> str:
    """``python -m ffgym.robots.info --calibration`` text, from its committed ``--json``."""
    from ffgym.robots.info import format_calibration

    return fenced(format_calibration(repo.load("robots-calibration")))


def robots_suite_block(repo: Repo) -> str:
    """The ``robots`` suite: IQM over seeds of the d_mean improvement (%) per robot trained on,
    condition evaluated and tuner (committed leaderboard jobs)."""
    from ffgym.benchmarks.analysis import results as res
    from ffgym.benchmarks.analysis.stats import iqm

    jobs = [j for j in res.load_results([repo.leaderboard / "robots"]) if j.ok]
    tuners = ["random-search", "cma-es", "pre-compensation", "zero-shot", "twin-ilc"]
    cells: dict[tuple[str, str], dict[str, list[float]]] = {}
    for j in jobs:
        for e in j.evals:
            key = (j.job.robot, e.condition)
            v = cast(float, e.improvement_pct["cart_mean_mm"])
            cells.setdefault(key, {}).setdefault(j.job.tuner, []).append(float(v))
    seeds = sorted({j.job.seed for j in jobs})
    lines = [
        "| trained on | evaluated on | " + " | ".join(tuners) + " |",
        "|---|---|" + "---|" * len(tuners),
    ]
    for (robot, cond), by in cells.items():
        where = {"train": f"{robot} (train)", "path": f"{robot}, other circle"}.get(
            cond, cond.removeprefix("robot-")
        )
        vals = [f"{iqm(np.asarray(by[t])):.1f}" if t in by else "-" for t in tuners]
        lines.append(f"| {robot} | {where} | " + " | ".join(vals) + " |")
    lines.append(f"\nIQM over seeds {', '.join(map(str, seeds))}.")
    return "\n".join(lines)
