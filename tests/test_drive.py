"""Wheel speeds from body speeds (eqs 2-3) and the wheel-speed limit."""

import numpy as np
import pytest

from runner.core.drive import DriveGeometry, wheel_speeds

GEOMETRY = DriveGeometry(wheel_radius=0.05, track_width=0.28, max_wheel_speed=20.0)


def test_eqs_2_3():
    # v = 0.3 m/s, w = 1 rad/s: rims at 0.3 -+ 0.14 m/s, i.e. 3.2 and 8.8 rad/s.
    assert wheel_speeds(0.3, 1.0, GEOMETRY) == pytest.approx((3.2, 8.8))


def test_limit_scales_both_wheels_and_keeps_the_curvature():
    left, right = wheel_speeds(2.0, 2.0, GEOMETRY)  # asks 34.4 and 45.6 rad/s
    assert max(abs(left), abs(right)) == pytest.approx(20.0)
    assert left / right == pytest.approx((2.0 - 0.28) / (2.0 + 0.28))


def test_within_the_limit_nothing_changes():
    assert wheel_speeds(-0.5, 0.0, GEOMETRY) == pytest.approx((-10.0, -10.0))


def test_the_limit_holds_to_the_last_bit():
    """limit / peak * peak can round one ulp above the limit (20.000000000000004 was seen)."""
    rng = np.random.default_rng(3)
    geometry = DriveGeometry(wheel_radius=0.05, track_width=0.28, max_wheel_speed=20.0)
    worst = max(
        max(abs(s) for s in wheel_speeds(v, w, geometry))
        for v, w in rng.uniform(-50.0, 50.0, size=(20000, 2))
    )
    assert worst == 20.0
