"""Blocks from the committed leaderboard jobs (``leaderboard/results/``): the headline
table, the new tuners against the paper methods and on held-out paths, the RL models and the
black-box harness check."""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import cast

import numpy as np

from ffgym.docfigures.common import Repo, improvements, is_train, not_train, value_range

#: paper method(s) of each paper task in the headline table
HEADLINE_METHODS: dict[str, tuple[str, ...]] = {
    "linear": ("xgboost-ilc",),
    "circle": ("xgboost-ilc",),
    "circle-h40-0.6": ("pre-compensation",),
    "circle-v30-0.6": ("pre-compensation",),
    "circle-v40-0.3": ("pre-compensation",),
    "lange-path1": ("lange-adapted", "lange-commands"),
    "lange-path2": ("lange-adapted", "lange-commands"),
}


HEADLINE_TUNERS: tuple[str, ...] = ("cma-es", "bo", "no-ilc", "twin-ilc")


def leaderboard_block(repo: Repo) -> str:
    """IQM improvement % [95 % CI] of the paper objective on the training task, per paper task,
    for the generic tuners, the paper methods and the new tuners (committed paper-suite jobs)."""
    from ffgym.benchmarks.analysis import results as res
    from ffgym.benchmarks.analysis.stats import stratified_bootstrap_ci
    from ffgym.benchmarks.analysis.tables import objective_metric

    dirs = sorted(p for p in repo.leaderboard.glob("paper*") if p.is_dir())
    # the paper suite's jobs (not paper-tracker's, whose folder matches the pattern too)
    jobs = [j for j in res.load_results(dirs) if j.ok and j.job.suite == "paper"]

    def cell(task: str, tuner: str) -> str:
        js = [j for j in jobs if j.job.task == task and j.job.tuner == tuner]
        if not js:
            return "-"
        om = objective_metric(js[0].job.objective)
        imp = []
        for j in js:
            e = next(e for e in j.evals if e.condition == "train")
            v = e.improvement_pct[om]
            imp.append(np.nan if v is None else float(v))
        ci = stratified_bootstrap_ci(np.asarray(imp))
        runs = int(round(float(np.median([j.n_runs for j in js]))))
        return f"{ci.fmt()} ({runs}; {len(js)} seeds)"

    head = ["task"] + [f"{t}" for t in HEADLINE_TUNERS] + ["paper method"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for task, methods in HEADLINE_METHODS.items():
        paper = ", ".join(f"{m} {cell(task, m)}" for m in methods)
        lines.append(
            f"| {task} | " + " | ".join(cell(task, t) for t in HEADLINE_TUNERS) + f" | {paper} |"
        )
    return "\n".join(lines)


def tuners_block(repo: Repo) -> str:
    """The moonshot against the best paper method (committed ``paper*`` leaderboard jobs,
    ``python -m ffgym.benchmarks.experiments.tuner_tables moonshot``) and the held-out paths (committed
    ``generalization`` and ``heldout`` jobs, ``tuner_tables heldout``)."""
    from ffgym.benchmarks.analysis import results as res
    from ffgym.benchmarks.analysis.tuner_tables import moonshot_rows
    from ffgym.benchmarks.harness import PAPER_OBJECTIVE

    lb = repo.leaderboard
    rows = moonshot_rows(res.load_results(sorted(lb.glob("paper*"))), "twin-ilc", PAPER_OBJECTIVE)
    reach = [w["reach"] for w in rows if np.isfinite(w["reach"])]
    ratio = [w["ratio"] for w in rows]
    above = [w["task"] for w in rows if w["ratio"] < 1.0]
    paper_runs = [w["paper_runs"] for w in rows]
    seeds = sorted({w["seeds"] for w in rows})
    held = [j for j in res.load_results([lb / "heldout"]) if j.ok]
    metric = "path_max_mm"

    def zero(tuner: str) -> float:  # held-out paths, 0 runs on them
        return float(np.mean(improvements(held, metric, tuner, not_train, "generalization")))

    def tuned(tuner: str) -> float:  # runs on the held-out path itself
        return float(np.mean(improvements(held, metric, tuner, is_train, "heldout-tune")))

    def train(tuner: str) -> float:  # the training task lange-path2
        return float(np.mean(improvements(held, metric, tuner, is_train, "generalization")))

    held_seeds = sorted({j.job.seed for j in held})
    txt = (
        f"Measured under the benchmark rules on the leaderboard plant ({'/'.join(map(str, seeds))} "
        "seeds, committed leaderboard results): `twin-ilc` reaches the best paper method's final "
        f"error after {value_range(reach, '{:.0f}')} runs (median over seeds) on {len(reach)} of "
        f"{len(rows)} paper tasks (the paper methods use {value_range(paper_runs, '{:.0f}')} runs), and ends "
        f"{value_range(ratio)}x below it at its budget"
    )
    txt += f" (above it on {', '.join(above)})." if above else "."
    txt += (
        f" On the held-out paths of the `generalization` suite ({len(held_seeds)} seed) the "
        "zero-shot tuner (trained on a digital twin only) gains "
        f"{zero('zero-shot'):.0f} % in maximal path error with 0 runs on them and "
        f"{tuned('zero-shot'):.0f} % after 3 runs; `twin-ilc` {zero('twin-ilc'):.0f} % and "
        f"{tuned('twin-ilc'):.0f} %, keeping {100 * zero('twin-ilc') / train('twin-ilc'):.0f} % "
        "of its training-task gain."
    )
    return txt


def tuners_moonshot_block(repo: Repo) -> str:
    """``python -m ffgym.benchmarks.experiments.tuner_tables moonshot`` on the committed paper-suite jobs."""
    from ffgym.benchmarks.analysis import results as res
    from ffgym.benchmarks.analysis.tuner_tables import moonshot_markdown, moonshot_rows
    from ffgym.benchmarks.harness import PAPER_OBJECTIVE

    dirs = sorted(repo.leaderboard.glob("paper*"))
    return moonshot_markdown(
        moonshot_rows(res.load_results(dirs), "twin-ilc", PAPER_OBJECTIVE), "twin-ilc"
    )


def tuners_heldout_block(repo: Repo) -> str:
    """``python -m ffgym.benchmarks.experiments.tuner_tables heldout`` on the committed held-out jobs."""
    from ffgym.benchmarks.analysis import results as res
    from ffgym.benchmarks.analysis.tuner_tables import heldout_markdown

    jobs = res.load_results([repo.leaderboard / "heldout"])
    return heldout_markdown(jobs, ["zero-shot", "twin-ilc"], 3)


def rl_block(repo: Repo) -> str:
    """Training figures of the committed RL models (their ``meta.json``)."""
    metas = [
        json.loads(p.read_text())
        for p in sorted((repo.root / "ffgym" / "baselines" / "rl" / "models").glob("*/meta.json"))
    ]
    steps = [m["train_steps"] for m in metas]
    wall = [m["wall_s"] / 60.0 for m in metas]
    paths = {len(m["train_tasks"]) for m in metas}
    return (
        f"{len(metas)} committed models, trained for {value_range(steps, '{:.0f}')} env steps each "
        f"(one step = one plant run; {value_range(wall, '{:.1f}')} min per model, "
        f"{sum(wall):.0f} min of wall time for all {len(metas)} on a {metas[0]['cpus']}-core "
        f"machine, from each model's `meta.json`) on {value_range(sorted(paths), '{:.0f}')} training "
        "paths."
    )


def rl_heldout_block(repo: Repo) -> str:
    """``python -m ffgym.benchmarks.experiments.rl.summary`` on the committed ``generalization`` jobs."""
    from ffgym.benchmarks.experiments.rl.summary import summarize

    lb = repo.leaderboard
    return "\n".join(summarize([lb / "generalization-rl", lb / "generalization"]))


def harness_blackbox_block(repo: Repo) -> str:
    """Random search against CMA-ES on the committed ``paper`` suite jobs: IQM improvement %
    [95 % CI] on ``linear`` and over all seven tasks, and P(CMA-ES > random search)."""
    from ffgym.benchmarks.analysis import results as res
    from ffgym.benchmarks.analysis.stats import probability_of_improvement, stratified_bootstrap_ci
    from ffgym.benchmarks.analysis.tables import objective_metric

    jobs = [j for j in res.load_results([repo.leaderboard / "paper"]) if j.ok]
    tasks = list(HEADLINE_METHODS)

    def matrix(tuner: str, on: Sequence[str]) -> np.ndarray:
        cols = []
        for task in on:
            js = sorted(
                (j for j in jobs if j.job.tuner == tuner and j.job.task == task),
                key=lambda j: j.job.seed,
            )
            om = objective_metric(js[0].job.objective)
            cols.append([float(cast(float, j.evals[0].improvement_pct[om])) for j in js])
        return np.asarray(cols, float).T

    lines = ["| task (objective) | random-search | cma-es |", "|---|---|---|"]
    poi = []
    for label, on in (("linear (rmse)", ["linear"]), (f"all {len(tasks)} tasks (IQM)", tasks)):
        rs, cma = matrix("random-search", on), matrix("cma-es", on)
        lines.append(
            f"| {label} | {stratified_bootstrap_ci(rs).fmt()} % | "
            f"{stratified_bootstrap_ci(cma).fmt()} % |"
        )
        poi.append(probability_of_improvement(cma, rs))
    seeds = len({j.job.seed for j in jobs})
    lines.append(
        f"\nP(CMA-ES > random search): {poi[0].fmt(2)} on `linear`, {poi[1].fmt(2)} over all "
        f"tasks ({seeds} seeds)."
    )
    return "\n".join(lines)
