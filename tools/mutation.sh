#!/usr/bin/env bash
# Mutation testing of ffgym's core with mutmut 3 (pip install -e ".[mutation]"), by hand or on a
# schedule, never in the per-commit CI (docs/testing.md has the last score and every survivor).
#
#   tools/mutation.sh [quick|core] [MAX_CHILDREN]
#
# core  (default): [tool.mutmut] of pyproject.toml as it is: trials, feedforward, metrics,
#       seeds, the gate and the report's statistics against their tests (hours on one core);
# quick: metrics, seeds and the gate against tests/test_metrics.py, tests/test_gate.py and the
#       seed tests (about 20 minutes on one core).
# MAX_CHILDREN: parallel mutants (default 1; every one is a forked pytest process).
#
# It runs in a scratch copy of the work tree (mutmut writes a mutants/ folder next to the code),
# at nice 10, and prints the score and the surviving mutants; `MUTATION_KEEP=1` keeps the copy
# (then `cd` there and `mutmut show NAME` shows a mutant's diff).
set -euo pipefail
profile=${1:-core}
children=${2:-1}
repo=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/ffgym-mutation.XXXXXX")
[ "${MUTATION_KEEP:-0}" = 1 ] || trap 'rm -rf "$work"' EXIT
cd "$repo"
git ls-files -co --exclude-standard -z | tar --null -T - -cf - | tar -xf - -C "$work"
cd "$work"
case "$profile" in
  core) ;;
  quick)
    python - <<'PY'
import re
from pathlib import Path

p = Path("pyproject.toml")
text = p.read_text()
quick = '''[tool.mutmut]
source_paths = ["ffgym"]
only_mutate = ["ffgym/metrics.py", "ffgym/seeds.py", "ffgym/benchmarks/analysis/gate.py"]
also_copy = ["leaderboard/results/smoke", "leaderboard/check-smoke.json"]
pytest_add_cli_args = ["-p", "no:cacheprovider", "-x"]
pytest_add_cli_args_test_selection = [
  "tests/test_metrics.py",
  "tests/test_gate.py",
  "tests/test_harness.py::test_seeds_distinct_and_stable",
  "tests/test_harness.py::test_seeds_reproduce_the_committed_files",
  "tests/test_harness.py::test_salt_ids",
]
'''
text, n = re.subn(r"\[tool\.mutmut\]\n(?:(?!\n\[).)*\n", quick, text, count=1, flags=re.S)
assert n == 1, "no [tool.mutmut] table in pyproject.toml"
p.write_text(text)
PY
    ;;
  *) echo "usage: tools/mutation.sh [quick|core] [MAX_CHILDREN]" >&2; exit 2 ;;
esac
echo "mutation testing ($profile) in $work, $children child(ren)"
start=$SECONDS
OMP_NUM_THREADS=1 nice -n 10 mutmut run --max-children "$children" > mutmut-run.log 2>&1 || {
  tail -c 2000 mutmut-run.log; exit 1; }
mutmut results --all true > mutmut-results.txt 2>/dev/null || mutmut results > mutmut-results.txt
python - "$((SECONDS - start))" <<'PY'
import collections
import sys
from pathlib import Path

rows = [l.strip().rsplit(": ", 1) for l in Path("mutmut-results.txt").read_text().splitlines()]
status = collections.Counter(s for _, s in rows if _)
total = sum(status.values())
killed = status.get("killed", 0) + status.get("caught by type check", 0)
print(f"{total} mutants in {int(sys.argv[1]) // 60} min: " + ", ".join(
    f"{n} {s}" for s, n in status.most_common()))
if total:
    print(f"score (killed / all): {killed / total:.1%}")
survivors = [name for name, s in rows if s in ("survived", "no tests", "timeout", "suspicious")]
print("not killed:")
for name in survivors:
    print("   ", name)
PY
