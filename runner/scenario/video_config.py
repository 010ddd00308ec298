"""The scenario's `video:` block: how a run's video is made (read by the renderer, owned by the schema)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, PositiveFloat, field_validator

from runner.core.config import Strict

_SIZE_RANGE = (32, 4096)


class VideoConfig(Strict):
    """How a run's video is made (the scenario's `video:` key)."""

    enabled: bool = Field(True, description="write <name>.mp4 with the run's results")
    size: tuple[int, int] = Field(
        (640, 480), description="frame width and height, px; even, 32..4096 (also accepts 'WxH')"
    )
    fps: PositiveFloat = Field(30.0, le=240.0, description="frames per second of simulated time, 1/s")
    camera: Literal["overview", "follow", "top"] = Field(
        "overview",
        description="overview: oblique, fits every path and trail (the default, for reports); "
        "follow: oblique, tracks one robot; "
        "top: a plan view straight down, paper-like, fits every path and trail",
    )
    follow: str | None = Field(None, description="robot the follow camera tracks; default the first robot")
    inset: bool = Field(False, description="strip chart of position error (cm) and g (1/m^2) against time")
    jobs: int = Field(0, ge=0, description="render processes; 0 = one per idle core")

    @field_validator("size", mode="before")
    @classmethod
    def _parse_size(cls, value):
        if isinstance(value, str):
            width, sep, height = value.lower().partition("x")
            if not (sep and width.strip().isdigit() and height.strip().isdigit()):
                raise ValueError(f"size must be WIDTHxHEIGHT, e.g. 640x480 (got {value!r})")
            return int(width), int(height)
        return value

    @field_validator("size")
    @classmethod
    def _check_size(cls, size: tuple[int, int]) -> tuple[int, int]:
        low, high = _SIZE_RANGE
        width, height = size
        if not (low <= width <= high and low <= height <= high):
            raise ValueError(f"width and height must be within {low}..{high} px (got {width}x{height})")
        if width % 2 or height % 2:
            raise ValueError(f"width and height must be even for H.264 in yuv420p (got {width}x{height})")
        return size
