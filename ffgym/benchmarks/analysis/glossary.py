"""The words of the report and the page: the glossary, which measurement each statistic uses,
the tuners' descriptions and the papers the paper methods come from."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from ffgym.baselines.registry import PAPER_METHODS
from ffgym.benchmarks.analysis.tables import tuner_key
from ffgym.papers import PAPERS


def paper_label(tuner: str) -> str | None:
    """``first paper`` (``first paper, our variant``) for a paper method, else None."""
    if tuner not in PAPER_METHODS:
        return None
    paper, variant = PAPER_METHODS[tuner]
    return f"{paper} paper" + (", our variant" if variant else "")


#: which measurement each statistic uses (the report and the page say it once, in these words)
MEASUREMENT = (
    "Improvements, absolute errors, the matrix, the rankings, IQMs and P(X > Y) are of the "
    "*true* link motion on fresh evaluation noise. Trials-to-target statistics (ERT, solved, "
    "ECDF) and the convergence curves are on the *measured* motion throughout: each training "
    "run's encoder-measured objective (what the tuner was told) against the standard "
    "controller's encoder-measured evaluation on the training task."
)

GLOSSARY: tuple[tuple[str, str], ...] = (
    (
        "improvement %",
        "100 (standard - tuned) / standard of the task's objective metric: the tuned "
        "feedforward against the standard controller (unity velocity feedforward) on the same "
        "fresh evaluation noise, true motion. Positive: the error went down.",
    ),
    (
        "IQM",
        "Interquartile mean over seeds (tasks x seeds in the across-task tables): the mean of "
        "the middle 50 %, robust to one odd seed.",
    ),
    (
        "95 % CI",
        "Percentile bootstrap of the IQM, seeds resampled within each task (rliable's "
        "stratified bootstrap). [n/a] with one seed: there is nothing to resample.",
    ),
    (
        "standard / tuned",
        "Absolute error of the objective metric (its unit beside it) of the standard controller "
        "and of the tuned feedforward, mean over the row's evaluations, true motion.",
    ),
    ("seeds", "Job seeds: each seed is its own hidden draw of the plant and its own noise."),
    (
        "runs",
        "Plant runs a job used, identification and refused runs included (mean over seeds); "
        "train+tune for tuners trained beforehand in simulation.",
    ),
    (
        "mean rank",
        "A tuner's rank (1 = best IQM) in each matrix column where it and at least one other "
        "tuner have a number, averaged; the number of those columns beside it. Mean ranks over "
        "different columns do not compare: the matrix groups the tuners by the columns they "
        "are ranked over (most first) and orders them by mean rank within a group.",
    ),
    (
        "P(X > Y)",
        "Probability that a seed of tuner X improves more than a seed of tuner Y (Mann-Whitney, "
        "ties half), averaged over tasks, with a stratified-bootstrap CI; 0.5: no difference. "
        "In the per-task rankings: against the next row down.",
    ),
    (
        "target -f",
        "A training run whose measured objective is (1 - f) x the standard controller's "
        "measured evaluation or below (f = 2, 5, 10 %).",
    ),
    (
        "ERT",
        "COCO's expected running time to the target: plant runs of all jobs (successful ones "
        "up to the target, the others all their runs) / jobs that reached it; inf: none did.",
    ),
    ("solved", "Jobs that reached the target / jobs."),
    ("ECDF", "Fraction of jobs that reached the target within k plant runs."),
    (
        "convergence curve",
        "Best measured objective so far against plant runs, median and interquartile band over "
        "seeds (a job that stopped before its budget keeps its best); dashed: the standard "
        "controller's measured evaluation.",
    ),
    ("faulted", "The tuned run faulted (a limit tripped) on that evaluation: no number."),
    (
        "n/a",
        "A held-out condition the tuner cannot serve (e.g. learned commands of one path): "
        "recorded as not applicable, nothing ran.",
    ),
    ("failed", "The job raised; its file keeps the error and the traceback."),
    (
        "paper method",
        "A tuner that implements one of the three papers' methods, run through the same harness "
        "on that paper's tasks.",
    ),
)


@dataclass(frozen=True)
class TunerDoc:
    name: str
    description: str
    paper: str | None  # "first paper" ... for a paper method
    citation: str | None


def tuner_docs(tuners: Iterable[tuple[str, str | None]]) -> list[TunerDoc]:
    """(name, module:Class or None) of each tuner -> its declared description (registry)."""
    from ffgym.baselines.registry import describe

    out = []
    for name, path in sorted(set(tuners), key=lambda tp: tuner_key(tp[0])):
        info = describe(path or name)
        paper = paper_label(name)
        cite = PAPERS[PAPER_METHODS[name][0]] if name in PAPER_METHODS else None
        out.append(TunerDoc(name, info.description, paper, cite))
    return out


def papers_cited(tuners: Iterable[str]) -> list[tuple[str, str]]:
    """(``first paper``, citation) of each paper a tuner of ``tuners`` comes from."""
    keys = sorted(
        {PAPER_METHODS[t][0] for t in tuners if t in PAPER_METHODS}, key=list(PAPERS).index
    )
    return [(f"{k} paper", PAPERS[k]) for k in keys]
