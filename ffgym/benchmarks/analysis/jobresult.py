"""One job's result, typed: the record a job file ``DIR/jobs/<job_id>.json`` holds.

:meth:`JobResult.from_json` reads the file's JSON (:meth:`JobResult.load` reads the file) and
:meth:`JobResult.to_json` gives it back with the same keys in the same order, so
``to_json(from_json(d)) == d`` and files on disk keep their bytes. The schema is described in
:mod:`ffgym.benchmarks.analysis.results`. A key the record does not know is an error (writing the record
back would drop it). Older files are normalised as loading always did: a job without ``robot``
ran on ffr14, an evaluation without ``robot`` on the job's robot.

Metric maps stay mappings (``{metric: value}``; ``None`` where the file has null: a non-finite
value or a refused run): which metrics a file holds depends on when it was written.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ffgym.benchmarks.analysis.definitions import changed_controllers, changed_tasks
from ffgym.config import DEFAULT_ROBOT
from ffgym.errors import ResultsError
from ffgym.provenance import engine_version

JOB_SCHEMA = "ffgym.bench.job/2"
#: job files written before the benchmark rules (tuners were told the true motion, the plant was
#: the scenario's reference draw): they still load, and reports mark them for regeneration
LEGACY_JOB_SCHEMAS = ("ffgym.bench.job/1",)

#: metric -> value (float or None; ``joint_rmse_mrad`` a list), ``fault`` -> message or None
Metrics = Mapping[str, Any]


def read_json(path: Path) -> Any:
    """The JSON of a results file; a missing or corrupt file is a ResultsError naming it."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ResultsError(f"cannot read results file {path}: {e.strerror}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise ResultsError(
            f"results file {path} is corrupt or truncated "
            f"(JSON error at line {e.lineno}, column {e.colno}: {e.msg}); "
            "delete it and rerun with --resume to recompute that job"
        ) from None


def _plain(obj: Any) -> Any:
    """A copy of JSON data: a record never shares containers with the dict it came from."""
    if isinstance(obj, Mapping):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


def _fields(
    d: Any, what: str, required: Sequence[str], optional: Sequence[str] = ()
) -> Mapping[str, Any]:
    if not isinstance(d, Mapping):
        raise ResultsError(f"{what} is not a JSON object (got {type(d).__name__})")
    missing = [k for k in required if k not in d]
    if missing:
        raise ResultsError(f"{what} lacks field(s) {', '.join(missing)}")
    unknown = [k for k in d if k not in required and k not in optional]
    if unknown:
        raise ResultsError(f"{what} has unknown field(s) {', '.join(map(str, unknown))}")
    return d


@dataclass(frozen=True)
class JobSpecRecord:
    """The ``job`` part: :meth:`JobSpec.to_dict() <ffgym.benchmarks.harness.suites.JobSpec.to_dict>` and
    the job id. ``None`` in the last four fields: absent from the file (``task_defs``: a job on
    named tasks; ``trial_tasks``, ``plant_salt``: a legacy file; ``tracker``: a file from before
    the tracker). ``plant_salt`` is ``public`` or ``private-<hash>``, never a salt."""

    suite: str
    task: str
    tuner: str
    seed: int
    budget: int
    objective: str
    parametrization: str | None
    interface: str | None
    heldout: tuple[Mapping[str, Any], ...]  # Condition.to_dict() of each held-out condition
    fallback: Mapping[str, str]
    scenario: str
    robot: str
    job_id: str
    task_defs: Mapping[str, Any] | None = None
    trial_tasks: tuple[str, ...] | None = None
    plant_salt: str | None = None
    tracker: bool | None = None
    tuner_path: str | None = None  # what was loaded when ``tuner`` is a display name
    tuner_args: Mapping[str, Any] | None = None  # the tuner's settings; None: none

    _REQUIRED = (
        "suite",
        "task",
        "tuner",
        "seed",
        "budget",
        "objective",
        "parametrization",
        "interface",
        "heldout",
        "fallback",
        "scenario",
        "job_id",
    )
    _OPTIONAL = (
        "robot",
        "task_defs",
        "trial_tasks",
        "plant_salt",
        "tracker",
        "tuner_path",
        "tuner_args",
    )

    @classmethod
    def from_json(cls, d: Any, what: str = "job") -> JobSpecRecord:
        d = _fields(d, what, cls._REQUIRED, cls._OPTIONAL)
        return cls(
            suite=d["suite"],
            task=d["task"],
            tuner=d["tuner"],
            seed=d["seed"],
            budget=d["budget"],
            objective=d["objective"],
            parametrization=d["parametrization"],
            interface=d["interface"],
            heldout=tuple(_plain(c) for c in d["heldout"]),
            fallback=_plain(d["fallback"]),
            scenario=d["scenario"],
            robot=d.get("robot", DEFAULT_ROBOT),  # files from before robots: ffr14
            job_id=d["job_id"],
            task_defs=_plain(d["task_defs"]) if "task_defs" in d else None,
            trial_tasks=tuple(d["trial_tasks"]) if "trial_tasks" in d else None,
            plant_salt=d.get("plant_salt"),
            tracker=d.get("tracker"),
            tuner_path=d.get("tuner_path"),
            tuner_args=_plain(d["tuner_args"]) if "tuner_args" in d else None,
        )

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "suite": self.suite,
            "task": self.task,
            "tuner": self.tuner,
            "seed": self.seed,
            "budget": self.budget,
            "objective": self.objective,
            "parametrization": self.parametrization,
            "interface": self.interface,
            "heldout": _plain(self.heldout),
            "fallback": _plain(self.fallback),
            "scenario": self.scenario,
            "robot": self.robot,
        }
        if self.task_defs is not None:
            d["task_defs"] = _plain(self.task_defs)
        if self.trial_tasks is not None:
            d["trial_tasks"] = list(self.trial_tasks)
        if self.plant_salt is not None:
            d["plant_salt"] = self.plant_salt
        if self.tracker is not None:
            d["tracker"] = self.tracker
        if self.tuner_path is not None:
            d["tuner_path"] = self.tuner_path
        if self.tuner_args is not None:
            d["tuner_args"] = _plain(self.tuner_args)
        d["job_id"] = self.job_id
        return d


@dataclass(frozen=True)
class PlantRecord:
    """The job's hidden plant: its draw (plant seed), ``TrueParams.digest()``, the salt id."""

    draw: int | None  # None under a private salt (the draw is not recorded)
    truth_sha256: str
    salt: str
    # the physics engine's version (part of the plant: another engine moves its numbers);
    # None: a file from before it was recorded
    engine: str | None = None

    @classmethod
    def from_json(cls, d: Any, what: str = "plant") -> PlantRecord:
        d = _fields(d, what, ("draw", "truth_sha256", "salt"), ("engine",))
        return cls(d["draw"], d["truth_sha256"], d["salt"], d.get("engine"))

    def to_json(self) -> dict[str, Any]:
        d = {"draw": self.draw, "truth_sha256": self.truth_sha256, "salt": self.salt}
        return d if self.engine is None else {**d, "engine": self.engine}

    def changed_engine(self) -> list[str]:
        """``["engine X"]`` if the job ran on another physics engine than this process's."""
        moved = self.engine is not None and self.engine != engine_version()
        return [f"engine {self.engine}"] if moved else []


_TRIAL_HEAD = ("trial", "purpose", "task", "seed", "score", "clipped")
_TRIAL_TAIL = ("fault", "measured", "wall_s")


@dataclass(frozen=True)
class TrialResult:
    """One plant run of the job's tuning (identification and refused runs included)."""

    trial: int  # 0-based index in the job
    purpose: str
    task: str  # the task it ran on (the training task or an identification task)
    seed: int | None  # None under a private salt
    score: float | None  # objective told to the tuner; None: not finite / not the training task
    clipped: bool
    metrics: Metrics  # of the true motion, in the file's order (``fault`` apart)
    fault: str | None  # a refused run: "refused: <why>"
    measured: Mapping[str, float | None] | None  # the measured motion's metrics; None: refused
    wall_s: float

    @classmethod
    def from_json(cls, d: Any, what: str = "trial") -> TrialResult:
        d = _fields(d, what, (*_TRIAL_HEAD, "fault", "wall_s"), list(d))  # the rest: metrics
        return cls(
            trial=d["trial"],
            purpose=d["purpose"],
            task=d["task"],
            seed=d["seed"],
            score=d["score"],
            clipped=d["clipped"],
            metrics={k: _plain(v) for k, v in d.items() if k not in _TRIAL_HEAD + _TRIAL_TAIL},
            fault=d["fault"],
            measured=_plain(d["measured"]) if "measured" in d else None,
            wall_s=d["wall_s"],
        )

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "trial": self.trial,
            "purpose": self.purpose,
            "task": self.task,
            "seed": self.seed,
            "score": self.score,
            "clipped": self.clipped,
            **_plain(self.metrics),
            "fault": self.fault,
        }
        if self.measured is not None:
            d["measured"] = _plain(self.measured)
        d["wall_s"] = self.wall_s
        return d


@dataclass(frozen=True)
class MeasuredEvaluation:
    """An evaluation's metrics of the measured motion (what a user of the cell would see)."""

    source: str  # "encoder"
    tuned: Metrics
    standard: Metrics
    improvement_pct: Mapping[str, float | None]

    _KEYS = ("source", "tuned", "standard", "improvement_pct")

    @classmethod
    def from_json(cls, d: Any, what: str = "measured") -> MeasuredEvaluation:
        d = _fields(d, what, cls._KEYS)
        return cls(*(_plain(d[k]) for k in cls._KEYS))

    def to_json(self) -> dict[str, Any]:
        return {k: _plain(getattr(self, k)) for k in self._KEYS}


@dataclass(frozen=True)
class Evaluation:
    """The tuned feedforward and the standard controller on one condition, same fresh noise;
    metrics of the true motion (the leaderboard's), ``measured`` beside them."""

    condition: str  # "train" or a held-out condition's name
    task: str
    robot: str
    split: str  # "train" | "heldout"
    seed: int | None  # None under a private salt
    tuned: Metrics
    standard: Metrics
    improvement_pct: Mapping[str, float | None]  # 100 (standard - tuned) / standard
    measured: MeasuredEvaluation | None = None  # None: a legacy file, or not applicable
    # "n/a": a held-out condition the tuner cannot serve (nothing ran, metrics null) and why
    status: str | None = None
    reason: str | None = None

    _REQUIRED = ("condition", "task", "split", "seed", "tuned", "standard", "improvement_pct")

    @property
    def applicable(self) -> bool:
        return self.status != "n/a"

    @property
    def fault(self) -> str | None:
        """The tuned run's fault (None: it ran cleanly)."""
        return self.tuned.get("fault")

    @classmethod
    def from_json(cls, d: Any, job_robot: str, what: str = "evaluation") -> Evaluation:
        d = _fields(d, what, cls._REQUIRED, ("robot", "measured", "status", "reason"))
        return cls(
            condition=d["condition"],
            task=d["task"],
            robot=d.get("robot", job_robot),  # files from before robots: the job's robot
            split=d["split"],
            seed=d["seed"],
            tuned=_plain(d["tuned"]),
            standard=_plain(d["standard"]),
            improvement_pct=_plain(d["improvement_pct"]),
            measured=(
                MeasuredEvaluation.from_json(d["measured"], f"{what}: measured")
                if "measured" in d
                else None
            ),
            status=d.get("status"),
            reason=d.get("reason"),
        )

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "condition": self.condition,
            "task": self.task,
            "robot": self.robot,
            "split": self.split,
            "seed": self.seed,
            "tuned": _plain(self.tuned),
            "standard": _plain(self.standard),
            "improvement_pct": _plain(self.improvement_pct),
        }
        if self.measured is not None:
            d["measured"] = self.measured.to_json()
        if self.status is not None:
            d["status"] = self.status
            d["reason"] = self.reason
        return d


# keys of every job file; the rules' keys (plant, objective_source, n_refused) only from schema 2
_JOB_KEYS = (
    "schema",
    "job",
    "status",
    "error",
    "parametrization",
    "trials",
    "evals",
    "best_params",
    "n_runs",
    "wall_s",
)
_RULES_KEYS = ("plant", "objective_source", "n_refused")
_OPTIONAL_KEYS: tuple[str, ...] = ("train_runs", "traceback", "tasks_sha256", "stack")
_OPTIONAL_KEYS += ("controllers_sha256", "isolation", "reference")


@dataclass(frozen=True)
class JobResult:
    """A finished job: what ran (``job``), on which plant, every plant run of its tuning
    (``trials``) and the evaluations of its result (``evals``; empty when it failed)."""

    schema: str
    job: JobSpecRecord
    status: str  # "ok" | "error"
    error: str | None  # the message of a failed job
    parametrization: str | None  # resolved name; None for fixed controllers
    plant: PlantRecord | None  # None: failed before the plant was drawn, or a legacy file
    objective_source: str | None  # "encoder" | "tracker"; None as ``plant``
    trials: tuple[TrialResult, ...]
    evals: tuple[Evaluation, ...]
    best_params: tuple[float, ...] | None  # physical units; None for fixed controllers
    n_runs: int  # plant runs used, refused ones included
    n_refused: int | None  # None: a legacy file
    wall_s: float
    train_runs: int | None = None  # plant runs of offline training (RL policies); None: none
    traceback: str | None = None  # of a failed job, beside the one-line ``error``
    # Task.digest() of each task the job ran on, by name; None: a file from before the digests
    tasks_sha256: Mapping[str, str] | None = None
    # ControllerConfig.digest() of each task's named controller; None: a file from before them
    controllers_sha256: Mapping[str, str] | None = None
    # ffgym.provenance.stack_versions() of the process that ran it; None: a file from before
    stack: Mapping[str, str] | None = None
    # how a private-salt job's tuner was held: sealed[+landlock], a weaker mode, in-process
    isolation: str | None = None
    reference: bool = False  # the oracle (it saw the true link error): no tuner, never ranked

    @property
    def job_id(self) -> str:
        return self.job.job_id

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def is_legacy(self) -> bool:
        """Written before the benchmark rules (schema ``ffgym.bench.job/1``)."""
        return self.schema in LEGACY_JOB_SCHEMAS

    @property
    def changed_tasks(self) -> list[str]:
        """The tasks this job ran on whose definition has changed since (or is gone): its
        results are not comparable with a rerun's. Empty for a file without digests."""
        if self.tasks_sha256 is None:
            return []
        return changed_tasks(self.tasks_sha256, self.job.task_defs or {}, self.job.suite)

    @property
    def changed_controllers(self) -> list[str]:
        """The named controllers this job's tasks ran on whose definition has changed since
        (or is gone). Empty for a file without their digests."""
        if self.controllers_sha256 is None:
            return []
        return changed_controllers(self.controllers_sha256)

    @property
    def changed_definitions(self) -> list[str]:
        """:attr:`changed_tasks` and :attr:`changed_controllers` (as ``controller NAME``): a
        job with any is not comparable with a rerun (the report marks it, a resume reruns
        it)."""
        engine = [] if self.plant is None else self.plant.changed_engine()
        return self.changed_tasks + [f"controller {c}" for c in self.changed_controllers] + engine

    def evaluation(self, condition: str) -> Evaluation | None:
        return next((e for e in self.evals if e.condition == condition), None)

    @classmethod
    def from_json(cls, d: Any, what: str = "job result") -> JobResult:
        """The record of a job file's JSON; a ResultsError (naming ``what``) if it is none."""
        if not isinstance(d, Mapping) or d.get("schema") not in (JOB_SCHEMA, *LEGACY_JOB_SCHEMAS):
            got = d.get("schema") if isinstance(d, Mapping) else type(d).__name__
            raise ResultsError(
                f"{what} is not a job result of schema {JOB_SCHEMA} (schema: {got!r})"
            )
        legacy = d["schema"] in LEGACY_JOB_SCHEMAS
        d = _fields(d, what, _JOB_KEYS + (() if legacy else _RULES_KEYS), _OPTIONAL_KEYS)
        job = JobSpecRecord.from_json(d["job"], f"{what}: job")
        plant = d.get("plant")
        return cls(
            schema=d["schema"],
            job=job,
            status=d["status"],
            error=d["error"],
            parametrization=d["parametrization"],
            plant=None if plant is None else PlantRecord.from_json(plant, f"{what}: plant"),
            objective_source=d.get("objective_source"),
            trials=tuple(
                TrialResult.from_json(t, f"{what}: trial {i}") for i, t in enumerate(d["trials"])
            ),
            evals=tuple(
                Evaluation.from_json(e, job.robot, f"{what}: evaluation {i}")
                for i, e in enumerate(d["evals"])
            ),
            best_params=None if d["best_params"] is None else tuple(d["best_params"]),
            n_runs=d["n_runs"],
            n_refused=d.get("n_refused"),
            wall_s=d["wall_s"],
            train_runs=d.get("train_runs"),
            traceback=d.get("traceback"),
            tasks_sha256=_digests(d.get("tasks_sha256"), what),
            controllers_sha256=_digests(d.get("controllers_sha256"), what, "controllers_sha256"),
            stack=_digests(d.get("stack"), what, "stack"),
            isolation=d.get("isolation"),
            reference=d.get("reference") is True,
        )

    def to_json(self) -> dict[str, Any]:
        """The job file's JSON (keys in the order the harness writes them)."""
        d: dict[str, Any] = {
            "schema": self.schema,
            "job": self.job.to_json(),
            "status": self.status,
            "error": self.error,
            **({} if self.traceback is None else {"traceback": self.traceback}),
            "parametrization": self.parametrization,
        }
        if not self.is_legacy:
            d["plant"] = None if self.plant is None else self.plant.to_json()
            d["objective_source"] = self.objective_source
        d["trials"] = [t.to_json() for t in self.trials]
        d["evals"] = [e.to_json() for e in self.evals]
        d["best_params"] = None if self.best_params is None else list(self.best_params)
        if self.tasks_sha256 is not None:  # the harness adds it once the plant is drawn
            d["tasks_sha256"] = dict(self.tasks_sha256)
        if self.controllers_sha256 is not None:
            d["controllers_sha256"] = dict(self.controllers_sha256)
        d["n_runs"] = self.n_runs
        if not self.is_legacy:
            d["n_refused"] = self.n_refused
        if self.train_runs is not None:
            d["train_runs"] = self.train_runs
        if self.isolation is not None:
            d["isolation"] = self.isolation
        d.update({"reference": True} if self.reference else {})
        d["wall_s"] = self.wall_s
        if self.stack is not None:
            d["stack"] = dict(self.stack)
        return d

    @classmethod
    def load(cls, path: Path) -> JobResult:
        """Read a job file: an unreadable, corrupt or inconsistent file is a ResultsError naming
        it (a job file is never skipped)."""
        what = f"results file {path}"
        r = cls.from_json(read_json(path), what)
        if r.job_id != Path(path).stem:
            raise ResultsError(f"{what} holds job {r.job_id!r}, not the job its name says")
        runs = r.train_runs
        if runs is not None and (isinstance(runs, bool) or not isinstance(runs, int) or runs < 0):
            raise ResultsError(f"{what}: train_runs = {runs!r} is not a count of runs")
        if r.ok and len(r.trials) != r.n_runs:
            raise ResultsError(f"{what}: n_runs = {r.n_runs} but {len(r.trials)} trials logged")
        return r


def _digests(d: Any, what: str, key: str = "tasks_sha256") -> dict[str, str] | None:
    """A name -> text object of the file (digests, the stack's versions), checked."""
    if d is None:
        return None
    if not isinstance(d, Mapping) or not all(
        isinstance(k, str) and isinstance(v, str) for k, v in d.items()
    ):
        kind = {"tasks_sha256": "task name -> digest", "stack": "package -> version"}
        raise ResultsError(
            f"{what}: {key} is not an object of {kind.get(key, 'controller name -> digest')}"
        )
    return dict(d)


def as_results(jobs: Iterable[JobResult]) -> list[JobResult]:
    """Job results as a list (an iterable is read once); a job file's JSON is refused: it is
    read by :meth:`JobResult.from_json`, the one reader."""
    out = list(jobs)
    for j in out:
        if not isinstance(j, JobResult):
            raise TypeError(
                f"expected a JobResult, got {type(j).__name__}: use JobResult.from_json"
            )
    return out
