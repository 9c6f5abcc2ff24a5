"""Every repository path that README.md and docs/*.md name exists: a file moved in the code
fails here until its documentation follows it.

A repository path is a code span (`...`) that starts with a top-level entry of the repository
(``ffgym/``, ``docs/``, ``tests/``, ``examples/``, ``leaderboard/``, ...) or with ``benchmarks/``
or ``baselines/`` (packages of ffgym, named without it: always a stale path), and every relative
Markdown link. Placeholders (``NAME``, ``DIR``, ``*``, ``<...>``), Gymnasium ids (``ffgym/X-v0``)
pytest node ids (``file.py::test``) and tuner paths (``file.py:Class``) are checked as the file."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# Output folders the commands create (``/results/`` in .gitignore) are not repository paths: a
# doc naming ``results/new`` as an example output must pass after the main command has run.
OUTPUT = {ln.strip("/") for ln in (ROOT / ".gitignore").read_text().split() if ln.startswith("/")}
TOP = {p.name for p in ROOT.iterdir() if not p.name.startswith(".")} - OUTPUT | {".ci"}
STALE = {"benchmarks", "baselines"}  # ffgym/benchmarks, ffgym/baselines without their prefix
PLACEHOLDER = re.compile(r"[*<>{}=|]|\.\.\.|\$|\bNAME\b|\bDIR\b|\bALGO\b|-v\d+$")
CODE = re.compile(r"`([^`\s]+)`")
LINK = re.compile(r"\]\(([^)\s]+)\)")


def repo_paths(doc: Path) -> list[tuple[int, str, Path]]:
    """(line, as written, where it must be) of every repository path ``doc`` names."""
    out = []
    for n, line in enumerate(doc.read_text().splitlines(), 1):
        for m in CODE.finditer(line):
            t = re.sub(r"\.py:\w+$", ".py", m.group(1).split("::")[0].rstrip(".,:;"))
            first = t.split("/")[0]
            if "/" in t and (first in TOP or first in STALE) and not PLACEHOLDER.search(t):
                out.append((n, t, ROOT / t))
        for m in LINK.finditer(line):
            t = m.group(1).split("#")[0]
            if t and "://" not in t and not t.startswith("mailto:") and ("/" in t or "." in t):
                out.append((n, t, doc.parent / t))
    return out


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_repository_path_a_doc_names_exists(doc: Path) -> None:
    missing = [f"{doc.name}:{n}: {t}" for n, t, p in repo_paths(doc) if not p.exists()]
    assert missing == [], "paths that do not exist (moved?):\n" + "\n".join(missing)


def test_the_check_finds_a_stale_path(tmp_path: Path) -> None:
    doc = tmp_path / "x.md"
    doc.write_text(
        "See `benchmarks/analysis/results.py`, `ffgym/nope.py`, `ffgym/tuning.py`, [t](tasks.md), "
        "`ffgym/LinearPath-v0`, `ffgym/robots/NAME/`, `tests/test_api.py::test_x`, "
        "`results/new`.\n"
    )
    found = {t for _, t, p in repo_paths(doc) if not (p.exists() or (ROOT / t).exists())}
    assert found == {"benchmarks/analysis/results.py", "ffgym/nope.py", "tasks.md"}
