"""The default framing (issue 22, item 5): every robot whole in the frame at every recorded time and
at least MIN_ROBOT_PX across; where the whole run cannot be shown so, the camera follows the group at
the largest size that keeps it whole, and says so in one line."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from test_panels import fleet

from runner.render.camera import MIN_ROBOT_PX, TOP_DOWN, Rig, follow_group, plan_view, robot_widths
from runner.render.compose import panel_bands
from runner.render.replay import ReplayScene
from runner.render.video import video_camera
from runner.scenario.load import load_scenarios
from runner.scenario.video_config import VideoConfig
from runner.trace.record import COLUMNS, RobotTrace, Trace

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted(p for p in ROOT.glob("scenarios/**/*.yaml") if not p.name.startswith("_"))


def on_reference(path: Path) -> Trace:
    """The first variant of a scenario file as a Trace whose robots ride their references exactly, at
    their control rates, for its whole duration: its geometry without a simulation."""
    scenario = load_scenarios(path)[0]
    robots = []
    for robot in scenario.robots:
        t = np.arange(0.0, scenario.duration + 1e-9, robot.controller.Ts)
        data = np.zeros((len(t), len(COLUMNS)))
        refs = [robot.path.reference(float(s), robot.speed_profile) for s in t]
        pose = {name: np.array([getattr(r, name) for r in refs]) for name in ("x", "y", "theta")}
        half = pose["theta"] / 2.0
        columns = {"t": t, "z": np.full(len(t), 0.05), "qz": np.sin(half), "qw": np.cos(half),
                   "P_xx": np.nan, "P_xy": np.nan, "P_yy": np.nan}  # fmt: skip
        for name, values in pose.items():
            columns |= {name: values, f"{name}_ref": values, f"{name}_est": values}
        for name, values in columns.items():
            data[:, COLUMNS.index(name)] = values
        robots.append(RobotTrace(robot.name, data, COLUMNS))
    return Trace(scenario.model_dump(mode="json"), tuple(robots), ())


def check_framing(trace: Trace, config: VideoConfig) -> tuple[float, str | None]:
    """Assert every robot whole inside the rows the panels leave at every recorded time; return the
    narrowest any robot looks (px) and the framing's note."""
    width, height = config.size
    framing = video_camera(trace, config)
    top, bottom = panel_bands(trace, width, height)
    with ReplayScene(trace.scenario) as scene:
        reach, across = scene.reach, scene.across
    narrowest = math.inf
    for robot, (radius, tall), wide in zip(trace.robots, reach, across, strict=True):
        offsets = np.array(list(itertools.product((-radius, radius), (-radius, radius), (0.0, tall))))
        for t, x, y in zip(robot["t"], robot["x"], robot["y"], strict=True):
            camera = framing(float(t))
            pixels, in_front = camera.project(offsets + (x, y, 0.0))
            assert in_front.all()
            assert (pixels[:, 0] >= -0.5).all() and (pixels[:, 0] <= width - 0.5).all(), (robot.name, t)
            assert (pixels[:, 1] >= top - 0.5).all() and (pixels[:, 1] <= height - bottom - 0.5).all()
            narrowest = min(narrowest, float(robot_widths(camera, [(x, y, 0.0)], [wide])[0]))
    return narrowest, framing.note


@pytest.mark.parametrize("camera", ["overview", "top"])
@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_scenarios_show_every_robot_whole_and_30_px_or_say_why(path, camera):
    trace = on_reference(path)
    config = VideoConfig(size=tuple(trace.scenario["video"]["size"]), camera=camera)
    narrowest, note = check_framing(trace, config)
    assert_noted(narrowest, note, camera)
    assert narrowest >= 0.8 * MIN_ROBOT_PX  # the shipped ones come close: the HUD leaves them room


def assert_noted(narrowest: float, note: str | None, camera: str) -> None:
    """Robots at least MIN_ROBOT_PX across, or the note that says how large the followed group is."""
    if note is None:
        assert narrowest >= MIN_ROBOT_PX - 1e-6
    elif "too wide to show larger" in note:  # still: following would not make them larger
        assert "\n" not in note and f"shows robots {narrowest:.0f} px across" in note
    else:  # the group at its widest does not fit at 30 px: as large as it does, said in one line
        assert "\n" not in note and f"{camera} camera follows them at {narrowest:.0f} px" in note


@pytest.mark.parametrize("camera", ["overview", "top"])
@pytest.mark.parametrize("robots", [1, 3])
def test_a_large_scene_is_followed_with_robots_30_px_across_when_the_group_fits(camera, robots):
    trace = fleet(robots, scale=6.0)  # circles 17 m across and more, the robots side by side
    narrowest, note = check_framing(trace, VideoConfig(size=(640, 480), camera=camera))
    assert note is not None and note.startswith("video: all of the run at 640x480 px shows robots")
    assert_noted(narrowest, note, camera)
    if robots == 1:  # one robot always fits
        assert narrowest >= MIN_ROBOT_PX - 1e-6


@pytest.mark.parametrize("camera", ["overview", "top"])
def test_a_fleet_too_wide_to_show_larger_is_framed_still_and_says_so(camera):
    """100 robots on a grid 27 m wide: following could not make them larger, only move the picture
    (and redraw the floor and trails every frame)."""
    from test_fleet_render import fleet as grid

    trace = grid(100)
    config = VideoConfig(size=(640, 480), camera=camera)
    framing = video_camera(trace, config)
    assert framing.note is not None and "too wide to show larger" in framing.note
    assert framing(0.0) is framing(2.0)  # one camera: the floor and trails are drawn once
    narrowest, note = check_framing(trace, config)
    assert_noted(narrowest, note, camera)


def test_a_small_scene_is_framed_whole_and_still():
    trace = fleet(1)
    framing = video_camera(trace, VideoConfig(size=(1280, 720), camera="top"))
    assert framing.note is None and np.array_equal(framing(0.0).projection, framing(2.0).projection)
    assert check_framing(trace, VideoConfig(size=(1280, 720), camera="top"))[0] >= MIN_ROBOT_PX


def test_robot_width_is_its_size_times_the_scale_in_plan_and_shrinks_with_distance():
    plan = plan_view(np.array([[-2.0, -1.5, 0.0], [2.0, 1.5, 0.1]]), 640, 480, margin=0.0)
    assert robot_widths(plan, [(1.0, 1.0, 0.0)], [0.25])[0] == pytest.approx(0.25 * 640 / 4.0)
    oblique = Rig((0.0, -0.6, 0.8), (0.0, 0.0, 1.0), 5.0).camera((0.0, 0.0, 0.0), 640, 480)
    near, far = robot_widths(oblique, [(0.0, -1.0, 0.0), (0.0, 1.0, 0.0)], [0.3, 0.3])
    assert near > far > 0
    assert TOP_DOWN[1] == (0.0, 1.0, 0.0)  # plan images have +y up: widths run along x


def test_following_pans_only_as_far_as_it_must_and_zooms_only_as_far_as_the_group_fits():
    camera = plan_view(np.array([[-10.0, -7.5, 0.0], [10.0, 7.5, 0.1]]), 640, 480, margin=0.0)  # 32 px/m
    times = np.arange(11.0)
    still = np.zeros((11, 1, 3))  # a point at rest: the window never moves
    at, used = follow_group(camera, times, still, 2.0, 0.1)
    assert used == 2.0 and np.allclose(at(0.0).projection, at(10.0).projection)
    moving = np.stack([np.stack([np.full(11, -1.0), np.zeros(11), np.zeros(11)], -1),
                       np.stack([times - 1.0, np.zeros(11), np.zeros(11)], -1)], axis=1)  # fmt: skip
    at, used = follow_group(camera, times, moving, 10.0, 0.1)
    widest = 10.0 * 32.0 + 1.0  # px at t = 10 s, with the pixels' edges
    assert used == pytest.approx(0.9 * 640 / widest)  # the group at its widest fills the window
    for t, points in zip(times, moving, strict=True):
        pixels, _ = at(float(t)).project(points)
        assert (pixels[:, 0] >= 0.05 * 640 - 1e-6).all() and (pixels[:, 0] <= 640 - 0.05 * 640).all()


def test_a_following_camera_eases_into_its_pan_and_keeps_the_robot_in_view():
    """A robot at rest for 5 s, then driving off at 1 m/s: the window picks up speed over a second or
    so instead of jumping to the robot's speed between two frames."""
    camera = plan_view(np.array([[-10.0, -7.5, 0.0], [10.0, 7.5, 0.1]]), 640, 480, margin=0.0)
    times = np.arange(0.0, 15.0, 0.02)
    x = np.where(times < 5.0, -8.0, times - 13.0)
    robot = np.stack([np.stack([x, np.zeros_like(x), np.zeros_like(x)], -1)], axis=1)
    at, used = follow_group(camera, times, robot, 4.0, 0.1)
    assert used == 4.0
    fixed = np.array([[0.0, 0.0, 0.0]])  # a point of the floor: how far the picture has panned
    pan = np.array([at(float(t)).project(fixed)[0][0, 0] for t in times])
    speed = np.diff(pan) / 0.02  # px/s
    robot_speed = 32.0 * 4.0  # px/s through the window
    assert np.abs(speed).max() == pytest.approx(robot_speed, rel=0.05)  # it keeps up
    assert np.abs(np.diff(speed)).max() < 0.1 * robot_speed  # but gets there over more than 10 frames
    for t, points in zip(times, robot, strict=True):
        pixels, _ = at(float(t)).project(points)
        assert 0.0 <= pixels[0, 0] <= 640.0
