"""The documentation stands on its own: no reference outside the repository, no machine path,
every paper cited in full where it is mentioned, and the README's figures are what the code
computes (``python -m ffgym.docfigures``)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from tolerance import CALIBRATION_REL, close

from ffgym import docfigures

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted([ROOT / "README.md", *(ROOT / "docs").rglob("*.md")])

#: what a line may not say: places outside the repository and absolute machine paths
FORBIDDEN = {
    "a path outside the repository": re.compile(r"\.\./shared|(?<![\w.-])shared/|seeds/\d"),
    "the internal spec": re.compile(r"\bDESIGN(\.md|\s+\d)?\b"),
    "an issue number": re.compile(r"\b[Ii]ssues?\s+#?\d+"),
    "an absolute machine path": re.compile(r"(?<![\w.:/-])/(work|root|home|Users|opt|mnt|srv)/"),
}

#: (how a document names the paper, a title fragment that a full citation contains)
PAPERS = (
    (
        re.compile(r"first paper", re.I),
        "data-driven feedforward optimization algorithm for industrial robots",
    ),
    (
        re.compile(r"second paper|Lange (and|&) Hirzinger", re.I),
        "adaptive minimization of the maximal path deviations of industrial robots",
    ),
    (
        re.compile(r"third paper", re.I),
        "improving the dynamic accuracy of industrial robots by trajectory pre-compensation",
    ),
)


def _rel(p: Path) -> str:
    return str(p.relative_to(ROOT))


@pytest.mark.parametrize("doc", DOCS, ids=_rel)
def test_no_reference_outside_the_repository(doc: Path) -> None:
    bad = [
        f"{_rel(doc)}:{i}: {what}: {line.strip()}"
        for i, line in enumerate(doc.read_text().splitlines(), 1)
        for what, pat in FORBIDDEN.items()
        if pat.search(line)
    ]
    assert not bad, "\n".join(bad)


def test_the_patterns_catch_what_they_should() -> None:
    # the check itself must be able to fail
    for line in (
        "see ../shared/DESIGN.md",
        "DESIGN 3 says",
        "issue 7",
        "`shared/seeds/001_x.txt`",
        "/work/venv/bin/python x.py",
        "run /root/x",
    ):
        assert any(p.search(line) for p in FORBIDDEN.values()), line
    for line in ("ffgym bench --out results/smoke", "https://example.org/a/b", "docs/lange.md"):
        assert not any(p.search(line) for p in FORBIDDEN.values()), line


@pytest.mark.parametrize("doc", DOCS, ids=_rel)
def test_every_mentioned_paper_is_cited_in_full(doc: Path) -> None:
    text = doc.read_text()
    flat = " ".join(text.split()).lower().replace('"', "").replace("*", "")
    missing = [title for mention, title in PAPERS if mention.search(text) and title not in flat]
    assert not missing, f"{_rel(doc)} mentions a paper without its citation: {missing}"


def test_readme_names_the_install_command_per_machine() -> None:
    text = (ROOT / "README.md").read_text()
    assert "pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu" in text
    # the test set-up command, installed through the lock, is the one .ci/run runs (+ -q)
    (test_cmd,) = [ln for ln in text.splitlines() if ln.endswith("&& pytest")]
    install = test_cmd.removesuffix(" && pytest").replace("pip install ", "pip install -q ")
    assert "-c requirements/lock.txt" in install
    ci = (ROOT / ".ci" / "run").read_text()
    assert install in ci.splitlines()
    (main_cmd,) = [
        ln for ln in text.splitlines() if "ffgym bench --suite smoke" in ln and "venv" in ln
    ]
    assert "pip install -c requirements/lock.txt -e ." in main_cmd
    pyproject = (ROOT / "pyproject.toml").read_text()
    assert re.findall(r'"torch[^"]*"', pyproject) == ['"torch>=2.8"']  # one torch requirement


@pytest.mark.parametrize("doc", sorted(docfigures.documents()))
def test_generated_blocks_are_current(doc: str) -> None:
    text = (ROOT / doc).read_text()
    new, changed = docfigures.render(text, doc=doc)
    assert not changed, f"{doc} blocks {changed} are out of date: run `python -m ffgym.docfigures`"
    assert new == text


#: figures of the README outside the generated blocks that are specifications (of a task, a
#: robot, a controller, a test or a statistic), not measurements
SPEC_FIGURES = frozenset(
    {
        "14 kg", "1400 mm", "1.5 m/s", "1.48 m", "0.25 ms", "1 ms", "4 ms", "12 ms", "150 s",
        "10-12 Hz", "15-18 1/s", "10 kg", "210 kg", "0.4 m", "80 %", "10 %", "95 %", "150 Hz",
        # the first paper's path profile (m/s^2, m/s^3), now (0.5), in 0.4 and before; its circle's radius and
        # the Table 4 value the profile is set from
        "16 m/s", "160 m/s", "12.5 m/s", "125 m/s", "10 m/s", "100 m/s", "100 mm", "2.36 mm",
    }
)  # fmt: skip
_FIGURE = re.compile(
    r"(?<![\w.])[-+]?\d+(?:\.\d+)?(?:\s?-\s?\d+(?:\.\d+)?)?\s?"
    r"(?:%|x\b|mm\b|mrad\b|um\b|ms\b|s\b|min\b|runs/s|Hz\b|m/s\b|kg\b|m\b|MB\b|1/s\b)"
)


#: history is exempt from the scan where it is labelled as such: the text between
#: ``<!-- history: WHAT -->`` and ``<!-- end: history -->`` (figures of an earlier version,
#: kept for the record: they are not claims about the code as it is)
HISTORY = re.compile(r"<!-- history: .*?-->.*?<!-- end: history -->", re.S)


def typed_figures(text: str) -> list[str]:
    """Numbers with a unit in Markdown text outside generated blocks, history blocks and code
    fences."""
    text = re.sub(r"<!-- generated: (\S+) .*?<!-- end: \1 -->", "", text, flags=re.S)
    text = HISTORY.sub("", text)
    text = re.sub(r"```.*?```", "", text, flags=re.S)
    return _FIGURE.findall(text)


def test_readme_has_no_typed_measurements() -> None:
    typed = set(typed_figures((ROOT / "README.md").read_text())) - SPEC_FIGURES
    assert not typed, (
        f"README figures outside generated blocks: {sorted(typed)}; generate them "
        "(ffgym/docfigures/) or, if they are specifications, add them to SPEC_FIGURES"
    )


def test_the_figure_scan_catches_typed_measurements() -> None:
    text = (
        "ratio 25.5x, run 0.063 s, gain 92-95 %, 3.27 mm\n"
        "<!-- generated: x (python -m ffgym.docfigures) -->\n0.5 mm\n<!-- end: x -->\n"
        "```bash\nffgym bench   # ~20 s\n```\n"
        "<!-- history: the 0.2 release -->\nit took 40 s\n<!-- end: history -->\n"
        "and now 7 s\n"
    )
    assert typed_figures(text) == ["25.5x", "0.063 s", "92-95 %", "3.27 mm", "7 s"]


#: docs/*.md figures outside generated and history blocks that were typed before the scan
#: covered docs/ (tests/doc_figures.json): each still to be generated, labelled history, or
#: named a specification or a paper's figure (docs/testing.md). A new typed figure fails.
DOC_FIGURES: dict[str, list[str]] = json.loads((ROOT / "tests" / "doc_figures.json").read_text())
DOC_PAGES = sorted((ROOT / "docs").rglob("*.md"))


def _unlisted(doc: Path) -> set[str]:
    return set(typed_figures(doc.read_text())) - SPEC_FIGURES - set(DOC_FIGURES.get(_rel(doc), []))


@pytest.mark.parametrize("doc", DOC_PAGES, ids=_rel)
def test_docs_have_no_new_typed_measurements(doc: Path) -> None:
    new = _unlisted(doc)
    assert not new, (
        f"{_rel(doc)}: typed figures {sorted(new)}: generate them (ffgym/docfigures/), label "
        "history as <!-- history: ... --> ... <!-- end: history -->, or if they are "
        "specifications add them to SPEC_FIGURES"
    )


def test_the_doc_figure_list_only_shrinks() -> None:
    """Every listed figure is still in its page: fixing one removes it from the list."""
    pages = {_rel(d): set(typed_figures(d.read_text())) for d in DOC_PAGES}
    stale = {doc: sorted(set(figs) - pages.get(doc, set())) for doc, figs in DOC_FIGURES.items()}
    assert not any(stale.values()), f"remove from tests/doc_figures.json: {stale}"


def test_the_docs_scan_catches_a_new_figure(tmp_path: Path) -> None:
    page = tmp_path / "docs" / "x.md"
    page.parent.mkdir()
    page.write_text("Tuning takes 12.5 s.\n<!-- history: v0.1 -->\n9 s\n<!-- end: history -->\n")
    assert set(typed_figures(page.read_text())) == {"12.5 s"}


def test_render_replaces_a_stale_block() -> None:
    stale = (
        "x\n<!-- generated: reproduce (python -m ffgym.docfigures) -->\nold numbers\n"
        "<!-- end: reproduce -->\ny"
    )
    new, changed = docfigures.render(stale, ["reproduce"])
    assert changed == ["reproduce"] and "old numbers" not in new
    assert new.startswith("x\n") and new.endswith("\ny")
    with pytest.raises(ValueError, match="no markers"):
        docfigures.render("no markers here", ["calibration"])


#: keys of the reproduce outputs that measure the machine, not the method
_TIMING = re.compile(r"wall_s|train_s_per_joint|predict_us_per_sample|stack")  # and versions


def _strip(obj: object) -> object:
    if isinstance(obj, dict):
        return {k: _strip(v) for k, v in obj.items() if not _TIMING.fullmatch(k)}
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    return obj


#: every committed docs/results/*.json and the command that writes it (docs/results/README.md)
RESULTS = {
    "ablation.json": "python -m ffgym.benchmarks.experiments.fidelity --ablation --json",
    "bands-draws.json": "python -m ffgym.benchmarks.experiments.fidelity --plant-seeds 1,2,3 --json",
    "convergence-default.json": "python -m ffgym.benchmarks.experiments.fidelity --convergence --json",
    "convergence-default-v1.json": "python -m ffgym.benchmarks.experiments.fidelity --convergence "
    "--scenario default-v1 --json",
    "deps-drift.json": "python -m tools.deps_drift --json",
    "engine-table.json": "python -m tools.engine_table --json --quiet",
    "ilc-model-error.json": "python -m ffgym.benchmarks.experiments.ilc_model_error --json",
    "iso9283-standard.json": "ffgym iso9283 --json --quiet",
    "iso9283-model.json": "ffgym iso9283 --feedforward model --json --quiet",
    "isolation-overhead.json": "python -m tools.isolation_overhead --seeds 2 --budget 10 --json",
    "isolation-overhead-30.json": "python -m tools.isolation_overhead --seeds 2 --budget 30 --json",
    "isolation-overhead-no-cma.json": (
        "python -m tools.isolation_overhead --seeds 2 --budget 10 --tuners standard,random-search "
        "--json"
    ),
    "lange.json": "ffgym reproduce lange --json --quiet",
    "lange-earlier.json": "ffgym reproduce lange --earlier-paths --json --quiet",
    "lange-fir-fit-earlier.json": "ffgym reproduce lange --earlier-paths --fir-fit --json",
    "lange-couplings-all.json": "ffgym reproduce lange --json --quiet --couplings all",
    "lange-fir-fit-default.json": "ffgym reproduce lange --fir-fit --json",
    "lange-fir-fit-ideal.json": "ffgym reproduce lange --earlier-paths --fir-fit --scenario ideal --json",
    "lange-fir-fit-ideal-ffr14.json": "ffgym reproduce lange --earlier-paths --fir-fit --scenario ideal --robot ffr14 --json",
    "lange-smooth-0.3.json": "ffgym reproduce lange --json --quiet --smooth-factor 0.3",
    "lange-smooth-1.json": "ffgym reproduce lange --json --quiet --smooth-factor 1",
    "lange-smooth-10.json": "ffgym reproduce lange --json --quiet --smooth-factor 10",
    "lange-fir-fit-no-vff-36hz.json": "ffgym reproduce lange --earlier-paths --fir-fit --json --quiet --servo position_vff_gain=0 --servo velocity_bandwidth_hz=36,36,36,45 --servo kp=57,57,57,71",
    "lange-servo-integrator-0.05.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo integral_corner_ratio=0.05",
    "lange-servo-integrator-0.5.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo integral_corner_ratio=0.5",
    "lange-servo-vff-0.5.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0.5",
    "lange-servo-vff-0.7.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0.7",
    "lange-servo-vff-0.8.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0.8",
    "lange-servo-vff-0.9.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0.9",
    "lange-fir-fit-vff-0.8.json": "ffgym reproduce lange --earlier-paths --fir-fit --json --quiet --servo position_vff_gain=0.8",
    "lange-servo-speed-0.5.json": "ffgym reproduce lange --earlier-paths --json --quiet --speed-scale 0.5",
    "lange-servo-no-vff-speed-0.6.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0 --speed-scale 0.6",
    "lange-servo-no-vff-speed-0.5.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0 --speed-scale 0.5",
    "lange-servo-no-vff-speed-0.45.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0 --speed-scale 0.45",
    "lange-servo-no-vff-speed-0.4.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0 --speed-scale 0.4",
    "lange-servo-no-vff-speed-0.37.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0 --speed-scale 0.37",
    "lange-servo-no-vff-speed-0.35.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0 --speed-scale 0.35",
    "lange-servo-no-vff-speed-0.37-draw1.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0 --speed-scale 0.37 --plant-seed 1",
    "lange-servo-no-vff-speed-0.37-draw2.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0 --speed-scale 0.37 --plant-seed 2",
    "lange-servo-no-vff-speed-0.37-draw3.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0 --speed-scale 0.37 --plant-seed 3",
    "lange-servo-no-vff.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0",
    "lange-servo-no-vff-30hz.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0 --servo velocity_bandwidth_hz=30,30,30,37.5 --servo kp=47,47,47,59",
    "lange-servo-no-vff-36hz.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0 --servo velocity_bandwidth_hz=36,36,36,45 --servo kp=57,57,57,71",
    "lange-servo-no-vff-42hz.json": "ffgym reproduce lange --earlier-paths --json --quiet --servo position_vff_gain=0 --servo velocity_bandwidth_hz=42,42,42,52.5 --servo kp=66,66,66,82",
    "perf.json": "python -m tools.perf --json",
    "pre-compensation.json": "ffgym reproduce pre-compensation --json --quiet",
    "robots-calibration.json": "python -m ffgym.robots.info --calibration --json",
    "xgboost-ilc.json": "ffgym reproduce xgboost-ilc --json --quiet",
    "xgboost-ilc-profile-7.5.json": "ffgym reproduce xgboost-ilc --json --quiet --earlier-paths --accel 7.5 --jerk 75",
    "xgboost-ilc-profile-10.json": "ffgym reproduce xgboost-ilc --json --quiet --earlier-paths --accel 10 --jerk 100",
    "xgboost-ilc-profile-15.json": "ffgym reproduce xgboost-ilc --json --quiet --earlier-paths --accel 15 --jerk 150",
    "xgboost-ilc-profile-20.json": "ffgym reproduce xgboost-ilc --json --quiet --earlier-paths --accel 20 --jerk 200",
    "xgboost-ilc-orientations.json": "python -m ffgym.benchmarks.experiments.orientation --step 5 --json --quiet --earlier-paths",
    "xgboost-ilc-orientations-calibrated.json": "python -m ffgym.benchmarks.experiments.orientation --step 5 --json --quiet",
    "xgboost-ilc-placement.json": "python -m ffgym.benchmarks.experiments.placement --json --quiet",
    "xgboost-ilc-earlier.json": "ffgym reproduce xgboost-ilc --json --quiet --earlier-paths",
    "xgboost-ilc-calibrated-profile-12.5.json": "ffgym reproduce xgboost-ilc --json --quiet --accel 12.5 --jerk 125",
    "xgboost-ilc-calibrated-profile-14.json": "ffgym reproduce xgboost-ilc --json --quiet --accel 14 --jerk 140",
    "xgboost-ilc-calibrated-profile-15.json": "ffgym reproduce xgboost-ilc --json --quiet --accel 15 --jerk 150",
    "xgboost-ilc-calibrated-profile-17.5.json": "ffgym reproduce xgboost-ilc --json --quiet --accel 17.5 --jerk 175",
    "xgboost-ilc-tool-best-line.json": "ffgym reproduce xgboost-ilc --json --quiet --earlier-paths --tool linear=-20,-25",
    "xgboost-ilc-tool-best-line-circle-12.json": "ffgym reproduce xgboost-ilc --json --quiet --earlier-paths --tool linear=-20,-25 --lateral-accel 12",
    "xgboost-ilc-tool-best.json": "ffgym reproduce xgboost-ilc --json --quiet --earlier-paths --tool linear=-20,-25 --tool circle=0,0",
    "xgboost-ilc-tool-best-circle-12.json": "ffgym reproduce xgboost-ilc --json --quiet --earlier-paths --tool linear=-20,-25 --tool circle=0,0 --lateral-accel 12",
    "xgboost-ilc-circle-12.json": "ffgym reproduce xgboost-ilc --json --quiet --earlier-paths --lateral-accel 12",
    "xgboost-ilc-circle-5.json": "ffgym reproduce xgboost-ilc --json --quiet --earlier-paths --lateral-accel 5",
}  # fmt: skip


def _committed(name: str) -> dict:
    return json.loads((ROOT / "docs" / "results" / name).read_text())


def test_every_committed_result_has_its_command() -> None:
    files = {p.name for p in (ROOT / "docs" / "results").glob("*.json")}
    assert files == set(RESULTS), "docs/results: list each file's command in RESULTS"
    table = (ROOT / "docs" / "results" / "README.md").read_text()
    for name, cmd in RESULTS.items():
        assert f"| `{name}` | `{cmd}` |" in table, name


def test_committed_results_convergence(monkeypatch: pytest.MonkeyPatch) -> None:
    """One row of each convergence table (linear, 1 physics step per servo cycle)."""
    from ffgym.benchmarks.experiments import fidelity

    monkeypatch.setattr(fidelity, "CONVERGENCE_TASKS", (("linear", "siasun"),))
    for name in ("convergence-default.json", "convergence-default-v1.json"):
        c = _committed(name)
        (row,) = fidelity.convergence(c["scenario"], substeps=(1,))
        want = next(r for r in c["rows"] if r["task"] == "linear" and r["substeps"] == 1)
        assert row == close(want)


def test_committed_results_robots_calibration(monkeypatch: pytest.MonkeyPatch) -> None:
    """ffr14 on the first calibration task."""
    from ffgym.robots import info

    c = _committed("robots-calibration.json")
    task = c["robots"]["ffr14"][0]["task"]
    monkeypatch.setattr(info, "CALIBRATION_TASKS", (task,))
    fresh = info.calibration("ffr14", c["scenario"], c["seeds"])
    assert fresh == close(c["robots"]["ffr14"][:1], CALIBRATION_REL)


def test_committed_results_ilc_model_error() -> None:
    """``lange-path2``'s rows, a fresh run; the ideal plant's compared."""
    from ffgym.benchmarks.experiments.ilc_model_error import rows

    want = next(
        r
        for r in _committed("ilc-model-error.json")["rows"]
        if r["task"] == "lange-path2" and r["plant"] == "ideal"
    )
    fresh = rows(["lange-path2"])[0]  # the ideal plant comes first
    assert fresh == close(want)


@pytest.mark.parametrize("name", ["iso9283-standard.json", "iso9283-model.json"])
def test_committed_results_iso9283(name: str) -> None:
    """The line at full speed, with the committed cycles."""
    from ffgym.benchmarks.experiments.iso9283 import run_experiment

    c = _committed(name)
    fresh = run_experiment(
        c["feedforward"], c["scenario"], c["seed"], c["cycles"], fractions=(1.0,), paths=("line",)
    )
    (want,) = [r for r in c["rows"] if r["path"] == "line" and r["speed_pct"] == 100]
    (row,) = fresh["rows"]
    assert row.keys() == want.keys()
    for k, v in want.items():
        assert row[k] == close(v), k
    for key in ("robot", "rated_speed_m_s", "cube", "plane", "corner_blend_m"):
        assert fresh[key] == c[key], key


def test_committed_results_timings_on_what_is_not_the_machine() -> None:
    """perf.json and isolation-overhead.json time the machine: a fresh count of their runs."""
    from ffgym.benchmarks.harness.suitefile import get_suite
    from ffgym.benchmarks.harness.suites import expand
    from ffgym.cell import RobotCell

    p = _committed("perf.json")
    cell = RobotCell.make(p["task"], p["scenario"])
    assert p["samples"] == cell.reference.n_samples
    assert p["physics_steps"] == cell.reference.n_samples * cell.controller.substeps
    for name in ("isolation-overhead", "isolation-overhead-30", "isolation-overhead-no-cma"):
        iso = _committed(f"{name}.json")
        jobs = expand(get_suite(iso["suite"]), iso["tuners"], iso["seeds"], iso["budget"])
        assert iso["jobs"] == len(jobs) and iso["identical"] is True, name


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "key"), [("ablation.json", "default-no-sensor-noise"), ("bands-draws.json", "draw 1")]
)
def test_committed_results_bands_of_one_paper(name: str, key: str) -> None:
    """The third paper's rows of one ablation line and of one plant draw."""
    from ffgym.benchmarks.experiments import fidelity

    c = _committed(name)
    if name == "ablation.json":
        effect = key.removeprefix(f"{c['base']}-no-")  # the column default-no-EFFECT
        fresh = fidelity.ablation(c["base"], c["seed"], ["pre-compensation"], [effect], False)
    else:
        fresh = fidelity.draws(c["base"], [int(key[5:])], c["seed"], ["pre-compensation"])
    want = [b for b in c["table"][key] if b["case"].startswith("third")]
    assert fresh["table"][key] == close(want)


@pytest.mark.slow
@pytest.mark.timeout(3600)
@pytest.mark.parametrize("name", ["xgboost-ilc", "pre-compensation", "lange"])
def test_committed_reproduce_outputs_match_a_fresh_run(name: str) -> None:
    p = subprocess.run(
        [sys.executable, "-m", "ffgym.cli", "reproduce", name, "--json", "--quiet"],
        capture_output=True,
        text=True,
        timeout=3600,
    )
    assert p.returncode == 0, p.stderr
    fresh = json.loads(p.stdout)
    committed = json.loads((ROOT / "docs" / "results" / f"{name}.json").read_text())
    assert _strip(fresh) == close(_strip(committed))


if __name__ == "__main__":  # python tests/test_docs.py: rewrite tests/doc_figures.json
    listed = {}
    for page in DOC_PAGES:
        figs = sorted(set(typed_figures(page.read_text())) - SPEC_FIGURES)
        if figs:
            listed[_rel(page)] = figs
    out = ROOT / "tests" / "doc_figures.json"
    out.write_text(json.dumps(listed, indent=1, ensure_ascii=False) + "\n")
    print(f"{out}: {sum(map(len, listed.values()))} figures in {len(listed)} pages")
