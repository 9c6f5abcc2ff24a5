"""What every ``ffgym`` command line shares: the parser, the common options, progress bars.

Every command builds its parser from :class:`Parser`, so a bad argument is an
:class:`~ffgym.errors.FFGymError`: :func:`ffgym.cli.main` prints it as one line on stderr and
exits with code 2. Progress bars (tqdm) go to stderr, so ``--json`` output on stdout stays
machine-readable; ``--quiet`` switches them off on every command.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Collection, Iterable, Sequence
from typing import Any, NoReturn

from ffgym.errors import FFGymError

#: optional extras of the distribution and the import names they provide
EXTRAS: dict[str, tuple[str, ...]] = {
    "rl": ("torch", "stable_baselines3", "yaml"),
    "ml": ("xgboost", "sklearn"),
    "bo": ("optuna", "nevergrad"),
    "ray": ("ray",),
}


class Parser(argparse.ArgumentParser):
    """``argparse`` parser whose usage errors are one-line :class:`FFGymError` s (exit 2)."""

    def error(self, message: str) -> NoReturn:
        raise FFGymError(f"{self.prog}: {message}")


def _int_at_least(lo: int) -> Any:
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"expected an integer >= {lo}, got {v}")
        return v

    parse.__name__ = f"integer >= {lo}"
    return parse


def positive_float(text: str) -> float:
    """argparse ``type=`` for magnitudes that must be finite and above 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text}")
    return v


positive_float.__name__ = "number > 0"

#: the servo-tuning fields of :class:`~ffgym.config.ControllerConfig` that ``--servo`` may set
SERVO_FIELDS = ("velocity_bandwidth_hz", "integral_corner_ratio", "kp", "position_vff_gain")


def servo_setting(text: str) -> tuple[str, float | tuple[float, ...]]:
    """argparse ``type=`` for ``--servo FIELD=VALUE``: a servo-tuning field of the controller
    configuration (:data:`SERVO_FIELDS`) and its value: positive numbers, for the per-joint
    fields one per joint from joint 1, comma-separated (one number: every joint)."""
    name, eq, value = text.partition("=")
    if not eq or name not in SERVO_FIELDS:
        raise argparse.ArgumentTypeError(
            f"expected FIELD=VALUE with FIELD one of {', '.join(SERVO_FIELDS)}, got {text!r}"
        )
    if name == "position_vff_gain":  # 0 (no velocity feedforward) is a valid setting
        try:
            v = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {value!r}") from None
        if not 0.0 <= v <= 1.0:
            raise argparse.ArgumentTypeError(f"{name} must be within [0, 1], got {value}")
        return name, v
    parts = [positive_float(x) for x in value.split(",")]
    if name == "integral_corner_ratio":
        if len(parts) != 1:
            raise argparse.ArgumentTypeError(f"{name} takes one number, got {value!r}")
        return name, parts[0]
    return name, tuple(parts)  # the servo gives joints past the last value the last value


#: argparse ``type=`` for seeds and counts that may be 0
nonnegative_int = _int_at_least(0)
#: argparse ``type=`` for counts that must be at least 1
positive_int = _int_at_least(1)


def add_seed(p: argparse.ArgumentParser, help: str = "noise seed (>= 0)") -> None:
    p.add_argument("--seed", type=nonnegative_int, default=0, help=help)


def add_plant_seed(p: argparse.ArgumentParser) -> None:
    """``--plant-seed N``: a draw of the scenario's plant family (default: its reference draw)."""
    p.add_argument(
        "--plant-seed",
        type=nonnegative_int,
        default=None,
        help="plant draw of the scenario's family (>= 0; default: the reference draw)",
    )


def add_quiet(p: argparse.ArgumentParser) -> None:
    """``--quiet``: no progress bar (``--no-progress`` is a hidden alias of it)."""
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    p.add_argument("--no-progress", dest="quiet", action="store_true", help=argparse.SUPPRESS)


def scenario_name(text: str) -> str:
    """argparse ``type=`` for scenario names (:func:`ffgym.config.get_scenario` decides)."""
    from ffgym.config import get_scenario
    from ffgym.errors import ConfigError

    try:
        get_scenario(text)
    except ConfigError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text


def add_scenario(p: argparse.ArgumentParser, default: str | None = "default") -> None:
    """``--scenario NAME`` (``default=None``: the command's own default, e.g. the suite's)."""
    from ffgym.config import SCENARIOS

    p.add_argument(
        "--scenario",
        default=default,
        type=scenario_name,
        metavar="NAME",
        help="plant scenario: ideal (true plant = nominal model), default (the leaderboard "
        "plant), hard (larger errors, delay, elastic gears); all: "
        f"{', '.join(SCENARIOS)}, or SCENARIO-no-EFFECT with one effect switched off "
        + (f"(default: {default})" if default else "(default: the suite's)"),
    )


class _DeprecatedAlias(argparse.Action):
    """An old option name that still works, with a one-line warning on stderr."""

    def __init__(self, option_strings: Sequence[str], dest: str, new: str, **kw: Any) -> None:
        self.new = new
        super().__init__(option_strings, dest, **kw)

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        print(
            f"{parser.prog}: warning: {option_string} is deprecated; use {self.new}",
            file=sys.stderr,
        )
        setattr(namespace, self.dest, values)


def add_feedforward(p: argparse.ArgumentParser) -> None:
    """``--feedforward none|standard|model`` (the old ``--controller`` is a deprecated alias;
    "controller" names the controller configuration: siasun, krc1, comrade)."""
    from ffgym.feedforward import FEEDFORWARD_MODES

    p.add_argument(
        "--feedforward",
        default="standard",
        choices=FEEDFORWARD_MODES,
        help="none: no feedforward; standard: unity velocity feedforward (the factory "
        "default); model: nominal inverse-dynamics torque + unity velocity feedforward",
    )
    p.add_argument(
        "--controller",
        dest="feedforward",
        choices=FEEDFORWARD_MODES,
        action=_DeprecatedAlias,
        new="--feedforward",
        help=argparse.SUPPRESS,
    )


def progress(total: int, desc: str, quiet: bool = False, unit: str = "run") -> Any:
    """A tqdm bar on stderr (``with progress(n, "bench") as bar: ... bar.update()``)."""
    from tqdm import tqdm

    return tqdm(
        total=total,
        desc=desc,
        unit=unit,
        disable=quiet,
        file=sys.stderr,
        dynamic_ncols=True,
        mininterval=0.5,
    )


def require(extra: str, command: str) -> None:
    """One-line error if a package of an optional extra cannot be imported."""
    for m in EXTRAS[extra]:
        try:
            importlib.import_module(m)
        except ImportError:
            raise FFGymError(missing_message(m, command)) from None


def missing_message(module: str, command: str = "this command") -> str:
    """The one-line message for a missing optional package."""
    top = module.split(".")[0]
    extra = next((e for e, mods in EXTRAS.items() if top in mods), None)
    how = f'pip install "ffgym[{extra}]"' if extra else f"pip install {top}"
    if extra == "rl":
        how += " (install a CPU build of torch first: see the README, Install)"
    return f"{command} needs the Python package {top!r}, which is not installed: {how}"


def text_table(
    head: Sequence[str], rows: Iterable[Sequence[object]], right: Collection[int] = ()
) -> list[str]:
    """Lines of a plain-text table: every column as wide as its widest entry (a long name
    widens its column, never shifts the others), two spaces between columns, the columns
    numbered in ``right`` right-aligned (numbers)."""
    cells = [[str(x) for x in r] for r in (head, *rows)]
    widths = [max(len(r[i]) for r in cells) for i in range(len(head))]
    return [
        "  ".join(
            x.rjust(w) if i in right else x.ljust(w) for i, (x, w) in enumerate(zip(r, widths))
        ).rstrip()
        for r in cells
    ]
