"""Shared pieces of the RL tuners: the low-dimensional action map and the metadata stored next to
every trained model (training itself, its path set and env wrappers:
:mod:`ffgym.benchmarks.experiments.rl`).

Why a low-dimensional action: the generalisation suite runs every task on the ``velocity``
interface, where ``vff-poly`` has 24 entries (u0..u3 per joint). The entry that matters is u2
(acceleration feedforward through the velocity loop, s): it compensates the inertia the servo
gains were not tuned for. A few thousand plant runs suffice to learn 6 numbers that depend on
the task descriptor; they do not suffice for 24. :class:`ActionMap` maps an action in
``[-1, 1]^k`` onto chosen entries of the parametrisation's normalised box (others stay at 0,
the standard controller), with a ``scale`` so that the useful region is not a sliver of it.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ffgym.errors import ConfigError
from ffgym.provenance import with_stack

META_FILE = "meta.json"
MODEL_FILE = "model.zip"
VECNORM_FILE = "vecnormalize.pkl"
META_SCHEMA = "ffgym.rl.model/1"


# --------------------------------------------------------------------------- action map


@dataclass(frozen=True)
class ActionMap:
    """Action ``a`` in ``[-1, 1]^k`` -> normalised parameter vector ``u`` of ``parametrization``:
    ``u[i] = scale * a[m]`` for the m-th selected entry, 0 elsewhere (0 = standard controller).

    ``entries``: name prefixes of the parametrisation's parameters (``u2`` selects ``u2_j1`` ..
    ``u2_j6`` of ``vff-poly``; ``g`` selects the gains of ``tff-gain``)."""

    parametrization: str = "vff-poly"
    entries: tuple[str, ...] = ("u2",)
    scale: float = 0.3

    def __post_init__(self) -> None:
        if not (np.isfinite(self.scale) and 0 < self.scale <= 1):
            raise ConfigError(f"action_map.scale must be in (0, 1], got {self.scale!r}")

    def indices(self, names: list[str]) -> np.ndarray:
        idx = [i for i, n in enumerate(names) if n.split("_")[0] in self.entries]
        if not idx:
            raise ConfigError(
                f"action_map entries {list(self.entries)} select none of "
                f"{self.parametrization!r}'s parameters ({', '.join(names[:8])} ...)"
            )
        return np.asarray(idx, dtype=int)

    def to_normalized(self, a: np.ndarray, names: list[str]) -> np.ndarray:
        idx = self.indices(names)
        a = np.clip(np.asarray(a, dtype=float).reshape(-1), -1.0, 1.0)
        if a.shape != idx.shape:
            raise ValueError(f"action must have {idx.size} entries, got {a.size}")
        u = np.zeros(len(names))
        u[idx] = self.scale * a
        return u

    @classmethod
    def from_dict(cls, d: dict[str, Any] | None) -> ActionMap:
        d = dict(d or {})
        unknown = set(d) - {"parametrization", "entries", "scale"}
        if unknown:
            raise ConfigError(f"unknown action_map key(s): {', '.join(sorted(unknown))}")
        if "entries" in d:
            d["entries"] = tuple(d["entries"])
        return cls(**d)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["entries"] = list(self.entries)
        return d


# --------------------------------------------------------------------------- metadata


def write_meta(folder: Path, meta: dict[str, Any]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / META_FILE).write_text(
        json.dumps(with_stack({"schema": META_SCHEMA, **meta}), indent=2) + "\n"
    )


def read_meta(folder: Path) -> dict[str, Any]:
    p = Path(folder) / META_FILE
    if not p.exists():
        raise ConfigError(
            f"{folder} is not a trained ffgym RL model (no {META_FILE}); "
            "train one with `ffgym train ALGO --out DIR`"
        )
    meta = json.loads(p.read_text())
    if meta.get("schema") != META_SCHEMA:
        raise ConfigError(f"{p}: schema {meta.get('schema')!r}, expected {META_SCHEMA!r}")
    return meta


def now() -> float:
    return time.perf_counter()
