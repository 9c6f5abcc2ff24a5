"""Blocks of docs/tuners.md on the ILC tuners: the lifted model's prediction error
(``docs/results/ilc-model-error.json``), and on ``flex-ilc`` ("Past the elastic floor") the gear datasheet's
tolerances (``ffgym.config.params``), and from the committed leaderboard jobs the paper tasks
against the best paper method (``paper*``), the held-out paths (``generalization-flex``) and
what a laser tracker buys (``paper-tracker`` against the same tuners' ``paper`` jobs)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ffgym.docfigures.common import Repo, value_range

if TYPE_CHECKING:
    from ffgym.benchmarks.analysis.jobresult import JobResult

TUNER = "flex-ilc"


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def datasheet_block(repo: Repo) -> str:
    """The tolerances of the gear datasheet and how the truth lies around it."""
    from ffgym.config.params import DAMPING_TOLERANCE, STIFFNESS_TOLERANCE

    k, d = STIFFNESS_TOLERANCE, DAMPING_TOLERANCE
    return (
        f"* **Stiffness: +-{_pct(k)}** (`STIFFNESS_TOLERANCE`). Harmonic Drive's engineering "
        'data call their torsional stiffness values K1-K3 "average values determined during '
        f'numerous tests" and give no per-unit bound; +-{_pct(k)} is the band a user plans '
        "with (the linearised value also depends on the load region of the reducer's kinked "
        "torque-torsion curve). Modelled as `true = datasheet * (1 + e)`, `e` normal with a "
        f"standard deviation of half the tolerance ({_pct(k / 2)}), clipped to +-{_pct(k)}.\n"
        f"* **Damping: +-{_pct(d)}** (`DAMPING_TOLERANCE`). Catalogues publish none; the value "
        "is an estimate (a modal damping ratio from tests), so its tolerance is wide: `e` with "
        f"a standard deviation of {_pct(d / 2)}, clipped to +-{_pct(d)}."
    )


def _jobs(repo: Repo, folders: Sequence[str]) -> list[JobResult]:
    from ffgym.benchmarks.analysis import results as res

    dirs = [repo.leaderboard / f for f in folders if (repo.leaderboard / f).is_dir()]
    return [j for j in res.load_results(dirs) if j.ok]


def moonshot_block(repo: Repo) -> str:
    """``tuner_tables moonshot --moonshot flex-ilc`` on the committed paper-suite jobs, and its
    summary."""
    from ffgym.benchmarks.analysis import results as res
    from ffgym.benchmarks.analysis.tuner_tables import moonshot_markdown, moonshot_rows
    from ffgym.benchmarks.harness import PAPER_OBJECTIVE

    dirs = sorted(p for p in repo.leaderboard.glob("paper*") if p.is_dir())
    rows = moonshot_rows(res.load_results(dirs), TUNER, PAPER_OBJECTIVE)
    if not rows:
        return f"(no committed `{TUNER}` jobs of the paper suite)"
    ratio = [w["ratio"] for w in rows]
    reach = [w["reach_max"] for w in rows]
    met = sum(r >= 2.0 for r in ratio)
    mine = [j for j in _jobs(repo, ["paper-new-flex"]) if j.job.tuner == TUNER]
    runs = float(np.mean([j.n_runs for j in mine])) if mine else float("nan")
    txt = (
        f"On {met} of {len(rows)} paper tasks `{TUNER}` ends at least 2x below the best paper "
        f"method ({value_range(ratio, '{:.1f}')}x); on every seed it is below that method's "
        f"final error after {value_range(reach, '{:.0f}')} run(s). Its jobs stop after "
        f"{runs:.0f} runs on average (`patience`)."
    )
    return moonshot_markdown(rows, TUNER) + "\n\n" + txt


def heldout_block(repo: Repo) -> str:
    """Training gain and held-out gains (0 runs on the path) of the generalization suite."""
    jobs = [j for j in _jobs(repo, ["generalization-flex"]) if j.job.tuner == TUNER]
    if not jobs:
        return f"(no committed `{TUNER}` jobs of the generalization suite)"
    metric = "path_max_mm"
    conds: dict[str, list[float]] = {}
    for j in jobs:
        for e in j.evals:
            v = e.improvement_pct[metric]
            conds.setdefault(e.condition, []).append(np.nan if v is None else float(v))
    train = float(np.mean(conds.pop("train")))
    held = {c: float(np.mean(v)) for c, v in conds.items()}
    mean = float(np.mean(list(held.values())))
    head = ["training task", *held, "held-out mean"]
    cells = [f"{train:.1f}", *(f"{v:.1f}" for v in held.values()), f"{mean:.1f}"]
    table = "\n".join(
        ["| " + " | ".join(head) + " |", "|" + "---|" * len(head), "| " + " | ".join(cells) + " |"]
    )
    worst = min(held, key=lambda c: held[c])
    return (
        f"{table}\n\n`{metric}` improvement % over the standard controller, mean of "
        f"{len(jobs)} seeds. The held-out paths keep {100 * mean / train:.0f} % of the training "
        f"gain on average and at least {100 * held[worst] / train:.0f} % on each ({worst})."
    )


def tracker_block(repo: Repo) -> str:
    """Final error per paper task on ``paper`` (encoders only) and ``paper-tracker``, per tuner
    that ran the tracker suite, over the seeds both ran."""
    from ffgym.benchmarks.analysis.tables import objective_metric
    from ffgym.benchmarks.harness.suitefile import PAPER_OBJECTIVE

    trk = _jobs(repo, ["paper-tracker"])
    plain = [j for j in _jobs(repo, ["paper-new", "paper-new-flex"]) if j.job.suite == "paper"]
    tuners = sorted({j.job.tuner for j in trk}, key=lambda t: (t != TUNER, t))
    if not trk:
        return "(no committed jobs of the paper-tracker suite)"
    lines = [
        "| task | metric | tuner | seeds | encoders only | with the tracker | factor |",
        "|---|---|---|---|---|---|---|",
    ]
    factors: dict[str, list[float]] = {t: [] for t in tuners}
    for task, obj in PAPER_OBJECTIVE.items():
        m = objective_metric(obj)
        unit = "mrad" if m == "rmse" else "mm"
        for t in tuners:
            a = {j.job.seed: j for j in plain if j.job.task == task and j.job.tuner == t}
            b = {j.job.seed: j for j in trk if j.job.task == task and j.job.tuner == t}
            seeds = sorted(set(a) & set(b))
            if not seeds:
                continue
            x = float(np.mean([a[s].evals[0].tuned[m] for s in seeds]))
            y = float(np.mean([b[s].evals[0].tuned[m] for s in seeds]))
            factors[t].append(x / y)
            lines.append(
                f"| {task} | {m} | {t} | {len(seeds)} | {x:.4f} {unit} | {y:.4f} {unit} | "
                f"{x / y:.1f}x |"
            )
    txt = "; ".join(f"`{t}` {value_range(f, '{:.1f}')}x" for t, f in factors.items() if f)
    return "\n".join(lines) + f"\n\nWhat the tracker buys (encoders-only error / tracker): {txt}."


def model_error_block(repo: Repo) -> str:
    """``python -m ffgym.benchmarks.experiments.ilc_model_error --json``: the lifted model's
    relative prediction error per motor, per task and plant variant."""
    from ffgym.benchmarks.experiments.ilc_model_error import markdown

    return markdown(repo.load("ilc-model-error")["rows"])
