"""Benchmark suites: which tasks a tuner is trained on, where its result is evaluated, with what
budget and objective (DESIGN 8).

A suite is a list of :class:`SuiteEntry` (one training task and its evaluation conditions).
:func:`expand` turns a suite x tuners x seeds into :class:`JobSpec` objects, the unit of work of
the harness. A job spec is plain data (picklable, JSON-able), so it travels to worker processes
and Ray tasks and into the results file unchanged.

Evaluation conditions (:class:`Condition`) are a task plus one change of the plant or controller:
held-out paths (the ``generalization`` suite) and perturbed plants (the ``robustness`` suite) are
the same mechanism.

Suites are TOML files, read by :mod:`ffgym.benchmarks.harness.suitefile` (which also holds the shipped
ones, ``ffgym/benchmarks/suites/*.toml``; format in ``docs/tasks.md``). A suite file may define
its own tasks; their definitions travel in each job spec (``JobSpec.task_defs``) and
:func:`job_task` builds them where the job runs.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from ffgym.baselines.registry import is_path
from ffgym.benchmarks.harness.isolation import Isolation, isolated_class
from ffgym.config import DEFAULT_ROBOT, get_controller, robot_label
from ffgym.errors import ConfigError
from ffgym.seeds import PUBLIC_SALT, salt_id
from ffgym.tasks import Task, build_task, get_task

# metrics every summary row carries (scalar; joint RMSE is summarised by ``rmse``)
SUMMARY_METRICS: tuple[str, ...] = (
    "rmse",
    "cart_mean_mm",
    "cart_max_mm",
    "cart_rms_mm",
    "path_rms_mm",
    "path_max_mm",
    "tracking_rms_mm",
    "contour_max_mm",
)


@dataclass(frozen=True)
class Condition:
    """Where a tuned feedforward is evaluated: a task, optionally on a changed plant/controller.

    ``scenario``: fields of :class:`ffgym.config.Scenario` to replace (e.g. ``delay_cycles=2``);
    ``controller``: fields of :class:`ffgym.config.ControllerConfig` to replace; gains may be given
    as ``{"kp_scale": 0.8}`` / ``{"velocity_bandwidth_scale": 0.8}`` (factors on the task's values).
    ``robot``: evaluate on another robot (a shipped robot name or a URDF path; None: the job's).
    """

    name: str
    task: str
    scenario: tuple[tuple[str, Any], ...] = ()
    controller: tuple[tuple[str, Any], ...] = ()
    robot: str | None = None

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "name": self.name,
            "task": self.task,
            "scenario": dict(self.scenario),
            "controller": dict(self.controller),
        }
        if self.robot is not None:  # absent = the job's robot (job ids of older files hold)
            d["robot"] = self.robot
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Condition:
        return cls(
            d["name"],
            d["task"],
            tuple(sorted(d.get("scenario", {}).items())),
            tuple(sorted(d.get("controller", {}).items())),
            d.get("robot"),
        )


@dataclass(frozen=True)
class SuiteEntry:
    """One training task of a suite and the conditions its result is evaluated on.

    ``interface``: override the task controller's interface for training and evaluation (None:
    the task's own). ``fallback``: parametrisation used by generic tuners whose default
    parametrisation does not fit the interface (e.g. ``vff-poly`` on a position interface).
    ``trial_tasks``: the identification / excitation tasks trials may run on besides the
    training task (the allow-list; every other task is refused).
    ``robot``: the robot trained on (a shipped robot name or a URDF path). ``tracker``: the
    tuners get a laser tracker's TCP measurement (:mod:`ffgym.tracker`) besides the encoders.
    """

    task: str
    objective: str
    heldout: tuple[Condition, ...] = ()
    interface: str | None = None
    fallback: dict[str, str] = field(default_factory=dict)
    trial_tasks: tuple[str, ...] = ()
    robot: str = DEFAULT_ROBOT
    tracker: bool = False

    def __hash__(self) -> int:  # fallback is a dict
        return hash(
            (
                self.task,
                self.objective,
                self.heldout,
                self.interface,
                self.trial_tasks,
                self.robot,
                self.tracker,
            )
        )


@dataclass(frozen=True)
class TunerChoice:
    """A tuner of a sweep: ``name`` (in job ids and reports), ``tuner`` (what to load: a
    registered or installed name, ``module:Class`` or ``file.py:Class``) and ``args`` (its
    constructor's keyword arguments, sorted by key)."""

    name: str
    tuner: str
    args: tuple[tuple[str, Any], ...] = field(default=(), hash=False)


def tuner_choice(text: str) -> TunerChoice:
    """``TUNER`` or ``NAME=TUNER`` (the command line's and the API's syntax): a registered
    name is its own name, a ``module:Class`` is named by the class's ``name`` attribute."""
    name, eq, tuner = text.partition("=")
    if eq and not is_path(name):
        name, tuner = name.strip(), tuner.strip()
        if not name or not tuner:
            raise ConfigError(f"tuner {text!r}: write NAME=TUNER, e.g. cma-small=cma-es")
        return TunerChoice(name, _absolute(tuner))
    text = _absolute(text.strip())
    return TunerChoice(display_name(text), text)


def display_name(load: str) -> str:
    """The name reports show: a registered name itself, else the tuner class's ``name``
    attribute (its class name if it sets none), never ``module:Class``. A tuner from outside
    is asked in its own process (:func:`~ffgym.benchmarks.harness.isolation.isolated_class`): the
    harness process never imports code it may have to isolate."""
    if not is_path(load):
        return load
    mod = load.rpartition(":")[0]
    if mod.endswith(".py") and not Path(mod).expanduser().is_file():  # named as written
        raise ConfigError(f"tuner {load!r}: no such file {mod}")
    cls = isolated_class(load, Isolation().for_sweep([], [load]))  # its file's folder bound
    return cls.name or load.rpartition(":")[2]


def _absolute(tuner: str) -> str:
    """A ``file.py:Class`` with the file's absolute path: worker processes, isolated tuner
    processes and Ray workers need not share the current folder (a missing file stays as
    written, for the error that names it)."""
    mod, colon, cls = tuner.rpartition(":")
    if colon and mod.endswith(".py") and not Path(mod).is_absolute() and Path(mod).is_file():
        return f"{Path(mod).resolve()}:{cls}"
    return tuner


def tuner_args(items: list[str]) -> dict[str, dict[str, Any]]:
    """``--tuner-arg NAME.KEY=VALUE`` items as NAME -> {KEY: VALUE}; VALUE is read as a TOML
    value (``4``, ``0.1``, ``true``, ``"text"``, ``[1, 2]``), else taken as text."""
    import tomllib

    out: dict[str, dict[str, Any]] = {}
    for item in items:
        target, eq, value = item.partition("=")
        name, dot, key = target.rpartition(".")
        if not (eq and dot and name and key.isidentifier()):
            raise ConfigError(f"--tuner-arg {item!r}: write NAME.KEY=VALUE, e.g. cma-es.popsize=4")
        try:
            v: Any = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:
            v = value
        out.setdefault(name, {})[key] = v
    return out


def resolve_tuners(
    tuners: list[str | TunerChoice],
    settings: dict[str, TunerChoice] | None = None,
    args: dict[str, dict[str, Any]] | None = None,
) -> list[TunerChoice]:
    """The tuners of a sweep: each a :class:`TunerChoice` as given, a name defined with settings
    (``settings``: a suite file's), or text for :func:`tuner_choice`; ``args`` (NAME -> {key:
    value}, the command line's ``--tuner-arg``) are added to the named tuner's arguments.
    Names must be distinct and may not pass for a registered tuner they are not."""
    from ffgym.baselines.registry import check_args, is_path, known_tuners, tuner_class

    settings = settings or {}
    out = []
    for t in tuners:
        c = t if isinstance(t, TunerChoice) else settings.get(t) or tuner_choice(t)
        c = TunerChoice(c.name, _absolute(c.tuner), c.args)
        if not c.name:  # a class of a suite file's table without a name: its own
            c = TunerChoice(tuner_choice(c.tuner).name, c.tuner, c.args)
        out.append(c)
    names = [c.name for c in out]
    for key, extra in (args or {}).items():
        if key not in names:
            raise ConfigError(
                f"--tuner-arg names tuner {key!r}, which is not in the sweep: {', '.join(names)}"
            )
        i = names.index(key)
        out[i] = TunerChoice(
            out[i].name, out[i].tuner, tuple(sorted({**dict(out[i].args), **extra}.items()))
        )
    if len(set(names)) != len(names):
        raise ConfigError(f"tuner listed twice: {','.join(names)}")
    known = known_tuners()
    for c in out:
        if c.name in known and c.tuner != c.name and c.tuner != known[c.name]:
            raise ConfigError(
                f"tuner {c.tuner!r} is named {c.name!r}, the name of a registered tuner; "
                f"give it another with NAME={c.tuner}"
            )
        if c.tuner == "oracle" and c.tuner not in known:
            tuner_class(c.tuner)  # the leaderboard's reference row: its own one-line refusal
        if c.tuner not in known and not is_path(c.tuner):
            raise ConfigError(
                f"unknown tuner {c.tuner!r}; known: {', '.join(known)} "
                "(or module:Class, path/to/file.py:Class)"
            )
        check_args(c.tuner, dict(c.args))
    return out


@dataclass(frozen=True)
class Suite:
    """Training entries x tuners x seeds with a budget on a scenario; ``tasks``: the task
    definitions of a suite file (name -> validated task table), named tasks need none;
    ``tuner_settings``: the suite file's tuners with settings (name -> choice)."""

    name: str
    description: str
    entries: tuple[SuiteEntry, ...]
    tuners: tuple[str, ...]
    seeds: int
    budget: int
    scenario: str = "default"
    tasks: dict[str, dict[str, Any]] = field(default_factory=dict, compare=False)
    tuner_settings: dict[str, TunerChoice] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class JobSpec:
    """One job: train ``tuner`` on ``task`` with ``budget`` plant runs, job seed ``seed``, then
    evaluate on the training condition and ``heldout``. ``parametrization`` None: resolved by the
    harness (tuner default, else the suite's fallback for the interface). ``robot``: a shipped
    robot name or a URDF path; job files written before robots were a dimension mean ffr14.
    ``trial_tasks``: the tasks besides ``task`` trials may run on. ``plant_salt``: salts the
    job's plant draw and noise seeds (the tuner never receives it); files record only
    :meth:`salt_id`."""

    suite: str
    task: str
    tuner: str
    seed: int
    budget: int
    objective: str
    parametrization: str | None = None
    interface: str | None = None
    heldout: tuple[Condition, ...] = ()
    fallback: tuple[tuple[str, str], ...] = ()
    scenario: str = "default"
    robot: str = DEFAULT_ROBOT
    # definitions of the suite-file tasks this job runs (name -> task table); named tasks: none
    task_defs: dict[str, dict[str, Any]] = field(default_factory=dict, hash=False)
    trial_tasks: tuple[str, ...] = ()
    plant_salt: str = PUBLIC_SALT
    tracker: bool = False  # the tuner gets a laser tracker's TCP measurement
    # what to load when ``tuner`` is not itself a registered name (a named setting, a
    # module:Class); None: ``tuner``. Absent from to_dict when None, so job ids hold.
    tuner_path: str | None = None
    # the tuner's constructor arguments (sorted by key); absent from to_dict when empty
    tuner_args: tuple[tuple[str, Any], ...] = field(default=(), hash=False)

    @property
    def tuner_load(self) -> str:
        """What :func:`ffgym.baselines.registry.tuner_class` resolves for this job."""
        return self.tuner_path or self.tuner

    def salt_id(self) -> str:
        """``public``, or ``private-<sha256 prefix>`` of a private salt."""
        return salt_id(self.plant_salt)

    @property
    def job_id(self) -> str:
        """Readable and unique: suite, (robot,) task, tuner, seed, plus a hash of everything
        else. The default robot is left out of both, so ids of jobs on ffr14 did not change
        when the robot became a field."""
        d = self.to_dict()
        if self.robot == DEFAULT_ROBOT:
            del d["robot"]
        # likewise the benchmark-rules fields at their defaults (no trial tasks, public salt);
        # job files of the old schema are not "finished" for a resume (results.finished_ids)
        if not self.trial_tasks:
            del d["trial_tasks"]
        if self.plant_salt == PUBLIC_SALT:
            del d["plant_salt"]
        if not self.tracker:
            del d["tracker"]
        h = hashlib.sha1(json.dumps(d, sort_keys=True).encode()).hexdigest()[:8]
        tuner = self.tuner.replace(":", "_").replace("/", "_")
        robot = "" if self.robot == DEFAULT_ROBOT else f"{robot_label(self.robot)}__"
        return f"{self.suite}__{robot}{self.task}__{tuner}__s{self.seed}__{h}"

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["heldout"] = [c.to_dict() for c in self.heldout]
        d["fallback"] = dict(self.fallback)
        if not self.task_defs:  # jobs on named tasks keep their ids
            del d["task_defs"]
        d["trial_tasks"] = list(self.trial_tasks)
        d["plant_salt"] = self.salt_id()  # never the private salt itself
        if self.tuner_path is None:  # tuners without settings keep their job ids
            del d["tuner_path"]
        if self.tuner_args:
            d["tuner_args"] = dict(self.tuner_args)
        else:
            del d["tuner_args"]
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> JobSpec:
        """Read back a spec; a private salt comes back as its id (``private-...``), which the
        harness refuses to run: the salt itself was never written."""
        d = dict(d)
        d.pop("job_id", None)
        d["heldout"] = tuple(Condition.from_dict(c) for c in d.get("heldout", []))
        d["fallback"] = tuple(sorted(d.get("fallback", {}).items()))
        d["trial_tasks"] = tuple(d.get("trial_tasks", ()))
        salt = d.get("plant_salt", "public")
        d["plant_salt"] = PUBLIC_SALT if salt == "public" else salt
        d["tuner_args"] = tuple(sorted(d.get("tuner_args", {}).items()))
        return cls(**d)


def job_task(spec: JobSpec, name: str) -> Task:
    """A task of a job: defined by the job's suite file, else a named task."""
    d = spec.task_defs.get(name)
    if d is None:
        return get_task(name)
    return build_task(name, d, spec.suite)


def _job_tasks(spec: JobSpec) -> dict[str, Task]:
    """Every task a job runs on (training, held-out, trial tasks), by the name it uses."""
    names = dict.fromkeys([spec.task, *(c.task for c in spec.heldout), *spec.trial_tasks])
    return {n: job_task(spec, n) for n in names}


def task_digests(spec: JobSpec) -> dict[str, str]:
    """:meth:`Task.digest <ffgym.tasks.Task.digest>` of every task a job runs on, by name:
    what its job file records."""
    return {n: t.digest() for n, t in _job_tasks(spec).items()}


def controller_digests(spec: JobSpec) -> dict[str, str]:
    """:meth:`ControllerConfig.digest <ffgym.config.ControllerConfig.digest>` of the named
    controller of every task a job runs on, by controller name: what its job file records."""
    names = dict.fromkeys(t.controller for t in _job_tasks(spec).values())
    return {c: get_controller(c).digest() for c in names}


def expand(
    suite: Suite,
    tuners: list[str | TunerChoice] | None = None,
    seeds: int | None = None,
    budget: int | None = None,
    parametrization: str | None = None,
    interface: str | None = None,
    scenario: str | None = None,
    tasks: list[str] | None = None,
    plant_salt: str = PUBLIC_SALT,
    robot: str | None = None,
    tuner_args: dict[str, dict[str, Any]] | None = None,
) -> list[JobSpec]:
    """All jobs of a suite (a shipped one or a file by name:
    :func:`ffgym.benchmarks.harness.suitefile.get_suite`): entries x tuners x seeds (seeds are
    0..seeds-1); ``tasks`` keeps
    only the entries whose training task is listed (a paper method on its paper's paths);
    ``scenario`` None: the suite's;
    ``robot`` trains every entry on that robot instead of the entry's own (held-out conditions
    that name a robot keep theirs); ``tuners``: names, ``NAME=TUNER`` or :class:`TunerChoice`
    (:func:`resolve_tuners`; default: the suite's), ``tuner_args``: NAME -> settings."""
    s = suite
    if tasks:
        unknown = sorted(set(tasks) - {e.task for e in s.entries})
        if unknown:
            raise ConfigError(
                f"suite {s.name!r} has no training task {', '.join(unknown)}; "
                f"its tasks: {', '.join(e.task for e in s.entries)}"
            )
        s = replace(s, entries=tuple(e for e in s.entries if e.task in tasks))
    choices = resolve_tuners(
        list(tuners) if tuners else list(s.tuners), s.tuner_settings, tuner_args
    )
    n_seeds = s.seeds if seeds is None else seeds
    n_budget = s.budget if budget is None else budget
    if n_seeds < 1:
        raise ConfigError(f"--seeds must be at least 1, got {n_seeds}")
    if n_budget < 1:
        raise ConfigError(f"--budget must be at least 1 plant run, got {n_budget}")
    jobs = []
    for e in s.entries:
        for tc in choices:
            for seed in range(n_seeds):
                jobs.append(
                    JobSpec(
                        suite=s.name,
                        task=e.task,
                        tuner=tc.name,
                        tuner_path=None if tc.tuner == tc.name else tc.tuner,
                        tuner_args=tc.args,
                        seed=seed,
                        budget=n_budget,
                        objective=e.objective,
                        parametrization=parametrization,
                        interface=interface or e.interface,
                        heldout=e.heldout,
                        fallback=tuple(sorted(e.fallback.items())),
                        scenario=scenario or s.scenario,
                        task_defs={
                            t: s.tasks[t]
                            for t in (e.task, *e.trial_tasks, *(c.task for c in e.heldout))
                            if t in s.tasks
                        },
                        trial_tasks=e.trial_tasks,
                        tracker=e.tracker,
                        plant_salt=plant_salt,
                        robot=robot or e.robot,
                    )
                )
    return jobs
