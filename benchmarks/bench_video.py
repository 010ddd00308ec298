"""Video rendering against the bare renderer, the default video's wall time, and memory against length.

1. ms per frame of `render_video` (floor, trails, robots, overlays, H.264 encode, join; one process)
   against the bare renderer: PyBullet's own picture of the same scene (plane + robots, EGL plugin
   where it loads, with shadows, else the TinyRenderer) through the same camera, piped into one ffmpeg
   with the same settings. Interleaved repetitions in this one run, for every camera (overview,
   follow, top) at 640x480 and 1280x720; medians and their ratio.
1b. ms per frame of the overview video of a fleet of 1, 10 and 100 copies of that robot (its
   recorded run replayed side by side on a grid, 3 m apart: rendering, not physics; at 10 and 100
   the robots are small enough to be drawn as sprites) and each against one robot's.
2. Wall time of the default video of scenarios/circle_drift.yaml (and with jobs=2).
3. Peak RSS of rendering a 120 s and a 20 s run of scenarios/circle.yaml, each in a fresh process:
   the render process itself, and its largest child (an ffmpeg).

    python benchmarks/bench_video.py [--repeats 3] [--seconds 10] [--sizes 640x480 1280x720] [--skip-rss]
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import importlib.util
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pybullet_data
import yaml

import runner
from runner.render.ffmpeg import H264Writer
from runner.render.quiet import quiet
from runner.render.video import render_video, video_camera
from runner.scenario.video_config import VideoConfig
from runner.sim.bullet import pybullet
from runner.trace.derived import frame_count
from runner.trace.record import RobotTrace, Trace

REPO = Path(__file__).resolve().parent.parent


def scenario_copy(source: Path, folder: Path, duration: float) -> Path:
    """A copy of a scenario file with another duration (s), written into `folder`."""
    data = yaml.safe_load(source.read_text(encoding="utf-8"))
    data["duration"] = duration
    data["name"] = f"{data['name']}_{duration:g}s"
    path = folder / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def floor_fps(trace: Trace, config: VideoConfig, out: Path) -> tuple[float, str]:
    """Frames per second of the bare renderer for the video `render_video` would make of `trace`."""
    width, height = config.size
    camera = video_camera(trace, config)(0.0)
    frames = frame_count(trace.scenario["duration"], config.fps)
    start = time.perf_counter()
    client = pybullet.connect(pybullet.DIRECT)
    renderer = "tiny"
    try:
        spec = importlib.util.find_spec("eglRenderer")
        if spec is not None:
            with quiet():
                plugin = pybullet.loadPlugin(spec.origin, "_eglRendererPlugin", physicsClientId=client)
            renderer = "egl" if plugin >= 0 else renderer
        pybullet.loadURDF(str(Path(pybullet_data.getDataPath()) / "plane.urdf"), physicsClientId=client)
        for spec in trace.scenario["robots"]:
            pybullet.loadURDF(spec["urdf"], (0, 0, 0.05), physicsClientId=client)
        flavour = pybullet.ER_BULLET_HARDWARE_OPENGL if renderer == "egl" else pybullet.ER_TINY_RENDERER
        with H264Writer(out, width, height, config.fps) as writer:
            for _ in range(frames):
                with quiet():  # the plugin prints on its first images
                    _, _, rgba, _, _ = pybullet.getCameraImage(
                        width,
                        height,
                        camera.gl_view(),
                        camera.gl_projection(),
                        shadow=renderer == "egl",
                        renderer=flavour,
                        flags=pybullet.ER_NO_SEGMENTATION_MASK,
                        physicsClientId=client,
                    )
                writer.write(rgba.reshape(height, width, 4)[:, :, :3])
    finally:
        with quiet():
            pybullet.disconnect(physicsClientId=client)
    return frames / (time.perf_counter() - start), renderer


def cpu_seconds() -> float:
    """User + system CPU time of this process and its waited-for children (the ffmpegs), s."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def compare_with_floor(trace: Trace, config: VideoConfig, repeats: int, folder: Path) -> None:
    """Interleave the runner and the bare renderer `repeats` times; print medians of wall and CPU
    ms per frame and their ratio."""
    wall = {"runner": [], "bare renderer": []}
    cpu = {"runner": [], "bare renderer": []}
    for _ in range(repeats):
        before = cpu_seconds()
        info = render_video(trace, folder / "pipeline.mp4", config=config)
        cpu["runner"].append((cpu_seconds() - before) / info["frames"] * 1000)
        wall["runner"].append(info["wall_time_s"] / info["frames"] * 1000)
        before = cpu_seconds()
        floor, renderer = floor_fps(trace, config, folder / "floor.mp4")
        cpu["bare renderer"].append((cpu_seconds() - before) / info["frames"] * 1000)
        wall["bare renderer"].append(1000 / floor)
    print(
        f"{config.camera}: {info['frames']} frames at {config.size[0]}x{config.size[1]}, jobs={config.jobs}, "
        f"bare renderer {renderer}, {repeats} interleaved repetitions:"
    )
    for name in wall:
        each = ", ".join(f"{f:.1f}" for f in wall[name])
        print(
            f"  {name:14s} {statistics.median(wall[name]):5.1f} ms/frame wall (each: {each}); "
            f"CPU {statistics.median(cpu[name]):5.1f} ms/frame"
        )
    ratio = statistics.median(wall["runner"]) / statistics.median(wall["bare renderer"])
    cpu_ratio = statistics.median(cpu["runner"]) / statistics.median(cpu["bare renderer"])
    print(f"  ratio          {ratio:.2f}x the bare renderer's wall time per frame, {cpu_ratio:.2f}x its CPU")


def fleet(trace: Trace, robots: int) -> Trace:
    """`robots` copies of the trace's first robot, each replaying its run 3 m from the next on a grid."""
    record, spec = trace.robots[0], trace.scenario["robots"][0]
    side = math.ceil(math.sqrt(robots))
    records, specs = [], []
    for i in range(robots):
        data = record.data.copy()
        shift = 3.0 * np.array([i % side, i // side])
        for axis, columns in enumerate((("x", "x_ref", "x_est"), ("y", "y_ref", "y_est"))):
            for column in columns:
                data[:, record.columns.index(column)] += shift[axis]
        name = f"robot{i:03d}"
        records.append(RobotTrace(name, data, record.columns))
        specs.append({**spec, "name": name})
    return dataclasses.replace(trace, scenario={**trace.scenario, "robots": specs}, robots=tuple(records))


def fleets(trace: Trace, sizes: list[int], repeats: int, folder: Path) -> None:
    """Print the median wall and CPU ms per frame of the overview video of each fleet, interleaved."""
    wall: dict[int, list[float]] = {n: [] for n in sizes}
    cpu: dict[int, list[float]] = {n: [] for n in sizes}
    traces = {n: fleet(trace, n) for n in sizes}
    for _ in range(repeats):
        for n in sizes:
            before = cpu_seconds()
            info = render_video(traces[n], folder / f"fleet{n}.mp4", config=VideoConfig(jobs=1))
            cpu[n].append((cpu_seconds() - before) / info["frames"] * 1000)
            wall[n].append(info["wall_time_s"] / info["frames"] * 1000)
    one = statistics.median(wall[sizes[0]])
    print(f"fleets, overview at 640x480, {info['frames']} frames, {repeats} interleaved repetitions:")
    for n in sizes:
        ms = statistics.median(wall[n])
        print(
            f"  {n:4d} robots {ms:6.1f} ms/frame wall, CPU {statistics.median(cpu[n]):6.1f} ms/frame: "
            f"{ms / one:.2f}x {sizes[0]} robot(s)"
        )


def default_video(folder: Path) -> None:
    result = runner.run(REPO / "scenarios" / "circle_drift.yaml")
    for jobs in (1, 2):
        config = VideoConfig(jobs=jobs)
        info = render_video(result.trace, folder / f"circle_drift_jobs{jobs}.mp4", config=config)
        print(
            f"circle_drift default video, jobs={jobs}: {info['wall_time_s']:.1f} s wall for "
            f"{info['frames']} frames ({result.scenario.duration:g} s simulated, {info['renderer']}; "
            f"the simulation took {result.wall_time:.2f} s)"
        )


def peak_rss(folder: Path, duration: float) -> dict:
    """Simulate circle.yaml for `duration` s here, render its video in a fresh process: peak RSS in MB."""
    result = runner.run(scenario_copy(REPO / "scenarios" / "circle.yaml", folder, duration))
    npz = folder / f"trace_{duration:g}.npz"
    result.trace.save_npz(npz)
    child = subprocess.run(
        [sys.executable, __file__, "--render-only", str(npz), str(folder / f"rss_{duration:g}.mp4")],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(child.stdout.strip().splitlines()[-1])


def sample_ffmpeg_peak(stop: threading.Event, peak_kb: list[int]) -> None:
    """Until `stop`, keep in peak_kb[0] the largest VmHWM (kB) of this process's ffmpeg children.

    (ru_maxrss of children would count the forked copy of this process before ffmpeg replaced it.)
    """
    while not stop.wait(0.05):
        for listing in Path(f"/proc/{os.getpid()}/task").glob("*/children"):
            for pid in listing.read_text().split():
                with contextlib.suppress(OSError):
                    if Path(f"/proc/{pid}/comm").read_text().startswith("ffmpeg"):
                        status = Path(f"/proc/{pid}/status").read_text()
                        for line in status.splitlines():  # a zombie has no VmHWM line
                            if line.startswith("VmHWM:"):
                                peak_kb[0] = max(peak_kb[0], int(line.split()[1]))


def render_only(npz: Path, out: Path) -> None:
    """The child of `peak_rss`: render one video, print peak RSS of itself and of its ffmpegs as JSON."""
    stop, ffmpeg_kb = threading.Event(), [0]
    sampler = threading.Thread(target=sample_ffmpeg_peak, args=(stop, ffmpeg_kb), daemon=True)
    sampler.start()
    info = render_video(Trace.load_npz(npz), out, config=VideoConfig())
    stop.set()
    sampler.join()
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    report = {
        "frames": info["frames"],
        "self_mb": own,
        "ffmpeg_mb": ffmpeg_kb[0] / 1024,
        "wall_s": info["wall_time_s"],
    }
    print(json.dumps(report))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated length of the compared video")
    parser.add_argument("--sizes", nargs="+", default=["640x480", "1280x720"])
    parser.add_argument("--cameras", nargs="*", default=["overview", "follow", "top"])
    parser.add_argument("--fleets", nargs="*", type=int, default=[1, 10, 100], help="robots per fleet video")
    parser.add_argument("--skip-default", action="store_true", help="skip the circle_drift default video")
    parser.add_argument("--skip-rss", action="store_true")
    parser.add_argument(
        "--render-only", nargs=2, type=Path, metavar=("TRACE_NPZ", "OUT_MP4"), help=argparse.SUPPRESS
    )
    args = parser.parse_args()
    if args.render_only:
        render_only(*args.render_only)
        return
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        trace = runner.run(scenario_copy(REPO / "scenarios" / "circle.yaml", folder, args.seconds)).trace
        for camera in args.cameras:
            for size in args.sizes:
                compare_with_floor(trace, VideoConfig(size=size, camera=camera, jobs=1), args.repeats, folder)
        if args.fleets:
            fleets(trace, args.fleets, args.repeats, folder)
        if not args.skip_default:
            default_video(folder)
        if not args.skip_rss:
            for duration in (20.0, 120.0):
                rss = peak_rss(folder, duration)
                run = f"{duration:g} s run ({rss['frames']} frames, {rss['wall_s']:.0f} s)"
                print(
                    f"peak RSS rendering a {run}: renderer {rss['self_mb']:.0f} MB, "
                    f"largest ffmpeg {rss['ffmpeg_mb']:.0f} MB"
                )


if __name__ == "__main__":
    main()
