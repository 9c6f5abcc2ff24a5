"""Tables of the tuners beyond the papers, generated from benchmark results.

``python -m ffgym.benchmarks.experiments.tuner_tables moonshot DIR [DIR ...] [--moonshot twin-ilc]``
    For each task of the ``paper`` suite: the best paper method (lowest mean final error on its
    paper's objective metric, fresh-noise evaluation on the training task), its final error and
    runs; the moonshot's runs to reach that error (median over seeds of the first trial whose
    metric is at or below it; ``-`` if never), its final error at the budget and the ratio.
    ``DIR``: results folders of ``ffgym bench --suite paper`` holding both tuners' jobs.

``python -m ffgym.benchmarks.experiments.tuner_tables heldout --out DIR [--tuners zero-shot,twin-ilc]``
    Runs (resumable) and tabulates the held-out paths of the ``generalization`` suite: the gain
    of each tuner's ``feedforward()`` on every held-out path after tuning on ``lange-path2``
    (0 runs on the held-out path), and after ``--runs`` runs on that path itself (each held-out
    path as a training task, velocity interface, same objective). SAC's committed held-out gain
    is the comparison the leaderboard states.

Bad arguments: one line, exit code 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ffgym.benchmarks.analysis import results as res
from ffgym.benchmarks.analysis.tuner_tables import (
    heldout_markdown,
    moonshot_markdown,
    moonshot_rows,
)
from ffgym.benchmarks.harness import (
    PAPER_OBJECTIVE,
    JobSpec,
    Study,
    Suite,
    SuiteEntry,
    TunerChoice,
    expand,
    get_suite,
    run_study,
)
from ffgym.errors import FFGymError


def heldout_specs(tuners: list[str], seeds: int, runs: int) -> tuple[list[JobSpec], list[JobSpec]]:
    """(generalization jobs, held-out-path tuning jobs)."""
    gen = get_suite("generalization")
    entry = gen.entries[0]
    names: list[str | TunerChoice] = list(tuners)
    a = expand(gen, tuners=names, seeds=seeds, budget=runs)
    own = Suite(
        "heldout-tune",
        "each held-out path of the generalization suite as its own training task",
        tuple(
            SuiteEntry(c.task, entry.objective, interface=entry.interface) for c in entry.heldout
        ),
        tuners=tuple(tuners),
        seeds=seeds,
        budget=runs,
    )
    return a, expand(own, tuners=names, seeds=seeds, budget=runs)


def heldout_study(tuners: list[str], seeds: int, runs: int) -> Study:
    """The held-out table as a study: its jobs and the table of their records."""
    gen, own = heldout_specs(tuners, seeds, runs)
    return Study(
        "heldout",
        tuple(gen + own),
        lambda jobs: heldout_markdown(jobs, tuners, runs),
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ffgym.benchmarks.experiments.tuner_tables")
    sub = ap.add_subparsers(dest="cmd", required=True)
    m = sub.add_parser("moonshot", help="moonshot vs best paper method per paper task")
    m.add_argument("dirs", nargs="+", type=Path)
    m.add_argument("--moonshot", default="twin-ilc")
    h = sub.add_parser("heldout", help="held-out paths: gain at 0 runs and after --runs runs")
    h.add_argument("--out", type=Path, required=True)
    h.add_argument("--tuners", default="zero-shot,twin-ilc")
    h.add_argument("--seeds", type=int, default=2)
    h.add_argument("--runs", type=int, default=3)
    h.add_argument("--workers", type=int, default=1)
    a = ap.parse_args(argv)
    try:
        if a.cmd == "moonshot":
            rows = moonshot_rows(res.load_results(a.dirs), a.moonshot, PAPER_OBJECTIVE)
            if not rows:
                raise FFGymError(
                    f"no paper task has jobs of both {a.moonshot} and a paper method in "
                    + ", ".join(map(str, a.dirs))
                )
            print(moonshot_markdown(rows, a.moonshot))
            return 0
        tuners = [t for t in a.tuners.split(",") if t]
        print(run_study(heldout_study(tuners, a.seeds, a.runs), a.out, workers=a.workers))
        return 0
    except FFGymError as e:
        print(f"ffgym: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
