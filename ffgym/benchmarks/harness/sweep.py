"""The benchmark harness: runs jobs through the one trial loop and evaluates their result.

:func:`run_job` is a pure function of a :class:`~ffgym.benchmarks.harness.suites.JobSpec`: it picks the
job's plant draw (a plant seed derived from the job seed and the plant salt), lets the tuner ask
for up to ``budget`` trials through :class:`~ffgym.trials.TrialRunner` (identification and
excitation runs included, each checked, counted and logged), then evaluates the tuner's final
``feedforward(view)`` with fresh noise on the training task and on every held-out condition,
next to the standard controller with the same noise (a paired comparison). The leaderboard
metrics are of the true motion; the measured ones (what a user sees) are reported beside them.
Seeds follow :class:`~ffgym.seeds.Seeds`, so a rerun with the same salt is bit-identical.

:func:`run_sweep` runs many jobs on local processes (default) or Ray, writes each finished job
atomically (:mod:`ffgym.benchmarks.analysis.results`) and skips finished jobs with ``resume``.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
import traceback
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ffgym.benchmarks.analysis import results as res
from ffgym.benchmarks.analysis.jobresult import (
    Evaluation,
    JobResult,
    JobSpecRecord,
    MeasuredEvaluation,
    PlantRecord,
    TrialResult,
)
from ffgym.benchmarks.analysis.manifest import Manifest
from ffgym.benchmarks.harness.isolation import (
    IsolatedTuner,
    Isolation,
    TunerProcessError,
)
from ffgym.benchmarks.harness.isolation.checks import ReportError, count, one_line
from ffgym.benchmarks.harness.isolation.integrity import preload
from ffgym.benchmarks.harness.jobs import (
    isolated_tuner,
    job_seeds,
    job_tuner,
    make_cell,
    resolve_parametrization,
    validate,
)
from ffgym.benchmarks.harness.suites import (
    SUMMARY_METRICS,
    Condition,
    JobSpec,
    controller_digests,
    task_digests,
)
from ffgym.cell import RobotCell
from ffgym.errors import ConfigError, FFGymError
from ffgym.metrics import objective
from ffgym.provenance import engine_version, stack_versions
from ffgym.record import FeedforwardSignals, RunRecord
from ffgym.seeds import PUBLIC_SALT
from ffgym.tracker import TrackerSpec
from ffgym.trials import (
    FAULT_SCORE,
    Refusal,
    TrialRunner,
    measured_run,
    metrics_row,
    refused_row,
)
from ffgym.tuning import TaskView, Tuner

FAULT_IMPROVEMENT = -100.0  # % recorded for every metric of a faulted evaluation run
TRIAL_METRICS = SUMMARY_METRICS

__all__ = ["FAULT_SCORE", "job_seeds", "make_cell", "run_job", "run_sweep"]


# --------------------------------------------------------------------------- one job


def _improvement(tuned: dict[str, Any], std: dict[str, Any]) -> dict[str, float | None]:
    out: dict[str, float | None] = {}
    for m in TRIAL_METRICS:
        if tuned["fault"] is not None:
            out[m] = FAULT_IMPROVEMENT
        elif std[m] > 0:
            out[m] = 100.0 * (std[m] - tuned[m]) / std[m]
        else:
            out[m] = None
    return out


def _rows(rec: RunRecord | Refusal, cell: RobotCell) -> tuple[dict[str, Any], dict[str, Any]]:
    """(true metrics, measured metrics) of an evaluation run."""
    if isinstance(rec, Refusal):
        row = refused_row(TRIAL_METRICS, rec.reason)
        return row, dict(row)
    return metrics_row(rec, TRIAL_METRICS), metrics_row(measured_run(rec, cell), TRIAL_METRICS)


def evaluation(
    runner: TrialRunner,
    cell: RobotCell,
    ff: FeedforwardSignals,
    seed: int,
    cond: Condition,
    robot: str,
    split: str,
) -> Evaluation:
    """One evaluation of a job: ``ff`` and the standard controller on ``cell`` with the same
    fresh noise ``seed``, true metrics and the measured ones beside them."""
    tuned, tuned_m = _rows(runner.evaluate(cell, ff, seed), cell)
    std, std_m = _rows(runner.evaluate(cell, "standard", seed), cell)
    return Evaluation(
        condition=cond.name,
        task=cond.task,
        robot=cond.robot or robot,
        split=split,
        seed=seed,
        tuned=tuned,
        standard=std,
        improvement_pct=_improvement(tuned, std),
        measured=MeasuredEvaluation(
            source="encoder",
            tuned=tuned_m,
            standard=std_m,
            improvement_pct=_improvement(tuned_m, std_m),
        ),
    )


def not_applicable(cond: Condition, robot: str, seed: int, reason: str) -> Evaluation:
    """The evaluation of a held-out condition the tuner cannot serve (declared
    ``serves_heldout_tasks = False``): ``status: "n/a"`` and why; no run, no metrics (null)."""
    blank: dict[str, Any] = {m: None for m in TRIAL_METRICS} | {"fault": None}
    return Evaluation(
        condition=cond.name,
        task=cond.task,
        robot=cond.robot or robot,
        split="heldout",
        seed=seed,
        tuned=dict(blank),
        standard=dict(blank),
        improvement_pct={m: None for m in TRIAL_METRICS},
        status="n/a",
        reason=reason,
    )


def run_job(
    spec: JobSpec, isolation: Isolation | None = None, reference: type[Tuner] | None = None
) -> JobResult:
    """Run one job and return its record (:class:`~ffgym.benchmarks.analysis.jobresult.JobResult`,
    the job file's fields).

    The job's plant is the draw ``Seeds(spec.seed, spec.plant_salt).plant`` of its scenario;
    the tuner gets views (:class:`~ffgym.tuning.TaskView`), never a cell, and every
    trial goes through :class:`~ffgym.trials.TrialRunner`. A tuner that raises does not stop a
    sweep: the job is recorded with ``status: error`` and the message, and the runs it used.

    ``isolation``: where it applies (:meth:`Isolation.applies
    <ffgym.benchmarks.harness.isolation.Isolation.applies>`), the tuner runs in its own process
    (:mod:`ffgym.benchmarks.harness.isolation`); None: in this one. Under a private plant salt
    the record holds neither the draw nor any noise seed (None), only the truth hash and the
    salt id. What the tuner prints goes to stderr, never into the command's output.

    ``reference``: not the job's tuner but this class (built with the job's ``tuner_args``),
    driven with each trial's true record (:meth:`~ffgym.trials.TrialRunner.drive`'s ``truth``;
    the class's ``see``): the oracle reference of :mod:`ffgym.benchmarks.experiments.oracle`,
    which no user can run. Its record has ``reference`` set."""
    with contextlib.redirect_stdout(sys.stderr):
        return _run_job(spec, isolation, reference)


def _run_job(
    spec: JobSpec, isolation: Isolation | None, reference: type[Tuner] | None
) -> JobResult:
    t_start = time.perf_counter()
    status, error, trace = "ok", None, None
    pname: str | None = None
    plant: PlantRecord | None = None
    source: str | None = None
    trials: list[dict[str, Any]] = []
    evals: list[Evaluation] = []
    best: tuple[float, ...] | None = None
    tasks_sha: dict[str, str] | None = None
    controllers_sha: dict[str, str] | None = None
    tuner: Tuner | None = None
    runner: TrialRunner | None = None
    public = spec.plant_salt == PUBLIC_SALT
    isolation_level: str | None = None
    try:
        seeds = job_seeds(spec)
        draw = seeds.plant
        objective(spec.objective)
        if reference is not None:
            tuner = reference(**dict(spec.tuner_args))
        else:
            tuner = isolated_tuner(spec, isolation) or job_tuner(spec)
        cell = make_cell(spec, plant_seed=draw)
        plant = PlantRecord(
            draw if public else None, cell.plant.true.digest(), spec.salt_id(), engine_version()
        )
        tasks_sha = task_digests(spec)
        controllers_sha = controller_digests(spec)
        resolved = resolve_parametrization(spec, tuner, cell.interface)
        needs = type(tuner).needs_parametrization
        pname = resolved if needs else None
        runner = TrialRunner(
            cell_for=lambda t: (
                cell if t == spec.task else make_cell(spec, Condition(t, t), plant_seed=draw)
            ),
            task=spec.task,
            budget=spec.budget,
            objective=spec.objective,
            seeds=seeds,
            trial_tasks=spec.trial_tasks,
            parametrization=pname,
            metrics=TRIAL_METRICS,
            tracker=TrackerSpec() if spec.tracker else None,
        )
        trials = runner.log
        ctx = runner.context()
        source = ctx.objective_source
        see = getattr(tuner, "see", None) if reference is not None else None
        runner.drive(tuner, ctx, see)  # only a reference is handed the truth
        if needs:
            best = tuple(float(x) for x in np.asarray(tuner.best(), dtype=float))
        conditions = [Condition("train", spec.task)] + list(spec.heldout)
        for k, cond in enumerate(conditions):
            seed = seeds.eval(k)
            if k > 0 and cond.task != spec.task and not type(tuner).serves_heldout_tasks:
                why = f"{spec.tuner} learns the training task only; it cannot serve {cond.task!r}"
                evals.append(not_applicable(cond, spec.robot, seed, why))
                continue
            ecell = cell if cond.name == "train" else make_cell(spec, cond, plant_seed=draw)
            ff = tuner.feedforward(TaskView.of(ecell))
            split = "train" if k == 0 else "heldout"
            evals.append(evaluation(runner, ecell, ff, seed, cond, spec.robot, split))
    except Exception as e:
        status = "error"
        msg = str(e) if isinstance(e, FFGymError) else f"{type(e).__name__}: {e}"
        tb = traceback.extract_tb(e.__traceback__)
        where = f" ({Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
        if isinstance(e, TunerProcessError):  # its line names the call and the tuner's place
            where = ""
        error = one_line(msg + where)  # a tuner's text: never a forged line
        trace = traceback.format_exc()  # the whole story, beside the one line
        evals = []
    finally:
        if not public:  # how the tuner of a private-salt job was held (a weaker mode shows)
            isolation_level = (
                tuner.isolation() if isinstance(tuner, IsolatedTuner) else "in-process"
            )
        if isinstance(tuner, IsolatedTuner):
            tuner.close()
    if not public:  # the evaluation noise seeds stay in this process
        evals = [replace(e, seed=None) for e in evals]
    # tuners trained offline (RL policies) report the plant runs their training used
    train_runs: int | None = None
    try:
        train_runs = None if tuner is None else count(tuner.train_runs, "train_runs")
    except ReportError as e:
        status, error, evals = "error", str(e), []
    return JobResult(
        schema=res.JOB_SCHEMA,
        job=JobSpecRecord.from_json({**spec.to_dict(), "job_id": spec.job_id}),
        status=status,
        error=error,
        parametrization=pname,
        plant=plant,
        objective_source=source,
        trials=tuple(TrialResult.from_json(t, f"trial {i}") for i, t in enumerate(trials)),
        evals=tuple(evals),
        best_params=best,
        n_runs=runner.used if runner is not None else 0,
        n_refused=runner.refused if runner is not None else 0,
        train_runs=train_runs,
        wall_s=time.perf_counter() - t_start,
        traceback=trace,
        tasks_sha256=tasks_sha,
        controllers_sha256=controllers_sha,
        stack=stack_versions(),  # what the numbers were made with
        isolation=isolation_level,
        reference=reference is not None,
    )


# --------------------------------------------------------------------------- sweeps


@dataclass(frozen=True)
class SweepOutcome:
    total: int  # jobs in the sweep
    ran: int  # jobs executed now
    skipped: int  # finished before (resume)
    failed: list[str]  # job ids with status error (this run and before)


def _progress(total: int, enabled: bool, desc: str):
    from tqdm import tqdm

    return tqdm(
        total=total,
        desc=desc,
        unit="job",
        disable=not enabled,
        file=sys.stderr,
        dynamic_ncols=True,
        mininterval=0.5,
    )


def _init_worker() -> None:
    # workers are single-threaded: 2-core machines are shared, and BLAS threads would fight
    os.environ.setdefault("OMP_NUM_THREADS", "1")


def _local(
    todo: list[JobSpec],
    workers: int,
    isolation: Isolation | None = None,
    reference: type[Tuner] | None = None,
):
    if workers <= 1:
        for spec in todo:
            yield run_job(spec, isolation, reference)
        return
    import multiprocessing as mp

    # spawn, not fork: the parent may hold threads (tqdm) and numba state
    with ProcessPoolExecutor(
        max_workers=workers, mp_context=mp.get_context("spawn"), initializer=_init_worker
    ) as pool:
        pending = {pool.submit(run_job, s, isolation, reference) for s in todo}
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                yield f.result()


def _ray(
    todo: list[JobSpec], workers: int, address: str | None, isolation: Isolation | None = None
):
    try:
        import ray
    except ImportError:
        raise ConfigError(
            "the ray executor needs Ray: pip install 'ffgym[ray]' (or use --executor local)"
        ) from None
    started = not ray.is_initialized()
    if started:
        kw: dict[str, Any] = dict(
            include_dashboard=False, log_to_driver=False, ignore_reinit_error=True
        )
        if address:
            kw["address"] = address
        else:
            kw["num_cpus"] = max(1, workers)
        ray.init(**kw)
    try:
        remote: Any = ray.remote(num_cpus=1)(run_job)  # ray's stubs miss the default arg
        pending = [remote.remote(s, isolation) for s in todo]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                yield ray.get(ref)
    finally:
        if started:
            ray.shutdown()


def _failed_ids(out: Path) -> set[str]:
    folder = Path(out) / "jobs"
    files = sorted(folder.glob("[!.]*.json")) if folder.is_dir() else []
    return {j.job_id for j in map(JobResult.load, files) if not j.ok}


def _same_sweep(out: Path, known: set[str], ids: set[str], mix: bool) -> None:
    """A different sweep into a folder that holds one mixes two sets of jobs in one report:
    refused unless asked for (``mix``)."""
    if mix or known == ids:
        return
    raise ConfigError(
        f"{out} holds another sweep ({len(known - ids)} of its {len(known)} jobs are not in "
        f"this one, {len(ids - known)} of this one's are not in it); pass --mix to add these "
        "jobs to it, or choose another --out"
    )


def run_sweep(
    jobs: list[JobSpec],
    out: Path,
    *,
    workers: int = 1,
    executor: str = "local",
    resume: bool = False,
    progress: bool = True,
    ray_address: str | None = None,
    on_job: Callable[[JobResult], None] | None = None,
    retry_failed: bool = False,
    mix: bool = False,
    isolation: Isolation | None = None,
    reference: type[Tuner] | None = None,
) -> SweepOutcome:
    """Run every job not yet in ``out`` and write each one atomically as it finishes.

    ``resume``: skip the jobs ``out`` holds; ``retry_failed``: but rerun those that failed (it
    implies ``resume``). ``out`` holding another sweep (its ``sweep.json`` lists other jobs) is
    an error unless ``mix``: then this sweep's jobs are added to it. ``isolation``: which jobs
    run their tuner in its own process, with what limits (None: every job in its worker's
    process; see :func:`run_job`). ``reference``: every job runs this reference class instead
    of a tuner (:func:`run_job`; local executor, in-process)."""
    resume = resume or retry_failed
    out = res.writable_folder(out, "results folder")
    ids = [j.job_id for j in jobs]
    if len(set(ids)) != len(ids):
        raise ConfigError("the sweep lists a job twice")
    if isolation is not None:  # the tuner sees neither --out nor the harness's folders
        isolation = isolation.for_sweep([str(out)], [j.tuner_load for j in jobs])
    if isolation is not None and jobs:  # all the harness imports, before any tuner starts
        preload(lambda: make_cell(jobs[0]).run("standard"))
    validate(jobs, isolation, reference)
    if reference is not None and (executor != "local" or isolation is not None):
        raise ConfigError("a reference runs on the local executor, in its worker's process")
    if executor not in ("local", "ray"):
        raise ConfigError(f"unknown executor {executor!r}; known: local, ray")
    if workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    manifest = out / "sweep.json"
    known: list[str] = []
    specs: dict[str, Any] = {}
    if manifest.exists():
        m = res.read_json(manifest)
        if not isinstance(m, dict) or m.get("schema") != res.SWEEP_SCHEMA:
            raise res.ResultsError(
                f"results file {manifest} is not a sweep manifest of schema {res.SWEEP_SCHEMA}"
            )
        known = list(m.get("jobs", []))
        _same_sweep(out, set(known), set(ids), mix)
        if mix:  # keep the other sweep's specs beside this one's
            specs = dict(m.get("specs", {}))
    finished = res.finished_ids(out)  # parses every job file: a corrupt one is an error here
    if retry_failed:
        finished -= _failed_ids(out)
    if finished & set(ids) and not resume:
        raise ConfigError(
            f"{out} already holds {len(finished & set(ids))} of these jobs; "
            "pass --resume to continue the sweep, or choose another --out"
        )
    sums = Manifest(out)  # the digests of the job files, each recorded as it is written
    res.write_json(
        manifest,
        {
            "schema": res.SWEEP_SCHEMA,
            "jobs": sorted(set(known) | set(ids)),
            "specs": specs | {j.job_id: j.to_dict() for j in jobs},
            **sums.marker(),
        },
    )
    todo = [j for j in jobs if j.job_id not in finished]
    failed: list[str] = []
    bar = _progress(len(jobs), progress, desc=f"bench {jobs[0].suite if jobs else ''}")
    bar.update(len(jobs) - len(todo))
    try:
        stream = (
            _ray(todo, workers, ray_address, isolation)
            if executor == "ray"
            else _local(todo, workers, isolation, reference)
        )
        for result in stream:
            res.write_job(out, result, before=sums.record)
            if not result.ok:
                failed.append(result.job_id)
            if on_job:
                on_job(result)
            bar.set_postfix_str(
                f"{result.job.tuner} {result.job.task} s{result.job.seed}", refresh=False
            )
            bar.update(1)
    finally:
        bar.close()
        sums.close()
    jobs_on_disk = res.load_results([out])  # checked against the manifest's digests
    res.write_tables(out, jobs_on_disk)
    failed_all = sorted({j.job_id for j in jobs_on_disk if not j.ok and j.job_id in set(ids)})
    return SweepOutcome(
        total=len(jobs), ran=len(todo), skipped=len(jobs) - len(todo), failed=failed_all
    )
