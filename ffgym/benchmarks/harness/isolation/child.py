"""The tuner process: ``python -m ffgym.benchmarks.harness.isolation.child FD``.

It serves one job's tuner over the socket ``FD`` (:mod:`.wire`): the harness sends ``init``
(which tuner, its arguments, the import path, the memory limit), then ``setup`` with the
:class:`~ffgym.tuning.TuningContext`, then ``done``/``ask``/``tell`` per trial, ``best`` and
``feedforward`` per evaluated view, and the harness ends the process. Every reply is JSON and ``.npy`` arrays; an
exception of the tuner (any, ``SystemExit`` and ``MemoryError`` included) is a reply naming its
type, message and place, and the process serves on until the harness ends it. The process holds
what the contract gives and nothing else: no cell, no plant, no seeds, no salt, no result files.
"""

from __future__ import annotations

import ctypes
import importlib
import resource
import signal
import socket
import sys
import traceback
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ffgym.benchmarks.harness.isolation import wire
from ffgym.benchmarks.harness.isolation.wire import SIGNALS, declared_keys
from ffgym.record import FeedforwardSignals
from ffgym.tuning import Trial, Tuner, TuningContext

_PR_SET_PDEATHSIG = 1
_NOT_WARM = ("__main__", "__mp_main__")


def _plain(v: Any) -> Any:
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    if v is None or isinstance(v, (str, bool, int, float)):
        return v
    raise TypeError(f"declared attribute of type {type(v).__name__}")


def _die_with_parent() -> None:
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass


def _limit_memory(mb: int | None) -> None:
    if mb is not None:
        n = int(mb) << 20
        resource.setrlimit(resource.RLIMIT_AS, (n, n))


def _signals(ff: Any, call: str) -> list[bytes]:
    if not isinstance(ff, FeedforwardSignals):
        raise TypeError(f"{call} gave {type(ff).__name__}, not FeedforwardSignals")
    return [wire.array_bytes(getattr(ff, k)) for k in SIGNALS]


class Session:
    """One tuner and what it was handed."""

    def __init__(self) -> None:
        self.tuner: Tuner | None = None
        self.ctx: TuningContext | None = None
        self.trial: Trial | None = None  # the last trial asked for: tell() gets it back
        self.received = wire.Receiver()

    def train_runs(self) -> int | None:
        v = getattr(self.tuner, "train_runs", None)
        try:
            return None if v is None else int(v)
        except (TypeError, ValueError):
            return None

    def handle(
        self, op: str, head: dict[str, Any], parts: list[bytes]
    ) -> tuple[dict[str, Any], list[bytes]]:
        if op == "init":
            return self._init(head, parts), []
        if op == "warm":
            return self._warm(head), []
        t = self.tuner
        assert t is not None, "init first"
        if self.ctx is not None:
            self.ctx.runs_used = int(head["runs_used"])
        if op == "setup":
            self.ctx = self.received.load(parts)
            self.ctx.runs_used = int(head["runs_used"])
            t.setup(self.ctx)
            return {}, []
        if op == "done":
            return {"value": bool(t.done())}, []
        if op == "ask":
            return self._ask(t)
        if op == "tell":
            meas, score = self.received.load(parts)
            assert self.trial is not None, "tell before ask"
            t.tell(self.trial, meas, score)
            return {}, []
        if op == "modules":  # what the spare of this tuner's next job may import beforehand
            return {"value": [n for n in sys.modules if n not in _NOT_WARM]}, []
        if op == "best":
            return {}, [wire.array_bytes(np.asarray(t.best(), dtype=float))]
        if op == "feedforward":
            return {}, _signals(t.feedforward(self.received.load(parts)), "feedforward(view)")
        raise ValueError(f"unknown call {op!r}")

    def _init(self, head: dict[str, Any], parts: list[bytes]) -> dict[str, Any]:
        from ffgym.baselines.registry import make_tuner

        sys.path[:] = [str(p) for p in head["sys_path"]]
        _limit_memory(head.get("memory_mb"))
        args = self.received.load(parts)
        self.tuner = t = make_tuner(str(head["tuner"]), **args)
        keys = declared_keys()
        return {
            "declared": {k: _plain(getattr(type(t), k)) for k in keys},
            "instance": {k: _plain(getattr(t, k)) for k in keys},
        }

    def _warm(self, head: dict[str, Any]) -> dict[str, Any]:
        sys.path[:] = [str(p) for p in head["sys_path"]]
        _limit_memory(head.get("memory_mb"))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for name in head["modules"]:
                if name not in sys.modules and name not in _NOT_WARM:
                    try:
                        importlib.import_module(name)
                    except BaseException:  # a module that does not import alone: skipped
                        pass
        return {}

    def _ask(self, t: Tuner) -> tuple[dict[str, Any], list[bytes]]:
        trial = t.ask()
        if not isinstance(trial, Trial):
            raise TypeError(f"ask() gave {type(trial).__name__}, not a Trial")
        if not isinstance(trial.purpose, str) or not (
            trial.task is None or isinstance(trial.task, str)
        ):
            raise TypeError("a Trial's purpose is a str and its task a str or None")
        self.trial = trial
        head = {"task": trial.task, "purpose": trial.purpose}
        if trial.params is not None:
            return {**head, "kind": "params"}, [
                wire.array_bytes(np.asarray(trial.params, dtype=float))
            ]
        return {**head, "kind": "signals"}, _signals(trial.signals, "ask()")


def _error(e: BaseException) -> dict[str, Any]:
    tb = traceback.extract_tb(e.__traceback__)
    msg = " ".join(str(e).split())[:400]
    return {
        "ok": False,
        "error": type(e).__name__,
        "message": msg,
        "where": f"{Path(tb[-1].filename).name}:{tb[-1].lineno}" if tb else "",
    }


def main(argv: list[str]) -> int:
    _die_with_parent()
    sock = socket.socket(fileno=int(argv[0]))
    session = Session()
    while True:
        try:
            head, parts = wire.recv(sock)
        except wire.Closed:  # the harness is gone
            return 0
        op = str(head.get("op"))
        reply: dict[str, Any]
        try:
            reply, arrays = session.handle(op, head, parts)
            reply["ok"] = True
        except BaseException as e:  # the tuner's failure is a reply, never this process's end
            reply, arrays = _error(e), []
        reply["train_runs"] = session.train_runs()
        try:
            wire.send(sock, reply, arrays)
        except OSError:
            return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
