"""Tuners of the second paper (Lange & Hirzinger) behind the ask/tell interface.

Every plant run is a :class:`~ffgym.tuning.Trial`: the excitation runs with stochastic command
noise (``purpose="excite"``) that identify Eq. 1, and every learning run (``purpose="tune"``).
The programme of each tuner is a generator that yields trials and receives their records, so the
harness drives it run by run and counts everything.

* :class:`LangeUniversal`: FIR controller (Eq. 4 + 6) trained on its training task (the paper:
  ``lange-path2``) by iterating inverse KF (mean joint errors) -> commands -> FIR training.
* :class:`LangeAdapted`: the universal controller (trained first on ``universal_task``, or given),
  then training continued on the training task in the paper's three-step order
  (``variant="max-path"``: mean joint errors, mean path errors, maximal path errors; the other
  variants stop at their criterion, see :data:`STAGES`).
* :class:`LangeCommands`: the learned commands of Eq. 3 executed directly (same stages), the
  ``sequence`` parametrisation.

Each stage runs until the measured criterion does not improve for ``patience`` runs (or
``stage_runs``); a failed step is retried from the best state with half the step.
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass
from typing import Any

import numpy as np

from ffgym.baselines.lange.kalman import ImpulseModel
from ffgym.baselines.lange.learn import (
    CRITERIA,
    Criterion,
    FIRTrainer,
    LangeConfig,
    MotorFrame,
    command_correction,
    excitation_signals,
    identify_model,
    measure,
    score,
)
from ffgym.errors import ConfigError
from ffgym.parametrizations import make_parametrization
from ffgym.record import FeedforwardSignals, MeasuredRun
from ffgym.tuning import TaskView, Trial, Tuner, TuningContext

#: learning stages of each variant (Section 4: "minimizing the mean joint errors, the mean path
#: errors and finally the maximal path errors")
STAGES: dict[str, tuple[Criterion, ...]] = {
    "rms-joint": ("rms-joint",),
    "max-joint": ("rms-joint", "max-joint"),
    "rms-path": ("rms-joint", "rms-path"),
    "max-path": ("rms-joint", "rms-path", "max-path"),
}

Program = Generator[Trial, MeasuredRun, Any]


@dataclass(frozen=True)
class UniversalController:
    """What a universal training hands on: the identified model and the FIR weights."""

    model: ImpulseModel
    params: np.ndarray


class _Lange(Tuner):
    paper = "second"
    parametrization = "fir"
    # every trial carries raw signals and feedforward() builds its own fir (it needs the
    # controller's interpolation cycle), so the harness need not build a parametrisation
    needs_parametrization = False

    def __init__(self, config: LangeConfig | None = None, **overrides: Any) -> None:
        cfg = config or LangeConfig()
        if overrides:
            import dataclasses

            unknown = set(overrides) - {f.name for f in dataclasses.fields(LangeConfig)}
            if unknown:
                raise ConfigError(f"lange: unknown option(s) {', '.join(sorted(unknown))}")
            cfg = dataclasses.replace(cfg, **overrides)
        self.cfg = cfg
        self.runs = 0
        self.history: list[dict[str, Any]] = []
        self._gen: Program | None = None
        self._last: MeasuredRun | None = None
        self._finished = False

    # ------------------------------------------------------------------ ask/tell plumbing
    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        self._gen = self._program()

    def ask(self) -> Trial:
        assert self._gen is not None, "setup() first"
        if not self._finished:
            try:
                # the first ask starts the program; later ones send it the last record
                return next(self._gen) if self._last is None else self._gen.send(self._last)
            except StopIteration:
                self._finished = True
        return self._final_trial()

    def tell(self, trial: Trial, record: MeasuredRun, score: float) -> None:
        self._last = record
        self.runs += 1
        self.history.append({"purpose": trial.purpose, "task": trial.task, **trial.info})

    def done(self) -> bool:
        return self._finished

    def _budget_left(self) -> int:
        return self.ctx.budget - self.runs

    def _program(self) -> Program:
        raise NotImplementedError

    def _final_trial(self) -> Trial:
        raise NotImplementedError

    # ------------------------------------------------------------------ building blocks
    def _cell(self, task: str | None) -> TaskView:
        return self.ctx.task_view(task)

    def _identify(self, task: str | None) -> Generator[Trial, MeasuredRun, ImpulseModel]:
        frame = MotorFrame(self._cell(task))
        recs = []
        for r in range(self.cfg.excitation_runs):
            ex = excitation_signals(frame, self.rng, self.cfg.excitation)
            recs.append(
                (
                    yield Trial(
                        signals=frame.signals(ex),
                        task=task,
                        purpose="excite",
                        info={"stage": "identify", "run": r},
                    )
                )
            )
        return identify_model(frame, recs, self.cfg)

    def _stages(
        self,
        frame: MotorFrame,
        task: str | None,
        state: np.ndarray,
        rec: MeasuredRun | None,
        stages: tuple[Criterion, ...],
        apply: Any,
        update: Any,
    ) -> Generator[Trial, MeasuredRun, tuple[np.ndarray, MeasuredRun]]:
        """Generic staged learning. ``apply(state) -> signals``; ``update(state, rec, crit, gain)
        -> new state``. Returns the best state and its record."""
        if rec is None:
            rec = yield Trial(signals=apply(state), task=task, info={"stage": "start"})
        for crit in stages:
            best_s, best_rec, best_score = state, rec, score(frame, rec, crit)
            gain, fails, used = 1.0, 0, 0
            while (
                used < self.cfg.stage_runs and fails < self.cfg.patience and self._budget_left() > 0
            ):
                cand = update(best_s, best_rec, crit, gain)
                r = yield Trial(signals=apply(cand), task=task, info={"stage": crit})
                used += 1
                s = score(frame, r, crit)
                if s < best_score:
                    best_s, best_rec, best_score, fails = cand, r, s, 0
                else:
                    fails += 1
                    gain *= 0.5
            state, rec = best_s, best_rec
        return state, rec


class _LangeFIR(_Lange):
    """Shared FIR machinery of the universal and adapted controllers."""

    def __init__(self, config: LangeConfig | None = None, **overrides: Any) -> None:
        super().__init__(config, **overrides)
        self.params: np.ndarray | None = None
        self.model: ImpulseModel | None = None

    def _couplings(self, cell: TaskView) -> tuple[tuple[int, int], ...]:
        return self.cfg.coupling_pairs(
            cell.reference.n_joints, np.asarray(cell.nominal.robot.drives.coupling)
        )

    def _fir(self, cell: TaskView):
        # learned weights may exceed the default box, which is meant for black-box search
        return make_parametrization(
            "fir",
            cell.reference,
            cell.nominal,
            cell.interface,
            n_d=self.cfg.n_d,
            n_c=self.cfg.n_c,
            couplings=self._couplings(cell),
            controller=cell.controller,
            rd_bound=1e3,
            rc_bound=1e3,
        )

    def _train(
        self, task: str | None, params: np.ndarray, stages: tuple[Criterion, ...]
    ) -> Generator[Trial, MeasuredRun, np.ndarray]:
        cell = self._cell(task)
        frame = MotorFrame(cell)
        fir = self._fir(cell)
        trainer = FIRTrainer(frame, self.cfg.n_d, self.cfg.n_c, self._couplings(cell))
        model = self.model
        assert model is not None

        def apply(p: np.ndarray) -> FeedforwardSignals:
            return fir.decode(p)

        def update(p: np.ndarray, rec: MeasuredRun, crit: Criterion, gain: float) -> np.ndarray:
            m = measure(frame, rec)
            target = (m.theta_c - frame.theta_d) + command_correction(
                frame, model, m, crit, self.cfg
            )
            new = trainer.train(target, p, model.sigma, self.cfg.fir_prior)
            return p + gain * (new - p)

        best, _ = yield from self._stages(frame, task, params, None, stages, apply, update)
        return best

    def best(self) -> np.ndarray:
        if self.params is None:
            return np.zeros(self._fir(self.ctx.view).dim)
        return self.params.copy()

    def feedforward(self, cell: TaskView) -> FeedforwardSignals:
        return self._fir(cell).decode(self.best())

    def _final_trial(self) -> Trial:
        return Trial(signals=self.feedforward(self.ctx.view), info={"stage": "final"})


class LangeUniversal(_LangeFIR):
    """Universal FIR controller trained on the training task (mean joint errors, Section 2)."""

    name = "lange-universal"
    description = "Universal FIR controller trained on the training task (second paper, Section 2)"

    def _program(self) -> Program:
        self.model = yield from self._identify(None)
        p0 = np.zeros(self._fir(self.ctx.view).dim)
        self.params = p0
        self.params = yield from self._train(None, p0, ("rms-joint",))

    def universal(self) -> UniversalController:
        assert self.model is not None and self.params is not None
        return UniversalController(self.model, self.params.copy())


class LangeAdapted(_LangeFIR):
    """Universal controller adapted to the training task; ``variant`` in :data:`STAGES`.

    ``universal``: a trained :class:`UniversalController` (else it is trained first on
    ``universal_task``, and those runs count too)."""

    name = "lange-adapted"
    description = (
        "Universal FIR controller (trained on lange-path2) adapted to "
        "the training task in three stages (second paper)"
    )
    # the universal controller is trained first on universal_task (default lange-path2)
    needs_trial_tasks = ("lange-path2",)

    def __init__(
        self,
        variant: str = "max-path",
        universal: UniversalController | None = None,
        universal_task: str = "lange-path2",
        config: LangeConfig | None = None,
        **overrides: Any,
    ) -> None:
        super().__init__(config, **overrides)
        if variant not in STAGES:
            raise ConfigError(f"lange: unknown variant {variant!r}; known: {', '.join(STAGES)}")
        self.variant, self.universal, self.universal_task = variant, universal, universal_task

    def _program(self) -> Program:
        if self.universal is None:
            task = self.universal_task
            self.model = yield from self._identify(task)
            dim = self._fir(self.ctx.view).dim
            self.params = np.zeros(dim)
            self.params = yield from self._train(task, self.params, ("rms-joint",))
            self.universal = UniversalController(self.model, self.params.copy())
        self.model, self.params = self.universal.model, self.universal.params.copy()
        self.params = yield from self._train(None, self.params, STAGES[self.variant])


class LangeCommands(_Lange):
    """Learned commands (Eq. 3) executed directly on the training task; ``variant`` in
    :data:`STAGES`. ``model``: an identified model to reuse (else excitation runs first)."""

    name = "lange-commands"
    description = (
        "Learned command path (Eq. 3) of the training task, executed directly (second paper)"
    )
    serves_heldout_tasks = False  # learned commands belong to one path
    parametrization = "sequence"

    def __init__(
        self,
        variant: str = "max-path",
        model: ImpulseModel | None = None,
        config: LangeConfig | None = None,
        **overrides: Any,
    ) -> None:
        super().__init__(config, **overrides)
        if variant not in STAGES:
            raise ConfigError(f"lange: unknown variant {variant!r}; known: {', '.join(STAGES)}")
        self.variant, self.model = variant, model
        self.dtheta: np.ndarray | None = None

    def _program(self) -> Program:
        if self.model is None:
            self.model = yield from self._identify(None)
        model = self.model
        frame = MotorFrame(self.ctx.view)
        self._frame = frame
        self.dtheta = np.zeros((frame.n_knots, len(frame.gear)))

        def update(d: np.ndarray, rec: MeasuredRun, crit: Criterion, gain: float) -> np.ndarray:
            return d + gain * command_correction(frame, model, measure(frame, rec), crit, self.cfg)

        self.dtheta, _ = yield from self._stages(
            frame, None, self.dtheta, None, STAGES[self.variant], frame.signals, update
        )

    def commands(self) -> FeedforwardSignals:
        """The learned command path of the training task."""
        frame = MotorFrame(self.ctx.view)
        d = self.dtheta if self.dtheta is not None else np.zeros((frame.n_knots, len(frame.gear)))
        return frame.signals(d)

    def best(self) -> np.ndarray:
        """Corrections at the knots in joint rad, knot-major: the ``sequence`` layout."""
        frame = MotorFrame(self.ctx.view)
        d = self.dtheta if self.dtheta is not None else np.zeros((frame.n_knots, len(frame.gear)))
        return (d @ frame.Ginv.T).reshape(-1)

    def feedforward(self, cell: TaskView) -> FeedforwardSignals:
        if cell.task.name != self.ctx.task.name:
            raise ConfigError(
                "lange-commands learns the commands of one path; it cannot execute "
                f"{cell.task.name!r} (train a lange-adapted controller instead)"
            )
        return self.commands()

    def _final_trial(self) -> Trial:
        return Trial(signals=self.commands(), info={"stage": "final"})


__all__ = [
    "CRITERIA",
    "STAGES",
    "LangeAdapted",
    "LangeCommands",
    "LangeUniversal",
    "UniversalController",
]
