"""runner: a headless PyBullet scenario runner for differential-drive robots.

import runner
result = runner.run("scenarios/circle.yaml")
result.metrics["robots"]["robot"]["rms_position_error"]
result.write("videos")
"""

from runner.api import Result, run
from runner.scenario import Scenario, load_scenario
from runner.trace import Trace

__all__ = ["Result", "Scenario", "Trace", "load_scenario", "run"]
