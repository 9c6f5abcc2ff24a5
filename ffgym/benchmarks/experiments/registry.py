"""The one registry of experiments (nevergrad's experiment registry is the model).

An experiment is a command that runs the harness or the trial loop for a purpose and prints or
writes what it found: a paper's tables (``ffgym reproduce NAME``), the band table and its
ablation, the ISO 9283 path test, RL training, the held-out tables. Each entry names its entry
point as ``module:function`` so that listing the registry imports nothing heavy (an experiment
may need an optional extra). ``ffgym experiment`` lists them; ``ffgym experiment NAME ...``
runs one. Each entry also declares ``quick``: the arguments of a small run of it (``{tmp}``:
a scratch folder), which a test runs for every registered experiment.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

from ffgym.errors import ConfigError

Kind = Literal["reproduce", "study", "training"]
Main = Callable[[Sequence[str] | None], int]

_PKG = "ffgym.benchmarks.experiments"


@dataclass(frozen=True)
class Experiment:
    """One registered experiment: its name, its ``main(argv) -> exit code`` and what it does."""

    name: str
    entry: str  # "module:function"
    kind: Kind
    description: str
    # the arguments of a small run (a smoke test of the whole command; "{tmp}": a scratch
    # folder), and whether even that takes long (the test suite's slow marker)
    quick: tuple[str, ...] = ()
    quick_is_slow: bool = False
    extra: str | None = None  # the optional extra it needs (None: the core install)

    def quick_argv(self, tmp: str) -> list[str]:
        return [a.replace("{tmp}", tmp) for a in self.quick]

    def load(self) -> Main:
        mod, fn = self.entry.split(":")
        main: Main = getattr(importlib.import_module(mod), fn)
        return main


EXPERIMENTS: dict[str, Experiment] = {
    e.name: e
    for e in (
        Experiment(
            "xgboost-ilc",
            f"{_PKG}.reproduce_xgboost_ilc:main",
            "reproduce",
            "first paper: XGBoost torque residuals + ILC of the velocity feedforward (Tables 2-4)",
            quick=("--trees", "5", "--quiet", "--json"),
            quick_is_slow=True,
            extra="ml",
        ),
        Experiment(
            "lange",
            f"{_PKG}.reproduce_lange:main",
            "reproduce",
            "second paper: Kalman-filter learning of the maximal path error (Table 1)",
            quick=("--stage-runs", "1", "--quiet", "--json"),
            quick_is_slow=True,
        ),
        Experiment(
            "pre-compensation",
            f"{_PKG}.reproduce_precomp:main",
            "reproduce",
            "third paper: model-based trajectory pre-compensation (Tables 1-3)",
            quick=("--n-tune", "1", "--n-eval", "1", "--quiet", "--json"),
            quick_is_slow=True,
        ),
        Experiment(
            "bands",
            f"{_PKG}.fidelity:main",
            "study",
            "the papers' gains in their bands; --plant-seeds, --ablation, --convergence",
            quick=("--papers", "pre-compensation", "--json"),
            quick_is_slow=True,
        ),
        Experiment(
            "iso9283",
            f"{_PKG}.iso9283:main",
            "study",
            "the ISO 9283 path test (path accuracy, repeatability, corner errors)",
            quick=("--cycles", "2", "--quiet", "--json"),
            quick_is_slow=True,
        ),
        Experiment(
            "heldout",
            f"{_PKG}.tuner_tables:main",
            "study",
            "tuner tables: zero-shot and moonshot tuners on held-out paths",
            quick=(  # the committed leaderboard jobs (the heldout mode runs jobs: minutes)
                "moonshot",
                "leaderboard/results/paper-new",
                "leaderboard/results/paper-pre-compensation",
            ),
        ),
        Experiment(
            "oracle",
            f"{_PKG}.oracle:main",
            "study",
            "the leaderboard's reference row: ILC on the true link error (no user can run it)",
            quick=(
                "--out",
                "{tmp}/oracle",
                "--tasks",
                "linear",
                "--seeds",
                "1",
                "--budget",
                "2",
                "--quiet",
            ),  # fmt: skip
        ),
        Experiment(
            "ilc-model-error",
            f"{_PKG}.ilc_model_error:main",
            "study",
            "how well the lifted ILC model predicts the plant's response, effect by effect",
            quick=("--tasks", "linear", "--json"),
            quick_is_slow=True,
        ),
        Experiment(
            "rl-summary",
            f"{_PKG}.rl.summary:main",
            "study",
            "held-out matrix of the RL tuners from result folders",
            quick=("leaderboard/results/generalization-rl",),
        ),
        Experiment(
            "train",
            f"{_PKG}.rl.train:main",
            "training",
            "train a stable-baselines3 agent (ppo, sac, td3) as a feedforward tuner",
            quick=("sac", "--steps", "4", "--out", "{tmp}/sac", "--quiet"),
            quick_is_slow=True,
            extra="rl",
        ),
        Experiment(
            "zero-shot-train",
            f"{_PKG}.zero_shot_train:main",
            "training",
            "train the zero-shot tuner's feedforward model on random paths",
            quick=("--paths", "2", "--iterations", "1", "--steps", "10", "--out", "{tmp}/m.npz"),
            quick_is_slow=True,
        ),
        Experiment(
            "orientation",
            f"{_PKG}.orientation:main",
            "study",
            "the first paper's starting points over tool orientations (calibrates its paths)",
            quick=("--step", "60", "--limit", "60", "--quiet", "--json"),
        ),
        Experiment(
            "placement",
            f"{_PKG}.placement:main",
            "study",
            "the first paper's circle: its speed and place, calibrated to its starting points",
            quick=("--quick", "--quiet", "--json"),
        ),
    )
}


def get_experiment(name: str) -> Experiment:
    if name not in EXPERIMENTS:
        raise ConfigError(f"unknown experiment {name!r}; known: {', '.join(EXPERIMENTS)}")
    return EXPERIMENTS[name]


def of_kind(kind: Kind) -> dict[str, Experiment]:
    return {n: e for n, e in EXPERIMENTS.items() if e.kind == kind}
