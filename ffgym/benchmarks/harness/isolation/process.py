"""The tuner process of one job: started, called within its limits, ended.

:class:`TunerProcess` starts ``python -m ffgym.benchmarks.harness.isolation.child`` with ``subprocess``
(a fresh interpreter, never a fork of a process that holds a plant), sealed where the machine
offers it (:func:`~.config.command`, :mod:`.seal`), in a fresh empty folder, with the
environment of :func:`~.config.child_env`; a socket pair is its only link to the harness, and
what it prints comes to the harness's stderr one sanitised line at a time, prefixed, at most
:data:`MAX_OUTPUT` bytes per process. Its replies are read up to ``max_reply_mb`` (a longer one
is refused before it is read) and the counts it reports are checked (:mod:`.checks`). Each
:meth:`TunerProcess.call` has a wall-clock limit (:class:`~.config.Isolation`); a call that times
out, a process that dies, exits or sends a malformed reply, and an exception of the tuner all
raise :class:`TunerProcessError` with one line naming the call and why, and the process is ended
(its whole process group; in a PID namespace every process it started).

A harness process keeps spare tuner processes (:func:`acquire`, :func:`start_spare`,
:func:`warm_spare`) so that the next job's interpreter starts while a job runs: a fresh one
for any tuner, and one that has imported one tuner's modules, for that tuner only.
"""

from __future__ import annotations

import atexit
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ffgym.benchmarks.harness.isolation import seal, wire
from ffgym.benchmarks.harness.isolation.checks import ReportError, count, one_line
from ffgym.benchmarks.harness.isolation.config import Isolation, command
from ffgym.errors import FFGymError

#: bytes of a tuner process's output forwarded to the harness's stderr (the rest is dropped)
MAX_OUTPUT = 1 << 20


class TunerProcessError(FFGymError):
    """A call of an isolated tuner that failed; the message is the job's one-line error."""


def _ended(rc: int | None) -> str:
    if rc is None:
        return "still running"
    if rc < 0:
        try:
            return f"killed by {signal.Signals(-rc).name}"
        except ValueError:
            return f"killed by signal {-rc}"
    return f"exit code {rc}"


def _call_name(op: str) -> str:
    return "__init__()" if op == "init" else f"{op}()"  # init: the import and the constructor


class TunerProcess:
    """One tuner process: started with ``subprocess`` (a fresh interpreter, in its own
    namespaces where available), in a fresh empty folder, with a socket as its only link."""

    def __init__(self, iso: Isolation, env: dict[str, str], key: Any = None) -> None:
        self.iso = iso
        self.key = key  # the limits and environment it was started with (see acquire)
        self.load = ""  # the tuner it serves
        self.repeat = False  # the job before was of the same tuner
        self.warmed_for: str | None = None  # a spare that imported this tuner's modules
        self.pending = 0  # replies to messages sent without waiting (post)
        self.spent = 0.0  # seconds of tuner calls so far (the job's cap)
        self.train_runs: int | None = None  # the tuner's train_runs, as of its last reply
        self.landlock = False  # its Landlock layer is on (it said so after init)
        self.sender = wire.Sender()
        self.cwd = tempfile.mkdtemp(prefix="ffgym-tuner-")
        ours, theirs = socket.socketpair()
        cmd, self.level, args_fd = command(iso, theirs.fileno())
        self.namespaced = self.level != "process"
        if self.level == "sealed":
            env = seal.child_env(env, seal.harness_path())
        try:
            self.proc: subprocess.Popen[bytes] | None = subprocess.Popen(
                cmd,
                cwd=self.cwd,
                env=env,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                pass_fds=(theirs.fileno(),) if args_fd is None else (theirs.fileno(), args_fd),
                start_new_session=True,  # its own process group: ended as one
            )
        except OSError as e:
            ours.close()
            shutil.rmtree(self.cwd, ignore_errors=True)
            raise TunerProcessError(f"the tuner process could not be started: {e}") from None
        finally:
            theirs.close()
            if args_fd is not None:
                os.close(args_fd)
        self.sock = ours
        threading.Thread(target=self._forward, daemon=True).start()

    def _forward(self) -> None:
        """The tuner's prints on the harness's stderr: one sanitised, prefixed line each."""
        assert self.proc is not None and self.proc.stdout is not None
        out, left = self.proc.stdout, MAX_OUTPUT
        for raw in iter(lambda: out.readline(4096), b""):
            if left > 0:
                left -= len(raw)
                line = one_line(raw.decode(errors="replace"))
                more = " [more output of this tuner dropped]" if left <= 0 else ""
                print(f"[tuner {one_line(self.load, 80) or '?'}] {line}{more}", file=sys.stderr)

    def sys_path(self) -> list[str]:
        """The tuner's import path: what the harness could import ('' made absolute), under
        the names a sealed process sees."""
        if self.level == "sealed":
            return seal.child_path(seal.harness_path())
        return [os.path.abspath(p) if p else os.getcwd() for p in sys.path]

    def limits(self) -> dict[str, Any]:
        """What the tuner process limits itself to before it imports tuner code."""
        iso = self.iso
        return {
            "memory_mb": iso.memory_mb,
            "cpu_s": int(iso.job_timeout_s) + 60,
            "file_mb": iso.scratch_mb,
            "procs": iso.max_procs,
            "landlock": self.level == "sealed",
        }

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def call(
        self, op: str, head: dict[str, Any], parts: Sequence[bytes] = ()
    ) -> tuple[dict[str, Any], list[np.ndarray]]:
        """Send one call and wait for its reply within the limits."""
        name = _call_name(op)
        if self.proc is None:
            raise TunerProcessError(f"tuner {name}: the tuner process has ended")
        limit = min(self.iso.timeout_s, self.iso.job_timeout_s - self.spent)
        t0 = time.monotonic()
        try:
            self.sock.settimeout(max(limit, 1e-3))
            wire.send(self.sock, {"op": op, **head}, parts)
            most = self.iso.max_reply_mb << 20
            for _ in range(self.pending):  # what it did before this job (a spare's warm-up)
                wire.recv(self.sock, t0 + limit, self.alive, most)
            self.pending = 0
            reply, blobs = wire.recv(self.sock, t0 + limit, self.alive, most)
            arrays = [wire.bytes_array(b) for b in blobs]
        except (wire.Timeout, TimeoutError):
            self.kill()
            if limit < self.iso.timeout_s:
                why = (
                    f"ran past the job's {self.iso.job_timeout_s:g} s of tuner time "
                    "(--tuner-job-timeout)"
                )
            else:
                why = f"did not return within {self.iso.timeout_s:g} s (--tuner-timeout)"
            raise TunerProcessError(f"tuner {name} {why}; its process was ended") from None
        except (wire.Closed, OSError):
            rc = self.kill(grace_s=2.0)  # a sealed one's exit status comes through bwrap
            raise TunerProcessError(
                f"the tuner process ended during {name} ({_ended(rc)})"
            ) from None
        except wire.Malformed as e:
            self.kill()
            raise TunerProcessError(
                f"the tuner process sent a malformed reply to {name}: {e}"
            ) from None
        finally:
            self.spent += time.monotonic() - t0
        try:
            self.train_runs = count(reply.get("train_runs"), "train_runs")
        except ReportError as e:
            self.kill()
            raise TunerProcessError(f"{e} (in its reply to {name})") from None
        if reply.get("ok") is not True:
            raise TunerProcessError(self._failure(name, reply))
        return reply, arrays

    def post(self, op: str, head: dict[str, Any]) -> None:
        """Send a message whose reply the next :meth:`call` reads (and drops)."""
        if self.proc is not None:
            try:
                self.sock.settimeout(self.iso.timeout_s)
                wire.send(self.sock, {"op": op, **head})
                self.pending += 1
            except OSError:
                self.kill()

    def _failure(self, name: str, reply: dict[str, Any]) -> str:
        err, msg = one_line(reply.get("error", "?"), 80), one_line(reply.get("message", ""))
        detail = f"{err}: {msg}" if msg else err
        where = f" ({one_line(reply['where'], 120)})" if reply.get("where") else ""
        if name == _call_name("init") and err == "ConfigError" and msg:
            return one_line(msg)  # a bad setting or a missing extra: the registry's line
        if err == "MemoryError":
            mb = self.iso.memory_mb
            limit = "" if mb is None else f" under --tuner-memory {mb} MB"
            return f"tuner {name} ran out of memory{limit} ({detail}){where}"
        return f"tuner {name} raised {detail}{where}"

    def kill(self, grace_s: float = 0.0) -> int | None:
        """End the process (its whole group; in a PID namespace every process it started) and
        remove its folder; the exit status. ``grace_s``: first wait that long for it to end by
        itself (its socket closed: it is ending, and its own exit status is the one to tell)."""
        rc = None
        if self.proc is not None:
            if grace_s > 0:
                try:
                    self.proc.wait(timeout=grace_s)
                except subprocess.TimeoutExpired:
                    pass
            if self.proc.poll() is None:
                try:
                    os.killpg(self.proc.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            rc = self.proc.wait()
            self.proc = None
        self.sock.close()
        shutil.rmtree(self.cwd, ignore_errors=True)
        return rc

    close = kill  # the job has its answers: nothing of the process is needed


# Spare processes per harness process. The fresh spare (_spare) is started while a job runs (an
# interpreter that imports ffgym meanwhile) and serves the next job if that job runs with the
# same limits and environment (else it is ended). When two jobs in a row are of one tuner (a
# sweep's seeds), a second spare (_warm) also imports what that tuner imported in its setup
# (warm_spare) and is kept for that tuner only; the fresh spare stays fresh, so the first job of
# the next tuner does not wait for an interpreter. Never two jobs in one process, and a process
# only ever holds one tuner's code: the modules a tuner names are imported for that tuner alone.
_spare: TunerProcess | None = None
_warm: TunerProcess | None = None
_last: str | None = None  # the tuner of the job before


def _end_spares() -> None:
    global _spare, _warm
    for p in (_spare, _warm):
        if p is not None:
            p.kill()
    _spare = _warm = None


atexit.register(_end_spares)


def _fits(p: TunerProcess | None, key: Any) -> bool:
    return p is not None and p.key == key and p.alive()


def acquire(iso: Isolation, load: str, env: dict[str, str]) -> TunerProcess:
    """A tuner process for one job of ``load``: the spare warmed for it, else the fresh spare,
    where they fit."""
    global _spare, _warm, _last
    key = (iso, sorted(env.items()))
    warm, _warm = _warm, None
    if warm is not None and warm.warmed_for == load and _fits(warm, key):
        process = warm
    else:
        if warm is not None:  # another tuner's modules: never another tuner's process
            warm.kill()
        spare, _spare = _spare, None
        if _fits(spare, key):
            assert spare is not None
            process = spare
        else:
            if spare is not None:
                spare.kill()
            process = TunerProcess(iso, env, key)
    process.load, process.repeat, _last = load, _last == load, load
    return process


def start_spare(process: TunerProcess, env: dict[str, str]) -> None:
    """Have a fresh spare for the next job (the limits and environment of ``process``'s): the
    one there if it fits, else a new one."""
    global _spare
    if _fits(_spare, process.key):
        return
    if _spare is not None:
        _spare.kill()
    _spare = TunerProcess(process.iso, env, process.key)


def warm_spare(process: TunerProcess, used: int) -> None:
    """The second job in a row of one tuner: start a spare for that tuner that imports what it
    imported so far."""
    global _warm
    if not process.repeat or (_warm is not None and _warm.warmed_for == process.load):
        return
    names = process.call("modules", {"runs_used": used})[0].get("value")
    if not isinstance(names, list) or len(names) > 50_000:
        raise TunerProcessError("the tuner process sent a malformed reply to modules()")
    ok = [n for n in names if isinstance(n, str) and all(p.isidentifier() for p in n.split("."))]
    if _warm is not None:
        _warm.kill()
    _warm = TunerProcess(process.iso, dict(process.key[1]), process.key)
    _warm.post("warm", {"sys_path": _warm.sys_path(), "limits": _warm.limits(), "modules": ok})
    _warm.warmed_for = process.load
