"""What an isolated tuner process gets: its limits, its environment, its world.

:class:`Isolation` is the policy of a sweep (plain data: it travels to worker processes and Ray
tasks with the job specs). The tuner process is started with ``subprocess`` (a fresh
interpreter, never a fork of a process that holds a plant) by :func:`command`, at the strongest
:func:`level` the machine offers: ``sealed`` (:mod:`.seal`: bubblewrap's read-only root with
only its scratch folder writable, its own namespaces, Landlock inside), else ``namespaces``
(util-linux ``unshare``: its own user, PID, mount and network namespaces, but the harness's
filesystem writable), else ``process`` (a plain child process). Under a private salt only
``sealed`` is run, unless the sweep asks for less (``weak``, ``--weak-isolation``), which every
job file then records (:func:`record`). :func:`child_env` is the user's environment without
ffgym's own variables (the plant salt) and without any variable that holds a private salt,
with every thread pool bounded to one thread.
"""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass, replace

from ffgym.errors import ConfigError

#: seconds one call of the tuner (setup, ask, tell, best, feedforward, ...) may take
DEFAULT_TIMEOUT_S = 300.0
#: seconds all calls of one job's tuner may take together
DEFAULT_JOB_TIMEOUT_S = 3600.0
#: address space of the tuner process, MB (the largest shipped tuner peaks near 1 GB)
DEFAULT_MEMORY_MB = 8192
#: the size of a sealed tuner's scratch folder (and the largest file it may write), MB
DEFAULT_SCRATCH_MB = 512
#: the largest reply a tuner may send, MB (a long task's three signals are a few MB)
DEFAULT_MAX_REPLY_MB = 256
#: processes (threads included) a tuner process may start
DEFAULT_MAX_PROCS = 256
#: isolation levels, strongest first; only the first holds a tuner under a private salt
LEVELS = ("sealed", "namespaces", "process")
#: thread pools of numerical libraries, bounded in the tuner process (2-core machines are shared)
THREAD_VARS = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "BLIS_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
    "NUMBA_NUM_THREADS",
)
#: the prefix of ffgym's own environment variables (the plant salt among them)
OWN_VARS = "FFGYM_"
MODES = ("auto", "on", "off")


@dataclass(frozen=True)
class Isolation:
    """How a sweep runs its tuners.

    ``mode``: ``on`` (every job's tuner in its own process), ``off`` (in the harness's process,
    for development), ``auto`` (isolated when the tuner is not one of ffgym's registered tuners,
    or the job is under a private plant salt). ``timeout_s``: wall-clock seconds per call,
    ``job_timeout_s``: seconds of all calls of a job together, ``memory_mb``: address-space limit
    of the tuner process (None: none), ``namespaces``: use Linux namespaces where available,
    ``seal``: seal where available (:mod:`.seal`), ``weak``: run a private-salt job's tuner
    even where it cannot be sealed (recorded in the job file), ``scratch_mb``: its scratch
    folder's size and the largest file it may write, ``max_reply_mb``: the largest reply read
    from it, ``max_procs``: processes it may start; ``hide``: harness paths it must not see
    even inside an import root (``--out``, the check file), ``files``: folders of
    ``file.py:Class`` tuners it may read (set by the sweep: :func:`for_sweep`).
    """

    mode: str = "auto"
    timeout_s: float = DEFAULT_TIMEOUT_S
    job_timeout_s: float = DEFAULT_JOB_TIMEOUT_S
    memory_mb: int | None = DEFAULT_MEMORY_MB
    namespaces: bool = True
    seal: bool = True
    weak: bool = False
    scratch_mb: int = DEFAULT_SCRATCH_MB
    max_reply_mb: int = DEFAULT_MAX_REPLY_MB
    max_procs: int = DEFAULT_MAX_PROCS
    hide: tuple[str, ...] = ()
    files: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ConfigError(f"isolation mode {self.mode!r}; known: {', '.join(MODES)}")
        if not self.timeout_s > 0 or not self.job_timeout_s > 0:
            raise ConfigError("tuner timeouts must be positive seconds")
        if self.memory_mb is not None and self.memory_mb < 64:
            raise ConfigError(f"--tuner-memory {self.memory_mb} MB is too small (>= 64)")
        if self.scratch_mb < 1 or self.max_reply_mb < 1 or self.max_procs < 1:
            raise ConfigError("scratch, reply and process limits must be >= 1")

    def applies(self, tuner: str, salt_is_public: bool) -> bool:
        """Whether the job of ``tuner`` (what the registry loads) runs isolated."""
        if self.mode != "auto":
            return self.mode == "on"
        from ffgym.baselines.registry import TUNERS

        return tuner not in TUNERS or not salt_is_public

    def for_sweep(self, hide: list[str], loads: list[str]) -> Isolation:
        """This policy with the sweep's hidden paths and the folders of its file tuners."""
        from ffgym.benchmarks.harness.isolation.seal import file_dirs

        h = tuple(dict.fromkeys([*self.hide, *(os.path.abspath(p) for p in hide)]))
        f = tuple(dict.fromkeys([*self.files, *file_dirs(loads)]))
        return replace(self, hide=h, files=f)

    def level(self) -> str:
        """The strongest isolation this machine offers this policy (:data:`LEVELS`)."""
        from ffgym.benchmarks.harness.isolation.seal import missing

        if self.seal and missing() is None:
            return "sealed"
        return "namespaces" if self.namespaces and namespace_prefix() else "process"

    def check_private(self) -> None:
        """Fail closed: a ConfigError (one line naming what is missing) if a private-salt
        tuner would run unsealed and the sweep did not ask for that (``weak``)."""
        if self.weak or self.level() == "sealed":
            return
        from ffgym.benchmarks.harness.isolation.seal import missing

        why = missing() if self.seal else "sealing is switched off"
        raise ConfigError(
            f"cannot seal the tuner processes under a private plant salt: {why}; "
            "pass --weak-isolation to run them unsealed (every job file records it)"
        )


def child_env(secrets: tuple[str, ...] = ()) -> dict[str, str]:
    """The tuner process's environment: the user's, less ffgym's variables and any variable
    whose value holds one of ``secrets`` (a private salt passed on under another name), with
    every thread pool at one thread."""
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(OWN_VARS) and not any(s and s in v for s in secrets)
    }
    env.update({k: "1" for k in THREAD_VARS})
    return env


#: util-linux: a user namespace (root inside, the caller's uid outside), PID namespace with a
#: fresh /proc, mount and network namespace; the tuner process is PID 1 there and every process
#: it starts dies with it (--kill-child)
UNSHARE = (
    "unshare",
    "--user",
    "--map-root-user",
    "--pid",
    "--fork",
    "--kill-child",
    "--mount",
    "--mount-proc",
    "--net",
    "--",
)


@functools.cache
def namespace_prefix() -> tuple[str, ...] | None:
    """The command prefix that runs a program in its own namespaces, or None where the machine
    does not allow unprivileged user namespaces (or lacks util-linux ``unshare``)."""
    if sys.platform != "linux" or shutil.which("unshare") is None:
        return None
    prefix: tuple[str, ...] = UNSHARE
    if shutil.which("setpriv") is not None:  # the tuner process dies with the harness
        prefix = ("setpriv", "--pdeathsig", "KILL", *prefix)
    try:
        r = subprocess.run(
            [*prefix, sys.executable, "-c", "import os; assert os.getpid() == 1"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            timeout=30,
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    return prefix if r.returncode == 0 else None


def command(iso: Isolation, fd: int) -> tuple[list[str], str, int | None]:
    """The tuner process's command line (it names neither the salt nor the output folder: only
    the sealing, the interpreter, the module and the number of its socket), its level, and for
    a sealed one the read end of a pipe that holds bwrap's arguments (``--args FD``: so
    ``/proc/1/cmdline`` inside names no harness path either; the caller passes it on and
    closes it)."""
    from ffgym.benchmarks.harness.isolation import seal

    cmd = [sys.executable, "-m", "ffgym.benchmarks.harness.isolation.child", str(fd)]
    level = iso.level()
    if level == "sealed":
        bwrap = seal.bwrap_path()
        assert bwrap is not None
        pre = seal.prefix(bwrap, seal.harness_path(), iso.scratch_mb, iso.hide, iso.files)
        data = "".join(f"{a}\0" for a in pre[1:]).encode()
        r, w = os.pipe()
        try:
            if len(data) >= 65536:  # a pipe's buffer: written whole before bwrap starts
                raise ConfigError("the sealed root needs more bwrap arguments than a pipe holds")
            os.write(w, data)
        except BaseException:
            os.close(r)
            raise
        finally:
            os.close(w)
        return [bwrap, "--args", str(r), *cmd], level, r
    prefix = namespace_prefix() if level == "namespaces" else None
    return ([*prefix, *cmd] if prefix else cmd), level, None
