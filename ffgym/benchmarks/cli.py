"""``ffgym bench`` and ``ffgym report`` (called by :mod:`ffgym.cli`; each returns an exit code).

    ffgym bench --suite S|F.toml [--tuners a,b] [--seeds N] [--budget K] --out DIR [--workers N]
                [--executor local|ray] [--resume [--retry-failed]] [--mix]
                [--check FILE [--allow-missing]]
                [--plant-salt SALT] [--tuner-arg NAME.KEY=VALUE ...]
                [--isolate | --no-isolate] [--tuner-timeout S] [--tuner-memory MB]
                [--tuner-scratch MB] [--tuner-max-reply MB] [--weak-isolation]
    ffgym report DIR [DIR ...] --out FOLDER [--html] [--write-check FILE --tolerance PCT]

Exit codes: 0 ok; 1 a job failed or ``--check`` failed (a regression, an entry missing from
the run, a failed job, a refused or faulted evaluation, a value that is not finite:
:mod:`ffgym.benchmarks.analysis.gate`); 2 a user error (one line).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ffgym.cliutil import Parser, add_quiet, add_scenario, positive_int
from ffgym.errors import FFGymError

if TYPE_CHECKING:
    from ffgym.benchmarks.analysis.jobresult import JobResult
    from ffgym.benchmarks.harness.isolation import Isolation
    from ffgym.benchmarks.harness.suites import JobSpec


def _bench_parser() -> argparse.ArgumentParser:
    from ffgym.benchmarks.harness.suitefile import SUITES
    from ffgym.config import INTERFACES, shipped_robots

    p = Parser(
        prog="ffgym bench",
        description="Run a benchmark suite: task x tuner x seed jobs "
        "with a plant-run budget; each finished job is written atomically to DIR/jobs.",
    )
    p.add_argument(
        "--suite",
        required=True,
        metavar="NAME|FILE.toml",
        help=f"a shipped suite ({', '.join(sorted(SUITES))}) or a suite file (docs/tasks.md)",
    )
    p.add_argument(
        "--tasks", help="comma-separated training tasks of the suite to keep (default: all)"
    )
    p.add_argument(
        "--tuners",
        help="comma-separated tuners (default: the suite's): registered or installed names "
        "(`ffgym tuners`), package.module:Class, path/to/file.py:Class, each optionally "
        "NAME=TUNER to name it (e.g. cma-small=cma-es)",
    )
    p.add_argument(
        "--tuner-arg",
        action="append",
        default=[],
        metavar="NAME.KEY=VALUE",
        help="a constructor argument of a listed tuner (VALUE read as TOML: 4, 0.1, true, "
        '"text"); repeatable, e.g. --tuners cma-small=cma-es --tuner-arg cma-small.popsize=4',
    )
    p.add_argument("--seeds", type=positive_int, help="job seeds 0..N-1 (default: the suite's)")
    p.add_argument(
        "--budget", type=positive_int, help="plant runs per job, identification runs included"
    )
    p.add_argument("--out", required=True, type=Path, help="results directory")
    p.add_argument("--workers", type=positive_int, default=1, help="parallel processes / Ray CPUs")
    p.add_argument(
        "--executor",
        choices=("local", "ray"),
        default="local",
        help="local processes (default) or Ray (the ray extra)",
    )
    p.add_argument("--ray-address", help="connect to this Ray cluster (default: start a local one)")
    p.add_argument("--resume", action="store_true", help="skip jobs already finished in --out")
    p.add_argument(
        "--retry-failed",
        action="store_true",
        help="with --resume: rerun the jobs of --out that failed (implies --resume)",
    )
    p.add_argument(
        "--mix",
        action="store_true",
        help="allow --out to hold another sweep (different jobs) and add this one's to it",
    )
    p.add_argument(
        "--check",
        type=Path,
        metavar="FILE",
        help="exit 1 with one line per failing entry of the committed numbers in FILE: worse "
        "than their tolerance, missing from the run, a failed job, a refused or faulted "
        "evaluation, a value that is not finite",
    )
    p.add_argument(
        "--allow-missing",
        action="store_true",
        help="with --check: a partial check; entries (or seeds) of FILE that are not in this "
        "run pass, the others are checked",
    )
    p.add_argument("--parametrization", help="override every tuner's parametrisation")
    p.add_argument(
        "--interface",
        choices=INTERFACES,
        help="override the controller interface of every task",
    )
    add_scenario(p, default=None)
    p.add_argument(
        "--plant-salt",
        metavar="SALT",
        help="private salt of the hidden plant draws and noise seeds (default: "
        "$FFGYM_PLANT_SALT, else the public salt); result files record only its hash",
    )
    _add_isolation(p)
    p.add_argument(
        "--robot",
        help="train every entry on this robot: a shipped robot name "
        f"({', '.join(shipped_robots())}) or a URDF path (default: each suite entry's robot, "
        "ffr14 unless the suite says otherwise)",
    )
    add_quiet(p)
    return p


def _print_summary(jobs: list[JobResult]) -> None:
    from ffgym.benchmarks.analysis.tables import objective_metric
    from ffgym.config import robot_label

    rows: dict[tuple[str, str, str, str], list[float]] = {}
    for j in jobs:
        if not j.ok:
            continue
        om = objective_metric(j.job.objective)
        for e in j.evals:
            key = (robot_label(j.job.robot), j.job.task, e.condition, j.job.tuner)
            imp = e.improvement_pct[om]
            rows.setdefault(key, []).append(imp if imp is not None else np.nan)
    print(
        f"{'robot':<8} {'task':<16} {'eval':<16} {'tuner':<16} {'seeds':>5} "
        f"{'improvement % (mean)':>22}"
    )
    for (robot, task, cond, tuner), v in sorted(rows.items()):
        print(f"{robot:<8} {task:<16} {cond:<16} {tuner:<16} {len(v):>5} {np.nanmean(v):>22.2f}")


def _add_isolation(p: argparse.ArgumentParser) -> None:
    from ffgym.benchmarks.harness.isolation import (
        DEFAULT_JOB_TIMEOUT_S,
        DEFAULT_MEMORY_MB,
        DEFAULT_TIMEOUT_S,
    )
    from ffgym.benchmarks.harness.isolation.config import DEFAULT_MAX_REPLY_MB, DEFAULT_SCRATCH_MB

    p.add_argument(
        "--isolate",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="run each job's tuner in its own process that gets only views, measurements and "
        "scores (default: for every tuner that is not a registered one and every job under a "
        "private salt); --no-isolate runs every tuner in the harness's process (development)",
    )
    p.add_argument(
        "--tuner-timeout",
        type=_seconds,
        default=DEFAULT_TIMEOUT_S,
        metavar="SECONDS",
        help="isolated tuners: wall-clock limit of each call (setup, ask, tell, best, "
        "feedforward); a call over it ends the tuner and fails the job "
        f"(default {DEFAULT_TIMEOUT_S:g})",
    )
    p.add_argument(
        "--tuner-job-timeout",
        type=_seconds,
        default=DEFAULT_JOB_TIMEOUT_S,
        metavar="SECONDS",
        help="isolated tuners: limit of all calls of one job together "
        f"(default {DEFAULT_JOB_TIMEOUT_S:g})",
    )
    p.add_argument(
        "--tuner-memory",
        type=_megabytes,
        default=DEFAULT_MEMORY_MB,
        metavar="MB",
        help="isolated tuners: address-space limit of the tuner process "
        f"(default {DEFAULT_MEMORY_MB}; 0: none)",
    )
    p.add_argument(
        "--tuner-scratch",
        type=_megabytes,
        default=DEFAULT_SCRATCH_MB,
        metavar="MB",
        help="sealed tuners: size of the scratch folder, the only place the tuner can write, "
        f"and of the largest file it may write (default {DEFAULT_SCRATCH_MB})",
    )
    p.add_argument(
        "--tuner-max-reply",
        type=_megabytes,
        default=DEFAULT_MAX_REPLY_MB,
        metavar="MB",
        help="isolated tuners: the largest reply read from the tuner process; a longer one "
        f"fails the job before it is read (default {DEFAULT_MAX_REPLY_MB})",
    )
    p.add_argument(
        "--weak-isolation",
        action="store_true",
        help="under a private salt, run the tuners even where they cannot be sealed "
        "(no bubblewrap): namespaces only, or a plain process; every job file and the report "
        "record it (default: such a sweep is refused, exit 2)",
    )


def _seconds(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"expected seconds > 0, got {text}")
    return v


def _megabytes(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer of MB, got {text!r}") from None
    if v != 0 and v < 64:
        raise argparse.ArgumentTypeError(f"expected 0 (no limit) or >= 64 MB, got {v}")
    return v


def _isolation(args: argparse.Namespace, jobs: Sequence[JobSpec]) -> Isolation:
    """The sweep's isolation policy: the tuners never see the check file (nor ``--out``: the
    sweep adds it). Under a private salt a tuner that cannot be sealed is refused before any
    run (exit 2), unless ``--weak-isolation``."""
    from ffgym.benchmarks.harness.isolation import Isolation

    iso = Isolation(
        mode={None: "auto", True: "on", False: "off"}[args.isolate],
        timeout_s=args.tuner_timeout,
        job_timeout_s=args.tuner_job_timeout,
        memory_mb=args.tuner_memory or None,
        weak=args.weak_isolation,
        scratch_mb=args.tuner_scratch,
        max_reply_mb=args.tuner_max_reply,
    )
    return iso.for_sweep([str(args.check)] if args.check else [], [j.tuner_load for j in jobs])


def bench_main(argv: Sequence[str]) -> int:
    from ffgym.benchmarks import harness
    from ffgym.benchmarks.analysis import results
    from ffgym.benchmarks.analysis.gate import gate, read_check
    from ffgym.benchmarks.harness.suitefile import get_suite
    from ffgym.benchmarks.harness.suites import expand, tuner_args
    from ffgym.seeds import plant_salt

    args = _bench_parser().parse_args(list(argv))
    suite = get_suite(args.suite)
    tuners = [t.strip() for t in args.tuners.split(",") if t.strip()] if args.tuners else None
    tasks = [t.strip() for t in args.tasks.split(",") if t.strip()] if args.tasks else None
    jobs = expand(
        suite,
        tuners,
        args.seeds,
        args.budget,
        args.parametrization,
        args.interface,
        args.scenario,
        tasks=tasks,
        plant_salt=plant_salt(args.plant_salt),
        robot=args.robot,
        tuner_args=tuner_args(args.tuner_arg),
    )
    if args.check is not None and not args.check.is_file():
        raise FFGymError(f"check file {args.check} does not exist")
    if args.allow_missing and args.check is None:
        raise FFGymError("--allow-missing needs --check FILE")
    # the committed numbers are read before any tuner runs; the verdict is on this process's
    # results (resumed jobs: read back, digests checked), never on files a tuner could reach
    entries = read_check(args.check) if args.check is not None else None
    ran: dict[str, JobResult] = {}
    resumed = (args.resume or args.retry_failed) and any((args.out / "jobs").glob("[!.]*.json"))
    finished = results.load_results([args.out]) if resumed else []
    outcome = harness.run_sweep(
        jobs,
        args.out,
        workers=args.workers,
        executor=args.executor,
        resume=args.resume,
        progress=not args.quiet,
        ray_address=args.ray_address,
        retry_failed=args.retry_failed,
        mix=args.mix,
        isolation=_isolation(args, jobs),
        on_job=lambda r: ran.update({r["job"]["job_id"]: results.as_results([r])[0]}),
    )
    ids = {j.job_id for j in jobs}
    before = {j.job_id: j for j in finished if j.job_id in ids}
    done = sorted({**before, **ran}.values(), key=lambda j: j.job_id)
    print(
        f"suite {suite.name}: {outcome.total} jobs ({outcome.ran} run, {outcome.skipped} "
        f"already finished), {len(outcome.failed)} failed; results in {args.out}"
    )
    _print_summary(done)
    code = 0
    for jid in outcome.failed:
        err = next(j.error for j in done if j.job_id == jid)
        print(f"FAILED {jid}: {err}")
        code = 1
    if args.check is not None:
        verdict = gate(done, args.check, allow_missing=args.allow_missing, entries=entries)
        for f in verdict.failures:
            print(f.line)
        print(verdict.summary(args.check))
        if not verdict.ok:
            code = 1
    return code


def _report_parser() -> argparse.ArgumentParser:
    p = Parser(
        prog="ffgym report",
        description="Markdown tables and PNG plots of one or more "
        "results directories (merged; e.g. one per tuner family).",
    )
    p.add_argument("dirs", nargs="+", type=Path, metavar="DIR", help="results directories")
    p.add_argument("--out", required=True, type=Path, metavar="FOLDER", help="report folder")
    p.add_argument("--title", default="ffgym benchmark results", help="page title")
    p.add_argument(
        "--html",
        action="store_true",
        help="also write FOLDER/index.html: a self-contained leaderboard page (sortable, "
        "filterable tables, embedded plots, links to each job's JSON)",
    )
    p.add_argument("--preamble", type=Path, help="Markdown file inserted under the title")
    p.add_argument(
        "--write-check",
        type=Path,
        metavar="FILE",
        help="also write the committed numbers for `ffgym bench --check`",
    )
    p.add_argument(
        "--tolerance",
        type=float,
        default=5.0,
        help="relative tolerance of --write-check entries, %% (default 5)",
    )
    return p


def report_main(argv: Sequence[str]) -> int:
    from ffgym.benchmarks.analysis import results
    from ffgym.benchmarks.analysis.report import write_check, write_report

    args = _report_parser().parse_args(list(argv))
    jobs = results.load_results(args.dirs)
    pre = ""
    if args.preamble:
        try:
            pre = args.preamble.read_text()
        except OSError as e:
            raise FFGymError(f"cannot read --preamble {args.preamble}: {e.strerror}") from None
    out = write_report(
        jobs,
        args.out,
        title=args.title,
        sources=[str(d) for d in args.dirs],
        preamble=pre,
        html=args.html,
    )
    print(f"report of {len(jobs)} jobs: {out}")
    if args.html:
        print(f"leaderboard page: {out.with_name('index.html')}")
    if args.write_check:
        n = write_check(jobs, args.write_check, args.tolerance)
        print(f"check file with {n} entries (tolerance {args.tolerance:g} %): {args.write_check}")
    return 0


if __name__ == "__main__":
    sys.exit(bench_main(sys.argv[1:]))
