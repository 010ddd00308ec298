"""Cost of one control tick of the EKF: a predict, one gyro update, and a fix every 10th tick, for the
base filter (x, y, theta, yaw_rate) and the fully augmented one (+ gyro bias, two wheel scale factors).
The fix is either on time or 0.2 s late (which rolls back and re-propagates three readings). Medians
of several repetitions, all variants interleaved.

    python benchmarks/bench_ekf.py [--repeats 7] [--ticks 2000]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from runner.core.geometry import Pose
from runner.estimation.ekf import EkfEstimator
from runner.estimation.ekf_config import EkfConfig, EkfNoise

TS = 0.1
NOISE = EkfNoise(
    wheel_travel_std=1.3e-4, wheel_slip_std=0.02, wheel_scale_std=0.01, wheel_scale_rw=1e-4,
    track_width_rel_std=0.01, gyro_std=0.01, gyro_bias_std=0.01, gyro_bias_rw=1e-4, fix_std=0.03,
)  # fmt: skip


def inputs(rng: np.random.Generator, ticks: int) -> np.ndarray:
    """Per tick: d_left, d_right (m), a gyro rate (rad/s) and a fix (x, y in m), roughly consistent."""
    d = 0.04 + 0.005 * rng.standard_normal((ticks, 2))
    rate = (d[:, 1] - d[:, 0]) / 0.28 / TS + 0.01 * rng.standard_normal(ticks)
    fix = 0.05 * rng.standard_normal((ticks, 2))
    return np.column_stack([d, rate, fix])


def one_run(augmented: bool, latency: float, data: np.ndarray) -> float:
    """Wall time per tick (s) of feeding `data` to a fresh filter."""
    cfg = EkfConfig(estimate_gyro_bias=augmented, estimate_wheel_scale=augmented, gate_probability=None)
    ekf = EkfEstimator(cfg, NOISE, Pose(0.0, 0.0, 0.0), 0.05, 0.28)
    start = time.perf_counter()
    for k, (d_left, d_right, rate, x, y) in enumerate(data, start=1):
        t = k * TS
        ekf.predict(t, d_left, d_right)
        ekf.update_gyro(t, rate)
        if k % 10 == 0:
            ekf.update_fix(t, t - latency, x, y)
    return (time.perf_counter() - start) / len(data)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--ticks", type=int, default=2000)
    args = parser.parse_args()
    data = inputs(np.random.default_rng(0), args.ticks)
    one_run(True, 0.2, data[:100])  # warm-up: imports, caches
    times = {(augmented, latency): [] for augmented in (False, True) for latency in (0.0, 0.2)}
    for _ in range(args.repeats):
        for augmented, latency in times:
            times[augmented, latency].append(one_run(augmented, latency, data))
    print(f"EKF control tick (predict + gyro + a fix every 10th), {args.ticks} ticks, "
          f"{args.repeats} repeats (medians)")  # fmt: skip
    for (augmented, latency), runs in times.items():
        label = "augmented, 7 states" if augmented else "base, 4 states     "
        print(f"  {label}, fix {latency:.1f} s late: {statistics.median(runs) * 1e6:7.1f} us per tick")


if __name__ == "__main__":
    main()
