"""The block registry (:data:`BLOCKS`: name -> document and maker), the rewriting of the blocks
between their markers and the command ``python -m ffgym.docfigures [--check] [--root DIR]``."""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ffgym.docfigures import (
    code,
    engine,
    flex,
    iso,
    lange,
    leaderboard,
    oracle,
    papers,
    perf,
    robots,
)
from ffgym.docfigures.common import Repo, find_repo

#: the first line of the package docstring (the help text)
DESCRIPTION = "Figures of the README and the docs that are generated, not typed: ``python -m ffgym.docfigures``."


@dataclass(frozen=True)
class Block:
    """A generated block: the document it lives in (relative to the repository) and its maker."""

    doc: str
    make: Callable[[Repo], str]


BLOCKS: dict[str, Block] = {
    "calibration": Block("README.md", papers.calibration_block),
    "performance": Block("README.md", perf.performance_block),
    "robots": Block("README.md", robots.robots_block),
    "reproduce": Block("README.md", papers.reproduce_block),
    "bands-summary": Block("README.md", papers.bands_summary_block),
    "rl": Block("README.md", leaderboard.rl_block),
    "tuners": Block("README.md", leaderboard.tuners_block),
    "iso9283": Block("README.md", iso.iso9283_block),
    "leaderboard": Block("README.md", leaderboard.leaderboard_block),
    "oracle": Block("README.md", oracle.oracle_summary_block),
    "performance-table": Block("docs/performance.md", perf.performance_table_block),
    "isolation-overhead": Block("docs/performance.md", perf.isolation_overhead_block),
    "deps-drift": Block("docs/testing.md", engine.deps_drift_block),
    "engine-table": Block("docs/fidelity.md", engine.engine_table_block),
    "robots-calibration": Block("docs/robots.md", robots.robots_calibration_block),
    "robots-suite": Block("docs/robots.md", robots.robots_suite_block),
    "tuners-heldout": Block("docs/tuners.md", leaderboard.tuners_heldout_block),
    "harness-blackbox": Block("docs/harness.md", leaderboard.harness_blackbox_block),
    "rl-heldout": Block("docs/rl.md", leaderboard.rl_heldout_block),
    "iso9283-standard": Block("docs/iso9283.md", iso.iso9283_standard_block),
    "iso9283-model": Block("docs/iso9283.md", iso.iso9283_model_block),
    "tuners-moonshot": Block("docs/tuners.md", leaderboard.tuners_moonshot_block),
    "ilc-model-error": Block("docs/tuners.md", flex.model_error_block),
    "flex-datasheet": Block("docs/tuners.md", flex.datasheet_block),
    "flex-moonshot": Block("docs/tuners.md", flex.moonshot_block),
    "flex-heldout": Block("docs/tuners.md", flex.heldout_block),
    "flex-tracker": Block("docs/tuners.md", flex.tracker_block),
    "oracle-table": Block("docs/tuners.md", oracle.oracle_table_block),
    "bands": Block("docs/fidelity.md", papers.bands_block),
    "ablation": Block("docs/fidelity.md", papers.ablation_block),
    "draws": Block("docs/fidelity.md", papers.draws_block),
    "convergence": Block("docs/fidelity.md", papers.convergence_block),
    "fidelity-iso9283": Block("docs/fidelity.md", iso.fidelity_iso_block),
    "xgboost-ilc-tables": Block("docs/xgboost_ilc.md", papers.xgboost_ilc_tables_block),
    "xgboost-profile": Block("docs/xgboost_ilc.md", papers.xgboost_profile_block),
    "xgboost-orientation": Block("docs/xgboost_ilc.md", papers.xgboost_orientation_block),
    "xgboost-calibration": Block("docs/xgboost_ilc.md", papers.xgboost_calibration_block),
    "pre-compensation-tables": Block("docs/precomp.md", papers.precomp_tables_block),
    "lange-tables": Block("docs/lange.md", lange.lange_tables_block),
    "lange-order": Block("docs/lange.md", lange.lange_order_block),
    "lange-smoothing": Block("docs/lange.md", lange.lange_smoothing_block),
    "lange-fir-fit": Block("docs/lange.md", lange.lange_fir_fit_block),
    "lange-servo": Block("docs/lange.md", lange.lange_servo_block),
    "lange-speed": Block("docs/lange.md", lange.lange_speed_block),
    "lange-couplings": Block("docs/lange.md", lange.lange_couplings_block),
    "benchmarks-map": Block("docs/architecture.md", code.benchmarks_map_block),
    "job-schema": Block("docs/harness.md", code.job_schema_block),
}

_PATTERN = (
    r"(<!-- generated: {name} \(python -m ffgym\.docfigures\) -->\n)(.*?)(\n<!-- end: {name} -->)"
)


def render(
    text: str,
    names: Sequence[str] | None = None,
    doc: str = "README.md",
    repo: Repo | None = None,
) -> tuple[str, list[str]]:
    """``text`` (the document ``doc``) with every block of that document (or those in
    ``names``) recomputed from ``repo`` (default: the checkout around the current directory),
    and the names that changed. A block whose markers are missing is an error."""
    changed: list[str] = []
    for name in names or [n for n, b in BLOCKS.items() if b.doc == doc]:
        pat = re.compile(_PATTERN.format(name=re.escape(name)), re.S)
        m = pat.search(text)
        if m is None:
            raise ValueError(f"{doc} has no markers for block {name!r}")
        repo = repo or find_repo()  # looked up at the first block, not for a marker error
        new = BLOCKS[name].make(repo)
        if m.group(2) != new:
            changed.append(name)
            text = text[: m.start(2)] + new + text[m.end(2) :]
    return text, changed


def documents(names: Sequence[str] | None = None) -> dict[str, list[str]]:
    """Document -> its blocks (all, or those in ``names``), in :data:`BLOCKS` order."""
    out: dict[str, list[str]] = {}
    for name, b in BLOCKS.items():
        if not names or name in names:
            out.setdefault(b.doc, []).append(name)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    from ffgym.cliutil import Parser

    ap = Parser(prog="python -m ffgym.docfigures", description=DESCRIPTION)
    ap.add_argument("--check", action="store_true", help="exit 1 if a block is out of date")
    ap.add_argument(
        "--root",
        metavar="DIR",
        help="the source checkout (default: the first directory from here upward whose "
        "pyproject.toml is ffgym's)",
    )
    ap.add_argument("blocks", nargs="*", help=f"blocks: {', '.join(BLOCKS)} (default: all)")
    args = ap.parse_args(list(argv) if argv is not None else None)
    unknown = [b for b in args.blocks if b not in BLOCKS]
    if unknown:
        ap.error(f"unknown block {unknown[0]!r}; known: {', '.join(BLOCKS)}")
    repo = find_repo(args.root)
    stale = 0
    for doc, names in documents(args.blocks).items():
        path = repo.root / doc
        text = path.read_text()
        new, changed = render(text, names, doc, repo)
        stale += len(changed)
        if args.check:
            for name in changed:
                print(f"{doc}: block {name!r} differs from what the code computes now")
            continue
        if changed:
            path.write_text(new)
        print(f"{doc}: {len(changed)} block(s) rewritten: {', '.join(changed) or 'none'}")
    return 1 if args.check and stale else 0
