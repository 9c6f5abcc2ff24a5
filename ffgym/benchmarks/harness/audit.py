"""``ffgym audit --plant-salt SALT RESULTS ...``: the salt holder checks a sweep's result files.

A private salt's job files record neither the plant draw nor any noise seed, only the truth hash
(``plant.truth_sha256``, :meth:`TrueParams.digest() <ffgym.config.TrueParams.digest>` of the
draw) and the salt's id. Whoever holds the salt recomputes each job's draw from the job seed
(``Seeds(seed, salt).plant``), rebuilds that plant and compares its digest with the file's; a
file that records its draw (the public salt) must record this one. One line per job, then a
summary.

Exit codes: 0 every job checked matches; 1 a mismatch, or a job of another salt; 2 a user error.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from ffgym.benchmarks.analysis.jobresult import JobResult
from ffgym.cliutil import Parser

_VERDICTS = ("ok", "mismatch", "other salt", "no plant")


def _parser() -> argparse.ArgumentParser:
    p = Parser(
        prog="ffgym audit",
        description="Recompute each job's plant draw from its seed and the plant salt and check "
        "the truth hash its result file records (private-salt files record no draw).",
    )
    p.add_argument(
        "results",
        nargs="+",
        type=Path,
        metavar="RESULTS",
        help="results directories (DIR/jobs/*.json) or job files",
    )
    p.add_argument(
        "--plant-salt",
        metavar="SALT",
        help="the salt the sweep ran with (default: $FFGYM_PLANT_SALT, else the public salt)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object per job")
    return p


def _jobs(paths: list[Path]) -> list[JobResult]:
    from ffgym.benchmarks.analysis import results
    from ffgym.errors import ResultsError

    jobs: list[JobResult] = []
    for p in paths:
        if p.is_dir():
            jobs += results.load_results([p])
        elif p.is_file():
            jobs.append(JobResult.load(p))
        else:
            raise ResultsError(f"no results directory or job file {p}")
    return jobs


def audit_job(job: JobResult, salt: str) -> dict[str, Any]:
    """The verdict on one job file: ``ok``, ``mismatch`` (the draw or the digest differs),
    ``other salt`` (the file's salt id is not ``salt``'s) or ``no plant`` (the job failed
    before its plant was drawn)."""
    from ffgym.benchmarks.harness.suites import JobSpec
    from ffgym.benchmarks.harness.sweep import make_cell
    from ffgym.seeds import Seeds, salt_id

    jid = job.job_id
    plant = job.plant
    if plant is None:
        return {"job_id": jid, "verdict": "no plant", "why": "the job recorded no plant"}
    if plant.salt != salt_id(salt):
        why = f"recorded salt {plant.salt}, this salt is {salt_id(salt)}"
        return {"job_id": jid, "verdict": "other salt", "why": why}
    spec = replace(JobSpec.from_dict(job.job.to_json()), plant_salt=salt)
    draw = Seeds(spec.seed, salt).plant
    if plant.draw is not None and plant.draw != draw:
        why = f"recorded draw {plant.draw}, the salt gives {draw}"
        return {"job_id": jid, "verdict": "mismatch", "why": why}
    digest = make_cell(spec, plant_seed=draw).plant.true.digest()
    if digest != plant.truth_sha256:
        why = f"truth_sha256 {plant.truth_sha256[:12]}..., the draw's {digest[:12]}..."
        return {"job_id": jid, "verdict": "mismatch", "why": why}
    return {"job_id": jid, "verdict": "ok", "why": f"truth_sha256 {digest[:12]}... matches"}


def audit_main(argv: Sequence[str]) -> int:
    from ffgym.seeds import plant_salt

    args = _parser().parse_args(list(argv))
    salt = plant_salt(args.plant_salt)
    verdicts = [audit_job(j, salt) for j in _jobs(args.results)]
    for v in verdicts:
        print(
            json.dumps(v) if args.json else f"{v['verdict'].upper():<10} {v['job_id']}: {v['why']}"
        )
    count = {k: sum(v["verdict"] == k for v in verdicts) for k in _VERDICTS}
    if not args.json:
        print(
            f"audit: {len(verdicts)} jobs, {count['ok']} match, {count['mismatch']} mismatch, "
            f"{count['other salt']} of another salt, {count['no plant']} without a plant"
        )
    return 1 if count["mismatch"] or count["other salt"] else 0
