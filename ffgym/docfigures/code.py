"""Blocks read from the source itself: the map of ``ffgym/benchmarks/`` by subpackage
(docs/architecture.md), so the map cannot fall behind a moved or added module."""

from __future__ import annotations

import ast
import re
from pathlib import Path

from ffgym.docfigures.common import Repo


def _markdown(rst: str) -> str:
    """Docstring markup as Markdown: ``code`` as `code`, a role by its shown name; notes that
    point at the design spec or an issue are left out (the docs stand on their own)."""
    rst = re.sub(r"\s*\((DESIGN|issue) [^)]*\)", "", rst)
    text = re.sub(r":\w+:`([^`<]*?)\s*<[^`>]*>`", r"`\1`", rst)  # :role:`text <target>`
    text = re.sub(r":\w+:`~?([^`]*\.)?([^`.]*)`", r"`\2`", text)  # :role:`~a.b.Name`
    return text.replace("``", "`").replace("|", "\\|")


def _summary(path: Path) -> str:
    """The first sentence of a module's docstring, on one line (a module without one: empty)."""
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    text = " ".join(doc.split("\n\n")[0].split())
    head = re.split(r"(?<=\.)\s+(?=[A-Z(`])", text, maxsplit=1)[0]
    return _markdown(head)


def _modules(pkg: Path) -> list[tuple[str, Path]]:
    """A package's modules and subpackages (name, file holding the docstring), sorted."""
    out = []
    for p in sorted(pkg.iterdir()):
        if p.suffix == ".py" and p.name != "__init__.py":
            out.append((p.stem, p))
        elif p.is_dir() and (p / "__init__.py").is_file():
            out.append((p.name + "/", p / "__init__.py"))
    return out


def benchmarks_map_block(repo: Repo) -> str:
    """``ffgym/benchmarks/`` by subpackage: each subpackage's role, then its modules with the
    first sentence of their docstrings (read from the checkout, never imported)."""
    root = repo.root / "ffgym" / "benchmarks"
    lines = ["| module | role |", "|---|---|"]
    for name, path in _modules(root):
        if name.endswith("/"):
            continue
        lines.append(f"| `ffgym/benchmarks/{name}.py` | {_summary(path)} |")
    for name, init in _modules(root):
        if not name.endswith("/"):
            continue
        lines.append(f"| **`ffgym/benchmarks/{name}`** | {_summary(init)} |")
        for sub, path in _modules(init.parent):
            shown = sub if sub.endswith("/") else f"{sub}.py"
            lines.append(f"| &nbsp;&nbsp;`{shown}` | {_summary(path)} |")
    return "\n".join(lines)


#: the typed job record, outermost first: each class is one JSON object of a job file
_RECORDS = (
    "JobResult",
    "JobSpecRecord",
    "PlantRecord",
    "TrialResult",
    "Evaluation",
    "MeasuredEvaluation",
)


def _field_notes(lines: list[str], node: ast.AnnAssign) -> str:
    """A field's comment: on its line after ``#``, else the comment lines just above it."""
    end = lines[(node.end_lineno or node.lineno) - 1]
    if "#" in end:
        return end.split("#", 1)[1].strip()
    above: list[str] = []
    k = node.lineno - 2
    while k >= 0 and lines[k].strip().startswith("#"):
        above.insert(0, lines[k].strip().lstrip("#").strip())
        k -= 1
    return " ".join(above)


def job_schema_block(repo: Repo) -> str:
    """The job file's schema: the fields of :class:`JobResult` and of the records it holds,
    with their types and comments, read from ``jobresult.py`` (the record is the schema)."""
    path = repo.root / "ffgym" / "benchmarks" / "analysis" / "jobresult.py"
    text = path.read_text()
    lines = text.splitlines()
    classes = {n.name: n for n in ast.parse(text).body if isinstance(n, ast.ClassDef)}
    out = []
    for name in _RECORDS:
        cls = classes[name]
        out += [f"**`{name}`**: {_markdown(_summary_of(cls))}", "", "| field | type | note |"]
        out.append("|---|---|---|")
        for node in cls.body:
            if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                if node.target.id.startswith("_"):
                    continue
                kind = ast.unparse(node.annotation).replace("|", "\\|")
                note = _markdown(_field_notes(lines, node))
                out.append(f"| `{node.target.id}` | `{kind}` | {note} |")
        out.append("")
    return "\n".join(out).rstrip("\n")


def _summary_of(node: ast.ClassDef) -> str:
    doc = ast.get_docstring(node) or ""
    return " ".join(doc.split("\n\n")[0].split())
