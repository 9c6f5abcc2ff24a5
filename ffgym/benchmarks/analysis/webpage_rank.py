"""The ranking sections of the leaderboard page (:mod:`~ffgym.benchmarks.analysis.webpage`), as HTML:
the tuner x task matrix (``<table id="matrix">``, the page's first table), the per-task
ranking tables with their convergence plots, the across-task ERT and P(X > Y) tables, the
tuners' descriptions and the glossary. The records come from
:func:`ffgym.benchmarks.analysis.ranking.build`."""

from __future__ import annotations

import base64
import html
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ffgym.benchmarks.analysis import ranking, reference
from ffgym.benchmarks.analysis.aggregate import TARGETS, SuiteStats, ert_text
from ffgym.benchmarks.analysis.glossary import (
    GLOSSARY,
    MEASUREMENT,
    PAPER_METHODS,
    TunerDoc,
    paper_label,
    papers_cited,
)
from ffgym.benchmarks.analysis.ranking import Cell, Column, Matrix, RankRow, Section
from ffgym.benchmarks.analysis.reportplots import convergence_name
from ffgym.benchmarks.analysis.tables import UNITS, objective_metric
from ffgym.config import DEFAULT_ROBOT, robot_label
from ffgym.papers import PAPERS

FULL_COLOUR_PCT = 50.0  # |improvement| at which a matrix cell's colour is saturated


def esc(x: object) -> str:
    return html.escape(str(x), quote=True)


def colour(v: float) -> str:
    """Background of a cell of improvement ``v`` %: green above 0, red below, white at 0."""
    if not np.isfinite(v):
        return "#f2f2f2"
    a = min(abs(v) / FULL_COLOUR_PCT, 1.0)
    light = 97 - 35 * a
    return f"hsl({120 if v > 0 else 0},55%,{light:.0f}%)"


def _tuner(tuner: str) -> str:
    paper = paper_label(tuner)
    tag = ""
    if paper:
        cite = PAPERS[PAPER_METHODS[tuner][0]]
        tag = f' <span class="paper" title="paper method: {esc(cite)}">{esc(paper)}</span>'
    return f'<a href="#tuner-{esc(tuner)}">{esc(tuner)}</a>{tag}'


def _cell_title(c: Cell) -> str:
    return (
        f"IQM {c.imp.point:.2f} % {c.imp.fmt_ci(2)}; seeds {ranking.seed_text(c.seeds)}; "
        f"{c.runs} plant runs per job; budget {c.budget}" + (f"; {c.note()}" if c.note() else "")
    )


def _matrix_td(c: Cell | None, best: bool, ratio: str = "") -> str:
    if c is None:
        return '<td class="none" title="not run">-</td>'
    if c.status != "ok":
        why = f" ({c.reason})" if c.reason else ""
        return f'<td class="status" title="{esc(c.status + why)}">{esc(c.status)}</td>'
    mark = '<span class="star" aria-label="best">★</span>' if best else ""
    note = f'<div class="ci">{esc(c.note())}</div>' if c.note() else ""
    note += f'<div class="ci oracle">{esc(ratio)}</div>' if ratio else ""
    digits = 0 if abs(c.imp.point) >= 100 else 1  # keeps -2491 [-2601, -2442] narrow
    return (
        f'<td class="{"best" if best else "val"}" data-v="{c.imp.point!r}" '
        f'style="background:{colour(c.imp.point)}" title="{esc(_cell_title(c))}">'
        f'{mark}<span class="v">{c.imp.point:.{digits}f}</span> '
        f'<span class="runs" title="plant runs per job">{esc(c.runs)}</span>'
        f'<div class="ci">{esc(c.imp.fmt_ci(digits))}</div>{note}</td>'
    )


def _ratio(floor: reference.Floor, col: Column, c: Cell | None) -> str:
    """A cell's ``N× oracle`` (its error over the oracle's, same seeds and budget)."""
    if c is None or c.status != "ok":
        return ""
    key = (col.suite, col.robot, col.task, c.budget, "train")
    return reference.ratio_text(floor.ratio(key, c.errors))


def _reference_tr(mat: Matrix, floor: reference.Floor) -> str:
    """The oracle's row: its cells and errors, no rank."""
    r = mat.reference
    if r is None:
        return ""
    tds = []
    for col, c in zip(mat.columns, r.cells):
        e = floor.error((col.suite, col.robot, col.task, c.budget, "train")) if c else None
        tds.append(_matrix_td(c, False, "" if e is None else f"error {e:.4g} {col.unit}"))
    return (
        f'<tr class="reference" data-tuner="{esc(r.tuner)}"><th class="rowhead">'
        f"<i>{esc(reference.REFERENCE_LABEL)}</i></th><td>not ranked</td>" + "".join(tds) + "</tr>"
    )


def matrix_html(mat: Matrix, floor: reference.Floor | None = None) -> str:
    floor = floor or reference.Floor({})
    groups: list[tuple[str, int]] = []
    for c in mat.columns:
        name = f"{c.suite} suite" if c.headline else c.suite
        if groups and groups[-1][0] == name:
            groups[-1] = (name, groups[-1][1] + 1)
        else:
            groups.append((name, 1))
    top = (
        '<th rowspan="2">tuner</th><th rowspan="2" title="mean rank over the columns the '
        "tuner and another have a number in (that many columns); compared within a group of "
        'rows ranked over the same columns">mean rank</th>'
        + "".join(
            f'<th colspan="{n}" class="grp" title="{esc(g)}">{esc(g)}</th>' for g, n in groups
        )
    )
    sub = "".join(
        f'<th title="{esc(c.suite)}: {esc(c.where)}, objective {esc(c.objective)}">'
        f'{esc(c.where)}<div class="ci">{esc(c.metric).replace("_", "_<wbr>")} %</div></th>'
        for c in mat.columns
    )
    body = []
    for i, r in enumerate(mat.rows):
        rank = f"{r.mean_rank:.1f} ({r.n_ranked})" if r.n_ranked else "-"
        # a line where the columns ranked over change: mean ranks compare within a group
        tier = ' class="tier"' if i and r.ranked_over != mat.rows[i - 1].ranked_over else ""
        body.append(
            f'<tr data-tuner="{esc(r.tuner)}"{tier}><th class="rowhead">{_tuner(r.tuner)}</th>'
            f'<td data-v="{r.mean_rank!r}">{rank}</td>'
            + "".join(
                _matrix_td(c, b, _ratio(floor, col, c))
                for col, c, b in zip(mat.columns, r.cells, r.best)
            )
            + "</tr>"
        )
    body.append(_reference_tr(mat, floor))
    n_head = sum(c.headline for c in mat.columns)
    cited = papers_cited(r.tuner for r in mat.rows)
    out = [
        f'<h2 id="ranking">Ranking: the {esc(mat.suite)} suite</h2>',
        '<div class="wide"><table id="matrix" class="matrix"><colgroup><col class="c-tuner">'
        f'<col class="c-rank"></colgroup><thead><tr>{top}</tr><tr>{sub}</tr></thead><tbody>',
        *body,
        "</tbody></table></div>",
        f'<p class="legend">Cells: IQM over seeds of the improvement % of the task\'s objective '
        "against the standard controller (true motion, fresh evaluation noise), plant runs per "
        "job beside it, 95 % stratified-bootstrap CI below (hover for seeds and budget); "
        f"green: error reduced, red: increased (full colour at ±{FULL_COLOUR_PCT:.0f} %); "
        f"★ best of its column. {n_head} columns of the {esc(mat.suite)} suite's tasks, then "
        f"{len(mat.columns) - n_head} of other suites' training conditions (one that repeats a "
        f"{esc(mat.suite)} task on the same plants is not repeated). A tuner's mean rank is "
        "over the columns where it and another tuner have a number (the count beside it); mean "
        "ranks over different columns do not compare, so the tuners are grouped by those "
        "columns (most first, a line between groups) and ordered by mean rank within a group; a "
        "badge names the paper of a paper method (hover for the citation).</p>",
    ]
    if mat.reference is not None:
        out.append(f'<p class="legend">{esc(reference.ORACLE_TEXT)}</p>')
    if cited:
        out.append(
            '<ul class="legend">'
            + "".join(f"<li><b>{esc(p)}</b>: {esc(c)}</li>" for p, c in cited)
            + "</ul>"
        )
    if mat.elsewhere:
        out.append(
            f'<p class="legend">Not in the {esc(mat.suite)} suite, so not a row (their tasks '
            "are ranked below): " + ", ".join(esc(t) for t in mat.elsewhere) + ".</p>"
        )
    return "\n".join(out)


# --------------------------------------------------------------------------- per task


def _num(x: float) -> str:
    return f"{x:.4g}" if np.isfinite(x) else "-"


def _rank_tr(i: int, r: RankRow, ratio: str | None = None, ref: bool = False) -> str:
    """One row; ``ratio``: its ÷ oracle cell (None: the table has no such column); ``ref``:
    the oracle's row (no rank)."""
    c = r.cell
    if c.status == "ok":
        imp = (
            f'<td data-v="{c.imp.point!r}" style="background:{colour(c.imp.point)}">'
            f'{c.imp.point:.1f} <span class="ci">{esc(c.imp.fmt_ci(1))}</span></td>'
        )
    else:
        why = f": {c.reason}" if c.reason else ""
        imp = f'<td class="status">{esc(c.status + why)}</td>'
    vs = r.vs_next.fmt(2) if r.vs_next is not None and not ref else "-"
    rank = ("ref" if ref else str(i + 1)) if c.status == "ok" else "-"
    name = f"<i>{esc(reference.REFERENCE_LABEL)}</i>" if ref else _tuner(r.tuner)
    div = "" if ratio is None else f"<td>{esc(ratio)}</td>"
    cls = ' class="reference"' if ref else ""
    return (
        f'<tr{cls} data-tuner="{esc(r.tuner)}"><td>{rank}</td>'
        f"<td>{name}{esc(r.label[len(r.tuner) :])}</td>{imp}"
        f'<td data-v="{r.standard!r}">{_num(r.standard)}</td>'
        f'<td data-v="{r.tuned!r}">{_num(r.tuned)}</td>{div}<td>{esc(c.runs)}</td>'
        f"<td>{len(c.seeds)} ({esc(ranking.seed_text(c.seeds))})</td><td>{esc(vs)}</td>"
        f"<td>{esc(c.note() or '-')}</td></tr>"
    )


def _rank_table(
    tid: str, sec: Section, cond: ranking.Condition, floor: reference.Floor | None = None
) -> str:
    om = objective_metric(sec.objective)
    unit = UNITS.get(om, "")
    head = ["#", "tuner", f"{om} improvement % IQM [95 % CI]", f"standard ({unit})"]
    head += [f"tuned ({unit})", "runs", "seeds", "P(> next)", "notes"]
    has_ref = bool(cond.reference)
    if has_ref:
        head.insert(5, "÷ oracle")
    floor = floor or reference.Floor({})

    def ratio(r: RankRow) -> str | None:
        if not has_ref:
            return None
        key = (sec.suite, sec.robot, sec.task, r.cell.budget, cond.name)
        x = floor.ratio(key, r.cell.errors)
        return "-" if x is None else f"{x:.2f}"

    ths = "".join(f"<th>{esc(h)}</th>" for h in head)
    rows = "".join(_rank_tr(i, r, ratio(r)) for i, r in enumerate(cond.rows))
    rows += "".join(_rank_tr(0, r, "-", ref=True) for r in cond.reference)
    return (
        f'<table id="{tid}" class="rank"><thead><tr>{ths}</tr></thead><tbody>{rows}</tbody></table>'
    )


def _cond_title(sec: Section, cond: ranking.Condition) -> str:
    if cond.name == "train":
        return f"train {sec.task} (training task)"
    where = cond.task if cond.robot == sec.robot else f"{cond.task} on {robot_label(cond.robot)}"
    return f"evaluated on {cond.name} ({where})"


def sections_html(
    secs: tuple[Section, ...],
    plot: Callable[[str], str | None],
    floor: reference.Floor | None = None,
) -> str:
    """A block per training task: its training ranking beside its convergence plot (``plot``:
    name -> ``<img>`` or None), the held-out conditions folded below."""
    out = [
        '<h2 id="per-task">Per task</h2>',
        '<p class="legend">Best first. Improvement and the absolute errors (mean over the '
        "evaluations) of the task's objective, true motion; P(&gt; next): P(X &gt; Y) against "
        "the next row with a number. Plots: best measured objective so far per plant run "
        "(median and interquartile band over seeds), dashed: the standard controller's "
        "measured evaluation.</p>",
    ]
    for k, sec in enumerate(secs):
        on = "" if sec.robot == DEFAULT_ROBOT else f" on {robot_label(sec.robot)}"
        out.append(
            f'<h3 id="task-{k}">{esc(sec.suite)}: {esc(sec.task)}{esc(on)} '
            f'<span class="count">objective {esc(sec.objective)}</span></h3>'
        )
        img = plot(convergence_name(sec.suite, sec.robot, sec.task))
        train = [c for c in sec.conditions if c.name == "train"]
        held = [c for c in sec.conditions if c.name != "train"]
        out.append('<div class="pair">')
        for c in train:
            out.append(f"<div>{_rank_table(f'rank-{k}-train', sec, c, floor)}</div>")
        if img:
            out.append(f"<figure>{img}</figure>")
        out.append("</div>")
        if held:
            out.append(f"<details><summary>{len(held)} held-out condition(s)</summary>")
            for i, c in enumerate(held):
                out.append(f"<h4>{esc(_cond_title(sec, c))}</h4>")
                out.append(_rank_table(f"rank-{k}-{i}", sec, c, floor))
            out.append("</details>")
        if sec.failed:
            items = "".join(
                f"<li><code>{esc(j.job_id)}</code>: {esc(j.error)}</li>" for j in sec.failed
            )
            out.append(f'<p class="err">{len(sec.failed)} job(s) failed:</p><ul>{items}</ul>')
    return "\n".join(out)


# --------------------------------------------------------------------------- across tasks


def aggregate_html(suites: tuple[tuple[str, str, SuiteStats], ...]) -> str:
    out = [
        '<h2 id="across-tasks">Across tasks: ERT and P(X &gt; Y)</h2>',
        '<p class="legend">Per suite and robot trained on: IQM over tasks x seeds (true motion); '
        "ERT: COCO expected running time in plant runs to the target -f, a training run's "
        "measured objective at (1 - f) x the standard controller's measured evaluation or below; "
        "solved: jobs that reached it.</p>",
    ]
    for n, (suite, robot, st) in enumerate(suites):
        head = ["tuner", "IQM improvement %"] + [f"ERT -{f:.0%}" for f in TARGETS]
        head += [f"solved -{f:.0%}" for f in TARGETS]
        rows = "".join(
            f"<tr><td>{esc(t.tuner)}</td><td>{esc(t.imp.fmt(1))}</td>"
            + "".join(f"<td>{ert_text(e)}</td>" for e in t.ert)
            + "".join(f"<td>{a}/{m}</td>" for a, m in t.solved)
            + "</tr>"
            for t in st.tuners
        )
        ths = "".join(f"<th>{esc(h)}</th>" for h in head)
        out.append(
            f"<h3>{esc(suite)} on {esc(robot_label(robot))}: {len(st.tasks)} training task(s)</h3>"
            f'<div class="pair"><div><table id="ert-{n}" class="rank"><thead><tr>{ths}</tr>'
            f"</thead><tbody>{rows}</tbody></table></div>"
        )
        if st.poi:
            prow = "".join(
                f"<tr><td>{esc(a)}</td><td>{esc(b)}</td><td>{esc(p.fmt(2))}</td></tr>"
                for a, b, p in st.poi
            )
            out.append(
                f"<details><summary>P(X &gt; Y), {len(st.poi)} pairs</summary>"
                f'<table id="poi-{n}" class="rank"><thead><tr><th>X</th><th>Y</th>'
                f"<th>P(X &gt; Y) [95 % CI]</th></tr></thead><tbody>{prow}</tbody></table>"
                "</details>"
            )
        out.append("</div>")
    return "\n".join(out)


def tuners_html(docs: list[TunerDoc]) -> str:
    rows = "".join(
        f'<tr id="tuner-{esc(d.name)}"><td><code>{esc(d.name)}</code></td>'
        f"<td>{esc(d.description)}</td>"
        f"<td>{esc(d.paper or '-')}</td><td>{esc(d.citation or '')}</td></tr>"
        for d in docs
    )
    return (
        '<h2 id="tuners">Tuners</h2><table id="tuner-list" class="rank wrap"><thead><tr>'
        "<th>tuner</th><th>what it does</th><th>paper method of</th><th>paper</th></tr>"
        f"</thead><tbody>{rows}</tbody></table>"
    )


def glossary_html() -> str:
    items = "".join(f"<dt>{esc(t)}</dt><dd>{esc(x)}</dd>" for t, x in GLOSSARY)
    return (
        f'<h2 id="glossary">Glossary</h2><p><b>Measurements.</b> {esc(MEASUREMENT)}</p>'
        f"<dl>{items}</dl>".replace("*true*", "<i>true</i>").replace(
            "*measured*", "<i>measured</i>"
        )
    )


def embed(path: Path, alt: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    return f'<img alt="{esc(alt)}" src="data:image/png;base64,{data}">'
