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
