"""The benchmark: ``harness/`` runs jobs and writes their records, ``analysis/`` reads the
records (statistics, tables, report, page, gate), ``experiments/`` declares studies on top of
both, and ``cli`` holds the commands (layers in docs/architecture.md)."""

from pathlib import Path

#: the shipped suite files (TOML data, read by the harness's parser and by the analysis, which
#: orders its tables by them)
SUITE_DIR = Path(__file__).with_name("suites")
