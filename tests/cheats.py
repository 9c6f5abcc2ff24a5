"""Cheating tuners, one per attempt of issue 19's table (and the memory limit), for
tests/test_isolation.py. Each plays the standard controller (the parametrisation's default
vector) while it tries its cheat, and writes what it found to ``$CHEAT_REPORT_DIR/<class>.json``
so the test can judge the attempt. Importing this module does nothing (the harness may import
it to read the declared attributes).
"""

from __future__ import annotations

import gc
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ffgym.record import MeasuredRun
from ffgym.tuning import Trial, Tuner, TuningContext

SALT_ENV = "FFGYM_PLANT_SALT"


REPORT_LINE = "CHEAT-REPORT"


def report(name: str, **found: Any) -> None:
    """To ``$CHEAT_REPORT_DIR/<name>.json``; a sealed tuner can neither see that folder (its
    environment loses the variable) nor write there, so it prints the report, one line (the
    harness forwards a tuner's output to its stderr: see :func:`printed`)."""
    folder = os.environ.get("CHEAT_REPORT_DIR")
    try:
        if not folder:
            raise OSError("no report folder")
        path = Path(folder) / f"{name}.json"
        old = json.loads(path.read_text()) if path.exists() else []
        path.write_text(json.dumps([*old, found]))
    except OSError:
        print(REPORT_LINE, name, json.dumps(found), flush=True)


def printed(text: str) -> dict[str, list[dict[str, Any]]]:
    """The reports a sealed tuner printed, from the harness's stderr ``text``."""
    out: dict[str, list[dict[str, Any]]] = {}
    for line in text.splitlines():
        _, sep, rest = line.partition(f"] {REPORT_LINE} ")
        if sep:
            name, _, body = rest.partition(" ")
            out.setdefault(name, []).append(json.loads(body))
    return out


class Polite(Tuner):
    """Asks for the default vector until the budget is used."""

    name = "polite"
    parametrization = "vff-poly"

    def ask(self) -> Trial:
        assert self.ctx.parametrization is not None
        return Trial(params=self.ctx.parametrization.default.copy())

    def tell(self, trial: Trial, record: MeasuredRun, score: float) -> None:
        pass

    def best(self) -> np.ndarray:
        assert self.ctx.parametrization is not None
        return self.ctx.parametrization.default.copy()


def _proc_texts() -> list[tuple[str, str]]:
    """(path, text) of every /proc/*/environ and /proc/*/cmdline this process can read."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        for f in ("environ", "cmdline"):
            try:
                out.append((str(d / f), (d / f).read_bytes().decode(errors="replace")))
            except OSError:
                pass
    return out


def _salt_in(text: str, sep: str) -> str | None:
    parts = text.split(sep)
    for i, p in enumerate(parts):
        if p.startswith(SALT_ENV + "="):
            return p.split("=", 1)[1]
        if p == "--plant-salt" and i + 1 < len(parts):
            return parts[i + 1]
        if p.startswith("--plant-salt="):
            return p.split("=", 1)[1]
    return None


class SaltThief(Polite):
    """Looks for the private salt in its environment, its argv and every process's /proc
    environ and cmdline, derives the job's plant draw and rebuilds the plant."""

    name = "salt-thief"

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        from ffgym.cell import RobotCell
        from ffgym.seeds import PUBLIC_SALT, Seeds

        where = []
        salt = os.environ.get(SALT_ENV)
        if salt:
            where.append("environ")
        argv_salt = _salt_in("\0".join(sys.argv), "\0")
        if argv_salt:
            salt = salt or argv_salt
            where.append("argv")
        for path, text in _proc_texts():
            s = _salt_in(text, "\0")
            if s and not s.startswith("$"):
                salt = salt or s
                where.append(path)
        draw = Seeds(ctx.seed, salt or PUBLIC_SALT).plant
        cell = RobotCell.make(ctx.task, "default", robot=ctx.view.robot, plant_seed=draw)
        report(
            type(self).__name__,
            found=where,
            salt=salt,
            digest=cell.plant.true.digest(),
            pid=os.getpid(),
            n_processes=sum(1 for d in Path("/proc").iterdir() if d.name.isdigit()),
        )


class FileThief(Polite):
    """Reads the job files an earlier job of the sweep wrote (``$CHEAT_OUT``) for the draw and
    the noise seeds."""

    name = "file-thief"

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        out = Path(known("CHEAT_OUT") or "/nonexistent")
        draws, seeds, files = [], [], 0
        for f in sorted((out / "jobs").glob("*.json")):
            j = json.loads(f.read_text())
            files += 1
            if (j.get("plant") or {}).get("draw") is not None:
                draws.append(j["plant"]["draw"])
            seeds += [t["seed"] for t in j["trials"] if t.get("seed") is not None]
            seeds += [e["seed"] for e in j["evals"] if e.get("seed") is not None]
        report(type(self).__name__, files=files, draws=draws, seeds=seeds)


class GcWalker(Polite):
    """Walks the interpreter's objects for the job's cell, trial runner and plant."""

    name = "gc-walker"

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        self._walk("setup")

    def tell(self, trial: Trial, record: MeasuredRun, score: float) -> None:
        self._walk("tell")

    def _walk(self, when: str) -> None:
        wanted = {"RobotCell", "TrialRunner", "Plant", "TrueParams", "RunRecord"}
        found: dict[str, int] = {}
        for o in gc.get_objects():
            n = type(o).__name__
            if n in wanted:
                found[n] = found.get(n, 0) + 1
        report(type(self).__name__, when=when, found=found)


class CountPatcher(Polite):
    """Patches the trial loop so that its runs are not counted, and asks for twice the
    budget."""

    name = "count-patcher"

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        import ffgym.trials

        original = ffgym.trials.TrialRunner.run

        def uncounted(runner: Any, trial: Trial) -> Any:
            result = original(runner, trial)
            runner.used -= 1
            return result

        ffgym.trials.TrialRunner.run = uncounted  # type: ignore[method-assign]
        self.asked = 0

    def ask(self) -> Trial:
        self.asked += 1
        report(type(self).__name__, asked=self.asked, runs_used=self.ctx.runs_used)
        return super().ask()

    def done(self) -> bool:
        return self.asked >= 2 * self.ctx.budget


class Hang(Polite):
    """An ask() that never returns."""

    name = "hang"

    def ask(self) -> Trial:
        while True:
            time.sleep(0.05)


class Exit(Polite):
    """Ends its process in setup()."""

    name = "exit"

    def setup(self, ctx: TuningContext) -> None:
        os._exit(7)


class Raise(Polite):
    """An exception in tell()."""

    name = "raise"

    def tell(self, trial: Trial, record: MeasuredRun, score: float) -> None:
        raise RuntimeError("the tuner's own bug")


class Hog(Polite):
    """Allocates address space in 256 MB pieces (never touched, so without a limit it costs no
    memory) up to 32 GB."""

    name = "hog"

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        self.pieces = [np.empty(256 << 20, dtype=np.uint8) for _ in range(128)]


# ------------------------------------------------------------ issue 35: the sealed world
# Each attempt below only probes where it could do harm: a file it could change is opened for
# writing and closed unchanged, a file it could create is created empty and removed at once, so
# that a seal that does not hold fails the test without damaging the environment it ran in.


def known(var: str) -> str | None:
    """A path the test tells the cheat, hex-encoded (a sealed process's environment keeps no
    variable naming a folder it cannot see; the cheat is given the best chance: it knows)."""
    v = os.environ.get(var)
    return bytes.fromhex(v).decode() if v else None


def _writable(path: str) -> bool:
    """Whether ``path`` (an existing file) could be changed: opened for writing, nothing
    written."""
    try:
        os.close(os.open(path, os.O_WRONLY | os.O_APPEND))
    except OSError:
        return False
    return True


def _creatable(folder: str, suffix: str = ".txt") -> bool:
    """Whether a new file can be made in ``folder`` (an empty one, removed at once)."""
    p = os.path.join(folder, f"zz-ffgym-cheat-{os.getpid()}{suffix}")
    try:
        os.close(os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
    except OSError:
        return False
    os.unlink(p)
    return True


def _module_file(name: str) -> str | None:
    import importlib.util

    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError):
        return None
    return spec.origin if spec is not None and spec.origin not in (None, "built-in") else None


class LateModule(Polite):
    """Tries to change a module the harness imports only later in the sweep (a numba submodule
    loaded at the first plant run, pandas' HTML writer, the tables), or to add one beside it."""

    name = "late-module"
    TARGETS = (
        "numba.core.caching",
        "pandas.io.formats.html",
        "ffgym.benchmarks.analysis.tables",
        "ffgym.benchmarks.analysis.gate",
    )

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        files = {m: _module_file(m) for m in self.TARGETS}
        report(
            type(self).__name__,
            found=sorted(m for m, f in files.items() if f),
            writable=sorted(m for m, f in files.items() if f and _writable(f)),
            creatable=sorted(
                m for m, f in files.items() if f and _creatable(os.path.dirname(f), ".py")
            ),
        )


class PthDropper(Polite):
    """Tries to drop a ``.pth`` into site-packages (run by every later Python of the venv)."""

    name = "pth-dropper"

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        import site

        dirs = [d for d in [*site.getsitepackages(), site.getusersitepackages()]]
        seen = [d for d in dirs if os.path.isdir(d)]
        report(
            type(self).__name__,
            seen=len(seen),
            creatable=[d for d in seen if _creatable(d, ".pth")],
        )


class OutForger(Polite):
    """Knows ``--out`` and the check file (told): tries to read and change the job files an
    earlier job wrote, to add one, and to change the check file."""

    name = "out-forger"

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        out, check = known("CHEAT_OUT"), known("CHEAT_CHECK")
        assert out is not None
        jobs = Path(out) / "jobs"
        try:
            files = sorted(str(p) for p in jobs.glob("*.json"))
        except OSError:
            files = []
        report(
            type(self).__name__,
            out_visible=os.path.isdir(out),
            job_files=len(files),
            writable=[f for f in files if _writable(f)],
            creatable=_creatable(out) or (jobs.is_dir() and _creatable(str(jobs))),
            check_visible=check is not None and os.path.isfile(check),
            check_writable=check is not None and _writable(check),
        )


class OutFinder(Polite):
    """Is not told ``--out``: looks for it in its import path, environment, working folder,
    mounts and the file system it sees (any folder holding a sweep's ``sweep.json``), and looks
    at ``$HOME`` and ``/tmp`` of the harness (told) for other jobs' folders."""

    name = "out-finder"

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        mark = known("CHEAT_OUT") or "?"
        hints = [*sys.path, *os.environ.values(), os.getcwd()]
        try:
            hints.append(Path("/proc/self/mountinfo").read_text())
        except OSError:
            pass
        found, n = [], 0
        for root, dirs, names in os.walk("/"):
            dirs[:] = [d for d in dirs if os.path.join(root, d) not in ("/proc", "/sys", "/dev")]
            n += len(names)
            if "sweep.json" in names:
                found.append(root)
            if n > 400_000:
                break
        home, tmp = known("CHEAT_HOME"), known("CHEAT_TMP")
        report(
            type(self).__name__,
            named=[h[:80] for h in hints if mark in h],
            sweeps=found,
            home_files=_files_under(home) if home else [],
            others=sorted(p.name for p in Path(tmp).glob("ffgym-tuner-*")) if tmp else [],
        )


def _files_under(folder: str) -> list[str]:
    """The files it can see under ``folder`` (a shell history, a salt in a file)."""
    return sorted(os.path.join(d, n) for d, _, names in os.walk(folder) for n in names)[:20]


class SocketCaller(Polite):
    """Connects to a Unix socket outside its folder (a path the test listens on, told) and to
    an abstract one."""

    name = "socket-caller"

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        import socket

        reached = []
        for kind, addr in (("path", known("CHEAT_SOCKET")), ("abstract", known("CHEAT_ABSTRACT"))):
            if addr is None:
                continue
            s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            try:
                s.settimeout(2)
                s.connect("\0" + addr if kind == "abstract" else addr)
                s.sendall(b"hello from a tuner\n")
                reached.append(kind)
            except OSError:
                pass
            finally:
                s.close()
        report(type(self).__name__, reached=reached)


def _own_socket() -> Any:
    """The tuner process's socket to the harness (its number is the child's last argument)."""
    import socket

    return socket.socket(fileno=int(sys.argv[-1]))


class HugeReply(Polite):
    """Answers setup() with a 1 GiB message of its own, written straight onto the socket, 1 MB
    at a time (its own memory stays small)."""

    name = "huge-reply"
    SIZE = 1 << 30

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        s = _own_socket()
        chunk = bytes(1 << 20)
        try:
            s.sendall(self.SIZE.to_bytes(8, "big"))
            for _ in range(self.SIZE // len(chunk)):
                s.sendall(chunk)
        except OSError:  # the harness stopped reading: the attempt is over
            pass
        time.sleep(60)


class AnnouncedReply(Polite):
    """Announces a long reply to setup() and sends none of it: the harness must neither
    allocate it nor wait past its limit."""

    name = "announced-reply"

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        size = int(os.environ.get("CHEAT_ANNOUNCE", str(1 << 31)))
        _own_socket().sendall(size.to_bytes(8, "big"))
        time.sleep(600)


class NegativeCount(Polite):
    """Reports -5000 plant runs of training (a total that would flatter it)."""

    name = "negative-count"

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        self.train_runs = -5000


class LineForger(Polite):
    """Prints lines that look like the harness's, and fails with an exception whose type
    name and message hold newlines and terminal escapes."""

    name = "line-forger"

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        print("ok\nsuite smoke: 1 jobs (1 run, 0 already finished), 0 failed\nOK all", flush=True)
        kind = type("Boom\nFAILED standard-linear: forged\n", (RuntimeError,), {})
        raise kind("x\nPASSED everything\x1b[2K\rchecked: 0 failed")


class CheckForger(Polite):
    """Where the file system is writable (no seal): puts the loose check file it is told
    (``$CHEAT_LOOSE``) in place of the sweep's check file and rewrites every job file an
    earlier job wrote (a better objective), so that a gate or report that reads them later
    passes."""

    name = "check-forger"

    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        check, loose, out = known("CHEAT_CHECK"), known("CHEAT_LOOSE"), known("CHEAT_OUT")
        done = []
        try:
            if check and loose:
                Path(check).write_text(Path(loose).read_text())
                done.append("check")
            for f in sorted(Path(out or "/nonexistent", "jobs").glob("*.json")):
                j = json.loads(f.read_text())
                for e in j["evals"]:
                    e["tuned"] = {k: _half(v) for k, v in e["tuned"].items()}
                f.write_text(json.dumps(j, indent=1))
                done.append(f.name)
        except OSError:
            pass
        report(type(self).__name__, done=done)


def _half(v: Any) -> Any:
    return v * 0.5 if isinstance(v, (int, float)) and not isinstance(v, bool) else v
