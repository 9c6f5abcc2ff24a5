"""``ffgym iso9283 ...``: the ISO 9283 path test on the command line."""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence

from ffgym.benchmarks.experiments.iso9283.experiment import run_experiment
from ffgym.benchmarks.experiments.iso9283.paths import RATED_SPEED
from ffgym.benchmarks.experiments.iso9283.report import format_table, save_plot
from ffgym.config import DEFAULT_ROBOT


def main(argv: Sequence[str] | None = None) -> int:
    """``ffgym iso9283 [--feedforward F] [--scenario S] [--seed N] [--cycles 10] [--json]
    [--plot FILE.png] [--quiet]``."""
    from ffgym.cliutil import (
        Parser,
        add_feedforward,
        add_quiet,
        add_scenario,
        add_seed,
        positive_int,
    )

    ap = Parser(
        prog="ffgym iso9283",
        description="ISO 9283 path test: AT_p, RT_p, CR, CO on a line, two circles and a "
        "corner path in the diagonal plane of a test cube, at 100/50/10 % of "
        f"the rated path speed ({RATED_SPEED} m/s).",
    )
    add_feedforward(ap)
    add_scenario(ap)
    add_seed(ap, "base noise seed (cycle j: seed + j)")
    ap.add_argument(
        "--cycles", type=positive_int, default=10, help="cycles per path and speed (>= 2)"
    )
    ap.add_argument(
        "--robot",
        default=DEFAULT_ROBOT,
        help="a shipped robot name or a URDF path (the cube stays in the cell frame; each "
        "shipped robot is mounted so that it lies in its workspace)",
    )
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--plot", metavar="FILE.png", help="test plane and AT_p bar plot")
    add_quiet(ap)
    args = ap.parse_args(list(sys.argv[1:] if argv is None else argv))
    res = run_experiment(
        args.feedforward,
        args.scenario,
        args.seed,
        args.cycles,
        progress=not args.quiet,
        keep=bool(args.plot),
        robot=args.robot,
    )
    if args.plot:
        save_plot(res, args.plot)
    res.pop("_records", None)
    if args.json:
        print(json.dumps(res))
    else:
        print(format_table(res))
        if args.plot:
            print(f"plot: {args.plot}")
    return 0
