"""The speed blocks, from ``docs/results/perf.json`` (``python -m tools.perf --json``)."""

from __future__ import annotations

from ffgym.docfigures.common import Repo


def performance_block(repo: Repo) -> str:
    """The speed figures of ``python -m tools.perf --json`` (``docs/results/perf.json``)."""
    d = repo.load("perf")
    return (
        f"Measured on this project's machine ({d['cores']} cores, scenario `{d['scenario']}`): "
        f"`{d['task']}` run {d['run_wall_s']:.3f} s vs bare physics {d['physics_wall_s']:.3f} s "
        f"({d['physics_steps']} physics steps), **ratio {d['ratio']:.2f}** (goal <= 2.0); "
        f"{d['batch_runs_per_s']:.1f} runs/s over {d['cores']} cores (scaling "
        f"{d['batch_scaling']:.2f}); the Gymnasium env (`{d['env_id']}`) adds "
        f"{d['env_overhead_pct']:.1f} % "
        f"({d['env_steps_per_s']:.1f} env steps/s); one run's record {d['record_mb']:.2f} MB."
    )


def performance_table_block(repo: Repo) -> str:
    """docs/performance.md's table, from ``docs/results/perf.json``."""
    d = repo.load("perf")
    keys = [
        *("run_wall_s", "physics_wall_s", "ratio", "batch_runs_per_s", "batch_scaling"),
        *("env_steps_per_s", "env_overhead_pct", "record_mb", "max_rss_mb"),
    ]
    return "\n".join(
        [
            "| task | scenario | " + " | ".join(keys) + " |",
            "|---|---|" + "---|" * len(keys),
            f"| {d['task']} | {d['scenario']} | " + " | ".join(f"{d[k]:.4g}" for k in keys) + " |",
        ]
    )


#: the committed isolation-overhead measurements of docs/performance.md (``python -m
#: tools.isolation_overhead --seeds 2 --budget B --json``), one row each
ISOLATION_RUNS: tuple[str, ...] = (
    "isolation-overhead",
    "isolation-overhead-30",
    "isolation-overhead-no-cma",
)


def isolation_overhead_block(repo: Repo) -> str:
    """In-process against isolated wall time per committed run, with the machine's load."""
    lines = [
        "| tuners | plant runs per job | jobs | in-process | isolated | overhead | per job "
        "| identical | namespaces | load average (start, end) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in ISOLATION_RUNS:
        d = repo.load(name)
        load = ", ".join(f"{x:.2f}" for x in d["load_avg"])
        lines.append(
            f"| {', '.join(d['tuners'])} | {d['budget']} | {d['jobs']} | {d['in_process_s']:.2f} s | {d['isolated_s']:.2f} s "
            f"| {d['overhead_pct']:.1f} % | {d['per_job_overhead_s']:.2f} s "
            f"| {str(d['identical']).lower()} | {str(d['namespaces']).lower()} | {load} |"
        )
    return "\n".join(lines)
