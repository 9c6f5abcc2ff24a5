"""The harness's side of an isolated tuner: :class:`IsolatedTuner`, a :class:`~ffgym.tuning.Tuner`
whose every call is answered by the job's own tuner process (:mod:`.process`).

The harness drives an :class:`IsolatedTuner` exactly like an in-process tuner: its
:class:`~ffgym.trials.TrialRunner` keeps the plant, the salt, the budget and the log, and the
tuner process receives only what the contract hands a tuner (the context with its views, then
per trial the measurement and the score, the views to evaluate). What comes back (trials, best
parameters, signals, the declared attributes) is checked here before the harness uses it; a
failed call raises :class:`~.process.TunerProcessError`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ffgym.benchmarks.harness.isolation.config import Isolation, child_env
from ffgym.benchmarks.harness.isolation.process import (
    TunerProcess,
    TunerProcessError,
    acquire,
    start_spare,
    sys_path,
    warm_spare,
)
from ffgym.benchmarks.harness.isolation.wire import SIGNALS, declared_keys
from ffgym.record import FeedforwardSignals, MeasuredRun
from ffgym.tuning import TaskView, Trial, Tuner, TuningContext


def _declared(values: Any) -> dict[str, Any]:
    """The declared attributes a tuner process reports, checked against the contract's types."""
    if not isinstance(values, dict):
        raise TunerProcessError("the tuner process sent malformed declarations")
    out: dict[str, Any] = {}
    for k in declared_keys():
        default = getattr(Tuner, k)
        v = values.get(k, default)
        if isinstance(v, list) and all(isinstance(x, str) for x in v):
            v = tuple(v)
        ok = (
            isinstance(v, (str, int, type(None)))
            if default is None
            else type(v) is type(default)  # bool is not int here
        )
        if not ok:
            raise TunerProcessError(
                f"the tuner declares {k} = {v!r}, not a {type(default).__name__}"
            )
        out[k] = v
    return out


def _floats(a: np.ndarray, what: str) -> np.ndarray:
    if a.dtype != np.float64:
        raise TunerProcessError(f"the tuner process sent {what} of dtype {a.dtype}, not float64")
    return a


def _signals(arrays: list[np.ndarray], call: str) -> FeedforwardSignals:
    if len(arrays) != len(SIGNALS):
        raise TunerProcessError(f"the tuner process sent malformed signals from {call}")
    try:
        return FeedforwardSignals(*(_floats(a, k) for k, a in zip(SIGNALS, arrays)))
    except ValueError as e:
        raise TunerProcessError(f"tuner {call} gave signals that are not valid: {e}") from None


class IsolatedTuner(Tuner):
    """A job's tuner in its own process (see the module docstring). Its class attributes are the
    tuner's declared ones (:func:`start_tuner` makes a subclass per job); ``train_runs``
    follows the tuner's own after every call."""

    def __init__(self, process: TunerProcess) -> None:
        self._process = process

    def _call(
        self, op: str, head: dict[str, Any] | None = None, parts: Sequence[bytes] = ()
    ) -> tuple[dict[str, Any], list[np.ndarray]]:
        ctx: TuningContext | None = getattr(self, "ctx", None)
        used = 0 if ctx is None else ctx.runs_used
        try:
            return self._process.call(op, {"runs_used": used, **(head or {})}, parts)
        finally:  # also after a failed call: the job reports what the tuner declared
            runs = self._process.train_runs
            if runs is None or (isinstance(runs, int) and not isinstance(runs, bool)):
                self.train_runs = runs

    def setup(self, ctx: TuningContext) -> None:
        self.ctx = ctx
        self._call("setup", parts=self._process.sender.parts(ctx))
        warm_spare(self._process, ctx.runs_used)

    def done(self) -> bool:
        v = self._call("done")[0].get("value")
        if not isinstance(v, bool):
            raise TunerProcessError("the tuner process sent a malformed reply to done()")
        return v

    def ask(self) -> Trial:
        head, arrays = self._call("ask")
        task, purpose, kind = head.get("task"), head.get("purpose"), head.get("kind")
        if not (task is None or isinstance(task, str)) or not isinstance(purpose, str):
            raise TunerProcessError("the tuner process sent a malformed trial")
        if kind == "params" and len(arrays) == 1:
            return Trial(params=_floats(arrays[0], "params"), task=task, purpose=purpose)
        if kind == "signals":
            return Trial(signals=_signals(arrays, "ask()"), task=task, purpose=purpose)
        raise TunerProcessError("the tuner process sent a malformed trial")

    def tell(self, trial: Trial, record: MeasuredRun, score: float) -> None:
        self._call("tell", parts=self._process.sender.parts((record, score)))

    def best(self) -> np.ndarray:
        arrays = self._call("best")[1]
        if len(arrays) != 1:
            raise TunerProcessError("the tuner process sent a malformed reply to best()")
        return _floats(arrays[0], "best()")

    def feedforward(self, view: TaskView) -> FeedforwardSignals:
        return _signals(
            self._call("feedforward", parts=self._process.sender.parts(view))[1],
            "feedforward(view)",
        )

    def close(self) -> None:
        self._process.close()


def start_tuner(
    load: str,
    iso: Isolation,
    args: dict[str, Any] | None = None,
    secrets: tuple[str, ...] = (),
    spare: bool = True,
) -> IsolatedTuner:
    """Start the tuner ``load`` (what the registry resolves: a name, ``module:Class``, ...)
    with constructor arguments ``args`` in its own process. ``secrets`` (the private salt) are
    kept out of its environment under any name. ``spare``: start the next job's process while
    this one runs."""
    env = child_env(secrets)
    process = acquire(iso, load, env)
    try:
        head = {"tuner": load, "sys_path": sys_path(), "memory_mb": iso.memory_mb}
        reply, _ = process.call("init", head, process.sender.parts(dict(args or {})))
        declared = _declared(reply.get("declared"))
        instance = _declared(reply.get("instance"))
    except BaseException:
        process.kill()
        raise
    if spare:
        start_spare(process, env)  # the next job's, while this one runs
    cls = type(f"Isolated[{declared['name'] or load}]", (IsolatedTuner,), declared)
    tuner = cls(process)
    for k, v in instance.items():  # what the constructor set on the instance
        if v != declared[k]:
            setattr(tuner, k, v)
    return tuner


def isolated_class(load: str, iso: Isolation, args: dict[str, Any] | None = None) -> type[Tuner]:
    """The declared class attributes of a tuner, read in its own process (the harness never
    imports the tuner's code): a :class:`Tuner` subclass that only declares."""
    tuner = start_tuner(load, iso, args, spare=False)  # a look, not a job: no spare after it
    tuner.close()
    return type(tuner)
