"""The Python API: a tuning problem as a function to minimise, and a benchmark in one call.

In the style of COCO's problems and Optuna's objectives::

    import ffgym

    p = ffgym.Problem("linear", budget=30, seed=0)
    score = p(p.x0)               # one plant run, counted: the measured objective (lower = better)
    lo, hi = p.bounds             # the parametrisation's box, physical units
    result = p.evaluate(best_x)   # fresh noise, as the harness scores: true and measured metrics

    df = ffgym.bench("smoke", tuners=["standard", "cma-es"], seeds=2, budget=6)

:class:`Problem` is one benchmark job with *you* as the tuner: the same hidden plant draw
(:func:`ffgym.benchmarks.harness.jobs.job_seeds`), the same cell (:func:`~ffgym.benchmarks.harness.jobs.make_cell`),
the same parametrisation and the one trial loop (:class:`ffgym.trials.TrialRunner`), so
``p(x)`` with the seed of a job gives that job's trial scores bit for bit. A run after the
budget is spent raises :class:`BudgetExhausted`. :func:`bench` runs a suite through the harness
(:func:`ffgym.benchmarks.harness.run_sweep`) and returns ``summary.csv`` as a DataFrame.
"""

from __future__ import annotations

import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ffgym.benchmarks.analysis import results as res
from ffgym.benchmarks.harness.jobs import job_seeds, make_cell, parametrization_name
from ffgym.benchmarks.harness.suitefile import get_suite
from ffgym.benchmarks.harness.suites import Condition, JobSpec, TunerChoice, expand
from ffgym.benchmarks.harness.sweep import TRIAL_METRICS, evaluation, run_sweep
from ffgym.config import DEFAULT_ROBOT, get_scenario, load_robot
from ffgym.errors import ConfigError, FFGymError
from ffgym.metrics import objective as objective_fn
from ffgym.parametrizations import Parametrization
from ffgym.seeds import plant_salt as salt_of
from ffgym.tasks import TASKS, task_definition
from ffgym.tasks.validate import Where, read_toml, robot_ref
from ffgym.trials import TrialRunner
from ffgym.tuning import TaskView, Trial

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["BudgetExhausted", "Problem", "bench"]

#: the parametrisation of a Problem on each interface when none is given (as the paper suite's)
DEFAULT_PARAMETRIZATION = "vff-poly"
POSITION_FALLBACK = "fir"


class BudgetExhausted(FFGymError):
    """A plant run was asked for after the problem's budget was spent."""


def _task(task: str) -> tuple[str, dict[str, dict[str, Any]], str | None]:
    """(name, suite-style task definitions, robot of a task file) of a task name or file."""
    if task in TASKS:
        return task, {}, None
    f = Path(task)
    if task.endswith(".toml") or f.is_file():
        data = read_toml(f)
        where = Where(f)
        if not isinstance(data.get("task"), dict):
            raise where.error("needs a [task] table (docs/tasks.md)")
        d = dict(data["task"])
        robot = (
            robot_ref(d.pop("robot"), where / "task" / "robot", f.parent) if "robot" in d else None
        )
        return f.stem, {f.stem: task_definition(f.stem, d, where / "task", f.parent)}, robot
    raise ConfigError(f"unknown task {task!r}; known: {', '.join(TASKS)}, or a task file F.toml")


class Problem:
    """One tuning job with you as the tuner (see the module docstring).

    ``task``: a named task (``ffgym tasks``) or a task file; ``robot``: a shipped robot or a URDF
    path (default: the task file's, else the named task's own, ``Task.robot``); ``scenario``: the
    plant family;
    ``objective``: what ``p(x)`` returns, computed from the measurement (encoders), lower is
    better; ``parametrization``: what ``x`` means (default ``vff-poly``, ``fir`` on a position
    interface); ``interface``: override the task controller's; ``budget``: plant runs;
    ``seed``: the job seed (with the salt it picks the hidden plant draw and every noise seed);
    ``plant_salt``: the private salt of the draws (default: ``$FFGYM_PLANT_SALT``, else public).
    """

    def __init__(
        self,
        task: str,
        *,
        robot: str | None = None,
        scenario: str = "default",
        objective: str = "rmse",
        parametrization: str | None = None,
        interface: str | None = None,
        budget: int = 30,
        seed: int = 0,
        plant_salt: str | None = None,
    ) -> None:
        budget = _count("budget", budget, 1)
        seed = _count("seed", seed, 0)
        name, defs, file_robot = _task(task)
        objective_fn(objective)
        get_scenario(scenario)
        # no robot given: the task file's, else the robot the named task is written for
        robot = robot or file_robot or (TASKS[name].robot if name in TASKS else DEFAULT_ROBOT)
        load_robot(robot)
        self.spec = JobSpec(
            suite="api",
            task=name,
            tuner="api",
            seed=int(seed),
            budget=int(budget),
            objective=objective,
            parametrization=parametrization,
            interface=interface,
            fallback=(("position", POSITION_FALLBACK),),
            scenario=scenario,
            robot=robot,
            task_defs=defs,
            plant_salt=salt_of(plant_salt),
        )
        self._seeds = job_seeds(self.spec)
        self._cell = make_cell(self.spec, plant_seed=self._seeds.plant)
        pname = parametrization_name(self.spec, DEFAULT_PARAMETRIZATION, self._cell.interface)
        self._runner = TrialRunner(
            cell_for=lambda t: self._cell,
            task=name,
            budget=int(budget),
            objective=objective,
            seeds=self._seeds,
            parametrization=pname,
            metrics=TRIAL_METRICS,
        )
        self._ctx = self._runner.context()
        assert self._ctx.parametrization is not None
        self.parametrization: Parametrization = self._ctx.parametrization
        self._evals = 0
        self.best_x: np.ndarray | None = None
        self.best_score = float("inf")

    # ------------------------------------------------------------------ what x is
    @property
    def x0(self) -> np.ndarray:
        """The standard controller's parameter vector (the factory default)."""
        return self.parametrization.default.copy()

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) of every parameter, physical units; trials outside are clipped."""
        return self.parametrization.low.copy(), self.parametrization.high.copy()

    @property
    def dim(self) -> int:
        return self.parametrization.dim

    @property
    def names(self) -> list[str]:
        return list(self.parametrization.names)

    @property
    def budget(self) -> int:
        return self._runner.budget

    @property
    def runs_used(self) -> int:
        """Plant runs so far (refused ones included)."""
        return self._runner.used

    @property
    def trials(self) -> list[dict[str, Any]]:
        """The log of every run, as a job file's ``trials``."""
        return self._runner.log

    # ------------------------------------------------------------------ runs
    def __call__(self, x: Sequence[float] | np.ndarray) -> float:
        """One plant run of the feedforward ``x`` (counted): its measured objective, or
        :data:`ffgym.trials.FAULT_SCORE` for a faulted or refused run. An ``x`` that is not
        :attr:`dim` finite numbers raises ValueError (as :meth:`evaluate` does) and spends no
        run."""
        if self._runner.used >= self._runner.budget:
            raise BudgetExhausted(
                f"the budget of {self._runner.budget} plant runs of this problem is spent "
                f"({self.spec.task}, seed {self.spec.seed}); make a new Problem to run more"
            )
        params = self._check(x)  # a bad x is the caller's error, not a spent run
        _, score = self._runner.run(Trial(params=params))
        if score < self.best_score:
            self.best_score, self.best_x = float(score), params.copy()
        return float(score)

    def _check(self, x: Sequence[float] | np.ndarray) -> np.ndarray:
        """``x`` as floats of the parametrisation's length, all finite; ValueError otherwise."""
        try:
            params = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(
                f"{self.parametrization.name}: x must be {self.dim} parameter values (numbers), "
                f"got {x!r}"
            ) from None
        return self.parametrization.check(params)

    def evaluate(self, x: Sequence[float] | np.ndarray, task: str | None = None) -> dict[str, Any]:
        """``x`` and the standard controller with the same fresh noise (not counted: the
        benchmark's own runs), scored as the harness scores a job: ``tuned``/``standard`` true
        metrics, ``improvement_pct``, and ``measured`` (what the encoders saw). The first call
        is the harness's training evaluation; each further call draws new noise. ``task``:
        evaluate on another named task (a held-out path) on the same plant."""
        params = self._check(x)
        k = self._evals
        self._evals += 1
        cond = Condition("train", self.spec.task) if task is None else Condition(task, task)
        cell = (
            self._cell if task is None else make_cell(self.spec, cond, plant_seed=self._seeds.plant)
        )
        ff = self._ctx.parametrization_for(TaskView.of(cell)).decode(params)
        split = "train" if task is None else "heldout"
        e = evaluation(self._runner, cell, ff, self._seeds.eval(k), cond, self.spec.robot, split)
        return e.to_json()

    def __repr__(self) -> str:
        return (
            f"Problem({self.spec.task!r}, robot={self.spec.robot!r}, dim={self.dim}, "
            f"budget={self.budget}, runs_used={self.runs_used}, seed={self.spec.seed})"
        )


def _count(what: str, value: object, least: int) -> int:
    """``value`` as an int of at least ``least``; a ConfigError naming ``what`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
        raise ConfigError(f"{what} must be an integer >= {least}, got {value!r}")
    return int(value)


def _choice(t: str | Mapping[str, Any] | TunerChoice) -> str | TunerChoice:
    if isinstance(t, Mapping):
        unknown = set(t) - {"name", "tuner", "args"}
        if unknown or "tuner" not in t:
            raise ConfigError(f"a tuner table has keys name, tuner, args; got {dict(t)!r}")
        args = dict(t.get("args", {}))
        return TunerChoice(str(t.get("name", "")), str(t["tuner"]), tuple(sorted(args.items())))
    return t


def bench(
    suite: str,
    *,
    tuners: Sequence[str | Mapping[str, Any] | TunerChoice] | None = None,
    seeds: int | None = None,
    budget: int | None = None,
    out: str | Path | None = None,
    workers: int = 1,
    tasks: Sequence[str] | None = None,
    scenario: str | None = None,
    robot: str | None = None,
    parametrization: str | None = None,
    interface: str | None = None,
    plant_salt: str | None = None,
    resume: bool = False,
    retry_failed: bool = False,
    mix: bool = False,
    progress: bool = False,
) -> pd.DataFrame:
    """Run a suite (a shipped name or a suite file) as ``ffgym bench`` does and return its
    summary (one row per job and evaluation condition: ``summary.csv``) as a DataFrame.

    ``tuners``: names (``"cma-es"``, ``"cma-small=cma-es"``, ``"module:Class"``,
    ``"file.py:Class"``) or tables as in a suite file (``{"name": "cma-small", "tuner":
    "cma-es", "args": {"popsize": 4}}``); default: the suite's. ``out``: the results folder
    (job files, ``trials.csv``, ``summary.csv``); None: a temporary folder, removed after."""
    choices = [_choice(t) for t in tuners] if tuners else None
    jobs = expand(
        get_suite(suite),
        choices,
        seeds,
        budget,
        parametrization,
        interface,
        scenario,
        tasks=list(tasks) if tasks else None,
        plant_salt=salt_of(plant_salt),
        robot=robot,
    )
    ids = {j.job_id for j in jobs}

    def run(folder: Path) -> pd.DataFrame:
        kw: dict[str, Any] = dict(resume=resume, retry_failed=retry_failed, mix=mix)
        run_sweep(jobs, folder, workers=workers, progress=progress, **kw)
        done = [j for j in res.load_results([folder]) if j.job_id in ids]
        return res.summary_table(done)

    if out is not None:
        return run(Path(out))
    with tempfile.TemporaryDirectory(prefix="ffgym-bench-") as tmp:
        return run(Path(tmp))
