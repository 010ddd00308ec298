"""An estimator against odometry alone on the same encoder readings, over a batch's seeds.

Reads the `<name>__seed=N/metrics.json` folders a `--seeds` batch wrote and applies README's
"much worse" (more than 1.25 x odometry's error + 0.1 m): the RMS estimation error per run, the
final one at every quantile over the seeds (k-th smallest against k-th smallest), and, for the
record, the final one per run. Issue 13's severe case, before and after the deweighting gate:

    runner tests/scenarios/severe_faults.yaml --seeds 30 --no-video --no-figures --out out/now
    runner tests/scenarios/severe_faults.yaml --seeds 30 --no-video --no-figures --out out/reject \\
        --set estimator.gate_action=reject
    python studies/versus_odometry.py out/now severe_faults robot
"""

from __future__ import annotations

import argparse
import json
import math
import re
import statistics
from pathlib import Path

RATIO, MARGIN = 1.25, 0.1  # "much worse": more than RATIO x odometry's error + MARGIN (m)


def much_worse(estimate: float, odometry: float) -> bool:
    return estimate > RATIO * odometry + MARGIN


def rows(folder: Path, scenario: str, robot: str) -> list[tuple[int, float, float, float, float]]:
    """(seed, rms, final, odometry rms, odometry final) in m, by seed."""
    out = []
    for path in folder.glob(f"{scenario}__seed=*/metrics.json"):
        seed = int(re.fullmatch(rf"{re.escape(scenario)}__seed=(\d+)", path.parent.name)[1])
        m = json.loads(path.read_text())["robots"][robot]
        keys = (
            "rms_estimation_error",
            "final_estimation_error",
            "rms_odometry_error",
            "final_odometry_error",
        )
        out.append((seed, *(m[k] for k in keys)))
    return sorted(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="the batch's --out folder")
    parser.add_argument("scenario", help="the scenario's name")
    parser.add_argument("robot", help="the robot whose estimator is compared")
    args = parser.parse_args()
    table = rows(args.folder, args.scenario, args.robot)
    if not table:
        raise SystemExit(f"no {args.scenario}__seed=N/metrics.json in {args.folder}")
    _, rms, final, odo_rms, odo_final = zip(*table, strict=True)

    def spread(values) -> str:
        over_seeds, median = math.sqrt(statistics.fmean(v * v for v in values)), statistics.median(values)
        return f"{min(values):.3f}-{max(values):.3f} m, median {median:.3f}, RMS {over_seeds:.3f}"

    print(f"{len(table)} runs of {args.scenario} / {args.robot}")
    print(f"  RMS error:   estimator {spread(rms)}; odometry {spread(odo_rms)}")
    print(f"  final error: estimator {spread(final)}; odometry {spread(odo_final)}")
    rms_bad = [s for s, e, _, o, _ in table if much_worse(e, o)]
    quantile_bad = [
        k for k, (e, o) in enumerate(zip(sorted(final), sorted(odo_final), strict=True)) if much_worse(e, o)
    ]
    final_bad = [s for s, _, e, _, o in table if much_worse(e, o)]
    ratio = max(e / o for e, o in zip(sorted(final), sorted(odo_final), strict=True))
    print(f"  RMS much worse in runs (seeds): {rms_bad or 'none'}")
    print(f"  final much worse at quantiles: {quantile_bad or 'none'} (largest k-th/k-th ratio {ratio:.2f})")
    print(f"  final much worse in runs (seeds), for the record: {final_bad or 'none'}")


if __name__ == "__main__":
    main()
