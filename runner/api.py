"""The Python API, mirroring the CLI: load a scenario, run it, get the trace and metrics, write them."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from runner.analysis.metrics import compute_metrics
from runner.render.video import render_video
from runner.results import simulated_time, write_results
from runner.run_info import RunInfo
from runner.scenario.load import load_scenario
from runner.scenario.models import Packages, RobotSpec, Scenario
from runner.scenario.urdf_check import spec_model
from runner.sim import engine
from runner.sim.rest import stance_warning
from runner.trace.record import Trace


@dataclass(frozen=True)
class Result:
    """A finished run: the scenario, its Trace, its metrics (as in metrics.json) and the wall time (s)."""

    scenario: Scenario
    trace: Trace
    metrics: dict
    wall_time: float

    def write(
        self,
        out_root: str | Path = "videos",
        video_progress: Callable[[int, int], None] | None = None,
        video_jobs: int | None = None,
        staged: bool = False,
    ) -> Path:
        """Write the results folder `out_root/<name>/` and return its path (with `staged`: the path of
        its hidden staging folder, left whole for `runner.results.commit` to swap in).

        With the scenario's `video.enabled` it holds `<name>.mp4`, with `figures` the figures, with `mcap`
        `<name>.mcap` (runner.export.mcap); `video_jobs`
        overrides the video's render processes, `video_progress(done, total)` hears its frames.
        """
        info = RunInfo.measure(self.wall_time, simulated_time(self.trace, self.scenario.duration))
        info.robots = {r.name: _robot_record(r, self.scenario.packages) for r in self.scenario.robots}
        config = self.scenario.video
        if video_jobs is not None:
            config = config.model_copy(update={"jobs": video_jobs})

        def media(folder: Path) -> None:
            video = folder / f"{self.scenario.name}.mp4"
            if config.enabled and any(len(robot.data) == 0 for robot in self.trace.robots):
                info.video = {"skipped": "a robot has no recorded tick: the run ended before it"}
            elif config.enabled:
                info.video = {**render_video(self.trace, video, config=config, progress=video_progress),
                                 "path": video.name}  # fmt: skip
            if self.scenario.figures:
                from runner.figures.plots import write_figures  # matplotlib: only when figures are wanted

                write_figures(self.trace, folder)
            if self.scenario.mcap:
                from runner.export.mcap import write_mcap

                write_mcap(self.trace, folder / f"{self.scenario.name}.mcap")

        folder = Path(out_root) / self.scenario.name
        return write_results(folder, self.trace, self.metrics, info, media, staged=staged)


def _robot_record(spec: RobotSpec, packages: Packages) -> dict:
    """run.json's record of a robot's model, with `stance`: the warning `runner lint` gives when its
    driven wheels carry too little of its weight (runner.sim.rest; measured once per model)."""
    model = spec_model(spec, packages)
    stance = stance_warning(model)
    return model.record() | ({"stance": stance} if stance else {})


def run(scenario: Scenario | str | Path, progress: Callable[[float], None] | None = None) -> Result:
    """Simulate a scenario (a loaded Scenario or the path of its YAML file).

    `progress(t)`, if given, hears the simulated time (s) once per simulated second.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    start = time.perf_counter()
    trace = engine.run(scenario, progress)
    wall = time.perf_counter() - start
    return Result(scenario, trace, compute_metrics(trace), wall)
