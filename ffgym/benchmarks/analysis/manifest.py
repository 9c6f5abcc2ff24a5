"""Every job file's digest, recorded as it is written; every reader refusing a changed file.

The manifest's digests (:class:`Manifest`) are ``DIR/sweep.sha256``, in ``sha256sum``'s format
(``cd DIR && sha256sum -c sweep.sha256`` checks them): a line is written *before* its job file,
so a killed sweep leaves no file without one. :func:`verify` (called by every reader of a
results folder: ``report``, ``bench --check`` and ``--resume``, ``audit``) refuses a job file
whose digest differs, or which the manifest does not list, with a
:class:`~ffgym.errors.ResultsError`. A folder written before the digests (no ``sweep.sha256``
and a ``sweep.json`` that does not ask for one) is read as it is. What the digests do not stop:
someone who rewrites the job files *and* the manifest (the seal,
:mod:`ffgym.benchmarks.harness.isolation.seal`, is what keeps a tuner from writing either).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from ffgym.errors import ResultsError

DIGESTS = "sweep.sha256"
#: the key of sweep.json that says the folder's job files have digests
MARKER = "sha256"


def sha256(text: str | bytes) -> str:
    data = text.encode() if isinstance(text, str) else text
    return hashlib.sha256(data).hexdigest()


def _lines(path: Path) -> dict[str, str]:
    """The digests of a ``sweep.sha256`` by file (relative to its folder); the last wins."""
    out: dict[str, str] = {}
    for n, line in enumerate(path.read_text().splitlines(), 1):
        digest, sep, name = line.partition("  ")
        if not sep or len(digest) != 64:
            raise ResultsError(f"manifest {path}: line {n} is not '<sha256>  <file>'")
        out[name] = digest
    return out


def _asks_digests(folder: Path) -> bool:
    try:
        m = json.loads((folder / "sweep.json").read_text())
    except (OSError, ValueError):
        return False
    return isinstance(m, dict) and m.get(MARKER) == DIGESTS


class Manifest:
    """The digests of a sweep's job files (module docstring)."""

    def __init__(self, out: Path) -> None:
        self.out = Path(out)
        self.path = self.out / DIGESTS
        self.digests = _lines(self.path) if self.path.is_file() else {}
        if not self.path.is_file():  # a folder from before the digests: its files as they are
            for p in sorted((self.out / "jobs").glob("[!.]*.json")):
                self.digests[f"jobs/{p.name}"] = sha256(p.read_bytes())
            self._rewrite()

    def marker(self) -> dict[str, str]:
        """What sweep.json holds to say its folder has digests."""
        return {MARKER: DIGESTS}

    def record(self, path: Path, text: str) -> None:
        """Append the digest of the job file ``path`` about to be written with ``text``."""
        name = f"jobs/{Path(path).name}"
        self.digests[name] = digest = sha256(text)
        self.out.mkdir(parents=True, exist_ok=True)
        with open(self.path, "a") as f:
            f.write(f"{digest}  {name}\n")
            f.flush()
            os.fsync(f.fileno())

    def _rewrite(self) -> None:
        """One line per file (what ``sha256sum -c`` expects), written atomically."""
        self.out.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_name(f".{DIGESTS}.tmp")
        tmp.write_text("".join(f"{d}  {n}\n" for n, d in sorted(self.digests.items())))
        os.replace(tmp, self.path)

    def close(self) -> None:
        """Drop the lines of files written again (a rerun job): one line per file."""
        self._rewrite()


def verify(folder: Path, only: list[Path] | None = None) -> None:
    """Refuse (:class:`~ffgym.errors.ResultsError`) a job file of ``folder`` (or of ``only``)
    that the manifest does not list or whose digest differs."""
    folder = Path(folder)
    path = folder / DIGESTS
    if not path.is_file():
        if _asks_digests(folder):
            raise ResultsError(f"results folder {folder} lost its manifest {DIGESTS}: refused")
        return
    digests = _lines(path)
    files = only if only is not None else sorted((folder / "jobs").glob("[!.]*.json"))
    for p in files:
        name = f"jobs/{Path(p).name}"
        want = digests.get(name)
        if want is None:
            raise ResultsError(
                f"job file {p} is not in the sweep's manifest {path}: refused (the harness "
                "did not write it)"
            )
        got = sha256(Path(p).read_bytes())
        if got != want:
            raise ResultsError(
                f"job file {p} changed after the harness wrote it (sha256 {got[:12]}..., "
                f"the manifest's {want[:12]}...): refused"
            )
