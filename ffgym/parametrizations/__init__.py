"""Feedforward parametrisations: a parameter vector <-> the signals the controller receives.

Every parametrisation has a physical view (``default``, ``low``, ``high`` in the units of its
``names``) and a normalised view in ``[-1, 1]^dim`` for RL with the default at 0, so the
normalised zero vector is the standard controller. See :class:`~.base.Parametrization`.

Registry: :data:`PARAMETRIZATIONS` maps names to ``module:Class`` (one module per family);
build one with :func:`make_parametrization`.
"""

from __future__ import annotations

import importlib

from ffgym.config import Interface
from ffgym.errors import ConfigError
from ffgym.nominal import NominalModel
from ffgym.parametrizations.base import Parametrization
from ffgym.record import FeedforwardSignals, Reference

PARAMETRIZATIONS: dict[str, str] = {
    "vff-poly": "ffgym.parametrizations.poly:VffPoly",
    "tff-gain": "ffgym.parametrizations.poly:TffGain",
    "fir": "ffgym.parametrizations.fir:FIR",
    "precomp": "ffgym.parametrizations.precomp:PreComp",
    "sequence": "ffgym.parametrizations.sequence:Sequence",
    "bspline": "ffgym.parametrizations.sequence:BSpline",
}


def parametrization_class(name: str) -> type[Parametrization]:
    try:
        mod_name, cls_name = PARAMETRIZATIONS[name].split(":")
    except KeyError:
        raise ConfigError(f"unknown parametrization {name!r}; known: {', '.join(PARAMETRIZATIONS)}") from None
    return getattr(importlib.import_module(mod_name), cls_name)


def make_parametrization(name: str, reference: Reference, nominal: NominalModel,
                         interface: Interface, base: FeedforwardSignals | None = None,
                         **kwargs: object) -> Parametrization:
    return parametrization_class(name)(reference, nominal, interface, base, **kwargs)


__all__ = ["PARAMETRIZATIONS", "Parametrization", "make_parametrization", "parametrization_class"]
