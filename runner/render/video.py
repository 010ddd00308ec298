"""Trace -> mp4: replay the recorded poses in PyBullet, draw the overlays, encode H.264.

The video has `frame_count(end, fps)` frames, `end` the simulated time the run reached (its duration
unless it ended early); frame f shows simulated time f / fps (s), the robots posed by interpolating
between control ticks. A run that ended early then shows its end card (the frame at `end`, dimmed,
saying when and why it stopped) for END_CARD_SECONDS: no frame shows a time past `end`.

It is always made as segments of `SEGMENT_SECONDS`, each encoded by its own ffmpeg with identical
settings and joined losslessly, so the output is the same whether one process renders the segments
in turn or `jobs` processes share them.
"""

from __future__ import annotations

import itertools
import json
import multiprocessing
import os
import queue
import tempfile
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from runner.errors import RunnerError
from runner.lifetime import die_with
from runner.render.camera import (
    MIN_ROBOT_PX,
    OBLIQUE,
    Camera,
    Framing,
    bounds,
    crop,
    fit,
    follow_group,
    plan_view,
    robot_widths,
    zoom,
)
from runner.render.compose import Composer, cap_height, panel_bands
from runner.render.disturb import zones
from runner.render.endcard import END_CARD_SECONDS, draw_end_card
from runner.render.ffmpeg import GifWriter, H264Writer, concat
from runner.render.floor import outline
from runner.render.replay import ReplayScene, require_urdf
from runner.render.text import Text
from runner.results import ended_early, simulated_time, write_atomically
from runner.scenario.video_config import VideoConfig
from runner.trace.derived import frame_count, has_estimator, position_at, robot_specs
from runner.trace.record import RobotTrace, Trace

#: Length of the independently encoded pieces of every video, s of video.
SEGMENT_SECONDS = 2.0
#: The follow camera frames a square this wide around its robot, m.
FOLLOW_SPAN = 2.0
#: Height the overview and top cameras keep in view above the ground (the robots), m.
ROBOT_HEIGHT = 0.15
#: Spare room around what the overview frames, fraction of the half-image on each side.
MARGIN = 0.04
#: The least magnification for which the overview and top cameras follow a group (below: still).
MIN_GAIN = 1.1
#: The longest a GIF plays (a longer run is sped up to fit), s, and its frame rate (GIF counts
#: delays in hundredths of a second: 8 each).
GIF_SECONDS, GIF_FPS = 6.0, 12.5

Progress = Callable[[int, int], None]


class VideoError(RunnerError):
    """A video cannot be made from this Trace with this configuration."""


def render_video(
    trace: Trace, out_path: str | Path, *, config: VideoConfig, progress: Progress | None = None
) -> dict:
    """Write the video of `trace` to `out_path` (mp4, H.264 High, yuv420p, faststart), atomically.

    `config.enabled` is the caller's switch: this renders regardless. `progress(done, total)` is called
    with frame counts as frames are encoded. Returns `path`, `frames`, `size` [w, h] px, `fps`,
    `renderer` ("tiny": PyBullet's TinyRenderer draws the robots), `jobs` (processes used),
    `segments`, `end_card_frames` (of `frames`; 0 for a run that went the whole duration), `framing`
    (only when the camera follows the robots: the one-line note saying why) and `wall_time_s`.

    With more than one job the segments are rendered by processes started with multiprocessing's
    "spawn" method (no fork of a process holding OpenGL or PyBullet state), which re-imports the
    caller's main module: scripts need the usual `if __name__ == "__main__":` guard.
    """
    start = time.perf_counter()
    out_path = Path(out_path)
    _check(trace, config)  # fail early on a bad configuration, before any process starts
    simulated, card = _timeline(trace, config.fps)
    total = simulated + card
    step = max(1, round(SEGMENT_SECONDS * config.fps))
    ranges = [range(first, min(first + step, total)) for first in range(0, total, step)]
    jobs = _worker_count(config.jobs, len(ranges))
    counter = _Counter(total, progress)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f".{out_path.name}.", dir=out_path.parent) as tmp:
        paths = [Path(tmp) / f"segment-{i:05d}.mp4" for i in range(len(ranges))]
        if jobs == 1:
            renderer, note = _render_segments(
                trace, config, zip(ranges, paths, strict=True), counter.frame_done
            )
        else:
            renderer, note = _render_in_processes(trace, config, ranges, paths, jobs, counter.frame_done)
        write_atomically(out_path, lambda path: concat(paths, path))
    return {
        "path": str(out_path),
        "frames": total,
        "size": list(config.size),
        "fps": config.fps,
        "renderer": renderer,
        "jobs": jobs,
        "segments": len(ranges),
        "end_card_frames": card,
        **({"framing": note} if note else {}),
        "wall_time_s": time.perf_counter() - start,
    }


def render_name(trace: Trace, config: VideoConfig, kind: str = "mp4") -> str:
    """The file a re-render writes by default: the run's name, camera, followed robot and size, e.g.
    `push.top.1280x720.mp4` (never the run's own `push.mp4`), or `.gif` for a GIF."""
    camera = config.camera + (f"-{_followed(trace, config.follow).name}" if config.camera == "follow" else "")
    return f"{trace.scenario['name']}.{camera}.{config.size[0]}x{config.size[1]}.{kind}"


def render_results_dir(
    results_dir: str | Path,
    config: VideoConfig,
    *,
    output: str | None = None,
    progress: Progress | None = None,
    gif: bool = False,
) -> Path:
    """Render a new video (with `gif`, a GIF: see `render_gif`) of `results_dir` from its trace.npz,
    not simulating; returns its path.

    It is written as `output` (a file name inside the folder) or as `render_name(...)`, and listed
    with its settings under "renders" in the folder's run.json (when there is one).
    """
    results_dir = Path(results_dir)
    source = results_dir / "trace.npz"
    if not source.is_file():
        raise VideoError(f"{source}: no such file (a results folder holds the trace.npz of a run)")
    trace = Trace.load_npz(source)
    kind = "gif" if gif else "mp4"
    name = output or render_name(trace, config, kind)
    if Path(name).name != name or not name.endswith(f".{kind}"):
        raise VideoError(f"--output must be a file name ending in .{kind}, without folders (got {name!r})")
    out_path = results_dir / name
    render = render_gif if gif else render_video
    info = render(trace, out_path, config=config, progress=progress)
    run_json = results_dir / "run.json"
    if run_json.is_file():
        record = json.loads(run_json.read_text(encoding="utf-8"))
        settings = config.model_dump(mode="json", exclude={"enabled", "jobs"})
        entry = {**settings, **info, "path": name}
        record["renders"] = [r for r in record.get("renders", []) if r.get("path") != name] + [entry]
        text = json.dumps(record, indent=2) + "\n"
        write_atomically(run_json, lambda path: path.write_text(text, encoding="utf-8"))
    return out_path


class _Counter:
    """Counts encoded frames and reports them to an optional progress callback."""

    def __init__(self, total: int, progress: Progress | None):
        self.done, self.total, self.progress = 0, total, progress
        if progress is not None:
            progress(0, total)

    def frame_done(self) -> None:
        self.done += 1
        if self.progress is not None:
            self.progress(self.done, self.total)


def _timeline(trace: Trace, fps: float) -> tuple[int, int]:
    """Frames of the simulation (up to the time it reached) and of the end card after them."""
    end = simulated_time(trace, float(trace.scenario["duration"]))
    card = round(END_CARD_SECONDS * fps) if trace.failure is not None else 0
    return frame_count(end, fps), card


def _worker_count(jobs: int, segments: int) -> int:
    """Processes to use: `jobs`, or one per idle core for 0; never more than there are segments."""
    if jobs == 0:
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
        jobs = max(1, round(cores - os.getloadavg()[0]))
    return max(1, min(jobs, segments))


def _followed(trace: Trace, name: str | None) -> RobotTrace:
    names = [robot.name for robot in trace.robots]
    if name is None:
        return trace.robots[0]
    if name not in names:
        raise VideoError(f"video.follow: no robot named {name!r} (robots: {', '.join(names)})")
    return trace.robot(name)


def _footprints(trace: Trace, reach: list[tuple[float, float]]) -> np.ndarray:
    """The corners of the box around each robot at each of its recorded poses, (N, 3) in m: `reach`
    gives each robot's horizontal radius and height, m."""
    corners = []
    for robot, (radius, height) in zip(trace.robots, reach, strict=True):
        xy = np.stack([robot["x"], robot["y"]], axis=1)
        for dx, dy, z in itertools.product((-radius, radius), (-radius, radius), (0.0, height)):
            corners.append(np.column_stack([xy + (dx, dy), np.full(len(xy), z)]))
    return np.concatenate(corners)


def _extent(trace: Trace) -> np.ndarray:
    """Every reference path, trail, event point and zone outline of the run on the ground, (N, 3) in m."""
    points = [(e["x"], e["y"]) for e in trace.events if e.get("x") is not None and e.get("y") is not None]
    for zone in zones(trace):
        points += [tuple(p) for p in outline(zone)]
    planar = [np.array(points, dtype=float).reshape(-1, 2)]
    for robot, spec in zip(trace.robots, robot_specs(trace), strict=True):
        columns = [("x_ref", "y_ref"), ("x", "y")] + ([("x_est", "y_est")] if has_estimator(spec) else [])
        planar += [np.stack([robot[x], robot[y]], axis=1) for x, y in columns]
    xy = np.concatenate(planar)
    return np.column_stack([xy, np.zeros(len(xy))])


def _box(trace: Trace, pad: float = 0.25) -> np.ndarray:
    """What the overview and top cameras must show: every path, trail and event, `pad` m spare, (2, 3)."""
    box = bounds(_extent(trace), pad=pad, min_size=1.0)
    box[1, 2] = ROBOT_HEIGHT
    return box


def _thinned(points: np.ndarray, most: int = 4000) -> np.ndarray:
    """Every k-th of `points` (N, 3), k such that at most about `most` remain."""
    return points[:: max(1, len(points) // most)]


def _check(trace: Trace, config: VideoConfig) -> None:
    """Raise what making the video would, without loading the robots: a robot without any tick, a
    followed robot that is not there, a robot model file that is missing."""
    if not trace.robots or any(len(robot.data) == 0 for robot in trace.robots):
        raise VideoError("the trace has a robot without any recorded tick")
    if config.camera == "follow":
        _followed(trace, config.follow)
    for spec in trace.scenario["robots"]:
        require_urdf(spec)


def video_camera(trace: Trace, config: VideoConfig) -> Framing:
    """The camera of `trace`'s video for each instant t (s), as `render_video` frames it."""
    with ReplayScene(trace.scenario) as scene:
        return _camera_for(trace, config, scene)


def _camera_for(trace: Trace, config: VideoConfig, scene: ReplayScene) -> Framing:
    """The camera for each instant t (s) of the video, in the rows the panels leave. The overview and
    top cameras frame every path, trail and event, and every robot whole at every recorded pose. Where
    a robot would then look narrower than MIN_ROBOT_PX, they frame the trajectories without spare
    room; where still, they follow the group: a window panned over that view, zoomed in as far as the
    robots need (or as the group at its widest allows), with a note saying so."""
    _check(trace, config)
    width, height = config.size
    if config.camera == "follow":
        robot = _followed(trace, config.follow)
        half = FOLLOW_SPAN / 2.0
        _, rig = fit(np.array([[-half, -half, 0.0], [half, half, ROBOT_HEIGHT]]), *OBLIQUE, width, height)
        return Framing(lambda t: rig.camera(np.append(position_at(robot, t), 0.0), width, height))
    top, bottom = panel_bands(trace, width, height)  # the HUD and legend sit beside what is framed
    inner = height - top - bottom
    bodies = _thinned(_footprints(trace, scene.reach), 8000)
    times = np.unique(np.concatenate([robot["t"] for robot in trace.robots]))
    # each robot's point on the ground under its base at each of those ticks, (robots, ticks, 3) in m
    ground = np.stack([np.stack([np.interp(times, r["t"], r[c]) for c in ("x", "y", "z")], axis=-1)
                       for r in trace.robots]) * (1.0, 1.0, 0.0)  # fmt: skip
    across = np.repeat(scene.across, len(times))

    def narrowest(camera: Camera) -> float:
        return float(robot_widths(camera, ground.reshape(-1, 3), across).min())

    for pad in (0.25, 0.0):
        fitted = _fitted(trace, config.camera, width, inner, bodies, pad)
        if (smallest := narrowest(fitted)) >= MIN_ROBOT_PX:
            return Framing.still(crop(fitted, 0, -top, width, inner + bottom))
    corners = np.concatenate([ground + offset for offset in _corner_offsets(scene.reach)], axis=0)
    at, used = follow_group(fitted, times, corners.transpose(1, 0, 2), MIN_ROBOT_PX / smallest, MARGIN)
    shows = f"video: all of the run at {width}x{height} px shows robots {smallest:.0f} px across"
    shows += f" (under {MIN_ROBOT_PX:.0f})"
    if used < MIN_GAIN:  # the group is as wide as the view: following would only move the picture
        still = crop(fitted, 0, -top, width, inner + bottom)
        wide = (
            "the group is too wide to show larger: a larger video.size or the follow camera shows them bigger"
        )
        return Framing(lambda t: still, f"{shows}, and {wide}")
    note = f"{shows}; the {config.camera} camera follows them at {smallest * used:.0f} px"
    return Framing(lambda t: crop(at(t), 0, -top, width, inner + bottom), note)


def _fitted(trace: Trace, camera: str, width: int, height: int, bodies: np.ndarray, pad: float) -> Camera:
    """The still camera of `camera` ("overview", "top") for width x height px that shows the run's
    paths, trails and events with `pad` m spare and every robot's `bodies` (N, 3) whole."""
    if camera == "top":
        return plan_view(bounds(np.concatenate([_box(trace, pad), bodies]), min_size=1.0), width, height)
    target, rig = fit(_box(trace, pad), *OBLIQUE, width, height, margin=MARGIN)
    content = _thinned(_extent(trace))
    content = np.concatenate([content, content + (0.0, 0.0, ROBOT_HEIGHT), bodies])
    return zoom(rig.camera(target, width, height), content, MARGIN)


def _corner_offsets(reach: list[tuple[float, float]]) -> list[np.ndarray]:
    """The offsets (robots, 1, 3) from each robot's ground point to each corner of its box (`reach`)."""
    radius, tall = np.array(reach).T
    signs = itertools.product((-1.0, 1.0), (-1.0, 1.0), (0.0, 1.0))
    return [np.stack([sx * radius, sy * radius, sz * tall], axis=-1)[:, None, :] for sx, sy, sz in signs]


class _Frames:
    """The frames of `trace`'s video at any simulated time, made in one process with `scene`: one
    camera and one Composer for every segment it renders (the Composer keeps its trails and floor
    for a camera that does not move, and redraws them when time goes back)."""

    def __init__(self, trace: Trace, config: VideoConfig, scene: ReplayScene):
        self.trace, self.size = trace, config.size
        self.camera_at = _camera_for(trace, config, scene)
        width, height = config.size
        self.composer = Composer(
            trace, scene, width, height, _box(trace), inset=config.inset, plan=config.camera == "top"
        )
        self._card: np.ndarray | None = None

    def __call__(self, t: float | None) -> np.ndarray:
        """The frame at simulated time t (s), or for None the end card of a run that ended early: RGB
        (height, width, 3) uint8."""
        if t is not None:
            return self.composer.frame(self.camera_at(t), t)
        if self._card is None:
            ended = ended_early(self.trace)
            assert ended is not None and self.trace.failure is not None  # asked only then
            end, word = ended
            card = self.composer.frame(self.camera_at(end), end)
            height = self.size[1]
            draw_end_card(card, f"{word} at {end:.2f} s", self.trace.failure, Text(cap_height(height) * 1.3),
                          Text(cap_height(height)))  # fmt: skip
            self._card = card
        return self._card


def _render_segments(
    trace: Trace, config: VideoConfig, segments: Iterable[tuple[range, Path]], frame_done: Callable[[], None]
) -> tuple[str, str | None]:
    """Render and encode each (frame range, mp4 path) in turn, in this process; returns the renderer used
    and the framing's note (None: the camera shows the whole run).

    A segment's ffmpeg finishes its file in the background while the next segment is rendered.
    """
    width, height = config.size
    simulated, _ = _timeline(trace, config.fps)
    finishing: H264Writer | None = None
    with ReplayScene(trace.scenario) as scene:
        frames_at = _Frames(trace, config, scene)
        try:
            for frames, path in segments:
                writer = H264Writer(path, width, height, config.fps, faststart=False)
                times = (index / config.fps if index < simulated else None for index in frames)
                try:
                    for t in times:
                        writer.write(frames_at(t))
                        frame_done()
                except BaseException:
                    writer.kill()
                    raise
                writer.finish_input()
                if finishing is not None:
                    finishing.wait()
                finishing = writer
        except BaseException:
            if finishing is not None:
                finishing.kill()
            raise
        if finishing is not None:
            finishing.wait()
        return scene.renderer, frames_at.camera_at.note


def render_gif(
    trace: Trace, out_path: str | Path, *, config: VideoConfig, progress: Progress | None = None
) -> dict:
    """Write a GIF of `trace` to `out_path`, atomically: the whole run in at most GIF_SECONDS (sped up
    when longer, the HUD still showing simulated time), at GIF_FPS, then the end card of a run that
    ended early; `config` as for `render_video` (its fps is not used). Returns `path`, `frames`,
    `size`, `fps`, `speed` (simulated s per s shown) and `wall_time_s`."""
    start = time.perf_counter()
    out_path = Path(out_path)
    _check(trace, config)  # fail early on a bad configuration
    end = simulated_time(trace, float(trace.scenario["duration"]))
    speed = max(1.0, end / GIF_SECONDS)
    times: list[float | None] = [i * speed / GIF_FPS for i in range(frame_count(end / speed, GIF_FPS))]
    times += [None] * (round(END_CARD_SECONDS * GIF_FPS) if trace.failure is not None else 0)
    counter = _Counter(len(times), progress)

    def write(path: Path) -> None:
        with ReplayScene(trace.scenario) as scene, GifWriter(path, *config.size, GIF_FPS) as writer:
            frames_at = _Frames(trace, config, scene)
            for t in times:
                writer.write(frames_at(t))
                counter.frame_done()

    out_path.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(out_path, write)
    return {
        "path": str(out_path),
        "frames": len(times),
        "size": list(config.size),
        "fps": GIF_FPS,
        "speed": speed,
        "wall_time_s": time.perf_counter() - start,
    }


def _worker(
    trace: Trace, config: VideoConfig, ranges: list[range], paths: list[Path], tasks, events, parent: int
) -> None:
    """A render process: takes segment indices from `tasks` until None, reports on `events`; it dies
    with its `parent` process, even one killed without a chance to clean up."""
    die_with(parent)
    try:
        segments = ((ranges[i], paths[i]) for i in iter(tasks.get, None))
        events.put(("done", _render_segments(trace, config, segments, lambda: events.put(("frame", None)))))
    except BaseException as exc:  # reported to the parent, which raises
        events.put(("error", f"{type(exc).__name__}: {exc}"))


def _render_in_processes(
    trace: Trace,
    config: VideoConfig,
    ranges: list[range],
    paths: list[Path],
    jobs: int,
    frame_done: Callable[[], None],
) -> tuple[str, str | None]:
    """Render the segments in `jobs` fresh processes (each its own PyBullet client); returns the renderer
    and the framing's note, as `_render_segments`."""
    context = multiprocessing.get_context("spawn")
    tasks, events = context.Queue(), context.Queue()
    for index in range(len(ranges)):
        tasks.put(index)
    for _ in range(jobs):
        tasks.put(None)
    workers = [
        context.Process(
            target=_worker, args=(trace, config, ranges, paths, tasks, events, os.getpid()), daemon=True
        )
        for _ in range(jobs)
    ]
    for worker in workers:
        worker.start()
    renderers: list[tuple[str, str | None]] = []
    try:
        while len(renderers) < jobs:
            try:
                kind, value = events.get(timeout=1.0)
            except queue.Empty:
                dead = [w.exitcode for w in workers if w.exitcode not in (None, 0)]
                if dead:
                    raise VideoError(f"a render process died (exit code {dead[0]})") from None
                continue
            if kind == "frame":
                frame_done()
            elif kind == "done":
                renderers.append(value)
            else:
                raise VideoError(f"a render process failed: {value}")
    finally:
        for worker in workers:
            if worker.is_alive() and len(renderers) < jobs:
                worker.terminate()
            worker.join()
    return "+".join(sorted({renderer for renderer, _ in renderers})), renderers[0][1]
