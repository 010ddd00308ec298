"""The EKF's configuration and noise model: what a scenario's `estimator: {type: ekf}` block says.

Kept apart from the filter itself so that the scenario schema loads without filterpy or scipy.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import Field

from runner.core.config import Strict


@dataclass(frozen=True, slots=True)
class EkfNoise:
    """Sensor noise as the sensors' settings give it, in the units the filter uses (all >= 0).

    The filter's wheel model: true rim travel = s (d - (c_new - c_old) - e) for a reading d (m), a
    scale factor s, the errors c of the cumulative counts at its two ends (std count_std each, held
    in the state: they do not accumulate) and e of variance wheel_travel_std^2 + wheel_loss_var |d| +
    (wheel_slip_std d)^2, white from reading to reading.

    count_std: m, std of a cumulative count's error: rounding, q / sqrt(12) with q = 2 pi r /
        ticks_per_rev (`count_rounding_std`), and the tick noise. 0: no count states.
    count_step: m, one count (q): the counts are rounded down, so a count's error is -q / 2 on
        average, except at the start, where the counts are exactly zero (the filter's first count
        error is q / 2 about the mean, with the tick noise's variance alone).
    wheel_travel_std: m, std of an encoder reading's own white error, whatever the distance. A noisy
        reading is a noisy regressor for the scale factors, which biases them towards zero (errors
        in variables); the filter removes that bias to first order (`EkfEstimator._debias`).
    wheel_slip_std: dimensionless, std of the ground's travel about s times the wheel's turning, as
        a fraction of it, per reading (slip, scale jitter).
    wheel_loss_var: m, variance per metre of travel of the ticks lost: a reading spanning n ticks of
        q m loses Binomial(n, p) of them, variance n p (1 - p) q^2 = p (1 - p) q |d|.
    wheel_scale_std: dimensionless, std of each wheel's scale factor s about 1 at the start, where
        true rim travel = s * reported travel (e.g. the std of true radius / nominal radius).
    wheel_scale_rw: 1/sqrt(s), random-walk density of s: its std grows by wheel_scale_rw sqrt(T) in T s.
    track_width_rel_std: dimensionless, relative error of the track width the odometry assumes; each
        heading increment gets this relative std.
    gyro_std: rad/s, std of the white noise on one gyro reading (> 0). From a noise density N
        (rad/s/sqrt(Hz)) sampled at f Hz with bandwidth f / 2: N sqrt(f / 2).
    gyro_bias_std: rad/s, std of the gyro's constant (turn-on) bias.
    gyro_bias_rw: rad/s/sqrt(s), random-walk density of the bias.
    fix_std: m, std of a fix's error on each of x and y (> 0).
    fix_heading_std: rad, std of a fix's heading, or None if fixes carry no heading.
    """

    wheel_travel_std: float
    wheel_slip_std: float
    wheel_scale_std: float
    wheel_scale_rw: float
    track_width_rel_std: float
    gyro_std: float
    gyro_bias_std: float
    gyro_bias_rw: float
    fix_std: float
    fix_heading_std: float | None = None
    wheel_loss_var: float = 0.0
    count_std: float = 0.0
    count_step: float = 0.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is not None and not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"EkfNoise.{f.name} must be finite and >= 0 (got {value!r})")
        if self.gyro_std <= 0.0 or self.fix_std <= 0.0 or self.fix_heading_std == 0.0:
            raise ValueError("EkfNoise.gyro_std, fix_std and fix_heading_std must be > 0")


def count_rounding_std(wheel_radius: float, ticks_per_rev: int) -> float:
    """Std (m) of a count's rounding error: q / sqrt(12), q = 2 pi wheel_radius / ticks_per_rev."""
    return 2.0 * math.pi * wheel_radius / ticks_per_rev / math.sqrt(12.0)


def rounded_noise_var(std: float) -> float:
    """Variance (counts^2) of rint(std z), z standard normal: the encoders' tick noise, rounded to whole
    counts (std = 0.5 gives 0.33, not 0.25): sum over k of k^2 P(k - 1/2 < std z < k + 1/2).
    """
    if std == 0.0:
        return 0.0

    def cdf(x: float) -> float:
        return 0.5 * (1.0 + math.erf(x / (std * math.sqrt(2.0))))

    return 2.0 * sum(k * k * (cdf(k + 0.5) - cdf(k - 0.5)) for k in range(1, math.ceil(10.0 * std) + 2))


#: The ceilings of the filter's noise settings, by unit: within them float64 holds the covariance
#: (its squares and products) without overflow and the filter stays invertible; a std beyond them is
#: no knowledge at all (a heading std above pi), or further than any floor (10^6 m). A std that must be
#: above 0 is at least _MIN_STD: below, the covariance is singular in float64.
_MAX_STD = {"m": 1e6, "rad": math.pi, "rad/s": 1e3, "1": 1.0}
_MIN_STD = 1e-9


def _override(description: str, unit: str, strictly_positive: bool = False) -> Any:
    low: dict[str, Any] = {"ge": _MIN_STD if strictly_positive else 0.0}
    return Field(
        None, **low, le=_MAX_STD[unit], description=f"{description}; null: the sensor settings' value"
    )


class EkfConfig(Strict):
    """The EKF's options as a scenario's `estimator:` block gives them."""

    estimate_gyro_bias: bool = Field(False, description="augment the state with the gyro bias, rad/s")
    estimate_wheel_scale: bool = Field(
        False, description="augment the state with each wheel's scale factor (true / reported travel)"
    )
    estimate_track_width: bool = Field(
        False,
        description="augment the state with the track factor (odometry's track / true track): the track "
        "error as the constant it is, not as white noise on each heading increment",
    )
    initial_position_std: float = Field(
        1e-4,
        ge=_MIN_STD,
        le=_MAX_STD["m"],
        description="std of the initial x and y, m (the simulator starts at initial_pose exactly)",
    )
    initial_heading_std: float = Field(
        1e-4,
        ge=_MIN_STD,
        le=_MAX_STD["rad"],
        description="std of the initial heading, rad (the simulator starts at it exactly)",
    )
    wheel_travel_std: float | None = _override("per-wheel white travel std per encoder reading, m", "m")
    count_std: float | None = _override(
        "std of a cumulative encoder count's error (rounding, tick noise), m", "m"
    )
    count_step: float | None = _override("one encoder count, m (counts are rounded down by up to one)", "m")
    wheel_slip_std: float | None = _override(
        "per-wheel relative travel std per reading (fraction of travel)", "1"
    )
    wheel_scale_std: float | None = _override("initial std of each wheel scale factor (dimensionless)", "1")
    wheel_scale_rw: float | None = _override("random walk of each wheel scale factor, 1/sqrt(s)", "1")
    track_width_rel_std: float | None = _override("relative std of the assumed track width", "1")
    gyro_std: float | None = _override(
        "white-noise std of one gyro reading, rad/s", "rad/s", strictly_positive=True
    )
    gyro_bias_std: float | None = _override("initial std of the gyro bias, rad/s", "rad/s")
    gyro_bias_rw: float | None = _override("random walk of the gyro bias, rad/s/sqrt(s)", "rad/s")
    fix_std: float | None = _override("std of a fix on each of x and y, m", "m", strictly_positive=True)
    fix_heading_std: float | None = _override("std of a fix's heading, rad", "rad", strictly_positive=True)
    wheel_loss_var: float | None = _override("travel variance per metre from lost ticks, m", "m")
    gate_probability: float | None = Field(
        0.997,
        gt=0.0,
        lt=1.0,
        description="a fix whose NIS exceeds this chi-square quantile is an outlier (see gate_action); "
        "null: no gate",
    )
    slip_gate_probability: float | None = Field(
        0.9999,
        gt=0.0,
        lt=1.0,
        description="a gyro reading whose NIS exceeds this chi-square(1) quantile is taken as wheel slip: "
        "its reading's wheels get the slip variance that explains it and the body its travel as position "
        "variance, then the gyro is applied; null: the gyro is never gated",
    )
    slip_window: float = Field(
        0.0,
        ge=0.0,
        le=60.0,
        description="s: the gyro's innovations summed over this window are tested at the slip gate too, "
        "so a disagreement that builds up over several readings, each inside its own gate, is found "
        "before the calibration states absorb it; 0: each reading alone",
    )
    gate_action: Literal["deweight", "reject"] = Field(
        "deweight",
        description="what is done with a fix outside the gate: deweight applies it with its noise scaled "
        "to put its NIS on the gate (a drifted filter is pulled back by every fix, a wild fix barely "
        "moves it); reject skips it",
    )
    gate_reset_after: int | None = Field(
        5,
        ge=1,
        description="after this many fixes outside the gate in a row (deweighted or rejected) the next "
        "one is applied with the covariance inflated to put it on the gate, so a filter that has drifted "
        "out of its own gate re-acquires the fixes; null: never",
    )
    history_duration: float | None = Field(
        None,
        gt=0.0,
        description="how far back a delayed fix can reach, s (must exceed the fix latency plus a control "
        "period); null: the fix latency + 1 s",
    )


#: s: a history_duration of null keeps the fix latency plus this (a fix waits up to a control period
#: for its tick, and the reading holding its time may span an encoder period).
HISTORY_MARGIN = 1.0

_NOISE_FIELDS = tuple(f.name for f in dataclasses.fields(EkfNoise))


def resolve_noise(config: EkfConfig, noise: EkfNoise) -> EkfNoise:
    """The noise the filter uses: `noise` with every non-null override of `config` written over it."""
    return dataclasses.replace(
        noise, **{name: getattr(config, name) for name in _NOISE_FIELDS if getattr(config, name) is not None}
    )
