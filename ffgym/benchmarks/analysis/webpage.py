"""The leaderboard page: one static, self-contained HTML file (``ffgym report --html``).

It opens on the ranking (:mod:`~ffgym.benchmarks.analysis.webpage_rank`): the tuner x task matrix of the
headline suite (the page's first table), then a ranking table per training task beside its
convergence plot, the across-task ERT and P(X > Y) tables; below them "all rows": two tables,
sortable (click a column head) and filterable (robot, scenario, suite, task, objective, tuner,
free text): a summary per (robot, scenario, suite, task, evaluation condition, tuner) with the
IQM improvement over seeds and its 95 % stratified-bootstrap CI, and one row per job and
evaluation condition with a link to the job's raw JSON file (relative to the page: moving the
page with its results folder keeps them). Then the ECDF plots, the tuners' descriptions and a
glossary. Plots are embedded as base64 PNG. Filters and sorting live in the page's address
(``index.html#suite=smoke&tuner=cma-es&sort=imp&order=desc``), so a filtered view can be
linked; the page's script reads the address on load and whenever a control changes it.
No network access, no external script or style sheet. The layout fits the window: wide tables
wrap their heads and scroll inside their own box, never the page.
"""

from __future__ import annotations

import html
import json
import os
from collections import defaultdict
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from ffgym.benchmarks.analysis import ranking, stats, webpage_rank
from ffgym.benchmarks.analysis.glossary import tuner_docs
from ffgym.benchmarks.analysis.jobresult import JobResult, as_results
from ffgym.benchmarks.analysis.results import atomic_write_text, job_path
from ffgym.benchmarks.analysis.tables import UNITS, objective_metric, tuner_key
from ffgym.config import robot_label

FILTERS = ("robot", "scenario", "suite", "task", "objective", "tuner")


def _robot(job: JobResult) -> str:
    return robot_label(job.job.robot)


def _num(v: Any) -> float:
    return float(v) if v is not None and np.isfinite(float(v)) else float("nan")


def _cell(text: str, value: float | None = None, cls: str = "") -> str:
    attrs = f' data-v="{value!r}"' if value is not None and np.isfinite(value) else ""
    attrs += f' class="{cls}"' if cls else ""
    return f"<td{attrs}>{text}</td>"


def _attrs(row: dict[str, str]) -> str:
    return " ".join(f'data-{k}="{html.escape(row[k], quote=True)}"' for k in FILTERS)


def _job_rows(jobs: list[JobResult], links: dict[str, str]) -> list[str]:
    out = []
    for j in jobs:
        spec = j.job
        om = objective_metric(spec.objective)
        base = {
            "robot": _robot(j),
            "scenario": spec.scenario,
            "suite": spec.suite,
            "task": spec.task,
            "objective": spec.objective,
            "tuner": spec.tuner,
        }
        link = links.get(spec.job_id)
        a = f'<a href="{html.escape(link, quote=True)}">JSON</a>' if link else "-"
        for e in j.evals or [None]:
            if e is None:
                cells = [_cell("-")] * 5 + [_cell(html.escape(str(j.error)), cls="err")]
                cond = "-"
            else:
                imp = _num(e.improvement_pct.get(om))
                tuned, std = _num(e.tuned[om]), _num(e.standard[om])
                cells = [
                    _cell(html.escape(e.task)),
                    _cell(html.escape(om)),
                    _cell(f"{imp:.1f}", imp),
                    _cell(f"{tuned:.4g}", tuned),
                    _cell(f"{std:.4g}", std),
                    _cell("fault" if e.fault else "ok"),
                ]
                cond = e.condition
            out.append(
                f"<tr {_attrs(base)}>"
                + "".join(_cell(html.escape(base[k])) for k in ("robot", "scenario", "suite"))
                + _cell(html.escape(spec.task))
                + _cell(html.escape(cond))
                + _cell(html.escape(spec.tuner))
                + _cell(str(spec.seed), float(spec.seed))
                + _cell(html.escape(spec.objective))
                + "".join(cells)
                + _cell(str(j.n_runs), float(j.n_runs))
                + _cell(a)
                + "</tr>"
            )
    return out


def _finite_mean(x: np.ndarray) -> float:
    """Mean of the finite entries; nan when there are none (a tuner whose every run faulted)."""
    f = x[np.isfinite(x)]
    return float(f.mean()) if f.size else float("nan")


def _summary_rows(jobs: list[JobResult]) -> list[str]:
    groups: dict[tuple[str, ...], list[tuple[float, float, float, int]]] = defaultdict(list)
    for j in jobs:
        if not j.ok:
            continue
        spec = j.job
        om = objective_metric(spec.objective)
        for e in j.evals:
            key: tuple[str, ...] = (
                _robot(j),
                spec.scenario,
                spec.suite,
                spec.task,
                e.condition,
                e.task,
                spec.tuner,
                spec.objective,
            )
            groups[key].append(
                (
                    _num(e.improvement_pct.get(om)),
                    _num(e.tuned[om]),
                    _num(e.standard[om]),
                    int(j.n_runs),
                )
            )
    out = []
    for gk in sorted(groups, key=lambda k: (*k[:6], tuner_key(k[6]), k[7])):
        robot, scenario, suite, task, cond, etask, tuner, obj = gk
        v = np.array(groups[gk], dtype=float)
        ci = stats.stratified_bootstrap_ci(v[:, 0])
        om = objective_metric(obj)
        unit = UNITS.get(om, "")
        row = dict(
            robot=robot, scenario=scenario, suite=suite, task=task, objective=obj, tuner=tuner
        )
        tuned, std = _finite_mean(v[:, 1]), _finite_mean(v[:, 2])
        out.append(
            f"<tr {_attrs(row)}>"
            + "".join(
                _cell(html.escape(x)) for x in (robot, scenario, suite, task, cond, etask, tuner)
            )
            + _cell(html.escape(f"{obj} ({om}, {unit})" if unit else obj))
            + _cell(str(len(v)), float(len(v)))
            + _cell(ci.fmt(1), ci.point)
            + _cell(f"{tuned:.4g}", tuned)
            + _cell(f"{std:.4g}", std)
            + _cell(f"{np.mean(v[:, 3]):.0f}", float(np.mean(v[:, 3])))
            + "</tr>"
        )
    return out


def _table(tid: str, head: list[tuple[str, str]], rows: list[str]) -> str:
    ths = "".join(f'<th data-key="{k}" title="sort">{html.escape(t)}</th>' for k, t in head)
    return (
        f'<div class="wide"><table id="{tid}" class="filterable"><thead><tr>{ths}</tr>'
        "</thead><tbody>\n" + "\n".join(rows) + "\n</tbody></table></div>"
    )


SUMMARY_HEAD = [
    ("robot", "robot"),
    ("scenario", "scenario"),
    ("suite", "suite"),
    ("task", "train task"),
    ("condition", "evaluated on"),
    ("etask", "eval task"),
    ("tuner", "tuner"),
    ("objective", "objective (metric, unit)"),
    ("seeds", "seeds"),
    ("imp", "improvement % IQM [95 % CI]"),
    ("tuned", "tuned (mean)"),
    ("standard", "standard (mean)"),
    ("runs", "runs"),
]
JOBS_HEAD = [
    ("robot", "robot"),
    ("scenario", "scenario"),
    ("suite", "suite"),
    ("task", "train task"),
    ("condition", "evaluated on"),
    ("tuner", "tuner"),
    ("seed", "seed"),
    ("objective", "objective"),
    ("etask", "eval task"),
    ("metric", "metric"),
    ("imp", "improvement %"),
    ("tuned", "tuned"),
    ("standard", "standard"),
    ("status", "status"),
    ("runs", "runs"),
    ("json", "raw"),
]

CSS = """
*{box-sizing:border-box}
body{font:14px/1.4 system-ui,sans-serif;margin:1em 1.2em;color:#222;max-width:100%}
h1{font-size:1.5em} h2{font-size:1.2em;margin-top:1.6em;border-bottom:1px solid #dde}
h3{font-size:1.05em;margin:1.2em 0 .3em} h4{font-size:.95em;margin:.8em 0 .2em}
nav a{margin-right:1em}
#filters{display:flex;flex-wrap:wrap;gap:.6em 1.2em;align-items:end;padding:.6em;
 background:#f4f6f8;border:1px solid #dde;position:sticky;top:0;z-index:1}
#filters label{display:flex;flex-direction:column;font-size:12px;color:#555}
.wide{max-width:100%;overflow-x:auto}
table{border-collapse:collapse;margin:.5em 0;font-size:13px}
th,td{border:1px solid #ccd;padding:2px 5px;text-align:left;white-space:nowrap}
th{background:#e8ecf0;white-space:normal;vertical-align:bottom}
table.filterable th{cursor:pointer;user-select:none}
th.asc::after{content:" \\25B2"} th.desc::after{content:" \\25BC"}
td[data-v]{text-align:right;font-variant-numeric:tabular-nums}
tr[hidden]{display:none} td.err,.err{color:#a00;white-space:normal}
.count,.legend{color:#555;font-size:12px} .legend{max-width:1100px}
table.matrix{font-size:12px;table-layout:fixed;width:100%}
table.matrix col.c-tuner{width:10.5em} table.matrix col.c-rank{width:4.6em}
table.matrix th,table.matrix td{white-space:normal;overflow-wrap:anywhere;padding:2px 3px}
table.matrix th.rowhead{text-align:left;background:#f4f6f8}
table.matrix td{text-align:right} table.matrix thead th{font-size:11px}
table.matrix th.grp{text-align:center}
table.matrix tr.tier>*{border-top:2px solid #777}
td.best{font-weight:bold;outline:2px solid #174;outline-offset:-2px} .star{color:#174}
td.status{color:#a00;text-align:center} td.none{color:#999;text-align:center}
.ci{font-size:10px;color:#555;font-weight:normal} .runs{font-size:10px;color:#555}
.paper{font-size:10px;color:#fff;background:#56a;border-radius:3px;padding:0 3px;
 white-space:nowrap;font-weight:normal} th.rowhead .paper{display:table;margin-top:1px}
table.wrap td{white-space:normal}
.pair{display:flex;flex-wrap:wrap;gap:.5em 1.5em;align-items:flex-start}
.pair>div{max-width:100%;overflow-x:auto}
figure{display:inline-block;margin:.4em;vertical-align:top;max-width:100%}
figure img{max-width:min(560px,100%);border:1px solid #ddd}
details{margin:.3em 0 .8em} summary{cursor:pointer;color:#345}
dt{font-weight:bold;margin-top:.4em} dd{margin-left:1.5em;max-width:1000px}
.warn{background:#fff4d6;border:1px solid #e5c46b;padding:.4em .8em}
"""

SCRIPT = r"""
const KEYS = %(keys)s;
function state() {
  const p = new URLSearchParams(location.hash.slice(1));
  const s = {};
  for (const k of [...KEYS, "q", "sort", "order"]) s[k] = p.get(k) || "";
  return s;
}
function setState(s) {
  const p = new URLSearchParams();
  for (const [k, v] of Object.entries(s)) if (v) p.set(k, v);
  history.replaceState(null, "", "#" + p.toString());
  apply();
}
function sortTable(t, key, order) {
  const ths = [...t.tHead.rows[0].cells];
  const i = ths.findIndex(th => th.dataset.key === key);
  ths.forEach(th => th.classList.remove("asc", "desc"));
  if (i < 0) return;
  ths[i].classList.add(order === "desc" ? "desc" : "asc");
  const sign = order === "desc" ? -1 : 1;
  const rows = [...t.tBodies[0].rows];
  const val = r => { const c = r.cells[i]; return c.dataset.v !== undefined ?
    parseFloat(c.dataset.v) : c.textContent; };
  rows.sort((a, b) => { const x = val(a), y = val(b);
    if (typeof x === "number" && typeof y === "number") return sign * (x - y);
    return sign * String(x).localeCompare(String(y)); });
  for (const r of rows) t.tBodies[0].appendChild(r);
}
function apply() {
  const s = state();
  for (const k of [...KEYS, "q"]) { const el = document.getElementById("f-" + k);
    if (el && el.value !== s[k]) el.value = s[k]; }
  const q = s.q.toLowerCase();
  for (const t of document.querySelectorAll("table.filterable")) {
    let shown = 0;
    for (const r of t.tBodies[0].rows) {
      const ok = KEYS.every(k => !s[k] || r.dataset[k] === s[k]) &&
        (!q || r.textContent.toLowerCase().includes(q));
      r.hidden = !ok; if (ok) shown++;
    }
    if (s.sort) sortTable(t, s.sort, s.order);
    const c = document.getElementById("n-" + t.id);
    if (c) c.textContent = shown + " of " + t.tBodies[0].rows.length + " rows";
  }
  for (const f of document.querySelectorAll("#plots figure")) {
    f.hidden = (s.suite && f.dataset.suite !== s.suite) || (s.task && f.dataset.task &&
      f.dataset.task !== s.task);
  }
}
for (const k of [...KEYS, "q"]) {
  const el = document.getElementById("f-" + k);
  el.addEventListener(k === "q" ? "input" : "change", () => {
    const s = state(); s[k] = el.value; setState(s); });
}
for (const th of document.querySelectorAll("table.filterable th")) th.addEventListener("click", () => {
  const s = state(); const same = s.sort === th.dataset.key;
  s.sort = th.dataset.key; s.order = same && s.order !== "desc" ? "desc" : "asc"; setState(s);
});
document.getElementById("reset").addEventListener("click", () => setState({}));
window.addEventListener("hashchange", apply);
apply();
"""


def _select(key: str, values: list[str]) -> str:
    opts = "".join(
        f'<option value="{html.escape(v, quote=True)}">{html.escape(v)}</option>' for v in values
    )
    return f'<label>{key}<select id="f-{key}"><option value="">all</option>{opts}</select></label>'


def write_html(
    jobs: Iterable[JobResult],
    out: Path,
    dirs: list[Path],
    plots: dict[str, list[str]] | None = None,
    plot_dir: Path | None = None,
    title: str = "ffgym benchmark results",
    ranked: ranking.Ranking | None = None,
) -> Path:
    """Write the leaderboard page ``out`` (an ``.html`` file); ``dirs`` are the results
    directories (each job row links to its file there, relative to the page); ``plots`` the
    PNG names per suite in ``plot_dir`` (embedded); ``jobs``: results or their JSON;
    ``ranked``: :func:`ffgym.benchmarks.analysis.ranking.build` of ``jobs`` if already computed."""
    out = Path(out)
    jobs = as_results(jobs)
    rk = ranked if ranked is not None else ranking.build(jobs)
    links: dict[str, str] = {}
    for j in jobs:
        jid = j.job_id
        for d in dirs:
            p = job_path(Path(d), jid)
            if p.is_file():
                links[jid] = os.path.relpath(p.resolve(), out.parent.resolve()).replace(os.sep, "/")
                break
    values = {
        "robot": sorted({_robot(j) for j in jobs}),
        **{
            k: sorted({str(getattr(j.job, k)) for j in jobs})
            for k in ("scenario", "suite", "task", "objective")
        },
        "tuner": sorted({j.job.tuner for j in jobs}, key=tuner_key),
    }
    pdir = Path(plot_dir or ".")
    made = {n for names in (plots or {}).values() for n in names}

    def plot(name: str) -> str | None:
        return webpage_rank.embed(pdir / name, name) if name in made else None

    figures = []
    for suite, names in sorted((plots or {}).items()):
        for name in names:
            if not name.startswith("ecdf_"):  # convergence plots sit beside their task's table
                continue
            figures.append(
                f'<figure data-suite="{html.escape(suite, quote=True)}" data-task="">'
                f"{plot(name)}<figcaption>{html.escape(name)}</figcaption></figure>"
            )
    n_fail = sum(not j.ok for j in jobs)
    nav = [("ranking", "ranking"), ("per-task", "per task"), ("across-tasks", "ERT, P(X > Y)")]
    nav += [("all-rows", "all rows"), ("plots", "plots"), ("tuners", "tuners")]
    nav += [("glossary", "glossary")]
    body = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{html.escape(title)}</title>",
        '<meta name="generator" content="ffgym report --html">',
        f"<style>{CSS}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        "<nav>"
        + "".join(f'<a href="#{a}">{html.escape(t)}</a>' for a, t in nav if a != "plots" or figures)
        + "</nav>",
        f"<p>{len(jobs)} jobs ({n_fail} failed). Improvement % = 100 (standard - tuned) / "
        "standard of the job's objective metric, on fresh evaluation noise; IQM over seeds "
        "with a 95 % stratified-bootstrap CI ([n/a] with one seed). The glossary at the end "
        "says which measurement each statistic uses.</p>",
    ]
    if rk.matrix is not None:
        body.append(webpage_rank.matrix_html(rk.matrix, rk.floor))
    if rk.warnings:
        body.append(
            '<div class="warn"><b>Warning:</b><ul>'
            + "".join(f"<li>{html.escape(w)}.</li>" for w in rk.warnings)
            + "</ul></div>"
        )
    body += [
        webpage_rank.sections_html(rk.sections, plot, rk.floor),
        webpage_rank.aggregate_html(rk.suites),
        '<h2 id="all-rows">All rows</h2>',
        '<p class="legend">Every (robot, scenario, suite, task, condition, tuner) and every job; '
        "filter, or click a column head to sort.</p>",
        '<div id="filters">'
        + "".join(_select(k, values[k]) for k in FILTERS)
        + '<label>text<input id="f-q" type="search" placeholder="any text"></label>'
        + '<button id="reset" type="button">reset</button></div>',
        '<h3>Summary</h3><p class="count" id="n-summary"></p>',
        _table("summary", SUMMARY_HEAD, _summary_rows(jobs)),
        '<h3>Jobs</h3><p class="count" id="n-jobs"></p>',
        _table("jobs", JOBS_HEAD, _job_rows(jobs, links)),
    ]
    if figures:
        body += ['<h2 id="plots">Plots</h2>', '<div id="plots">', *figures, "</div>"]
    body += [
        webpage_rank.tuners_html(tuner_docs((j.job.tuner, j.job.tuner_path) for j in jobs)),
        webpage_rank.glossary_html(),
    ]
    body += [f"<script>{SCRIPT % {'keys': json.dumps(list(FILTERS))}}</script>", "</body></html>"]
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, "\n".join(body) + "\n")
    return out
