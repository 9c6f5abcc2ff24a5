"""The leaderboard page (``ffgym report --html``) opened in headless Chromium: it opens on the
tuner x task matrix of the paper suite (one row per tuner, the best cell of each column marked),
the ranking tables are sorted, the filters and the sorting of "all rows" work, the plots are
embedded, the job links are relative and resolve, and at 1400 px nothing is cut."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

from ffgym.benchmarks.analysis.results import load_results
from ffgym.benchmarks.analysis.webpage import JOBS_HEAD
from ffgym.benchmarks.harness.suitefile import get_suite
from ffgym.benchmarks.harness.suites import expand
from ffgym.benchmarks.harness.sweep import run_sweep

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="needs Chromium (Debian package chromium; .ci/run installs it)"
)
WIDTH = 1400
DIRS = ("paper", "paper-xgboost-ilc", "smoke", "mine")

# appended to a copy of the page: what a visitor at WIDTH px would see cut
MEASURE = """<script>
const vw = document.documentElement.clientWidth;
const cut = [];
for (const t of document.querySelectorAll("table")) {
  if (t.closest("details:not([open])")) continue;
  const box = t.parentElement;
  const r = t.getBoundingClientRect();
  if (r.right > vw + 0.5 || box.scrollWidth > box.clientWidth + 0.5) cut.push(t.id);
}
const m = document.createElement("pre"); m.id = "measure";
m.textContent = JSON.stringify({viewport: vw, scroll: document.documentElement.scrollWidth, cut});
document.body.appendChild(m);
</script>"""


class _Dom(HTMLParser):
    """Rows of every table: id -> [(attrs of the tr, [(text, attrs) of each td])], in order."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: dict[str, list[tuple[dict, list[list]]]] = {}
        self.heads: dict[str, list[str]] = {}
        self.order: list[str] = []
        self.imgs: list[str] = []
        self.links: dict[str, list[str]] = {}
        self.texts: dict[str, str] = {}
        self._t: str | None = None
        self._cell: list | None = None
        self._id: str | None = None
        self._in_tbody = False
        self._in_thead = False

    def handle_starttag(self, tag: str, attrs: list) -> None:
        a = dict(attrs)
        if tag == "table":
            self._t = a.get("id") or f"table-{len(self.order)}"
            self.order.append(self._t)
            self.tables[self._t], self.heads[self._t], self.links[self._t] = [], [], []
        elif tag == "thead":
            self._in_thead = True
        elif tag == "tbody":
            self._in_tbody = True
        elif tag == "tr" and self._in_tbody:
            self.tables[self._t].append((a, []))
        elif tag in ("td", "th") and self._in_tbody:
            self._cell = ["", a, tag]
            self.tables[self._t][-1][1].append(self._cell)
        elif tag == "th" and self._in_thead:
            self.heads[self._t].append("")
        elif tag == "img":
            self.imgs.append(a.get("src", ""))
        elif tag == "a" and self._in_tbody:
            self.links[self._t].append(a["href"])
        if "id" in a and tag in ("p", "pre"):
            self._id = a["id"]
            self.texts[self._id] = ""

    def handle_endtag(self, tag: str) -> None:
        if tag == "tbody":
            self._in_tbody = False
        elif tag == "thead":
            self._in_thead = False
        elif tag in ("td", "th"):
            self._cell = None
        elif tag in ("p", "pre"):
            self._id = None

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell[0] += data
        elif self._in_thead and self._t and self.heads[self._t]:
            self.heads[self._t][-1] += data
        if self._id is not None:
            self.texts[self._id] += data

    def visible(self, table: str) -> list[tuple[dict, list]]:
        return [r for r in self.tables[table] if "hidden" not in r[0]]


def _chromium(tmp: Path, *args: str) -> subprocess.CompletedProcess:
    r = subprocess.run(
        [
            str(CHROMIUM),
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--hide-scrollbars",
            f"--window-size={WIDTH},1200",
            f"--user-data-dir={tmp / 'chromium-profile'}",
            *args,
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    return r


def _dom(page: Path, fragment: str, tmp: Path) -> _Dom:
    r = _chromium(tmp, "--dump-dom", page.resolve().as_uri() + fragment)
    d = _Dom()
    d.feed(r.stdout)
    assert {"matrix", "summary", "jobs"} <= set(d.tables), "the page's tables did not render"
    return d


@pytest.fixture(scope="module")
def page(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The page of a small paper sweep (two tasks on two robots, a paper method on one), the
    smoke suite (another suite's training condition) and the example suite file."""
    tmp = tmp_path_factory.mktemp("leaderboard")
    paper = get_suite("paper")
    sweeps = {
        "paper": expand(
            paper, ["standard", "random-search"], 2, 2, tasks=["linear", "lange-path2"]
        ),
        "paper-xgboost-ilc": expand(paper, ["xgboost-ilc"], 1, 3, tasks=["linear"]),
        "smoke": expand(get_suite("smoke"), ["standard", "random-search"], 2, 2),
        "mine": expand(
            get_suite(str(ROOT / "examples" / "my-suite.toml")), ["random-search"], 1, 2
        ),
    }
    for name, jobs in sweeps.items():
        run_sweep(jobs, tmp / name, progress=False)
    r = subprocess.run(
        [sys.executable, "-m", "ffgym.cli", "report", *DIRS, "--out", "report", "--html"],
        capture_output=True,
        text=True,
        cwd=tmp,
    )
    assert r.returncode == 0, r.stderr
    return tmp / "report" / "index.html"


def _n_eval_rows(tmp: Path) -> int:
    return sum(len(j.evals) for j in load_results([tmp / d for d in DIRS]))


def test_page_opens_on_the_paper_matrix(page: Path, tmp_path: Path) -> None:
    d = _dom(page, "", tmp_path)
    assert d.order[0] == "matrix"  # the first table of the page
    rows = d.tables["matrix"]
    paper_tuners = {
        j.job.tuner
        for j in load_results([page.parents[1] / "paper", page.parents[1] / "paper-xgboost-ilc"])
    }
    names = [r[0]["data-tuner"] for r in rows]
    assert sorted(names) == sorted(paper_tuners)  # one row per tuner of the paper suite
    heads = d.heads["matrix"]
    assert heads[:3] == ["tuner", "mean rank", "paper suite"] and heads[3] == "smoke"
    cols = heads[4:]  # the column labels (second head row)
    assert cols[0].startswith("linear") and cols[1].startswith("lange-path2 (kr6)")
    assert cols[2].startswith("linear")  # the smoke suite's training condition
    for k in range(len(cols)):
        cells = [r[1][2 + k] for r in rows]
        vals = [float(c[1]["data-v"]) for c in cells if "data-v" in c[1]]
        best = [c for c in cells if c[1].get("class") == "best"]
        assert best and all(float(c[1]["data-v"]) == max(vals) for c in best)
        assert all("★" in c[0] for c in best)
    # the paper method is marked, with its paper; its cell without the tuner's task says "-"
    xg = next(r for r in rows if r[0]["data-tuner"] == "xgboost-ilc")
    assert xg[1][0][0] == "xgboost-ilc first paper"  # the badge, its citation on hover
    assert 'class="paper" title="paper method: &quot;Data-Driven' in page.read_text()
    assert xg[1][3][0] == "-"  # xgboost-ilc did not run lange-path2
    assert "[n/a]" in xg[1][2][0]  # one seed: no CI
    # ordered by mean rank
    # grouped by the columns their mean rank is over (most first), by mean rank within a group
    ranked = [r[1][1] for r in rows if r[1][1][1].get("data-v") != "nan"]
    keys = [(-int(c[0].rsplit("(", 1)[1].rstrip(")")), float(c[1]["data-v"])) for c in ranked]
    assert keys == sorted(keys)


def test_ranking_tables_sorted_with_errors_and_units(page: Path, tmp_path: Path) -> None:
    d = _dom(page, "", tmp_path)
    ranked = [t for t in d.order if t.startswith("rank-") and t.endswith("-train")]
    assert ranked and ranked[0] == "rank-0-train"  # the paper suite's first task first
    assert d.heads["rank-0-train"][3:5] == ["standard (mrad)", "tuned (mrad)"]
    for t in ranked:
        imps = [float(r[1][2][1]["data-v"]) for r in d.tables[t] if "data-v" in r[1][2][1]]
        assert imps == sorted(imps, reverse=True)
    assert d.tables["ert-0"] and d.tables["tuner-list"]
    assert "P(X > Y) [95 % CI]" in d.heads["poi-0"]  # the paper suite's, first
    text = page.read_text()
    assert 'id="glossary"' in text and "encoder-measured evaluation" in text


def test_all_rows_plots_and_links(page: Path, tmp_path: Path) -> None:
    d = _dom(page, "", tmp_path)
    n = _n_eval_rows(page.parents[1])
    assert len(d.tables["jobs"]) == n and len(d.visible("jobs")) == n
    assert d.texts["n-jobs"] == f"{n} of {n} rows"
    assert d.imgs and all(s.startswith("data:image/png;base64,") for s in d.imgs)
    links = d.links["jobs"]
    assert len(links) == n
    for href in links:  # relative links to the raw job files: they survive a move
        assert not href.startswith(("/", "file:")) and "://" not in href
        f = (page.parent / unquote(urlparse(href).path)).resolve()
        assert f.is_file() and f.suffix == ".json"


def test_filters_and_sorting_work(page: Path, tmp_path: Path) -> None:
    d = _dom(page, "#suite=my-suite", tmp_path)
    rows = d.visible("jobs")
    assert len(rows) == 3 and {r[0]["data-suite"] for r in rows} == {"my-suite"}
    assert {r[0]["data-task"] for r in d.visible("summary")} == {"weld-seam"}
    total = len(d.tables["jobs"])
    assert d.texts["n-jobs"] == f"3 of {total} rows"
    # the ranking tables are not filtered
    assert len(d.visible("matrix")) == len(d.tables["matrix"])

    d = _dom(page, "#suite=smoke&tuner=random-search&task=linear&sort=tuned&order=desc", tmp_path)
    rows = d.visible("jobs")
    assert len(rows) == 4  # 2 seeds x (train, circle)
    assert all(
        r[0]["data-tuner"] == "random-search" and r[0]["data-task"] == "linear" for r in rows
    )
    col = [k for k, _ in JOBS_HEAD].index("tuned")
    tuned = [float(r[1][col][1]["data-v"]) for r in rows]
    assert tuned == sorted(tuned, reverse=True) and tuned[0] > tuned[-1]
    assert len(d.tables["jobs"]) == total  # hidden rows stay in the table


def test_fits_1400_px(page: Path, tmp_path: Path) -> None:
    probe = page.with_name("measure.html")
    probe.write_text(page.read_text().replace("</body>", MEASURE + "</body>"))
    d = _Dom()
    d.feed(_chromium(tmp_path, "--dump-dom", probe.resolve().as_uri()).stdout)
    m = json.loads(d.texts["measure"])
    assert m["viewport"] <= WIDTH and m["scroll"] <= m["viewport"], m
    assert m["cut"] == [], f"tables cut at {WIDTH} px: {m['cut']}"
    shot = tmp_path / "page.png"
    _chromium(tmp_path, f"--screenshot={shot}", page.resolve().as_uri())
    assert shot.stat().st_size > 10_000
