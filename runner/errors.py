"""The runner's error hierarchy. Library code raises these; only the CLI turns them into messages."""

from __future__ import annotations


class RunnerError(Exception):
    """Base of every error the runner raises on purpose."""


class ScenarioError(RunnerError):
    """A scenario file is invalid. Holds one line per problem, each `FILE:LINE:COL: key.path: what`."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class RobotModelError(RunnerError):
    """A URDF does not describe a usable differential-drive robot (missing joint, odd wheel shape)."""


class SimulationError(RunnerError):
    """A run could not finish (for example a non-finite pose)."""


class Diverged(SimulationError):
    """A divergence guard tripped (non-finite pose, tipped over, out of bounds); the message says which."""
