"""``xgboost-ilc``: the first paper's data-driven feedforward generator as a harness tuner.

Protocol (paper Sec. 5.2), every plant run a :class:`~ffgym.tuning.Trial`:

1. data collection (``purpose="identify"``): ``n_data`` executions of the training path with
   the pre-optimisation feedforward (nominal-model torque + unity velocity feedforward). The
   first of them is the "before" state. The residual model for Table 2 is fitted on the
   consecutive pairs of all but the last data run and scored on the last one (held out, fresh
   noise); then it is refitted on all pairs.
2. torque-feedforward iterations: tau_ff* = RNEA + predicted residual (Eq. 2) from the planned
   motion and the stored torque of the previous execution, refitted after each run; stop when
   the measured joint RMSE improves by less than ``torque_tol`` or after ``max_torque_iter``.
3. velocity-feedforward iterations: the vff-poly parameters (Eq. 10-12) on top of the best
   torque feedforward, updated by the least-squares form of Eq. 18 (:mod:`.ilc`); stop on
   convergence (``ILCConfig.tol``) or after ``max_vff_iter``.

The stop rules use the measured error q_d - q_meas only; the harness score is ignored.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ffgym.baselines.xgboost_ilc.ilc import ILCConfig, VffILC, measured_error
from ffgym.baselines.xgboost_ilc.residual import (
    HybridTorqueModel,
    XGBParams,
    require_xgboost,
    training_sample,
)
from ffgym.errors import ConfigError
from ffgym.feedforward import for_interface, nominal_torque
from ffgym.parametrizations import Parametrization, make_parametrization
from ffgym.record import FeedforwardSignals, MeasuredRun
from ffgym.tuning import TaskView, Trial, Tuner, TuningContext


def measured_rmse(rec: MeasuredRun) -> float:
    """RMS over joints of the per-joint RMSE of q_d - q_meas, mrad (inf for a faulted run)."""
    if rec.fault is not None:
        return float("inf")
    return float(np.sqrt(np.mean(measured_error(rec) ** 2)) * 1e3)


@dataclass
class Step:
    """One executed trial of the protocol, for reports and plots."""

    stage: str  # "data", "torque", "vff"
    index: int  # 1-based within the stage
    record: MeasuredRun
    measured_rmse_mrad: float
    tau_ff: np.ndarray | None = None
    params: np.ndarray | None = None


@dataclass
class Table2:
    """Torque-residual RMSE per joint (N m) on a held-out execution."""

    model: list[float]
    hybrid: list[float]

    @property
    def reduction_pct(self) -> list[float]:
        return [100.0 * (1.0 - h / m) if m > 0 else 0.0 for m, h in zip(self.model, self.hybrid)]


class XGBoostILC(Tuner):
    """Hybrid (nominal + XGBoost) torque feedforward, then ILC of the polynomial velocity
    feedforward (first paper). Needs the ``torque+velocity`` interface.

    Args: ``n_data`` data runs (>= 2; 3 gives a held-out run for Table 2), ``max_torque_iter``
    and ``max_vff_iter`` iteration caps, ``torque_tol`` relative improvement below which the
    torque stage stops, ``xgb`` the regressor settings (Table 1; ``n_estimators`` may be
    lowered for tests), ``ilc`` the ILC settings, ``jacobian``
    ``"paper"`` (Eq. 17 as printed, the paper's method; the default) or ``"loop"`` (our variant:
    the regressor filtered through the nominal servo loop, which converges further).
    """

    name = "xgboost-ilc"
    paper = "first"
    interfaces = ("torque+velocity",)
    extra = "ml"
    parametrization = "vff-poly"

    def __init__(
        self,
        n_data: int = 3,
        max_torque_iter: int = 2,
        max_vff_iter: int = 2,
        torque_tol: float = 0.05,
        xgb: XGBParams | None = None,
        ilc: ILCConfig | None = None,
        jacobian: str = "paper",
        n_estimators: int | None = None,
    ) -> None:
        if n_data < 2:
            raise ConfigError(
                "xgboost-ilc needs n_data >= 2 (a training pair needs a previous run)"
            )
        self.n_data = n_data
        self.max_torque_iter = max_torque_iter
        self.max_vff_iter = max_vff_iter
        self.torque_tol = torque_tol
        p = xgb or XGBParams()
        if n_estimators is not None:
            p = XGBParams(**{**p.__dict__, "n_estimators": int(n_estimators)})
        self.xgb = p
        self.ilc_config = ilc or ILCConfig()
        self.jacobian = jacobian
        self.steps: list[Step] = []
        self.table2: Table2 | None = None
        self.fit_times: list[float] = []  # s per joint model, every fit
        self.predict_us: list[float] = []

    # ------------------------------------------------------------------ setup
    def setup(self, ctx: TuningContext) -> None:
        super().setup(ctx)
        require_xgboost()
        if ctx.interface != "torque+velocity":
            raise ConfigError(
                "xgboost-ilc learns torque and velocity feedforward; the task's "
                f"controller has the {ctx.interface!r} interface"
            )
        cell = ctx.view
        self._ref = cell.reference
        self._nom = cell.nominal
        self._model_ff = for_interface(
            cell.interface, self._ref, tau_ff=nominal_torque(self._ref, self._nom)
        )
        self.model = HybridTorqueModel(params=self.xgb, seed=ctx.seed)
        self.general: HybridTorqueModel | None = None
        self._stage = "data"
        self._best_tau = self._model_ff.tau_ff
        self._best_rmse = float("inf")
        self._best_params = self._vff(self._best_tau).default.copy()
        self._vff_P: Parametrization | None = None
        self._ilc: VffILC | None = None
        self._next_params: np.ndarray | None = None
        self._pending_tau: np.ndarray | None = None
        self._done = False

    def _vff(self, tau: np.ndarray) -> Parametrization:
        base = for_interface(self.ctx.interface, self._ref, tau_ff=tau)
        return make_parametrization("vff-poly", self._ref, self._nom, self.ctx.interface, base)

    def _records(self) -> list[MeasuredRun]:
        return [s.record for s in self.steps]

    def _fit(self, model: HybridTorqueModel, recs: list[MeasuredRun]) -> None:
        pairs = [
            training_sample(r, self._nom, p, model.use_previous_torque, model.motion)
            for p, r in zip(recs[:-1], recs[1:])
        ]
        model.fit(pairs)
        self.fit_times.extend(model.train_s_per_joint)

    def _torque_ff(self) -> np.ndarray:
        tau, _ = self.model.feedforward(self._ref, self._nom, self.steps[-1].record.tau_joint_meas)
        self.predict_us.append(self.model.predict_us_per_sample)
        return tau

    # ------------------------------------------------------------------ ask / tell
    def ask(self) -> Trial:
        if self._done:
            raise RuntimeError("xgboost-ilc has converged; check done() before ask()")
        if self._stage == "data":
            k = sum(s.stage == "data" for s in self.steps) + 1
            return Trial(
                signals=self._model_ff, purpose="identify", info={"stage": "data", "index": k}
            )
        if self._stage == "torque":
            k = sum(s.stage == "torque" for s in self.steps) + 1
            tau = self._torque_ff()
            sig = for_interface(self.ctx.interface, self._ref, tau_ff=tau)
            self._pending_tau = tau  # kept here, not in info: info stays JSON-serialisable
            return Trial(signals=sig, purpose="tune", info={"stage": "torque", "index": k})
        k = sum(s.stage == "vff" for s in self.steps) + 1
        assert self._next_params is not None and self._vff_P is not None
        sig = self._vff_P.decode(self._next_params)
        return Trial(
            signals=sig,
            purpose="tune",
            info={"stage": "vff", "index": k, "params": [float(x) for x in self._next_params]},
        )

    def tell(self, trial: Trial, record: MeasuredRun, score: float) -> None:
        stage = trial.info.get("stage", self._stage)
        err = measured_rmse(record)
        params = np.asarray(trial.info["params"], float) if "params" in trial.info else None
        tau = self._pending_tau if stage == "torque" else None
        self.steps.append(
            Step(stage, int(trial.info.get("index", 0)), record, err, tau_ff=tau, params=params)
        )
        if stage == "data":
            self._tell_data(record, err)
        elif stage == "torque":
            self._tell_torque(err)
        else:
            self._tell_vff(record, err)

    def _tell_data(self, record: MeasuredRun, err: float) -> None:
        data = self._records()
        if len(data) == 1:
            self._best_rmse, self._best_record = err, record
        if len(data) < self.n_data:
            return
        if len(data) >= 3:  # Table 2: fit on all but the last data run, score on the last
            self._fit(self.model, data[:-1])
            m, h = self.model.evaluate(data[-1], self._nom, data[-2])
            self.table2 = Table2(m, h)
        self._fit(self.model, data)
        self._stage = "torque" if self.max_torque_iter > 0 else "vff"
        if self._stage == "vff":
            self._start_vff()

    def _tell_torque(self, err: float) -> None:
        k = sum(s.stage == "torque" for s in self.steps)
        improved = err < self._best_rmse * (1.0 - self.torque_tol)
        # the paper keeps the hybrid-model feedforward (Eq. 2) unless it made tracking worse:
        # accept it when the measured RMSE is within torque_tol of the best so far
        if err <= self._best_rmse * (1.0 + self.torque_tol):
            self._best_rmse = min(err, self._best_rmse)
            tau = self.steps[-1].tau_ff
            assert tau is not None  # every torque-stage step carries its torque feedforward
            self._best_tau = tau
            self._best_record = self.steps[-1].record
        if improved and k < self.max_torque_iter:
            # the run is training data for the next torque iteration (pair with its predecessor)
            self._fit(self.model, [r for r in self._records()])
            return
        self._start_vff()

    def _start_vff(self) -> None:
        self._stage = "vff"
        if self.max_vff_iter <= 0:
            self._done = True
            return
        cfg = self.ctx.controller
        self._vff_P = self._vff(self._best_tau)
        self._ilc = VffILC(
            self._ref,
            np.asarray(cfg.kp, float),
            2 * np.pi * np.asarray(cfg.velocity_bandwidth_hz, float),
            self.ilc_config,
            jacobian=self.jacobian,
        )
        # the best torque run used the default vff parameters: the ILC starts from it
        self._best_params = self._vff_P.default.copy()
        self._propose(self._best_params, self._best_record)

    def _propose(self, params: np.ndarray, record: MeasuredRun) -> None:
        assert self._ilc is not None and self._vff_P is not None
        self._next_params, _ = self._vff_P.clip(self._ilc.step(params, record))

    def _tell_vff(self, record: MeasuredRun, err: float) -> None:
        k = sum(s.stage == "vff" for s in self.steps)
        params = self.steps[-1].params
        assert params is not None  # every vff-stage step carries its parameters
        improved = err < self._best_rmse * (1.0 - self.ilc_config.tol)
        if err < self._best_rmse:
            self._best_rmse, self._best_params, self._best_record = err, params, record
        if not improved or k >= min(self.max_vff_iter, self.ilc_config.max_iter):
            self._done = True
            return
        self._propose(params, record)

    # ------------------------------------------------------------------ results
    def done(self) -> bool:
        return self._done

    def best(self) -> np.ndarray:
        return np.asarray(self._best_params, float).copy()

    @property
    def best_tau_ff(self) -> np.ndarray:
        return np.asarray(self._best_tau)

    def iterations(self) -> dict[str, int]:
        """Feedforward iterations executed per stage (data runs excluded)."""
        return {st: sum(s.stage == st for s in self.steps) for st in ("torque", "vff")}

    def feedforward(self, cell: TaskView) -> FeedforwardSignals:
        """Training path: the best torque feedforward found (the one the velocity ILC was learned
        on) plus the learned vff-poly parameters. Any other path: tau_ff* from a residual model
        without the previous-torque feature (that path has no stored execution), fitted on all
        runs of the training path, plus the same vff-poly parameters."""
        if cell.interface != "torque+velocity":
            raise ConfigError(
                f"xgboost-ilc feedforward needs torque+velocity, not {cell.interface!r}"
            )
        ref = cell.reference
        same = (
            ref.task == self._ref.task
            and ref.n_samples == self._ref.n_samples
            and np.array_equal(ref.q, self._ref.q)
        )
        if same:
            tau = self.best_tau_ff
        else:
            if self.general is None:
                self.general = HybridTorqueModel(
                    params=self.xgb, use_previous_torque=False, seed=self.ctx.seed
                )
                samples = [
                    training_sample(r, self._nom, None, False)
                    for r in self._records()
                    if r.fault is None
                ]
                self.general.fit(samples)
            tau, _ = self.general.feedforward(ref, cell.nominal)
        base = for_interface(cell.interface, ref, tau_ff=tau)
        P = make_parametrization("vff-poly", ref, cell.nominal, cell.interface, base)
        return P.decode(P.clip(self.best())[0])

    def summary(self) -> dict[str, Any]:
        return {
            "iterations": self.iterations(),
            "runs": len(self.steps),
            "measured_rmse_mrad": [s.measured_rmse_mrad for s in self.steps],
            "stages": [f"{s.stage}{s.index}" for s in self.steps],
        }


class XGBoostILCLoop(XGBoostILC):
    """``xgboost-ilc`` with our loop-filtered ILC regressor (``jacobian="loop"``) instead of
    the paper's Eq. 17: not the paper's method, an improvement of it, on the leaderboard beside
    it."""

    name = "xgboost-ilc-loop"
    our_variant = True
    description = (
        "xgboost-ilc with a loop-filtered ILC regressor instead of "
        "the paper's Eq. 17 (beyond the first paper)"
    )

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("jacobian", "loop")
        super().__init__(**kwargs)
