"""The architecture rules that no linter checks on its own: no import cycle anywhere in ffgym
(import-linter checks the layers, ``lint-imports`` in .ci/run), small modules, one version."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import grimp
import networkx as nx
import pytest

import ffgym

PKG = Path(ffgym.__file__).parent
MAX_LINES = 550


def _graph() -> nx.DiGraph:
    g = grimp.build_graph("ffgym", include_external_packages=False)
    dg = nx.DiGraph()
    for m in g.modules:
        dg.add_node(m)
        for dep in g.find_modules_directly_imported_by(m):
            dg.add_edge(m, dep)
    return dg


def _cycles(dg: nx.DiGraph) -> list[list[str]]:
    # a package's __init__ importing its own submodules is not a cycle of two concepts
    parent_edges = [(a, b) for a, b in dg.edges if b.startswith(a + ".")]
    h = dg.copy()
    h.remove_edges_from(parent_edges)
    return [sorted(c) for c in nx.strongly_connected_components(h) if len(c) > 1]


def test_no_import_cycle_anywhere() -> None:
    assert _cycles(_graph()) == []


def test_the_cycle_check_finds_a_planted_cycle() -> None:
    dg = _graph()
    dg.add_edge("ffgym.errors", "ffgym.trials")  # errors -> trials -> ... -> errors
    assert any("ffgym.errors" in c and "ffgym.trials" in c for c in _cycles(dg))


def test_trials_and_envs_import_no_tuner_and_tuners_no_harness() -> None:
    g = grimp.build_graph("ffgym", include_external_packages=False)
    for low in ("ffgym.trials", "ffgym.envs", "ffgym.tuning"):
        assert not g.chain_exists(importer=low, imported="ffgym.baselines", as_packages=True), low
    assert not g.chain_exists(
        importer="ffgym.baselines", imported="ffgym.benchmarks", as_packages=True
    )


@pytest.mark.parametrize("path", sorted(PKG.rglob("*.py")), ids=lambda p: str(p.relative_to(PKG)))
def test_module_size(path: Path) -> None:
    n = len(path.read_text().splitlines())
    assert n <= MAX_LINES, f"{path.relative_to(PKG)} has {n} lines (one job per file)"


def test_version_is_the_installed_one() -> None:
    assert ffgym.__version__ == importlib.metadata.version("ffgym")


def test_no_main_in_the_tuners() -> None:
    """Baselines are tuners only; commands live in ffgym.benchmarks.experiments."""
    offenders = [
        str(p.relative_to(PKG))
        for p in (PKG / "baselines").rglob("*.py")
        if "def main(" in p.read_text()
    ]
    assert offenders == []


def test_benchmarks_map_is_generated_and_lists_every_module() -> None:
    """docs/architecture.md's map of ffgym/benchmarks/ is the code's (the block is rendered from
    the checkout) and names every module and subpackage under its subpackage."""
    from ffgym.docfigures.code import benchmarks_map_block
    from ffgym.docfigures.common import Repo

    repo = Repo(PKG.parent)
    block = benchmarks_map_block(repo)
    doc = (repo.root / "docs" / "architecture.md").read_text()
    assert block in doc, "run `python -m ffgym.docfigures benchmarks-map`"
    bench = PKG / "benchmarks"
    for sub in ("harness", "analysis", "experiments"):
        assert f"**`ffgym/benchmarks/{sub}/`**" in block
        for p in (bench / sub).iterdir():
            if p.suffix == ".py" and p.name != "__init__.py":
                assert f"`{p.name}`" in block, p
            elif (p / "__init__.py").is_file():
                assert f"`{p.name}/`" in block, p


def test_analysis_never_imports_the_harness() -> None:
    g = grimp.build_graph("ffgym", include_external_packages=False)
    assert not g.chain_exists(
        importer="ffgym.benchmarks.analysis",
        imported="ffgym.benchmarks.harness",
        as_packages=True,
    )


def test_every_tuner_package_is_in_the_independence_contract() -> None:
    """The contract that tuner packages never import each other lists every package (and every
    module) under ffgym/baselines/ but the registry: a new tuner package cannot slip past it."""
    import tomllib

    meta = tomllib.loads((PKG.parent / "pyproject.toml").read_text())
    (contract,) = [
        c for c in meta["tool"]["importlinter"]["contracts"] if c["type"] == "independence"
    ]
    base = PKG / "baselines"
    here = {
        f"ffgym.baselines.{p.stem}"
        for p in base.iterdir()
        if (p.is_dir() and (p / "__init__.py").is_file())
        or (p.suffix == ".py" and p.name not in ("__init__.py", "registry.py"))
    }
    assert set(contract["modules"]) == here
