"""The base of every scenario schema model."""

from pydantic import BaseModel, ConfigDict


class Strict(BaseModel):
    """Unknown keys are errors; validated instances are frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True)
