"""What today's newest releases would move: the plant's fingerprint on the lock against a fresh
venv with the newest release of every runtime dependency.

    python -m tools.deps_drift [--json] [--keep DIR]

Run it before a dependency bump and once a month (docs/testing.md, "Bumping the lock"). It

1. computes :mod:`tools.fingerprint` (with ``--envs``) in this interpreter, which should be the
   locked stack (the output says whether it is);
2. creates a temporary venv, installs the project there without the lock, then upgrades the
   numerical stack to its newest releases even past ``pyproject.toml``'s upper bounds (a bound
   is what this script is for: it shows what lifting it would move);
3. computes the fingerprint in that venv and prints which numbers move (relative change above
   the tolerance, 1e-9) and by how much, and which packages moved.

It needs the package index (it installs packages); nothing in ffgym itself does.
"""

from __future__ import annotations

import argparse
import datetime
import json
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

from ffgym.provenance import LOCKED, STACK, drift

ROOT = Path(__file__).resolve().parents[1]
TOLERANCE = 1e-9  # docs/testing.md, "Tolerance policy"


def _newest_venv(where: Path) -> Path:
    subprocess.run([sys.executable, "-m", "venv", str(where)], check=True)
    py = where / "bin" / "python"
    pip = [str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check"]
    subprocess.run([*pip, "-e", str(ROOT)], check=True)
    # past the project's upper bounds: pip warns about the conflict and installs
    subprocess.run([*pip, "--upgrade", *STACK.values()], check=True, stderr=subprocess.DEVNULL)
    return py


def _fingerprint_in(py: Path) -> dict[str, object]:
    p = subprocess.run(
        [str(py), "-m", "tools.fingerprint", "--envs", "--quiet"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        text=True,
        check=True,
    )
    out: dict[str, object] = json.loads(p.stdout)
    return out


def compare(locked: dict, newest: dict) -> dict[str, object]:
    moved_numbers = []
    for key, a in locked["numbers"].items():
        b = newest["numbers"].get(key)
        r = abs(b - a) / max(abs(a), 1e-300) if b is not None else float("inf")
        if r > TOLERANCE:
            moved_numbers.append({"number": key, "locked": a, "newest": b, "rel": r})
    packages = {
        k: [locked["stack"].get(k), newest["stack"].get(k)]
        for k in sorted(set(locked["stack"]) | set(newest["stack"]))
        if k not in ("platform",) and locked["stack"].get(k) != newest["stack"].get(k)
    }
    return {
        "date": datetime.date.today().isoformat(),
        "tolerance": TOLERANCE,
        "reference_is_locked": not drift(locked["stack"]),
        "locked_stack": locked["stack"],
        "newest_stack": newest["stack"],
        "moved_packages": packages,
        "numbers": len(locked["numbers"]),
        "moved_numbers": moved_numbers,
        "max_rel": max((m["rel"] for m in moved_numbers), default=0.0),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", action="store_true", help="print JSON (docs/results/deps-drift.json)")
    ap.add_argument("--keep", metavar="DIR", help="build the venv here and keep it")
    args = ap.parse_args(argv)
    from tools.fingerprint import fingerprint

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        locked = fingerprint(envs=True, quiet=True)
    with tempfile.TemporaryDirectory() as tmp:
        py = _newest_venv(Path(args.keep) if args.keep else Path(tmp) / "venv")
        newest = _fingerprint_in(py)
    out = compare(locked, newest)
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    if not out["reference_is_locked"]:
        print(
            f"note: this interpreter is not the locked stack ({LOCKED}); moves are relative to it"
        )
    for k, (a, b) in out["moved_packages"].items():  # type: ignore[attr-defined]
        print(f"package {k}: {a} -> {b}")
    for m in out["moved_numbers"]:  # type: ignore[attr-defined]
        print(f"{m['number']:55s} {m['locked']:12.6g} -> {m['newest']:12.6g} ({m['rel']:.2e})")
    print(f"{len(out['moved_numbers'])} of {out['numbers']} numbers moved beyond {TOLERANCE:g}")  # type: ignore[arg-type]
    return 0


if __name__ == "__main__":
    sys.exit(main())
