"""The leaderboard's ranking, as data: the tuner x task matrix and the per-task ranking tables.

:func:`matrix` is the headline: rows = the tuners of the headline suite (``paper`` when the
results hold it), columns = that suite's training tasks, then the training condition of each
other suite whose jobs have at least the headline's budget and share two or more of its tuners;
a cell is the IQM over seeds of the improvement % of the task's objective on the training task
(true motion, fresh evaluation noise) with its 95 % stratified-bootstrap CI. Another suite's
training condition that repeats a headline task (same robot, task, objective, interface,
scenario, plant salt and budget: the same plants) is no column of its own. A row's mean rank is
over the columns where it and at least one other tuner have a number; mean ranks over different
columns do not compare (1.0 over 15 columns is not better than 1.9 over 19), so the rows are
grouped by the columns they are ranked over (:attr:`MatrixRow.ranked_over`; the most columns
first) and ordered by mean rank within a group. :func:`rank_rows` is one condition of one
training task, every tuner that ran it, best first, with P(X > Y) against the next row down.
:func:`seed_warnings` names the comparisons whose tuners ran different seed sets.

A tuner that ran one task with two budgets (the ``heldout`` sweep's 3-run jobs beside the
30-run ones) is two rows of a ranking table; a matrix cell takes its largest budget. The Markdown
report (:mod:`~ffgym.benchmarks.analysis.report`) and the page (:mod:`~ffgym.benchmarks.analysis.webpage_rank`)
render these records.
"""

from __future__ import annotations

import tomllib
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy import stats as sps

from ffgym.benchmarks import SUITE_DIR
from ffgym.benchmarks.analysis import reference, stats, tables
from ffgym.benchmarks.analysis.aggregate import SuiteStats, suite_stats
from ffgym.benchmarks.analysis.jobresult import JobResult
from ffgym.benchmarks.analysis.stats import Interval
from ffgym.benchmarks.analysis.tables import UNITS, objective_metric, tuner_key
from ffgym.config import DEFAULT_ROBOT, robot_label

OTHER_METRICS = ("rmse", "cart_mean_mm", "cart_max_mm", "path_max_mm")
HEADLINE_SUITE = "paper"  # the matrix's suite when the results hold it

_Group = tuple[str, str, str]  # (suite, robot trained on, training task)


def seed_text(seeds: Iterable[int]) -> str:
    """``0-4``, ``0, 2, 5`` or ``-``: a set of job seeds, short."""
    s = sorted(set(seeds))
    if not s:
        return "-"
    if s == list(range(s[0], s[-1] + 1)) and len(s) > 2:
        return f"{s[0]}-{s[-1]}"
    return ", ".join(map(str, s))


@dataclass(frozen=True)
class Column:
    """One training condition: a task of a suite on a robot, its objective."""

    suite: str
    robot: str
    task: str
    objective: str
    headline: bool  # a task of the headline suite (else another suite's training condition)

    @property
    def metric(self) -> str:
        return objective_metric(self.objective)

    @property
    def unit(self) -> str:
        return UNITS.get(self.metric, "")

    @property
    def where(self) -> str:
        """The task, with the robot when it is not the default one."""
        return self.task + ("" if self.robot == DEFAULT_ROBOT else f" ({robot_label(self.robot)})")

    @property
    def label(self) -> str:
        return self.where if self.headline else f"{self.suite}: {self.where}"


@dataclass(frozen=True)
class Cell:
    """One tuner on one condition: the IQM improvement % over its seeds and what it used."""

    imp: Interval
    seeds: tuple[int, ...]
    runs: str  # mean plant runs per job ("train+tune" for tuners trained beforehand)
    budget: int
    faults: int  # evaluations whose tuned run faulted
    not_applicable: int  # evaluations recorded "n/a" (a held-out condition the tuner cannot serve)
    failed: int  # jobs that failed (no evaluation)
    reason: str | None = None  # why "n/a"
    errors: tuple[tuple[int, float], ...] = ()  # (job seed, tuned error): the oracle ratio's

    @property
    def status(self) -> str:
        """``ok`` (a number), ``n/a``, ``faulted`` or ``failed`` (no number and why)."""
        if np.isfinite(self.imp.point):
            return "ok"
        if self.not_applicable:
            return "n/a"
        if self.faults:
            return "faulted"
        return "failed"

    def note(self) -> str:
        """What beside the number the reader must know ("" if nothing)."""
        parts = []
        if self.failed:
            parts.append(f"{self.failed} failed")
        if self.faults:
            parts.append(f"{self.faults} faulted")
        if self.not_applicable and self.status == "ok":
            parts.append(f"{self.not_applicable} n/a")
        return ", ".join(parts)


def runs_text(jobs: Sequence[JobResult]) -> str:
    """Mean plant runs per job; tuners trained beforehand (RL) show ``train+tune``."""
    if not jobs:
        return "-"
    runs = f"{np.mean([j.n_runs for j in jobs]):.0f}"
    if all(j.train_runs is not None for j in jobs):
        runs = f"{np.mean([j.train_runs for j in jobs]):.0f}+{runs}"
    return runs


def cell(jobs: Sequence[JobResult], condition: str, metric: str) -> Cell:
    """The cell of ``jobs`` (one tuner, one training task, one budget; failed ones included)."""
    ok = tables.ok(jobs)
    evals = [e for e in (j.evaluation(condition) for j in ok) if e is not None]
    na = [e for e in evals if not e.applicable]
    return Cell(
        imp=stats.stratified_bootstrap_ci(tables.values(ok, condition, metric, "imp")),
        seeds=tuple(sorted(j.job.seed for j in ok)),
        runs=runs_text(ok),
        budget=max(j.job.budget for j in jobs),
        faults=sum(1 for e in evals if e.applicable and e.fault),
        not_applicable=len(na),
        failed=len(jobs) - len(ok),
        reason=na[0].reason if na else None,
        errors=tuple(
            (j.job.seed, float(v))
            for j, v in zip(ok, tables.values(ok, condition, metric, "tuned"))
            if np.isfinite(v)
        ),
    )


# --------------------------------------------------------------------------- the matrix


@dataclass(frozen=True)
class MatrixRow:
    tuner: str
    cells: tuple[Cell | None, ...]  # None: the tuner did not run that column
    best: tuple[bool, ...]  # the best number of its column (ties: each)
    mean_rank: float  # nan: no column with a number beside another tuner's
    n_ranked: int  # columns the mean rank is over (those where two or more tuners have one)
    ranked_over: tuple[int, ...] = ()  # those columns' indices: rows compare within one set


@dataclass(frozen=True)
class Matrix:
    suite: str
    columns: tuple[Column, ...]
    rows: tuple[MatrixRow, ...]
    elsewhere: tuple[str, ...]  # tuners of the other columns that did not run the headline suite
    reference: MatrixRow | None = None  # the oracle's row: shown, never ranked


def headline_suite(jobs: Sequence[JobResult]) -> str | None:
    """``paper`` if the results hold it, else the suite with the most jobs (None: no jobs)."""
    suites = [j.job.suite for j in jobs]
    if HEADLINE_SUITE in suites:
        return HEADLINE_SUITE
    return max(sorted(set(suites)), key=suites.count) if suites else None


def _task_order(suite: str) -> dict[str, int]:
    """The entries' order of a shipped suite (its tasks as its file lists them). The suite files
    are data: read here as TOML, so that the analysis needs nothing of the harness."""
    f = SUITE_DIR / f"{suite}.toml"
    if not f.is_file():
        return {}
    entries = tomllib.loads(f.read_text()).get("entries", [])
    return {e["task"]: i for i, e in enumerate(entries)}


def _by_group(jobs: Iterable[JobResult]) -> dict[_Group, list[JobResult]]:
    g: dict[_Group, list[JobResult]] = defaultdict(list)
    for j in jobs:
        g[(j.job.suite, j.job.robot, j.job.task)].append(j)
    return g


def _condition_key(jobs: Sequence[JobResult]) -> tuple[object, ...]:
    """What makes a training condition, the suite aside: another suite's training run with
    the same key as a headline task is the same benchmark (same plants, same numbers)."""
    s = jobs[0].job
    budget = max(j.job.budget for j in jobs)
    tracker = bool(s.tracker)  # None: a file from before the tracker field, i.e. none
    return (s.robot, s.task, s.objective, s.interface, s.scenario, tracker, s.plant_salt, budget)


def _largest_budget(jobs: Sequence[JobResult]) -> list[JobResult]:
    top = max(j.job.budget for j in jobs)
    return [j for j in jobs if j.job.budget == top]


def matrix(jobs: Sequence[JobResult]) -> Matrix | None:
    """The tuner x task matrix of the headline suite (None when there are no jobs); the
    oracle's jobs are no row of it (:func:`build` adds its reference row)."""
    jobs = reference.split(jobs)[0]
    suite = headline_suite(jobs)
    if suite is None:
        return None
    groups = _by_group(jobs)
    head = [g for g in groups if g[0] == suite]
    order = _task_order(suite)
    head.sort(key=lambda g: (order.get(g[2], len(order)), g[2], g[1]))
    tuners = sorted({j.job.tuner for g in head for j in groups[g]}, key=tuner_key)
    min_budget = min(j.job.budget for g in head for j in groups[g])
    extra = []
    same = {_condition_key(groups[g]) for g in head}
    for g in sorted(set(groups) - set(head)):
        ok = tables.ok(groups[g])
        shared = {j.job.tuner for j in ok} & set(tuners)
        if (
            ok
            and len(shared) >= 2
            and max(j.job.budget for j in ok) >= min_budget
            and _condition_key(groups[g]) not in same  # a headline task again: no new column
        ):
            extra.append(g)
    cols = tuple(
        Column(g[0], g[1], g[2], groups[g][0].job.objective, g[0] == suite) for g in head + extra
    )
    cells: dict[str, list[Cell | None]] = {}
    for t in tuners:
        row: list[Cell | None] = []
        for col in cols:
            tj = [j for j in groups[(col.suite, col.robot, col.task)] if j.job.tuner == t]
            row.append(cell(_largest_budget(tj), "train", col.metric) if tj else None)
        cells[t] = row
    ranks: dict[str, list[float]] = defaultdict(list)
    over: dict[str, list[int]] = defaultdict(list)
    best: dict[str, list[bool]] = {t: [False] * len(cols) for t in tuners}
    for k in range(len(cols)):
        have = [(t, x.imp.point) for t in tuners if (x := cells[t][k]) and x.status == "ok"]
        if not have:
            continue
        r = sps.rankdata([-v for _, v in have], method="average")
        top = max(v for _, v in have)
        for (t, v), rank in zip(have, r):
            if len(have) > 1:  # alone in a column is no rank
                ranks[t].append(float(rank))
                over[t].append(k)
            best[t][k] = v == top
    rows = [
        MatrixRow(
            t,
            tuple(cells[t]),
            tuple(best[t]),
            float(np.mean(ranks[t])) if ranks[t] else float("nan"),
            len(ranks[t]),
            tuple(over[t]),
        )
        for t in tuners
    ]
    # a mean rank compares only with those over the same columns: groups of rows, most first
    rows.sort(
        key=lambda r: (
            not r.n_ranked,
            -r.n_ranked,
            r.ranked_over,
            r.mean_rank if r.n_ranked else 0.0,
            tuner_key(r.tuner),
        )
    )
    elsewhere = sorted({j.job.tuner for g in extra for j in groups[g]} - set(tuners), key=tuner_key)
    return Matrix(suite, cols, tuple(rows), tuple(elsewhere))


# --------------------------------------------------------------------------- per-task tables


@dataclass(frozen=True)
class RankRow:
    """One tuner (and budget) on one condition of a training task."""

    tuner: str
    label: str  # the tuner, with its budget when it ran the task with several
    parametrization: str
    cell: Cell
    standard: float  # the standard controller's objective metric, mean over the row's evals
    tuned: float  # the tuned one's (true motion)
    others: tuple[tuple[str, float], ...]  # (metric, IQM improvement %) of the other metrics
    vs_next: Interval | None  # P(this row > the next row with a number); None: last


def conditions(jobs: Sequence[JobResult]) -> list[tuple[str, str, str]]:
    """(condition, evaluated task, robot) of a training task's jobs, training first."""
    seen: dict[str, tuple[str, str, str]] = {}
    for j in tables.ok(jobs):
        for e in j.evals:
            seen.setdefault(e.condition, (e.condition, e.task, e.robot))
    return sorted(seen.values(), key=lambda c: c[0] != "train")


def rank_rows(jobs: Sequence[JobResult], condition: str) -> list[RankRow]:
    """Every (tuner, budget) of one training task's jobs on ``condition``, best first; rows
    without a number (n/a, faulted, failed) last."""
    if not jobs:
        return []
    om = objective_metric(jobs[0].job.objective)
    keyed: dict[tuple[str, int], list[JobResult]] = defaultdict(list)
    for j in jobs:
        keyed[(j.job.tuner, j.job.budget)].append(j)
    budgets: dict[str, set[int]] = defaultdict(set)
    for t, b in keyed:
        budgets[t].add(b)
    rows = []
    for (t, b), tj in keyed.items():
        ok = tables.ok(tj)
        rows.append(
            RankRow(
                tuner=t,
                label=t if len(budgets[t]) == 1 else f"{t} (budget {b})",
                parametrization=str(ok[0].parametrization or "-") if ok else "-",
                cell=cell(tj, condition, om),
                standard=_finite_mean(tables.values(ok, condition, om, "standard")),
                tuned=_finite_mean(tables.values(ok, condition, om, "tuned")),
                others=tuple(
                    (m, stats.iqm(tables.values(ok, condition, m, "imp")))
                    for m in OTHER_METRICS
                    if m != om
                ),
                vs_next=None,
            )
        )
    rows.sort(key=lambda r: (-_or_inf(r.cell.imp.point), tuner_key(r.tuner), r.cell.budget))
    out = []
    for i, r in enumerate(rows):
        nxt = next((s for s in rows[i + 1 :] if s.cell.status == "ok"), None)
        vs = None
        if r.cell.status == "ok" and nxt is not None:
            vs = stats.probability_of_improvement(
                _imps(keyed[(r.tuner, r.cell.budget)], condition, om),
                _imps(keyed[(nxt.tuner, nxt.cell.budget)], condition, om),
            )
        out.append(replace(r, vs_next=vs))
    return out


def _imps(jobs: Sequence[JobResult], condition: str, metric: str) -> np.ndarray:
    return tables.values(tables.ok(jobs), condition, metric, "imp")


def _or_inf(x: float) -> float:
    return x if np.isfinite(x) else -np.inf


def _finite_mean(x: np.ndarray) -> float:
    f = x[np.isfinite(x)]
    return float(f.mean()) if f.size else float("nan")


def groups(jobs: Sequence[JobResult]) -> list[tuple[_Group, list[JobResult]]]:
    """The training tasks of the results, headline suite first, then by suite, robot, task."""
    suite = headline_suite(jobs)
    order = _task_order(suite) if suite else {}
    g = _by_group(jobs)
    return sorted(
        g.items(),
        key=lambda kv: (kv[0][0] != suite, kv[0][0], order.get(kv[0][2], len(order)), kv[0]),
    )


# --------------------------------------------------------------------------- warnings


def seed_warnings(jobs: Sequence[JobResult]) -> list[str]:
    """One line per suite and pattern of training tasks whose tuners (and budgets) ran
    different seed sets: their comparison is not over the same plants."""
    found: dict[tuple[str, str], list[str]] = defaultdict(list)  # (suite, parts) -> tasks
    for (suite, robot, task), gj in groups(jobs):
        sets: dict[tuple[int, ...], list[str]] = defaultdict(list)
        keyed: dict[tuple[str, int], set[int]] = defaultdict(set)
        for j in tables.ok(gj):
            keyed[(j.job.tuner, j.job.budget)].add(j.job.seed)
        multi = {t for t, _ in keyed if sum(1 for u, _ in keyed if u == t) > 1}
        for (t, b), seeds in sorted(keyed.items(), key=lambda kv: tuner_key(kv[0][0])):
            sets[tuple(sorted(seeds))].append(t if t not in multi else f"{t} (budget {b})")
        if len(sets) > 1:
            parts = "; ".join(
                f"seeds {seed_text(s)}: {', '.join(ts)}"
                for s, ts in sorted(sets.items(), key=lambda kv: (-len(kv[0]), kv[0]))
            )
            found[(suite, parts)].append(
                task if robot == DEFAULT_ROBOT else f"{task} on {robot_label(robot)}"
            )
    out = []
    for (suite, parts), where in found.items():
        tasks = where[0] if len(where) == 1 else f"{len(where)} tasks ({', '.join(where)})"
        out.append(f"suite {suite}, {tasks}: tuners compared over different seed sets ({parts})")
    return out


def engine_warnings(jobs: Sequence[JobResult]) -> list[str]:
    """One line if the jobs ran on more than one physics engine release (as their files
    record it): another engine moves every plant number, so the tables mix two plants."""
    engines: dict[str, int] = defaultdict(int)
    for j in jobs:
        if j.plant is not None and j.plant.engine is not None:
            engines[j.plant.engine] += 1
    if len(engines) < 2:
        return []
    counts = ", ".join(f"MuJoCo {e}: {n} jobs" for e, n in sorted(engines.items()))
    return [
        f"these results mix physics engines ({counts}): their numbers differ by the engine, "
        "not only by the tuner; rerun the older jobs on one engine before comparing them"
    ]


# --------------------------------------------------------------------------- everything at once


@dataclass(frozen=True)
class Condition:
    """One evaluation condition of a training task and its ranking."""

    name: str  # "train" or a held-out condition
    task: str  # the task evaluated
    robot: str  # the robot evaluated on
    rows: tuple[RankRow, ...]
    reference: tuple[RankRow, ...] = ()  # the oracle's row (never ranked); empty: none


@dataclass(frozen=True)
class Section:
    """One training task: its conditions' rankings and its failed jobs."""

    suite: str
    robot: str
    task: str
    objective: str
    conditions: tuple[Condition, ...]
    failed: tuple[JobResult, ...]


@dataclass(frozen=True)
class Ranking:
    """What the report and the page show, computed once (bootstraps are not free)."""

    matrix: Matrix | None
    sections: tuple[Section, ...]
    suites: tuple[tuple[str, str, SuiteStats], ...]  # (suite, robot, its across-task stats)
    warnings: tuple[str, ...]
    floor: reference.Floor = reference.Floor({})  # the oracle's errors (the ratio column)


def sections(jobs: Sequence[JobResult], refs: Sequence[JobResult] = ()) -> list[Section]:
    """A section per training task (:func:`groups` order), every condition ranked; ``refs``:
    the oracle's jobs, a reference row of each condition they ran (not ranked)."""
    jobs, more = reference.split(jobs)
    out = []
    by_group = _by_group([*refs, *more])
    for (suite, robot, task), gj in groups(jobs):
        rj = by_group.get((suite, robot, task), [])
        conds = tuple(
            Condition(c, etask, erobot, tuple(rank_rows(gj, c)), tuple(rank_rows(rj, c)))
            for c, etask, erobot in conditions(gj)
        )
        failed = tuple(j for j in gj if not j.ok)
        out.append(Section(suite, robot, task, gj[0].job.objective, conds, failed))
    return out


def _reference_row(mat: Matrix | None, refs: Sequence[JobResult]) -> MatrixRow | None:
    """The oracle's cells of the matrix's columns (its largest budget, as a tuner's)."""
    if mat is None or not refs:
        return None
    g = _by_group(refs)
    cells = tuple(
        cell(_largest_budget(rj), "train", col.metric)
        if (rj := g.get((col.suite, col.robot, col.task)))
        else None
        for col in mat.columns
    )
    if not any(cells):
        return None
    return MatrixRow(reference.REFERENCE, cells, (False,) * len(cells), float("nan"), 0)


def build(jobs: Sequence[JobResult]) -> Ranking:
    """The matrix, a section per training task, the across-task statistics per suite and
    robot, and the seed-set and engine warnings of ``jobs``. The oracle's jobs
    (:mod:`~ffgym.benchmarks.analysis.reference`) are taken out first: a reference row and
    each tuner's ratio to it, never a rank, a statistic or a warning."""
    jobs, refs = reference.split(jobs)
    head = headline_suite(jobs)
    pairs = sorted({(j.job.suite, j.job.robot) for j in jobs}, key=lambda p: (p[0] != head, p))
    suites = tuple((s, r, suite_stats(jobs, s, r)) for s, r in pairs)
    warnings = tuple(seed_warnings(jobs) + engine_warnings(jobs))
    mat = matrix(jobs)
    if mat is not None:
        mat = replace(mat, reference=_reference_row(mat, refs))
    floor = reference.Floor.of(refs)
    return Ranking(mat, tuple(sections(jobs, refs)), suites, warnings, floor)
