"""Tuners by name. Entries are ``module:Class`` strings resolved on use, so an optional
dependency (xgboost, stable-baselines3) is only imported by the tuner that needs it.

Three more ways to name a tuner, beside the registered names of :data:`TUNERS`:

* an installed package's entry point in the group ``ffgym.tuners`` (:data:`ENTRY_POINT_GROUP`;
  ``[project.entry-points."ffgym.tuners"] my-tuner = "mypkg.tuner:MyTuner"`` in its
  ``pyproject.toml``): ``my-tuner`` is then a name like the registered ones (a registered name
  wins over an entry point of the same name);
* ``package.module:Class``: any importable module;
* ``path/to/file.py:Class``: a Python file, imported by path (no package needed).

:func:`describe` tells what a tuner declares (description, interfaces, extra) for
``ffgym tuners``, importing each class only to read its attributes.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import os
import re
import sys
import types
import typing
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from types import ModuleType
from typing import Any

from ffgym.cliutil import missing_message, require
from ffgym.errors import ConfigError, FFGymError
from ffgym.tuning import Tuner

TUNERS: dict[str, str] = {
    "none": "ffgym.baselines.fixed:NoFeedforward",
    "standard": "ffgym.baselines.fixed:Standard",
    "random-search": "ffgym.baselines.blackbox.search:RandomSearch",
    "cma-es": "ffgym.baselines.blackbox.search:CMAES",
    "pre-compensation": "ffgym.baselines.precomp.tuner:PreCompensation",
    "xgboost-ilc": "ffgym.baselines.xgboost_ilc.tuner:XGBoostILC",
    "xgboost-ilc-loop": "ffgym.baselines.xgboost_ilc.tuner:XGBoostILCLoop",
    "lange-universal": "ffgym.baselines.lange.tuner:LangeUniversal",
    "lange-adapted": "ffgym.baselines.lange.tuner:LangeAdapted",
    "lange-commands": "ffgym.baselines.lange.tuner:LangeCommands",
    "ppo": "ffgym.baselines.rl.tuner:PPOTuner",
    "sac": "ffgym.baselines.rl.tuner:SACTuner",
    "td3": "ffgym.baselines.rl.tuner:TD3Tuner",
    "p-ilc": "ffgym.baselines.ilc.tuner:PILC",
    "no-ilc": "ffgym.baselines.ilc.tuner:NormOptimalILC",
    "bo": "ffgym.baselines.blackbox.surrogate:BayesOpt",
    "ngopt": "ffgym.baselines.blackbox.surrogate:NGOpt",
    "twin-ilc": "ffgym.baselines.ilc.twin_ilc:TwinILC",
    "flex-ilc": "ffgym.baselines.ilc.flex_ilc:FlexILC",
    "zero-shot": "ffgym.baselines.ilc.zero_shot:ZeroShot",
    "ppo-ilc": "ffgym.baselines.rl.tuner:PPOILCTuner",
    "sac-ilc": "ffgym.baselines.rl.tuner:SACILCTuner",
    "td3-ilc": "ffgym.baselines.rl.tuner:TD3ILCTuner",
}
"""Name -> ``module:Class``: an index, so that naming a tuner imports only its own module. The
class declares its name and its other metadata (``Tuner.name``, ``paper``, ``our_variant``,
``interfaces``, ``extra``); a test checks that the index says what the classes declare."""

#: the paper methods, name -> (paper, our variant?): an index of the classes' ``paper`` and
#: ``our_variant`` (checked against them by the same test); the report and the page read it
#: without importing the tuners
PAPER_METHODS: dict[str, tuple[str, bool]] = {
    "xgboost-ilc": ("first", False),
    "xgboost-ilc-loop": ("first", True),
    "lange-universal": ("second", False),
    "lange-adapted": ("second", False),
    "lange-commands": ("second", False),
    "pre-compensation": ("third", False),
}

#: the entry-point group third-party packages register their tuners in
ENTRY_POINT_GROUP = "ffgym.tuners"


def plugin_tuners() -> dict[str, str]:
    """Tuners of installed packages (entry points of :data:`ENTRY_POINT_GROUP`): name ->
    ``module:Class``; names of :data:`TUNERS` are left out (the registered tuner wins)."""
    return {
        ep.name: ep.value for ep in entry_points(group=ENTRY_POINT_GROUP) if ep.name not in TUNERS
    }


def known_tuners() -> dict[str, str]:
    """Every tuner with a name: the registered ones, then those of installed packages."""
    return {**TUNERS, **plugin_tuners()}


def is_path(name: str) -> bool:
    """``module:Class`` or ``file.py:Class`` rather than a name."""
    return ":" in name


def _module_of_file(file: str, name: str) -> ModuleType:
    p = Path(file).expanduser()
    if not p.is_file():
        raise ConfigError(f"tuner {name!r}: no such file {file}")
    resolved = p.resolve()
    # one module per file, named after its path, so a file is executed once per process
    mod_name = f"ffgym_tuner_{resolved.stem}_{hashlib.sha1(str(resolved).encode()).hexdigest()[:8]}"
    if mod_name in sys.modules:
        return sys.modules[mod_name]
    spec = importlib.util.spec_from_file_location(mod_name, resolved)
    if spec is None or spec.loader is None:
        raise ConfigError(f"tuner {name!r}: {file} is not a Python file")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = mod
    try:
        spec.loader.exec_module(mod)
    except Exception as e:
        del sys.modules[mod_name]
        raise ConfigError(
            f"tuner {name!r}: importing {file} failed: {type(e).__name__}: {e}"
        ) from None
    return mod


def tuner_class(name: str) -> type[Tuner]:
    """Resolve a registered or installed name, a ``module:Class`` or a ``file.py:Class`` to a
    Tuner subclass; a ConfigError (one line) for anything else."""
    known = TUNERS if name in TUNERS else known_tuners()
    path = known.get(name, name)
    if name == "oracle" and name not in known:  # the leaderboard's reference row
        raise ConfigError(
            "'oracle' is the leaderboard's reference, not a tuner: it learns on the true link "
            "error, which no user has (ffgym experiment oracle runs it)"
        )
    if not is_path(path):
        raise ConfigError(
            f"unknown tuner {name!r}; known: {', '.join(known)} "
            "(or give a third-party tuner as module:Class or path/to/file.py:Class)"
        )
    mod_name, _, cls_name = path.rpartition(":")
    if mod_name.endswith(".py") or "/" in mod_name or "\\" in mod_name:
        mod = _module_of_file(mod_name, name)
    else:
        try:
            mod = importlib.import_module(mod_name)
        except ModuleNotFoundError as e:
            if e.name and not mod_name.startswith(e.name) and not e.name.startswith("ffgym"):
                raise ConfigError(f"tuner {name!r}: {missing_message(e.name)}") from None
            raise ConfigError(f"tuner {name!r} cannot be loaded: {e}") from None
    cls = getattr(mod, cls_name, None)
    if cls is None:
        raise ConfigError(f"tuner {name!r}: {mod_name} has no class {cls_name!r}")
    if not (isinstance(cls, type) and issubclass(cls, Tuner)):
        raise ConfigError(f"tuner {name!r}: {path} is not a ffgym.tuning.Tuner subclass")
    return cls


def check_args(name: str, args: dict[str, Any]) -> None:
    """ConfigError (one line) if the tuner's constructor takes no such keyword arguments, or a
    value is not of the type its annotation declares (``popsize: int`` given ``"abc"``)."""
    if not args:
        return
    cls = tuner_class(name)
    sig = inspect.signature(cls)
    try:
        sig.bind(**args)
    except TypeError:
        known = [p for p in sig.parameters if p not in ("self", "args", "kwargs")]
        raise ConfigError(
            f"tuner {name!r} takes no setting(s) {', '.join(sorted(args))} as given; "
            f"its settings: {', '.join(known) or 'none'}"
        ) from None
    try:
        hints = typing.get_type_hints(cls.__init__)
    except Exception:  # an annotation that does not resolve at run time: nothing to check
        hints = {}
    for key, value in args.items():
        kinds = _plain_types(hints.get(key))
        if kinds and not _is_a(value, kinds):
            default = sig.parameters[key].default
            like = "" if default is inspect.Parameter.empty else f" (its default: {default!r})"
            what = " or ".join(_WORDS.get(k, k.__name__) for k in kinds if k is not type(None))
            raise ConfigError(f"tuner {name!r}: {key} must be {what}{like}, got {value!r}")


_WORDS: dict[type, str] = {int: "an integer", float: "a number", str: "text", bool: "true or false"}


def _plain_types(hint: Any) -> tuple[type, ...]:
    """The classes of a plain annotation (``int``, ``float | None``, ``str | Path``); empty
    for anything else (generics, literals, protocols), which is then not checked."""
    if hint is None:
        return ()
    parts = (
        typing.get_args(hint)
        if typing.get_origin(hint) in (typing.Union, types.UnionType)
        else (hint,)
    )
    if not all(isinstance(t, type) and typing.get_args(t) == () for t in parts):
        return ()
    return tuple(parts)


def _is_a(value: Any, kinds: tuple[type, ...]) -> bool:
    if isinstance(value, bool):  # a TOML true is no count
        return bool in kinds
    if isinstance(value, int) and float in kinds:  # popsize = 4 for a float setting
        return True
    if isinstance(value, str) and any(issubclass(k, os.PathLike) for k in kinds):
        return True  # a path given as text
    return isinstance(value, kinds)


def make_tuner(name: str, **kwargs: object) -> Tuner:
    """The tuner ``name`` built with its settings; a ConfigError (one line) if its extra is not
    installed, it takes no such setting, a value is not of the declared type, or its
    constructor rejects a value (ValueError / TypeError). The harness builds each tuner of a
    sweep once before the first job, so such a mistake never fails job after job."""
    cls = tuner_class(name)
    if cls.extra is not None:
        try:
            require(cls.extra, f"tuner {name!r}")
        except FFGymError as e:
            raise ConfigError(str(e)) from None
    check_args(name, dict(kwargs))
    try:
        return cls(**kwargs)
    except FFGymError:
        raise
    except (TypeError, ValueError) as e:
        raise ConfigError(f"tuner {name!r}: {' '.join(str(e).split())}") from None


@dataclass(frozen=True)
class TunerInfo:
    """What ``ffgym tuners`` prints of one tuner (from its declared class attributes)."""

    name: str
    path: str  # module:Class
    source: str  # "registry" | "entry point"
    description: str
    interfaces: tuple[str, ...]  # empty: any
    extra: str | None
    needs_trial_tasks: tuple[str, ...] = ()
    serves_heldout_tasks: bool = True


def _summary(cls: type[Tuner]) -> str:
    """The declared ``description``, else the docstring's first sentence without markup."""
    if cls.description:
        return cls.description
    text = " ".join((inspect.getdoc(cls) or "").split("\n\n")[0].split())
    text = re.sub(r":\w+:`~?(?:[\w.]+\.)?([^`]+)`", r"\1", text).replace("``", "")
    # the first ". " that ends a sentence (not "Eq. 3", "e.g. x")
    m = re.search(r"(?<!Eq)(?<!e\.g)(?<!i\.e)(?<!cf)\.\s", text)
    return (text[: m.start()] if m else text).rstrip(".")


def describe(name: str, source: str = "registry") -> TunerInfo:
    """The declarations of a tuner; a tuner whose module cannot be imported (a missing extra)
    is described by the error."""
    path = known_tuners().get(name, name)
    try:
        cls = tuner_class(name)
    except ConfigError as e:
        return TunerInfo(name, path, source, f"(cannot be loaded: {e})", (), None)
    return TunerInfo(
        name=name,
        path=path,
        source=source,
        description=_summary(cls),
        interfaces=tuple(cls.interfaces),
        extra=cls.extra,
        needs_trial_tasks=tuple(cls.needs_trial_tasks),
        serves_heldout_tasks=cls.serves_heldout_tasks,
    )


def list_tuners() -> list[TunerInfo]:
    """Every registered tuner, then every installed plugin tuner."""
    plugins = plugin_tuners()
    return [describe(n) for n in TUNERS] + [describe(n, "entry point") for n in plugins]
