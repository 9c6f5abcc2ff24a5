"""The second paper's blocks of docs/lange.md: Table 1, its ordering, the smoothing sweep, the
in-sample FIR fits and the servo and path-speed studies (from the committed
``docs/results/lange*.json``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ffgym.docfigures.common import Repo, fenced


def lange_tables_block(repo: Repo) -> str:
    """``ffgym reproduce lange`` Table 1, from ``docs/results/lange.json``."""
    from ffgym.benchmarks.experiments.reproduce_lange import format_text

    return fenced(format_text(repo.load("lange")))


#: the rows of the ordering table of docs/lange.md (Table 1's path-1 maxima)
LANGE_ORDER: tuple[tuple[str, str], ...] = (
    ("standard", "standard"),
    ("universal", "universal (trained on path 2)"),
    ("adapted-rms-joint", "adapted, rms-joint"),
    ("adapted-max-joint", "adapted, max-joint"),
    ("adapted-rms-path", "adapted, rms-path"),
    ("adapted-max-path", "adapted, max-path"),
    ("commands-rms-joint", "learned commands, rms-joint"),
    ("commands-max-path", "learned commands, max-path"),
)


def lange_order_block(repo: Repo) -> str:
    """Path 1's maximal path error per controller, paper / encoders / true motion
    (``docs/results/lange.json``)."""
    rows = {r["controller"]: r for r in repo.load("lange")["rows"]}
    lines = [
        "| controller | paper | ours, encoders | ours, true motion |",
        "|---|---|---|---|",
    ]
    for key, label in LANGE_ORDER:
        r = rows[key]
        lines.append(
            f"| {label} | {r['paper_path1_max_mm']:.3f} | {r['path1_max_encoder_mm']:.3f} | "
            f"{r['path1_max_mm']:.3f} |"
        )
    return "\n".join(lines)


#: the smoothing sweep of docs/lange.md: (file of docs/results, smooth_factor); the default
#: (3) is ``lange.json`` itself
LANGE_SMOOTHING: tuple[tuple[str, str], ...] = (
    ("lange-smooth-0.3", "0.3"),
    ("lange-smooth-1", "1"),
    ("lange", "3 (default)"),
    ("lange-smooth-10", "10"),
)


def lange_smoothing_block(repo: Repo) -> str:
    """The second paper's three gains for each smoothing of the learned commands
    (``ffgym reproduce lange --json --smooth-factor X``)."""
    lines = [
        "| `--smooth-factor` | universal | adapted max-path | commands max-path | "
        "commands max-path, path 1 max (mm, encoders) |",
        "|---|---|---|---|---|",
    ]
    for name, label in LANGE_SMOOTHING:
        d = repo.load(name)
        ratio = {b["case"].rsplit(", ", 1)[-1]: b["ratio"] for b in d["bands"]}
        cm = next(r for r in d["rows"] if r["controller"] == "commands-max-path")
        lines.append(
            f"| {label} | {ratio['universal']:.2f}x | {ratio['adapted-max-path']:.2f}x | "
            f"{ratio['commands-max-path']:.2f}x | {cm['path1_max_encoder_mm']:.3f} |"
        )
    return "\n".join(lines)


#: the ``--fir-fit`` runs of docs/lange.md: (file of docs/results, column head); all but the
#: first on the paths' earlier definitions (``--earlier-paths``: full speed, ``krc1-vff``)
LANGE_FIR_FITS: tuple[tuple[str, str], ...] = (
    ("lange-fir-fit-default", "as shipped: `kr6`, default plant"),
    ("lange-fir-fit-earlier", "earlier paths: `kr6`, default plant, `krc1-vff`"),
    ("lange-fir-fit-ideal", "earlier paths: `kr6`, ideal plant"),
    ("lange-fir-fit-ideal-ffr14", "earlier paths: `ffr14`, ideal plant"),
    ("lange-fir-fit-vff-0.8", "earlier paths, 0.8 of the velocity feedforward"),
    (
        "lange-fir-fit-no-vff-36hz",
        "earlier paths, no velocity feedforward, loops calibrated (middle calibrated row below)",
    ),
)

#: the servo sensitivity study of docs/lange.md (``ffgym reproduce lange --earlier-paths --json
#: --servo ...``, the settings are read from each file): the files of docs/results
LANGE_SERVO: tuple[str, ...] = (
    "lange-earlier",
    "lange-servo-integrator-0.05",
    "lange-servo-integrator-0.5",
    "lange-servo-vff-0.9",
    "lange-servo-vff-0.8",
    "lange-servo-vff-0.7",
    "lange-servo-vff-0.5",
    "lange-servo-no-vff",
    "lange-servo-no-vff-30hz",
    "lange-servo-no-vff-36hz",
    "lange-servo-no-vff-42hz",
)


def _options(d: dict[str, Any]) -> str:
    """The ``ffgym reproduce lange`` options a committed output was run with (read from it)."""

    def value(v: Any) -> str:
        return ",".join(f"{x:g}" for x in v) if isinstance(v, list) else f"{v:g}"

    parts = ["`--earlier-paths`"] if d.get("paths") == "earlier" else []
    parts += [f"`{k}={value(v)}`" for k, v in (d.get("servo") or {}).items()]
    if d.get("speed_scale") is not None:  # the paths' motion faster or slower in time
        parts.append(f"`--speed-scale {d['speed_scale']:g}`")
    if d.get("plant_seed") is not None:  # another draw of the plant family
        parts.append(f"`--plant-seed {d['plant_seed']}`")
    return " ".join(parts) or "(as shipped)"


#: the path-speed study of docs/lange.md (``ffgym reproduce lange --earlier-paths --json
#: --servo ... --speed-scale F``): the files of docs/results; ``lange`` (as shipped) after the
#: row it adopted
LANGE_SPEED: tuple[str, ...] = (
    "lange-earlier",
    "lange-servo-speed-0.5",
    "lange-servo-no-vff",
    "lange-servo-no-vff-speed-0.6",
    "lange-servo-no-vff-speed-0.5",
    "lange-servo-no-vff-speed-0.45",
    "lange-servo-no-vff-speed-0.4",
    "lange-servo-no-vff-speed-0.37",
    "lange",
    "lange-servo-no-vff-speed-0.37-draw1",
    "lange-servo-no-vff-speed-0.37-draw2",
    "lange-servo-no-vff-speed-0.37-draw3",
    "lange-servo-no-vff-speed-0.35",
)


def lange_servo_block(repo: Repo) -> str:
    """Per ``--servo`` setting of the ``krc1`` controller: the standard controller against the
    paper's (encoder view; path 1's rms is the band table's starting point), the mean radial
    error on path 1's circle, and the three gains."""
    return _lange_servo_table(repo, LANGE_SERVO)


def lange_speed_block(repo: Repo) -> str:
    """The servo table's columns per path speed (``--speed-scale``), with and without the
    drive's velocity feedforward."""
    return _lange_servo_table(repo, LANGE_SPEED)


def _lange_servo_table(repo: Repo, names: Sequence[str]) -> str:
    lines = [
        "| `ffgym reproduce lange` options | standard: path 1 max / paper | path 1 rms / paper "
        "| path 2 rms / paper "
        "| path 2 max / paper | path 1 circle radius error (mm) | universal | adapted max-path "
        "| commands max-path |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name in names:
        d = repo.load(name)
        std = d["rows"][0]
        gain = {b["case"].rsplit(", ", 1)[-1]: b for b in d["bands"]}

        def g(key: str) -> str:
            b = gain[key]
            return f"{b['ratio']:.2f}x" + ("" if b["ok"] else "*")

        lines.append(
            f"| {_options(d)} "
            f"| {std['path1_max_encoder_mm'] / std['paper_path1_max_mm']:.2f} "
            f"| {std['path1_rms_encoder_mm'] / std['paper_path1_rms_mm']:.2f} "
            f"| {std['path2_rms_encoder_mm'] / std['paper_path2_rms_mm']:.2f} "
            f"| {std['path2_max_encoder_mm'] / std['paper_path2_max_mm']:.2f} "
            f"| {std['path1_circle_radius_error_encoder_mm']:+.2f} "
            f"| {g('universal')} | {g('adapted-max-path')} | {g('commands-max-path')} |"
        )
    return "\n".join(lines)


def lange_fir_fit_block(repo: Repo) -> str:
    """Path 1's maximal path error (encoders) of each in-sample FIR fit, with its gain over the
    standard controller (``ffgym reproduce lange --fir-fit --json``)."""
    runs = [{r["fit"]: r for r in repo.load(name)["rows"]} for name, _ in LANGE_FIR_FITS]
    lines = [
        "| FIR structure, fitted in sample (path 1 max, mm, encoders) | "
        + " | ".join(head for _, head in LANGE_FIR_FITS)
        + " |",
        "|---|" + "---|" * len(LANGE_FIR_FITS),
    ]
    for fit in runs[0]:
        cells = []
        for rows in runs:
            v, std = rows[fit]["path1_max_encoder_mm"], rows["standard"]["path1_max_encoder_mm"]
            cells.append(f"{v:.2f}" + ("" if fit == "standard" else f" ({std / v:.1f}x)"))
        lines.append(f"| {fit} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def lange_couplings_block(repo: Repo) -> str:
    """The paper's wrist couplings of Eq. 6 (the default) against couplings between every pair
    of motors (``ffgym reproduce lange --json --quiet --couplings all``): path 1's gains and the
    adapted controllers' path 2 maxima (encoder view)."""
    lines = [
        "| Eq. 6 couplings | universal, path 1 max gain | adapted max-path, path 1 max gain "
        "| adapted controllers, path 2 max (mm) | universal, path 2 max (mm) |",
        "|---|---|---|---|---|",
    ]
    for name, label in (("lange", "wrist (the paper's, default)"), ("lange-couplings-all", "all")):
        d = repo.load(name)
        ratio = {b["case"].rsplit(", ", 1)[-1]: b["ratio"] for b in d["bands"]}
        p2 = {r["controller"]: r["path2_max_encoder_mm"] for r in d["rows"]}
        ad = [v for k, v in p2.items() if k.startswith("adapted")]
        lines.append(
            f"| {label} | {ratio['universal']:.2f}x | {ratio['adapted-max-path']:.2f}x "
            f"| {min(ad):.3f}-{max(ad):.3f} | {p2['universal']:.3f} |"
        )
    return "\n".join(lines)
