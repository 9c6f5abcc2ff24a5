"""Reports of benchmark results: Markdown tables, PNG plots, and the benchmark-CI check.

:func:`write_report` turns job results (one or several results directories, merged) into
``FOLDER/README.md`` plus ``FOLDER/plots/*.png``, from the records of
:func:`ffgym.benchmarks.analysis.ranking.build`:

- first, the tuner x task matrix of the headline suite (``paper`` when present): IQM
  improvement % of each task's objective with its CI and the runs used, the best per column
  marked, tuners grouped by the columns they are ranked over and ordered by mean rank within
  a group, paper methods named; its heatmap ``plots/matrix_*.png``;
- warnings (tuners compared over different seed sets), printed on stderr too;
- per suite (and robot trained on): the IQM over tasks x seeds, COCO's ERT and the solved
  counts per target, P(X > Y) between tuners;
- per training task and evaluation condition, a ranking table, best first: improvement,
  the standard controller's and the tuned absolute error with the unit, runs, seeds, P(X > Y)
  against the next row; n/a, faulted and failed cells say so; the task's convergence plot;
- the ECDF plots, the tuners' descriptions and a glossary.

Which measurement each statistic uses: :data:`ffgym.benchmarks.analysis.glossary.MEASUREMENT`.
:func:`write_report` with ``html=True`` also writes the leaderboard page ``FOLDER/index.html``
(:mod:`ffgym.benchmarks.analysis.webpage`).

:func:`write_check` stores the per-tuner means with a tolerance; :func:`check` compares a new
sweep against such a file (``ffgym bench --check``); both live in :mod:`ffgym.benchmarks.analysis.gate`.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from ffgym.benchmarks.analysis import ranking, reference, reportplots
from ffgym.benchmarks.analysis.aggregate import TARGETS, SuiteStats, ert_text, suite_stats

# the benchmark-CI gate has a module of its own; its names stay importable from here
from ffgym.benchmarks.analysis.gate import check as check
from ffgym.benchmarks.analysis.gate import gate as gate
from ffgym.benchmarks.analysis.gate import write_check as write_check
from ffgym.benchmarks.analysis.glossary import (
    GLOSSARY,
    MEASUREMENT,
    paper_label,
    papers_cited,
    tuner_docs,
)
from ffgym.benchmarks.analysis.jobresult import JobResult, as_results
from ffgym.benchmarks.analysis.ranking import Cell, Matrix, Ranking, RankRow, Section
from ffgym.benchmarks.analysis.results import atomic_write_text, writable_folder

# objective_metric lives in tables; callers from before it moved still import it from here
from ffgym.benchmarks.analysis.tables import UNITS, objective_metric, tuner_key
from ffgym.benchmarks.analysis.webpage import write_html
from ffgym.config import robot_label
from ffgym.errors import ResultsError

HEADLINE = ranking.OTHER_METRICS
_Jobs = Iterable[JobResult]


def _md(head: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + [
        "| " + " | ".join(r) + " |" for r in rows
    ]


def _tuner_md(tuner: str) -> str:
    paper = paper_label(tuner)
    return f"`{tuner}`" + (f" *(paper method: {paper})*" if paper else "")


# --------------------------------------------------------------------------- the matrix


def _matrix_cell(c: Cell | None, best: bool, ratio: str = "") -> str:
    if c is None:
        return "-"
    if c.status != "ok":
        return f"{c.status} ({c.runs} runs)"
    digits = 0 if abs(c.imp.point) >= 100 else 1
    v = f"{c.imp.point:.{digits}f}"
    v = f"**{v}** ★" if best else v
    note = f", {c.note()}" if c.note() else ""
    ratio = f" · {ratio}" if ratio else ""
    return f"{v}<br><sub>{c.imp.fmt_ci(digits)} · {c.runs} runs{note}{ratio}</sub>"


def matrix_ratio(floor: reference.Floor, col: ranking.Column, c: Cell | None) -> str:
    """A matrix cell's ``N× oracle`` (its error over the oracle's, same seeds and budget)."""
    if c is None or c.status != "ok":
        return ""
    key = (col.suite, col.robot, col.task, c.budget, "train")
    return reference.ratio_text(floor.ratio(key, c.errors))


def reference_md(mat: Matrix, floor: reference.Floor) -> list[str]:
    """The oracle's row of the matrix (not ranked) and what it is."""
    r = mat.reference
    if r is None:
        return []
    cells = []
    for col, c in zip(mat.columns, r.cells):
        e = floor.error((col.suite, col.robot, col.task, c.budget, "train")) if c else None
        err = "" if e is None else f"error {e:.4g} {col.unit}"
        cells.append(_matrix_cell(c, False, err))
    return [f"| *{reference.REFERENCE_LABEL}* | not ranked | " + " | ".join(cells) + " |"]


def matrix_lines(
    mat: Matrix, heatmap: str | None = None, floor: reference.Floor | None = None
) -> list[str]:
    """The headline matrix as Markdown (``heatmap``: its PNG's path relative to the report;
    ``floor``: the oracle's errors, its reference row and each cell's ratio to it)."""
    floor = floor or reference.Floor({})
    head = ["tuner", "mean rank (columns)"] + [
        f"{c.label}<br><sub>{c.metric} %</sub>" for c in mat.columns
    ]
    rows = [
        [_tuner_md(r.tuner), f"{r.mean_rank:.1f} ({r.n_ranked})" if r.n_ranked else "-"]
        + [
            _matrix_cell(c, b, matrix_ratio(floor, col, c))
            for col, c, b in zip(mat.columns, r.cells, r.best)
        ]
        for r in mat.rows
    ]
    n_head = sum(c.headline for c in mat.columns)
    lines = [
        f"## Ranking: the `{mat.suite}` suite",
        "",
        f"IQM over seeds of the improvement % of each task's objective against the standard "
        "controller (true motion, fresh evaluation noise), 95 % stratified-bootstrap CI and "
        f"plant runs per job below; ★ best of its column. {n_head} columns of the "
        f"`{mat.suite}` suite's tasks, then {len(mat.columns) - n_head} of other suites' "
        f"training conditions (one that repeats a `{mat.suite}` task on the same plants is not "
        "repeated). A tuner's mean rank is over the columns where it and another tuner have a "
        "number (the count beside it); mean ranks over different columns do not compare, so "
        "the tuners are grouped by those columns (most first) and ordered by mean rank within "
        "a group.",
        *(["", reference.ORACLE_TEXT] if mat.reference is not None else []),
        "",
        *_md(head, rows),
        *reference_md(mat, floor),
    ]
    cited = papers_cited(r.tuner for r in mat.rows)
    if cited:
        lines += ["", "Paper methods:", ""] + [f"- {p}: {c}" for p, c in cited]
    if mat.elsewhere:
        lines += [
            "",
            f"Not in the `{mat.suite}` suite, so not a row (see their tasks below): "
            + ", ".join(f"`{t}`" for t in mat.elsewhere)
            + ".",
        ]
    if heatmap:
        lines += ["", f"![the matrix as a heatmap]({heatmap})"]
    return lines


# --------------------------------------------------------------------------- per task


def _imp_md(r: RankRow) -> str:
    c = r.cell
    if c.status == "ok":
        return c.imp.fmt(1)
    return f"n/a ({c.reason})" if c.status == "n/a" and c.reason else c.status


def _num(x: float, fmt: str = "{:.3f}") -> str:
    return fmt.format(x) if np.isfinite(x) else "-"


def rank_table_lines(
    sec: Section, cond: ranking.Condition, floor: reference.Floor | None = None
) -> list[str]:
    """One condition of one training task, ranked; the oracle's row below (not ranked) and
    each row's error over the oracle's where it ran the condition (``floor``)."""
    floor = floor or reference.Floor({})
    om = objective_metric(sec.objective)
    unit = UNITS.get(om, "")
    where = cond.task if cond.robot == sec.robot else f"{cond.task} on {robot_label(cond.robot)}"
    title = f"train {sec.task} on {robot_label(sec.robot)}"
    if cond.name != "train":
        title += f", evaluated on {cond.name} ({where})"
    rows = cond.rows
    others = [m for m, _ in rows[0].others] if rows else []
    head = ["#", "tuner", f"{om} improvement % IQM [95 % CI]", f"standard {om} ({unit})"]
    head += [f"tuned {om} ({unit})", "runs", "seeds", "P(> next)", "param.", "budget"]
    head += [f"{m} %" for m in others] + ["notes"]
    ref = bool(cond.reference)
    if ref:
        head.insert(5, "÷ oracle")
    body = []
    for i, r in enumerate(rows + cond.reference):
        key = (sec.suite, sec.robot, sec.task, r.cell.budget, cond.name)
        ratio = floor.ratio(key, r.cell.errors) if i < len(rows) else None
        is_ref = i >= len(rows)
        body.append(
            [
                ("ref" if is_ref else str(i + 1)) if r.cell.status == "ok" else "-",
                f"*{reference.REFERENCE_LABEL}*" if is_ref else _tuner_md(r.label),
                _imp_md(r),
                _num(r.standard),
                _num(r.tuned),
                *([_num(ratio, "{:.2f}") if ratio is not None else "-"] if ref else []),
                r.cell.runs,
                f"{len(r.cell.seeds)} ({ranking.seed_text(r.cell.seeds)})",
                r.vs_next.fmt(2) if r.vs_next is not None and not is_ref else "-",
                r.parametrization,
                str(r.cell.budget),
            ]
            + [_num(v, "{:.1f}") for _, v in r.others]
            + [r.cell.note() or "-"]
        )
    return [
        "",
        f"#### {title}",
        "",
        f"Objective `{sec.objective}` ({om}, {unit}), best first. Improvement % = 100 "
        "(standard - tuned) / standard, IQM over seeds; standard and tuned: mean absolute "
        "error over the evaluations; P(> next): P(X > Y) against the next row with a number.",
        "",
        *_md(head, body),
    ]


def section_lines(
    sec: Section, plot: str | None, floor: reference.Floor | None = None
) -> list[str]:
    lines: list[str] = []
    for cond in sec.conditions:
        lines += rank_table_lines(sec, cond, floor)
        if cond.name == "train" and plot:
            lines += ["", f"![convergence, {sec.task}]({plot})"]
    if sec.failed:
        lines += [
            "",
            f"**{len(sec.failed)} job(s) failed** (no numbers, listed so that nothing is "
            "dropped silently):",
            "",
        ]
        lines += [f"- `{j.job_id}`: {j.error}" for j in sec.failed]
    return lines


def suite_tables(jobs: _Jobs, suite: str, robot: str | None = None) -> list[str]:
    """Per training task ranking tables of a suite (of one robot's jobs if ``robot`` is given)."""
    js = [
        j
        for j in as_results(jobs)
        if j.job.suite == suite and (robot is None or j.job.robot == robot)
    ]
    lines: list[str] = []
    for sec in ranking.sections(js):
        lines += section_lines(sec, None)
    return lines


# --------------------------------------------------------------------------- across tasks


def aggregate_lines(suite: str, robot: str | None, st: SuiteStats) -> list[str]:
    """IQM / ERT / solved / probability-of-improvement tables of one suite (and robot)."""
    lines = [
        "",
        f"#### {suite}{'' if robot is None else f' on {robot_label(robot)}'}: all training "
        f"tasks ({len(st.tasks)}), objective improvement %",
        "",
        "IQM over tasks x seeds with a 95 % stratified-bootstrap CI (seeds resampled within "
        "each task; true motion). ERT: COCO expected running time in plant runs to reach the "
        "target on the training task; target -f: a training run's measured objective at "
        "(1 - f) x the standard controller's measured evaluation or below (both encoder "
        "measured); solved: jobs that reached it.",
        "",
    ]
    head = (
        ["tuner", "IQM improvement %"]
        + [f"ERT -{f:.0%}" for f in TARGETS]
        + [f"solved -{f:.0%}" for f in TARGETS]
    )
    rows = [
        [t.tuner, t.imp.fmt(1)] + [ert_text(e) for e in t.ert] + [f"{a}/{n}" for a, n in t.solved]
        for t in st.tuners
    ]
    lines += _md(head, rows)
    if st.poi:
        lines += [
            "",
            "Probability of improvement P(X > Y) on the training task's objective "
            "improvement, averaged over tasks [95 % CI]:",
            "",
        ]
        lines += _md(["X", "Y", "P(X > Y)"], [[a, b, p.fmt(2)] for a, b, p in st.poi])
    return lines


def aggregate_tables(jobs: _Jobs, suite: str, robot: str | None = None) -> list[str]:
    """IQM / ERT / probability-of-improvement tables of a suite (one robot's jobs if given)."""
    return aggregate_lines(suite, robot, suite_stats(as_results(jobs), suite, robot))


# --------------------------------------------------------------------------- words


def tuner_lines(jobs: list[JobResult]) -> list[str]:
    docs = tuner_docs((j.job.tuner, j.job.tuner_path) for j in jobs)
    rows = [[f"`{d.name}`", d.description, d.paper or "-"] for d in docs]
    return ["", "## Tuners", "", *_md(["tuner", "what it does", "paper method of"], rows)]


def glossary_lines() -> list[str]:
    lines = ["", "## Glossary", "", f"**Measurements.** {MEASUREMENT}", ""]
    return lines + [f"- **{term}**: {text}" for term, text in GLOSSARY]


def write_report(
    jobs: _Jobs,
    folder: Path,
    title: str = "ffgym benchmark results",
    sources: list[str] | None = None,
    preamble: str = "",
    html: bool = False,
) -> Path:
    """Write ``folder/README.md`` and ``folder/plots``; ``html``: also the leaderboard page
    ``folder/index.html`` (:mod:`ffgym.benchmarks.analysis.webpage`; job rows link to their files in
    the ``sources`` directories). Warnings go to stderr and into both."""
    folder = writable_folder(folder, "report folder")
    jobs = as_results(jobs)
    if not jobs:
        raise ResultsError("no job results to report")
    rk: Ranking = ranking.build(jobs)
    jobs, refs = reference.split(jobs)  # the oracle: reference rows only (rk has them)
    if not jobs:
        raise ResultsError("no tuner's job results to report (only the oracle reference's)")
    for w in rk.warnings:
        print(f"ffgym report: warning: {w}", file=sys.stderr)
    plots = reportplots.plots(jobs, folder / "plots")
    heat = reportplots.heatmap(rk.matrix, folder / "plots") if rk.matrix else None
    suites = sorted({j.job.suite for j in jobs})
    n_fail = sum(not j.ok for j in jobs)
    lines = [f"# {title}", "", "<!-- generated by `ffgym report`; do not edit by hand -->", ""]
    if rk.matrix is not None:
        lines += matrix_lines(rk.matrix, f"plots/{heat}" if heat else None, rk.floor) + [""]
    if rk.warnings:
        lines += [f"**Warning:** {w}." for w in rk.warnings] + [""]
    if preamble:
        lines += [preamble, ""]
    lines += [
        f"{len(jobs)} jobs ({n_fail} failed) in suite(s) {', '.join(suites)}; tuners "
        f"{', '.join(sorted({j.job.tuner for j in jobs}, key=tuner_key))}"
        + (f"; {len(refs)} jobs of the reference {reference.REFERENCE_LABEL}" if refs else "")
        + f". {MEASUREMENT}"
    ]
    if sources:
        lines += ["", "Results from: " + ", ".join(f"`{s}`" for s in sources)]
    n_legacy = sum(j.is_legacy for j in jobs)
    if n_legacy:
        lines += [
            "",
            f"**{n_legacy} of these jobs predate the benchmark rules** (job schema "
            "`ffgym.bench.job/1`: tuners were told the true motion, the plant was the "
            "scenario's reference draw, metrics covered the whole run); regenerate them with "
            "`ffgym bench` before comparing them with new results.",
        ]
    per_job = [j.changed_definitions for j in jobs]  # each rebuilds its tasks: once per job
    changed = sorted({t for names in per_job for t in names})
    if changed:
        n = sum(bool(names) for names in per_job)
        lines += [
            "",
            f"**{n} of these jobs ran on an earlier definition of their task or controller** "
            f"({', '.join(f'`{t}`' for t in changed)}: the digest in the job file is not "
            "today's definition); rerun them before comparing them with new results.",
        ]
    made = {n for names in plots.values() for n in names}
    for suite in suites:
        lines += ["", f"## Suite `{suite}`"]
        robots = [r for s, r, _ in rk.suites if s == suite]
        for robot in robots:  # one set of tables per robot trained on
            label = f"robot `{robot_label(robot)}`"
            lines += ["", f"### {label} ({suite})"] if len(robots) > 1 else []
            st = next(st for s, r, st in rk.suites if (s, r) == (suite, robot))
            lines += aggregate_lines(suite, robot, st)
            lines += ["", f"### Per task ({suite}, {label})"]
            for sec in rk.sections:
                if (sec.suite, sec.robot) == (suite, robot):
                    name = reportplots.convergence_name(suite, robot, sec.task)
                    plot = f"plots/{name}" if name in made else None
                    lines += section_lines(sec, plot, rk.floor)
        ecdf = [p for p in plots.get(suite, []) if p.startswith("ecdf_")]
        if ecdf:
            lines += ["", f"### Trials to target ({suite})", ""]
            lines += [f"![{p}](plots/{p})" for p in ecdf]
    lines += tuner_lines(jobs) + glossary_lines()
    text = "\n".join(lines) + "\n"
    out = folder / "README.md"
    atomic_write_text(out, text)
    if html:
        write_html(
            jobs,
            folder / "index.html",
            [Path(s) for s in sources or []],
            plots,
            folder / "plots",
            title=title,
            ranked=rk,
        )
    return out
