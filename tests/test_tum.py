"""The TUM trajectories of a run, cross-checked with evo: its APE is our position and estimation error."""

import os
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")  # evo imports matplotlib; no display here

from evo.core import metrics, sync  # noqa: E402
from evo.tools import file_interface  # noqa: E402

import runner  # noqa: E402
from runner.trace.tum import TRAJECTORIES  # noqa: E402

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """circle_drift, shortened: an odometry robot and an EKF robot, their results folder."""
    scenario = runner.load_scenario(
        SCENARIOS / "circle_drift.yaml", ["duration=6", "video.enabled=false", "figures=false"]
    )
    result = runner.run(scenario)
    return result, result.write(tmp_path_factory.mktemp("out")) / "tum"


def evo_ape_rms(reference: Path, estimate: Path) -> float:
    """evo's APE, translation part, no alignment: the RMS of what `evo_ape tum REF EST` prints."""
    ref, est = (file_interface.read_tum_trajectory_file(str(p)) for p in (reference, estimate))
    ref, est = sync.associate_trajectories(ref, est)
    ape = metrics.APE(metrics.PoseRelation.translation_part)
    ape.process_data((ref, est))
    return ape.get_statistic(metrics.StatisticsType.rmse)


@pytest.mark.parametrize("robot", ["odometry", "ekf"])
def test_evo_ape_is_our_position_and_estimation_error(written, robot):
    result, folder = written
    ours = result.metrics["robots"][robot]
    tracking = evo_ape_rms(folder / f"{robot}.reference.tum", folder / f"{robot}.truth.tum")
    estimation = evo_ape_rms(folder / f"{robot}.truth.tum", folder / f"{robot}.estimate.tum")
    assert ours["rms_estimation_error"] > 1e-3  # the believed pose is not the truth: a real check
    assert tracking == pytest.approx(ours["rms_position_error"], abs=1e-9, rel=0)
    assert estimation == pytest.approx(ours["rms_estimation_error"], abs=1e-9, rel=0)


def test_files_hold_every_tick_with_exact_shared_timestamps(written):
    result, folder = written
    assert sorted(p.name for p in folder.iterdir()) == sorted(
        f"{r}.{kind}.tum" for r in ("odometry", "ekf") for kind in TRAJECTORIES
    )
    for robot in result.trace.robots:
        columns = {}
        for kind, (x, y, theta) in TRAJECTORIES.items():
            lines = (folder / f"{robot.name}.{kind}.tum").read_text().splitlines()
            rows = np.array([[float(v) for v in line.split(" ")] for line in lines])
            assert rows.shape == (len(robot["t"]), 8)
            columns[kind] = rows[:, 0]
            np.testing.assert_array_equal(rows[:, 1], robot[x])  # bit for bit
            np.testing.assert_array_equal(rows[:, 2], robot[y])
            np.testing.assert_array_equal(rows[:, 3], 0.0)
            heading = 2.0 * np.arctan2(rows[:, 6], rows[:, 7])
            np.testing.assert_allclose(np.angle(np.exp(1j * (heading - robot[theta]))), 0.0, atol=1e-12)
        for times in columns.values():
            np.testing.assert_array_equal(times, robot["t"])
