"""The ``zero-shot`` tuner: the learned loop inverse (:mod:`.model`) proposes the velocity
feedforward of any path with 0 plant runs; on the training task norm-optimal ILC on the measured
error refines it with the runs of the budget. ``feedforward()`` on another path is the
proposal for that path (0 runs on it). Interfaces: ``velocity`` and ``torque+velocity`` (the
correction acts on the velocity feedforward on both).

The model records the plant family it was trained on (its meta's ``plant_version``); if that is
not today's definition of that scenario on that robot (or the model records none), ``setup`` warns
(:class:`~ffgym.envs.common.StalePlantWarning`) and keeps the note in ``plant_note`` and in
every trial's ``info``, as the RL tuners do."""

from __future__ import annotations

import warnings
from typing import Any

from ffgym.baselines.ilc.tuner import NormOptimalILC, controller_of, interface_of, same_reference
from ffgym.baselines.ilc.zero_shot_model import MLP, MODEL_FILE, propose
from ffgym.config import DEFAULT_ROBOT
from ffgym.envs.common import StalePlantWarning, plant_mismatch
from ffgym.errors import ConfigError
from ffgym.record import FeedforwardSignals
from ffgym.tuning import Trial, TuningContext

RETRAIN = "python -m ffgym.benchmarks.experiments.zero_shot_train"


class ZeroShot(NormOptimalILC):
    """``model``: path of the weights (default: the shipped ``model.npz``); other arguments as
    :class:`~ffgym.baselines.ilc.tuner.NormOptimalILC`."""

    name = "zero-shot"
    description = (
        "A learned loop inverse proposes the velocity feedforward of any "
        "path (0 runs); ILC refines it on the training task"
    )
    interfaces = ("velocity", "torque+velocity")  # it proposes velocity feedforward

    def __init__(
        self,
        model: str | None = None,
        s_rel: float = 0.05,
        delay_cycles: int = 1,
        patience: int = 5,
    ) -> None:
        super().__init__(s_rel, 0.0, None, delay_cycles, "v_ff", patience=patience)
        self.model_path = model

    def setup(self, ctx: TuningContext) -> None:
        self.mlp = MLP.load(MODEL_FILE if self.model_path is None else self.model_path)  # type: ignore[arg-type]
        if interface_of(ctx) == "position":
            raise ConfigError(
                "zero-shot proposes velocity feedforward; the position interface has none"
            )
        meta = self.mlp.meta
        # staleness of the training plant only: proposing for other robots' paths is what the
        # model is for (the robots suite scores that transfer)
        why = plant_mismatch(
            meta.get("plant_version"),
            str(meta.get("scenario", "default")),
            str(meta.get("robot", DEFAULT_ROBOT)),
            RETRAIN,
        )
        self.plant_note = None if why is None else f"{self.name}: {why}"
        if self.plant_note is not None:
            warnings.warn(self.plant_note, StalePlantWarning, stacklevel=2)
        super().setup(ctx)

    def ask(self) -> Trial:
        trial = super().ask()
        if self.plant_note is not None:
            trial.info["plant_note"] = self.plant_note
        return trial

    def start_signals(self) -> FeedforwardSignals | None:
        return propose(self.mlp, self.ref, self.nom, self.controller, self.interface)

    def feedforward(self, cell: Any) -> FeedforwardSignals:
        if same_reference(cell.reference, self.ref):
            return self.ks.signals(self.best_u)
        return propose(
            self.mlp, cell.reference, cell.nominal, controller_of(cell), interface_of(cell)
        )
