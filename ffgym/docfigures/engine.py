"""The reproducibility blocks: the plant on two MuJoCo releases (``docs/results/engine-table.json``,
``python -m tools.engine_table --json``) and today's dependency drift
(``docs/results/deps-drift.json``, ``python -m tools.deps_drift --json``)."""

from __future__ import annotations

from ffgym.docfigures.common import Repo


def _pct(a: float, b: float) -> str:
    return f"{100 * (b - a) / a:+.3f} %" if a else "n/a"


def engine_table_block(repo: Repo) -> str:
    """Per number of the fingerprint: today's model on the locked engine, and the relative moves
    to the other engine (today's model and the candidate) and to the candidate model."""
    d = repo.load("engine-table")
    lo, hi = d["engines"]["locked"], d["engines"]["other"]
    lines = [
        f"| number (standard run) | today's model, MuJoCo {lo} | MuJoCo {hi}, today's model "
        f"| MuJoCo {hi}, chained model | chained model, MuJoCo {lo} |",
        "|---|---|---|---|---|",
    ]
    moves: dict[str, float] = {"engine": 0.0, "chained engine": 0.0, "model": 0.0}
    for r in d["rows"]:
        c0, c1 = r[f"current@{lo}"], r[f"current@{hi}"]
        n0, n1 = r[f"chained@{lo}"], r[f"chained@{hi}"]
        for k, (a, b) in {
            "engine": (c0, c1),
            "chained engine": (n0, n1),
            "model": (c0, n0),
        }.items():
            moves[k] = max(moves[k], abs(b - a) / abs(a))
        lines.append(
            f"| {r['number'].removeprefix('run ')} | {c0:.5g} | {_pct(c0, c1)} | {_pct(n0, n1)} "
            f"| {_pct(c0, n0)} |"
        )
    lines += [
        "",
        f"Largest move: MuJoCo {lo} to {hi} {100 * moves['engine']:.2f} % (today's model), "
        f"{100 * moves['chained engine']:.2f} % (chained model); today's to the chained model "
        f"{100 * moves['model']:.2f} % (on MuJoCo {lo}).",
    ]
    return "\n".join(lines)


def deps_drift_block(repo: Repo) -> str:
    """Which packages' newest releases differ from the lock and which numbers they move."""
    d = repo.load("deps-drift")
    moved = d["moved_packages"]
    pk = ", ".join(f"{k} {a} -> {b}" for k, (a, b) in moved.items()) or "none"
    lines = [
        f"On {d['date']}: packages whose newest release differs from the lock: {pk}. "
        f"{len(d['moved_numbers'])} of {d['numbers']} fingerprint numbers move beyond "
        f"{d['tolerance']:g} (largest {100 * d['max_rel']:.3f} %)"
        + (":" if d["moved_numbers"] else "."),
    ]
    if d["moved_numbers"]:
        lines += ["", "| number | locked | newest | change |", "|---|---|---|---|"]
        for m in d["moved_numbers"]:
            lines.append(
                f"| {m['number'].removeprefix('run ')} | {m['locked']:.6g} | {m['newest']:.6g} "
                f"| {_pct(m['locked'], m['newest'])} |"
            )
    return "\n".join(lines)
