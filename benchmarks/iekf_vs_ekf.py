"""The invariant EKF against the EKF on the same readings (issue 21): physics-free replay, N seeds.

For each case (the severe case, 60 s, and the consistency suite's replayed cases, 30 s) both
estimators replay the same seeds through `replay_run` (tests/test_consistency.py); the ensemble is
judged by `runner.analysis.consistency`. Printed per case and estimator: share of ticks after 5 s
inside the 95 % bounds of the ensemble pose NEES, its time average, the position and heading NEES
averages, the fix and gyro NIS averages, and the RMS position error over all runs and ticks.
`iekf-tangent` is the IEKF reporting its covariance to first order (T P T^T) instead of its belief's
second moment: what the filter gains apart from how its covariance is read.

    python benchmarks/iekf_vs_ekf.py [--seeds 30] [CASE ...]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from test_iekf import replayed  # noqa: E402

from runner.estimation.estimators import IekfFusion  # noqa: E402
from runner.scenario.load import load_scenario  # noqa: E402

SUITE = ROOT / "tests" / "scenarios" / "consistency"
CASES = {
    "severe": (ROOT / "tests" / "scenarios" / "severe_faults.yaml", 60.0),
    **{
        name: (SUITE / f"{name}.yaml", 30.0)
        for name in (
            "sinusoid",
            "figure_eight",
            "fast_gyro",
            "late_lost_fixes",
            "calibration",
            "coarse_encoders",
            "harsh",
        )  # fmt: skip
    },
}


class TangentIekf(IekfFusion):
    """The IEKF with its pose covariance to first order."""

    @property
    def covariance(self) -> np.ndarray:
        return self.ekf.covariance[:3, :3]


ESTIMATORS = {"ekf": "ekf", "iekf": "iekf", "iekf-tangent": f"{__name__}:TangentIekf"}


def measure(case: str, seeds: int) -> dict[str, dict]:
    path, duration = CASES[case]
    spec = load_scenario(path).robots[0]
    return {label: replayed(spec, kind, seeds, duration) for label, kind in ESTIMATORS.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", choices=[[], *CASES], help="default: all")
    parser.add_argument("--seeds", type=int, default=30)
    args = parser.parse_args()
    print("case | estimator | pose NEES inside | pose mean | position | heading | fix NIS | gyro NIS | RMS m")
    for case in args.cases or CASES:
        for label, m in measure(case, args.seeds).items():
            print(
                f"{case} | {label} | {100 * m['ensemble_pose_nees_in_95']:.1f} % | "
                f"{m['ensemble_pose_nees_mean']:.2f} | {m['ensemble_position_nees_mean']:.2f} | "
                f"{m['ensemble_heading_nees_mean']:.2f} | {m['ensemble_fix_nis_mean']:.3f} | "
                f"{m['ensemble_gyro_nis_mean']:.3f} | {m['rms_position_error']:.3f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
