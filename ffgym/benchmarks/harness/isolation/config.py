"""What an isolated tuner process gets: its limits, its environment, its namespaces.

:class:`Isolation` is the policy of a sweep (plain data: it travels to worker processes and Ray
tasks with the job specs). The tuner process is started with ``subprocess`` (a fresh
interpreter, never a fork of a process that holds a plant) by :func:`command`: where Linux user
namespaces are available, through util-linux ``unshare`` in its own user, PID, mount and network
namespace (it sees only its own processes under a fresh ``/proc``, and no network but its own
loopback), and ``setpriv --pdeathsig`` so it dies with the harness. :func:`child_env` is the
user's environment without ffgym's own variables (the plant salt) and without any variable that
holds a private salt, with every thread pool bounded to one thread.
"""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass

from ffgym.errors import ConfigError

#: seconds one call of the tuner (setup, ask, tell, best, feedforward, ...) may take
DEFAULT_TIMEOUT_S = 300.0
#: seconds all calls of one job's tuner may take together
DEFAULT_JOB_TIMEOUT_S = 3600.0
#: address space of the tuner process, MB (the largest shipped tuner peaks near 1 GB)
DEFAULT_MEMORY_MB = 8192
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
    of the tuner process (None: none), ``namespaces``: use Linux namespaces where available.
    """

    mode: str = "auto"
    timeout_s: float = DEFAULT_TIMEOUT_S
    job_timeout_s: float = DEFAULT_JOB_TIMEOUT_S
    memory_mb: int | None = DEFAULT_MEMORY_MB
    namespaces: bool = True

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ConfigError(f"isolation mode {self.mode!r}; known: {', '.join(MODES)}")
        if not self.timeout_s > 0 or not self.job_timeout_s > 0:
            raise ConfigError("tuner timeouts must be positive seconds")
        if self.memory_mb is not None and self.memory_mb < 64:
            raise ConfigError(f"--tuner-memory {self.memory_mb} MB is too small (>= 64)")

    def applies(self, tuner: str, salt_is_public: bool) -> bool:
        """Whether the job of ``tuner`` (what the registry loads) runs isolated."""
        if self.mode != "auto":
            return self.mode == "on"
        from ffgym.baselines.registry import TUNERS

        return tuner not in TUNERS or not salt_is_public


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


def command(iso: Isolation, fd: int) -> tuple[list[str], bool]:
    """The tuner process's command line (it names neither the salt nor the output folder: only
    the interpreter, the module and the number of its socket) and whether it runs in its own
    namespaces."""
    prefix = namespace_prefix() if iso.namespaces else None
    cmd = [sys.executable, "-m", "ffgym.benchmarks.harness.isolation.child", str(fd)]
    return ([*prefix, *cmd], True) if prefix else (cmd, False)
