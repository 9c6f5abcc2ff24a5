"""TOML tables checked value by value, for task files and suite files alike.

Every error is one line naming the file and the dotted key (:class:`Where`), raised as
:class:`~ffgym.errors.ConfigError`; TOML syntax errors name the line.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from ffgym.errors import ConfigError


class Where:
    """The file and the dotted key an error is about."""

    def __init__(self, file: str | Path, key: str = "") -> None:
        self.file, self.key = str(file), key

    def __truediv__(self, part: str | int) -> Where:
        k = f"{self.key}[{part}]" if isinstance(part, int) else f"{self.key}.{part}".strip(".")
        return Where(self.file, k)

    def error(self, msg: str) -> ConfigError:
        return ConfigError(f"{self.file}: {self.key}: {msg}" if self.key else f"{self.file}: {msg}")


def read_toml(file: str | Path) -> dict[str, Any]:
    f = Path(file)
    try:
        with f.open("rb") as fh:
            return tomllib.load(fh)
    except OSError as e:
        raise ConfigError(f"cannot read {f}: {e.strerror or e}") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{f}: TOML syntax error: {e}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{f}: not a UTF-8 text file") from None


def check_keys(
    d: Any, where: Where, allowed: set[str], required: frozenset[str] | set[str] = frozenset()
) -> None:
    if not isinstance(d, dict):
        raise where.error(f"must be a table, got {type(d).__name__}")
    unknown = sorted(set(d) - allowed)
    if unknown:
        raise (where / unknown[0]).error(f"unknown key; known: {', '.join(sorted(allowed))}")
    missing = sorted(required - set(d))
    if missing:
        raise (where / missing[0]).error("missing (required)")


def number(v: Any, where: Where, positive: bool = False, minimum: float | None = None) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise where.error(f"must be a number, got {v!r}")
    if positive and v <= 0:
        raise where.error(f"must be positive, got {v!r}")
    if minimum is not None and v < minimum:
        raise where.error(f"must be at least {minimum:g}, got {v!r}")
    return float(v)


def boolean(v: Any, where: Where) -> bool:
    if not isinstance(v, bool):
        raise where.error(f"must be true or false, got {v!r}")
    return v


def integer(v: Any, where: Where, minimum: int = 1) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
        raise where.error(f"must be an integer >= {minimum}, got {v!r}")
    return int(v)


def string(v: Any, where: Where) -> str:
    if not isinstance(v, str) or not v.strip():
        raise where.error(f"must be a non-empty string, got {v!r}")
    return v


def vec(v: Any, where: Where) -> tuple[float, float, float]:
    if not isinstance(v, list) or len(v) != 3:
        raise where.error(f"must be [x, y, z] (three numbers), got {v!r}")
    x, y, z = (number(c, where / i) for i, c in enumerate(v))
    return (x, y, z)


def vecs(v: Any, where: Where, minimum: int = 2) -> list[tuple[float, float, float]]:
    if not isinstance(v, list) or len(v) < minimum:
        raise where.error(f"must be a list of at least {minimum} points [x, y, z]")
    return [vec(p, where / i) for i, p in enumerate(v)]


def choice(v: Any, where: Where, known: tuple[str, ...] | list[str]) -> str:
    if v not in known:
        raise where.error(f"unknown value {v!r}; known: {', '.join(known)}")
    return str(v)


def robot_ref(v: Any, where: Where, base: Path) -> str:
    """A shipped robot name, or a URDF file (relative to the suite or task file)."""
    r = string(v, where)
    if r.lower().endswith(".urdf") and not Path(r).is_absolute():
        r = str((base / r).resolve())
    return r
