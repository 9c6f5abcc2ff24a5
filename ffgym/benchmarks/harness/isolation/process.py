"""The tuner process of one job: started, called within its limits, ended.

:class:`TunerProcess` starts ``python -m ffgym.benchmarks.harness.isolation.child`` with ``subprocess``
(a fresh interpreter, never a fork of a process that holds a plant), in its own namespaces where
the machine offers them (:func:`~.config.command`), in a fresh empty folder, with the
environment of :func:`~.config.child_env`; a socket pair is its only link to the harness. Each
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
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ffgym.benchmarks.harness.isolation import wire
from ffgym.benchmarks.harness.isolation.config import Isolation, command
from ffgym.errors import FFGymError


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
        self.train_runs: Any = None  # the tuner's train_runs, as of its last reply
        self.sender = wire.Sender()
        self.cwd = tempfile.mkdtemp(prefix="ffgym-tuner-")
        ours, theirs = socket.socketpair()
        cmd, self.namespaced = command(iso, theirs.fileno())
        try:
            self.proc: subprocess.Popen[bytes] | None = subprocess.Popen(
                cmd,
                cwd=self.cwd,
                env=env,
                stdin=subprocess.DEVNULL,
                stdout=2,  # its prints go where the harness's warnings go, not into its output
                pass_fds=(theirs.fileno(),),
                start_new_session=True,  # its own process group: ended as one
            )
        except OSError as e:
            ours.close()
            shutil.rmtree(self.cwd, ignore_errors=True)
            raise TunerProcessError(f"the tuner process could not be started: {e}") from None
        finally:
            theirs.close()
        self.sock = ours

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
            for _ in range(self.pending):  # what it did before this job (a spare's warm-up)
                wire.recv(self.sock, t0 + limit, self.alive)
            self.pending = 0
            reply, blobs = wire.recv(self.sock, t0 + limit, self.alive)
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
            rc = self.kill()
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
        self.train_runs = reply.get("train_runs")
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
        err, msg = str(reply.get("error", "?")), str(reply.get("message", ""))
        detail = f"{err}: {msg}" if msg else err
        where = f" ({reply['where']})" if reply.get("where") else ""
        if name == _call_name("init") and err == "ConfigError" and msg:
            return msg  # a bad setting or a missing extra: the registry's line as it is
        if err == "MemoryError":
            mb = self.iso.memory_mb
            limit = "" if mb is None else f" under --tuner-memory {mb} MB"
            return f"tuner {name} ran out of memory{limit} ({detail}){where}"
        return f"tuner {name} raised {detail}{where}"

    def kill(self) -> int | None:
        """End the process (its whole group; in a PID namespace every process it started) and
        remove its folder; the exit status."""
        rc = None
        if self.proc is not None:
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
    head = {"sys_path": sys_path(), "memory_mb": process.iso.memory_mb, "modules": ok}
    if _warm is not None:
        _warm.kill()
    _warm = TunerProcess(process.iso, dict(process.key[1]), process.key)
    _warm.post("warm", head)
    _warm.warmed_for = process.load


def sys_path() -> list[str]:
    # the tuner imports what the harness could import; '' (the harness's folder) made absolute
    return [os.path.abspath(p) if p else os.getcwd() for p in sys.path]
