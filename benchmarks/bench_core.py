"""Runner vs the bare PyBullet floor: a 25 s circle run (no video) against the same world stepped the
same number of times with constant wheel commands and nothing else. Both are measured in this one
process, interleaved, and reported as medians with their ratio (the machine is shared and noisy).

    python benchmarks/bench_core.py [--repeats 15] [--scenario scenarios/circle.yaml] [--robots N]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import pybullet_data

import runner
from runner.scenario.schema import Scenario, load_scenario
from runner.sim.bullet import pybullet

REPO = Path(__file__).resolve().parent.parent


def bare_floor(scenario: Scenario) -> float:
    """Wall time of the bare floor: connect, load plane and robots, set constant wheel speeds, step."""
    start = time.perf_counter()
    client = pybullet.connect(pybullet.DIRECT)
    pybullet.setTimeStep(1.0 / scenario.physics_hz, physicsClientId=client)
    pybullet.setGravity(0, 0, -9.81, physicsClientId=client)
    pybullet.loadURDF(str(Path(pybullet_data.getDataPath()) / "plane.urdf"), physicsClientId=client)
    flags = pybullet.URDF_USE_INERTIA_FROM_FILE | pybullet.URDF_USE_IMPLICIT_CYLINDER
    for i, robot in enumerate(scenario.robots):
        body = pybullet.loadURDF(robot.urdf, (5.0 * i, 0, 0.05), flags=flags, physicsClientId=client)
        pybullet.setJointMotorControlArray(
            body, (0, 1), pybullet.VELOCITY_CONTROL, targetVelocities=(5.4, 7.2), forces=(0.3, 0.3),
            physicsClientId=client,
        )  # fmt: skip
    for _ in range(round(scenario.duration * scenario.physics_hz)):
        pybullet.stepSimulation(physicsClientId=client)
    pybullet.disconnect(physicsClientId=client)
    return time.perf_counter() - start


def replicate(scenario: Scenario, robots: int) -> Scenario:
    """The scenario with its first robot copied `robots` times, 5 m apart along x (they never meet)."""
    if robots == 1:
        return scenario
    first = scenario.robots[0]
    copies = []
    for i in range(robots):
        dx = 5.0 * i
        path = first.path.model_copy(update={"origin": (first.path.origin[0] + dx, first.path.origin[1])})
        start = first.initial_pose.model_copy(update={"x": first.initial_pose.x + dx})
        copies.append(first.model_copy(update={"name": f"r{i}", "path": path, "initial_pose": start}))
    return scenario.model_copy(update={"robots": copies})


def runner_run(scenario: Scenario) -> float:
    start = time.perf_counter()
    runner.run(scenario)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--scenario", type=Path, default=REPO / "scenarios" / "circle.yaml")
    parser.add_argument("--robots", type=int, default=1, help="copies of the scenario's first robot")
    args = parser.parse_args()
    scenario = replicate(load_scenario(args.scenario), args.robots)
    steps = round(scenario.duration * scenario.physics_hz) * len(scenario.robots)
    floor, full = [], []
    runner_run(scenario)  # warm-up: imports, file caches
    for _ in range(args.repeats):
        floor.append(bare_floor(scenario))
        full.append(runner_run(scenario))
    f, r = statistics.median(floor), statistics.median(full)
    print(f"scenario {scenario.name}: {scenario.duration:g} s simulated, {len(scenario.robots)} robot(s), "
          f"{steps} robot-steps, {args.repeats} repeats (medians)")  # fmt: skip
    print(f"  bare PyBullet floor: {f * 1e3:8.1f} ms  ({f / steps * 1e6:.1f} us per robot-step)")
    print(f"  runner (no video):   {r * 1e3:8.1f} ms  ({r / steps * 1e6:.1f} us per robot-step)")
    print(f"  ratio runner/floor:  {r / f:.3f}   (target <= 1.3)")


if __name__ == "__main__":
    main()
