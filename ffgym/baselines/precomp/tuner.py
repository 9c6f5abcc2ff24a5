"""The third paper's pre-compensation as a tuner: excite, identify, execute the reference
circle repeatedly, fit scales and time shift, done.

Trials, in order (all counted by the harness):

1. ``n_excite`` excitation runs (``purpose="excite"``) of the training task with a
   band-limited multisine (5 Hz, as the paper) added to the standard velocity feedforward; the
   velocity controller (PI with tachometer feedback), the position gain and the transport
   delays are fitted from them (:func:`~ffgym.baselines.precomp.method.identify_controller`);
2. ``n_tune`` executions (``purpose="tune"``) of the training task with the untuned
   compensation (scales 1, time shift = the identified position-command delay); their
   measurements are averaged and the per-joint scale factors (rigid body, friction) and the
   time shift are fitted (:func:`~ffgym.baselines.precomp.method.fit_scales`, ``fit_shift``).

The result is a :mod:`precomp <ffgym.parametrizations.precomp>` parameter vector
``[s_rb (n), s_fr (n), delta (s)]`` plus the identified controller model; ``feedforward(view)``
builds the compensated velocity feedforward for any task on the same robot and controller
(the paper's validation circles).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ffgym.baselines.precomp.method import (
    ControllerModel,
    average_records,
    fit_scales,
    fit_shift,
    identify_controller,
    multisine,
    precomp_signals,
)
from ffgym.errors import ConfigError
from ffgym.feedforward import for_interface
from ffgym.parametrizations.precomp import PreComp
from ffgym.record import FeedforwardSignals, MeasuredRun
from ffgym.tuning import TaskView, Trial, Tuner, TuningContext


@dataclass(frozen=True)
class PreCompConfig:
    """Defaults of the method (paper values where the paper gives them).

    ``excite_fraction``: multisine peak as a fraction of each joint's rated speed (0.0065 of
    3.05 rad/s = 0.02 rad/s on axes 1-3: torque excitation well above the current-sensor noise,
    position excursions of a few mrad). ``band_hz``: multisine band limit (paper: 5 Hz).
    ``n_tune``: executions of the reference circle that are averaged (paper: 15).
    ``scale_bounds``: admissible scale factors between the sub-models.
    """

    n_excite: int = 2
    excite_fraction: float = 0.0065
    band_hz: float = 5.0
    n_tune: int = 15
    scale_bounds: tuple[float, float] = (0.5, 1.5)
    tune_shift: bool = True
    max_delay: int = 3  # servo cycles searched per transport delay in the identification
    max_shift: float = 0.01  # s, |delta| bound (the precomp parametrisation's)


class PreCompensation(Tuner):
    """Model-based trajectory pre-compensation (third paper). Keyword arguments override
    :class:`PreCompConfig` fields, e.g. ``PreCompensation(n_tune=5)``."""

    name = "pre-compensation"
    paper = "third"
    interfaces = ("velocity", "torque+velocity")  # it acts through the velocity feedforward
    parametrization = "precomp"
    # trials carry signals (the identified controller model is not a parameter the harness can
    # decode), so the harness need not build the parametrisation
    needs_parametrization = False

    def __init__(self, config: PreCompConfig | None = None, **overrides: Any) -> None:
        cfg = config or PreCompConfig()
        try:
            self.config = replace(cfg, **overrides)
        except TypeError as e:
            raise ConfigError(f"pre-compensation: {e}") from None
        if self.config.n_excite < 1:
            raise ConfigError("pre-compensation needs at least one excitation run (n_excite >= 1)")
        self.model: ControllerModel | None = None
        self._params: np.ndarray | None = None

    # ------------------------------------------------------------------ ask / tell
    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        if ctx.interface == "position":
            raise ConfigError(
                "pre-compensation acts through the velocity feedforward; the "
                "position interface has none (use a velocity or torque+velocity "
                "controller)"
            )
        if ctx.budget < 1:
            raise ConfigError("pre-compensation needs a budget of at least one run")
        cfg = self.config
        # keep at least one run for tuning when tuning is asked for and the budget allows
        keep = 1 if (cfg.n_tune > 0 and ctx.budget > 1) else 0
        self.n_excite = min(cfg.n_excite, ctx.budget - keep)
        self.n_tune = max(0, min(cfg.n_tune, ctx.budget - self.n_excite))
        self.excite: list[MeasuredRun] = []
        self.tune: list[MeasuredRun] = []
        self.model = None
        self._params = None
        self._initial: np.ndarray | None = None
        self._finished = False
        self.fit_info: dict[str, Any] = {}

    def _excitation(self, k: int) -> FeedforwardSignals:
        ref = self.ctx.reference
        speed = np.asarray(self.ctx.nominal.robot.drives.joint_speed, float)
        seed = int(self.rng.integers(2**31)) + k
        ex = multisine(
            ref.n_samples,
            ref.dt,
            self.config.excite_fraction * speed,
            band_hz=self.config.band_hz,
            seed=seed,
        )
        return for_interface(self.ctx.interface, ref, v_ff=ref.qd + ex)

    def ask(self) -> Trial:
        if len(self.excite) < self.n_excite:
            k = len(self.excite)
            return Trial(signals=self._excitation(k), purpose="excite", info={"index": k})
        assert self._initial is not None, "tell() identifies the controller after excitation"
        return Trial(
            signals=self.signals_for(self.ctx.view, self._initial),
            purpose="tune",
            info={"params": self._initial.tolist()},
        )

    def tell(self, trial: Trial, record: MeasuredRun, score: float) -> None:
        if trial.purpose == "excite":
            self.excite.append(record)
            if len(self.excite) == self.n_excite:
                self._identify()
            return
        self.tune.append(record)
        if len(self.tune) >= self.n_tune:
            self._fit()

    def _identify(self) -> None:
        ok = [r for r in self.excite if r.fault is None]
        if not ok:
            raise ConfigError(
                f"every excitation run faulted ({self.excite[0].fault}); lower excite_fraction"
            )
        ref = self.ctx.reference
        self.model = identify_controller(ok, self.ctx.nominal.G, ref.dt, self.config.max_delay)
        n = ref.n_joints
        # untuned compensation: full model torques, shift = the identified position delay
        delta0 = self.model.delay_pos * ref.dt
        self._initial = np.concatenate([np.ones(2 * n), [delta0]])
        self._params = self._initial.copy()
        if self.n_tune == 0:
            self._finished = True

    def _fit(self) -> None:
        assert self._initial is not None
        ref = self.ctx.reference
        moving = np.any(np.abs(ref.qd) > 1e-9, axis=1)
        try:
            avg = average_records(self.tune)
        except ValueError:
            self._finished = True  # every tuning run faulted: keep the untuned compensation
            return
        param = self._parametrization(self.ctx.view, self._initial[-1])
        s_rb, s_fr = fit_scales(avg, param.tau_rb, param.tau_fr, moving, self.config.scale_bounds)
        delta = float(self._initial[-1])
        lag = fit_shift(avg, ref, moving) if self.config.tune_shift else 0.0
        delta = float(np.clip(delta + lag, -self.config.max_shift, self.config.max_shift))
        self._params = np.concatenate([s_rb, s_fr, [delta]])
        self.fit_info = {"n_averaged": avg.n_runs, "residual_lag_s": lag}
        self._finished = True

    def done(self) -> bool:
        return self._finished

    # ------------------------------------------------------------------ results
    def best(self) -> np.ndarray:
        if self._params is None:
            n = self.ctx.reference.n_joints
            return np.zeros(2 * n + 1)  # nothing identified yet: the standard controller
        return self._params.copy()

    def _parametrization(self, cell: TaskView, delta: float) -> PreComp:
        assert self.model is not None
        return precomp_signals(cell.reference, cell.nominal, cell.interface, self.model, delta)

    def signals_for(self, cell: TaskView, params: np.ndarray) -> FeedforwardSignals:
        """Compensated feedforward of ``params`` ([s_rb, s_fr, delta]) on any task's cell."""
        if self.model is None:
            return for_interface(cell.interface, cell.reference)
        p = np.asarray(params, float)
        return self._parametrization(cell, float(p[-1])).decode(p)

    def feedforward(self, cell: TaskView) -> FeedforwardSignals:
        return self.signals_for(cell, self.best())

    def report(self) -> dict[str, Any]:
        """Identified model and tuned parameters, JSON-able."""
        out: dict[str, Any] = {"runs": {"excite": len(self.excite), "tune": len(self.tune)}}
        if self.model is not None:
            out["controller"] = self.model.to_dict()
        if self._params is not None:
            n = self.ctx.reference.n_joints
            out["s_rb"] = self._params[:n].tolist()
            out["s_fr"] = self._params[n : 2 * n].tolist()
            out["delta_s"] = float(self._params[-1])
        out.update(self.fit_info)
        return out
