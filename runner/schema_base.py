"""The base of every scenario schema model, and the check every clock of a scenario must pass."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, ValidationInfo


class Strict(BaseModel):
    """Unknown keys are errors; validated instances are frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True)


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
