"""The report's PNG plots (matplotlib, Agg): per training task the convergence curves, per suite
the ECDFs of trials-to-target, and a heatmap of the headline matrix.

Convergence curves and ECDFs are on the measured motion throughout (the runs' encoder-measured
objective against the standard controller's encoder-measured evaluation,
:func:`~ffgym.benchmarks.analysis.tables.training_scores`); the heatmap shows the matrix's numbers (true
motion, :mod:`~ffgym.benchmarks.analysis.ranking`).
"""

from __future__ import annotations

import warnings
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from ffgym.benchmarks.analysis import stats, tables
from ffgym.benchmarks.analysis.aggregate import TARGETS
from ffgym.benchmarks.analysis.jobresult import JobResult
from ffgym.benchmarks.analysis.ranking import Matrix
from ffgym.benchmarks.analysis.tables import UNITS, objective_metric, tuner_key
from ffgym.config import DEFAULT_ROBOT, robot_label


def convergence_name(suite: str, robot: str, task: str) -> str:
    on = "" if robot == DEFAULT_ROBOT else f"_{robot_label(robot)}"
    return f"convergence_{suite}{on}_{task}.png"


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _convergence(plt: Any, group: list[JobResult], title: str, path: Path) -> bool:
    runners = {
        t: js for (t,), js in tables.group(group, "tuner").items() if any(j.trials for j in js)
    }
    if not runners:
        return False
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for tuner in sorted(runners, key=tuner_key):
        curves = [stats.best_so_far(tables.training_scores(j)) for j in runners[tuner]]
        n = max(len(c) for c in curves)
        m = np.full((len(curves), n), np.nan)
        for i, c in enumerate(curves):
            m[i, : len(c)] = c
            if len(c):  # a job that stopped early keeps its best: the median does not jump
                m[i, len(c) :] = c[-1]
        m[~np.isfinite(m)] = np.nan  # runs before a first training-task score: no curve
        x = np.arange(1, n + 1)
        with warnings.catch_warnings(), np.errstate(invalid="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            med = np.nanmedian(m, axis=0)
            lo, hi = np.nanpercentile(m, 25, axis=0), np.nanpercentile(m, 75, axis=0)
        ax.plot(x, med, label=f"{tuner} ({len(curves)} seeds)")
        ax.fill_between(x, lo, hi, alpha=0.2)
    std = [s for s in map(tables.standard_measured, group) if s is not None]
    if std:
        ax.axhline(float(np.median(std)), color="k", ls="--", lw=0.8, label="standard (eval)")
    om = objective_metric(group[0].job.objective)
    ax.set(
        xlabel="plant runs",
        ylabel=f"best measured {om} so far ({UNITS.get(om, '')})",
        title=title,
    )
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True


def _ecdf(plt: Any, group: list[JobResult], path: Path) -> bool:
    by_tuner = {
        t: js for (t,), js in tables.group(group, "tuner").items() if any(j.trials for j in js)
    }
    if not by_tuner:
        return False
    fig, axes = plt.subplots(1, len(TARGETS), figsize=(3.2 * len(TARGETS), 3), sharey=True)
    for ax, frac in zip(np.atleast_1d(axes), TARGETS):
        for tuner in sorted(by_tuner, key=tuner_key):
            js = by_tuner[tuner]
            hits = [tables.trials_to_target(j, frac) for j in js]
            k, f = stats.ecdf(hits, max(j.job.budget for j in js))
            ax.step(k, f, where="post", label=tuner)
        ax.set(
            xlabel="plant runs", title=f"target: -{frac:.0%} vs standard (measured)", ylim=(0, 1.02)
        )
    np.atleast_1d(axes)[0].set_ylabel("fraction of jobs")
    np.atleast_1d(axes)[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True


def heatmap(mat: Matrix, folder: Path) -> str:
    """Write the matrix as an image (IQM improvement % per tuner and column, the best of a
    column boxed) into ``folder``; its name."""
    plt = _pyplot()
    folder.mkdir(parents=True, exist_ok=True)
    name = f"matrix_{mat.suite}.png"
    v = np.array(
        [[c.imp.point if c is not None else np.nan for c in r.cells] for r in mat.rows], float
    )
    fig, ax = plt.subplots(figsize=(max(4.5, 1.6 + 0.7 * v.shape[1]), 1.6 + 0.3 * v.shape[0]))
    ax.imshow(np.clip(v, -50, 50), cmap="RdYlGn", vmin=-50, vmax=50, aspect="auto")
    for i, r in enumerate(mat.rows):
        for k, c in enumerate(r.cells):
            txt = "-" if c is None else (f"{c.imp.point:.0f}" if c.status == "ok" else c.status)
            ax.text(
                k,
                i,
                txt,
                ha="center",
                va="center",
                fontsize=7,
                weight="bold" if r.best[k] else "normal",
            )
            if r.best[k]:
                ax.add_patch(plt.Rectangle((k - 0.5, i - 0.5), 1, 1, fill=False, lw=1.5))
    ax.set_xticks(
        range(v.shape[1]), [c.label for c in mat.columns], rotation=40, ha="right", fontsize=7
    )
    ax.set_yticks(range(v.shape[0]), [r.tuner for r in mat.rows], fontsize=7)
    ax.set_title(f"{mat.suite} suite: IQM improvement % (boxed: best of a column)", fontsize=8)
    fig.tight_layout()
    fig.savefig(folder / name, dpi=100)
    plt.close(fig)
    return name


def plots(jobs: list[JobResult], folder: Path) -> dict[str, list[str]]:
    """Write the convergence and ECDF plots into ``folder``; their PNG names per suite."""
    plt = _pyplot()
    folder.mkdir(parents=True, exist_ok=True)
    made: dict[str, list[str]] = defaultdict(list)
    ok = tables.ok(jobs)
    for (suite, robot, task), group in sorted(tables.group(ok, "suite", "robot", "task").items()):
        name = convergence_name(suite, robot, task)
        title = f"{suite}: {task}" + ("" if robot == DEFAULT_ROBOT else f" ({robot_label(robot)})")
        if _convergence(plt, group, title, folder / name):
            made[suite].append(name)
    for (suite,), group in sorted(tables.group(ok, "suite").items()):
        name = f"ecdf_{suite}.png"
        if _ecdf(plt, group, folder / name):
            made[suite].append(name)
    return made
