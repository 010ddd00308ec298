"""Finding controller and estimator plug-ins by their `type:` name.

A name is a built-in (`BUILTINS`), an entry point of an installed distribution in group
`runner.controllers` or `runner.estimators` (read with importlib.metadata), or `module:Class`. Every
one is loaded the same way, from its "module:Class" target, and checked against its protocol
(runner.core.plugins): a `Params` pydantic model and the protocol's methods. An unknown name or a
target that does not load is a PluginError saying what is known, with a did-you-mean.
"""

from __future__ import annotations

import difflib
import functools
import importlib
import inspect
import traceback
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel

from runner.errors import RunnerError, SimulationError

Kind = Literal["controller", "estimator"]

#: Entry-point group of each kind of plug-in.
GROUPS: dict[Kind, str] = {"controller": "runner.controllers", "estimator": "runner.estimators"}

#: The built-ins of each kind, name -> "module:Class", found like any plug-in.
BUILTINS: dict[Kind, dict[str, str]] = {
    "controller": {
        "adaptive": "runner.core.control:AdaptiveController",
        "kanayama": "runner.core.kanayama:KanayamaController",
        "pure_pursuit": "runner.core.pure_pursuit:PurePursuitController",
    },
    "estimator": {
        "truth": "runner.estimation.estimators:TruthEstimator",
        "odometry": "runner.estimation.estimators:OdometryEstimator",
        "ekf": "runner.estimation.estimators:EkfFusion",
        "iekf": "runner.estimation.estimators:IekfFusion",
    },
}

#: The type a scenario gets when it names none.
DEFAULTS: dict[Kind, str] = {"controller": "adaptive", "estimator": "truth"}

#: The methods each kind of plug-in must have, besides `Params`.
_METHODS: dict[Kind, tuple[str, ...]] = {
    "controller": ("step", "recorded"),
    "estimator": ("update", "recorded"),
}


class PluginError(RunnerError, ValueError):
    """A plug-in name that names nothing, or a plug-in that does not load or keep its protocol."""


@dataclass(frozen=True)
class PluginInfo:
    """Where a plug-in name comes from: its "module:Class" target and its origin (for `runner plugins`)."""

    kind: Kind
    name: str
    target: str
    origin: str  # "built-in" or "<distribution> <version>"


@functools.cache
def installed(kind: Kind) -> dict[str, PluginInfo]:
    """Every plug-in of `kind` known by name: the built-ins, then the installed entry points by name.

    An entry point with a built-in's name is refused (PluginError): which one ran would be unclear.
    """
    known = {name: PluginInfo(kind, name, target, "built-in") for name, target in BUILTINS[kind].items()}
    for point in sorted(entry_points(group=GROUPS[kind]), key=lambda p: p.name):
        dist = point.dist
        origin = f"{dist.name} {dist.version}" if dist is not None else "an entry point"
        first = known.get(point.name)
        if first is not None and first.target != point.value:
            raise PluginError(
                f"{kind} {point.name!r} is registered twice: by {first.origin} ({first.target})"
                f" and by {origin} ({point.value})"
            )
        known[point.name] = PluginInfo(kind, point.name, point.value, origin)
    return known


def resolve(kind: Kind, name: str) -> Any:
    """The plug-in class `name` of `kind` (a known name or "module:Class"), loaded and checked."""
    known = installed(kind)
    if name in known:
        return _load(kind, known[name].target)
    if ":" in name:
        return _load(kind, name)
    close = difflib.get_close_matches(name, known, n=1)
    hint = f"did you mean {close[0]!r}? " if close else ""
    raise PluginError(f"unknown {kind} type {name!r}; {hint}(known: {', '.join(known)}; or module:Class)")


@functools.cache
def _load(kind: Kind, target: str) -> Any:
    module_name, _, attribute = target.partition(":")
    try:
        plugin: Any = importlib.import_module(module_name)
        for part in attribute.split("."):
            plugin = getattr(plugin, part)
    except Exception as exc:  # whatever the plug-in's import raised: it is the plug-in's fault
        raise PluginError(f"{kind} {target!r} does not load: {type(exc).__name__}: {exc}") from None
    params = getattr(plugin, "Params", None)
    model = inspect.isclass(params) and issubclass(params, BaseModel) and params is not BaseModel
    missing = [] if model else ["a Params pydantic model"]
    missing += [f"a method {m}()" for m in _METHODS[kind] if not callable(getattr(plugin, m, None))]
    if not inspect.isclass(plugin) or missing:
        needs = ", ".join(missing) or "a class"
        raise PluginError(f"{kind} {target!r} is not a {kind} plug-in: it needs {needs}")
    return plugin


def source_file(plugin: type) -> str | None:
    """The file that defines the plug-in class (None for one without a file)."""
    try:
        return inspect.getsourcefile(plugin)
    except TypeError:
        return None


class PluginFault(SimulationError):
    """Plug-in code raised: the run ends there, failed. The message is one line (the exception and
    the plug-in's file:line); `detail` holds the full traceback, for the run's folder."""

    def __init__(self, message: str, detail: str):
        super().__init__(message)
        self.detail = detail


def fault(kind: Kind, name: str, plugin: type, exc: BaseException, during: str) -> PluginFault:
    """The PluginFault for `exc`, raised by plug-in `name`'s code `during` (e.g. "step" at t = 1.20 s).

    It names the last frame of the traceback inside the plug-in's own file (where its code went
    wrong, not the runner's or a library's), or the last frame when none is.
    """
    frames = traceback.extract_tb(exc.__traceback__)
    own = source_file(plugin)
    inside = [f for f in frames if own is not None and f.filename == own]
    where = (inside or frames)[-1] if frames else None
    at = f" ({Path(where.filename).name}:{where.lineno})" if where is not None else ""
    text = f"{type(exc).__name__}: {exc}".splitlines()[0] if str(exc) else type(exc).__name__
    detail = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    return PluginFault(f"{kind} {name!r} raised {text}{at} during {during}", detail)


def listing() -> tuple[list[str], bool]:
    """`runner plugins`'s lines: per kind, each plug-in's name, origin and parameters (name, type,
    default, description), or why it does not load; and whether one does not."""
    lines, broken = [], False
    for kind in GROUPS:
        keys = "type: NAME, Ts: PERIOD, ..." if kind == "controller" else "type: NAME, ..."
        lines.append(f"{kind}s (`{kind}: {{{keys}}}`, entry-point group {GROUPS[kind]}):")
        try:
            known = installed(kind)
        except PluginError as exc:
            lines.append(f"  {exc}")
            broken = True
            continue
        for name, info in known.items():
            default = " (the default)" if name == DEFAULTS[kind] else ""
            lines.append(f"  {name}{default}: {info.origin}, {info.target}")
            try:
                params = resolve(kind, name).Params
            except PluginError as exc:
                lines.append(f"    does not load: {exc}")
                broken = True
                continue
            for field, spec in params.model_fields.items():
                given = (
                    "required" if spec.is_required() else f"= {spec.get_default(call_default_factory=True)!r}"
                )
                about = f": {spec.description}" if spec.description else ""
                lines.append(f"    {field} {given}{about}")
    return lines, broken
