"""The base of every scenario schema model, and the check every clock of a scenario must pass."""

from __future__ import annotations

from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationInfo

Model = TypeVar("Model", bound=BaseModel)


class Strict(BaseModel):
    """Unknown keys are errors; validated instances are frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class Registry(dict):
    """The kinds of one component chosen by `type:` in YAML (paths, disturbances, estimators).

    Maps each kind's name (its config class's `type` default) to what builds it; refuses duplicates,
    so a new kind is one class registered in one file.
    """

    def __init__(self, what: str):
        super().__init__()
        self.what = what

    def register(self, config_class: type[Model], entry: Any = None) -> type[Model]:
        """Register `config_class` (with `entry`, default the class itself); usable as a decorator."""
        name = config_class.model_fields["type"].default
        if name in self:
            raise ValueError(f"{self.what} type {name!r} is registered twice")
        self[name] = config_class if entry is None else entry
        return config_class


def check_whole_physics_steps(period: float, info: ValidationInfo, what: str) -> None:
    """Refuse a period (s) that is not a whole number of physics steps.

    The physics rate comes from the validation context (`physics_hz`), which the scenario loader
    sets; without it (a model built on its own) there is nothing to check against.
    """
    hz = (info.context or {}).get("physics_hz")
    if not isinstance(hz, (int, float)) or isinstance(hz, bool) or hz <= 0:
        return
    steps = period * hz
    if abs(steps - round(steps)) > 1e-6 * max(1.0, steps) or round(steps) < 1:
        raise ValueError(
            f"{what} must be a whole number of physics steps of 1/{hz:g} s "
            f"(got {period:g} s = {steps:g} steps)"
        )
