"""Readable names for runs and variants, from the resolved scenario (never from its file-safe slug).

A variant's factors are its controller mode ("adaptive" or "constant") followed by its `matrix:`
values in matrix order, e.g. {"controller": "adaptive", "μ": "0.3", "g_init": "30"}, which reads as
"adaptive, μ = 0.3, g_init = 30".
"""

from __future__ import annotations

import re

#: How matrix keys (their last dotted part) are printed.
SYMBOLS = {"mu": "μ", "zeta": "ζ"}


def factors(scenario: dict, robot: str | None = None) -> dict[str, str]:
    """The factors that name this run (and `robot`, when given, as the last factor)."""
    out = {}
    mode = _controller_mode(scenario)
    if mode is not None:
        out["controller"] = mode
    out.update(variant_factors(scenario.get("variant") or {}))
    if robot is not None:
        out["robot"] = robot
    return out


def variant_factors(variant: dict) -> dict[str, str]:
    """A `matrix:` variant ({"controller.mu": 0.3}) as printable factors ({"μ": "0.3"})."""
    return {_key_name(key): _value_text(value) for key, value in variant.items()}


def join(named: dict[str, str]) -> str:
    """'adaptive, μ = 0.3, g_init = 30' from factors (controller mode, variant and robot stand alone)."""
    return ", ".join(v if k in ("controller", "variant", "robot") else f"{k} = {v}" for k, v in named.items())


def variant_label(scenario: dict) -> str:
    """A run's readable label: its factors joined, or its name when it has none."""
    return join(factors(scenario)) or str(scenario.get("name", ""))


def base_name(scenario: dict) -> str:
    """The scenario's name without the matrix suffix (`circle_adaptive__mu=0.1` -> `circle_adaptive`)."""
    return str(scenario.get("name", "")).split("__")[0]


def _controller_mode(scenario: dict) -> str | None:
    modes = {bool(r.get("controller", {}).get("adaptive", True)) for r in scenario.get("robots", [])}
    if len(modes) != 1:
        return None
    return "adaptive" if modes.pop() else "constant"


def _key_name(key: str) -> str:
    last = re.sub(r"\[\d+\]", "", key).split(".")[-1]
    return SYMBOLS.get(last, last)


def _value_text(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)
