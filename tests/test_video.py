"""Videos: the camera projection, the overlays, the mp4 itself, re-rendering and parallel rendering.

Traces are made up (a robot spiralling onto a circle), so these tests exercise the video code alone
and stay fast; frames are small (160 x 120).
"""

from __future__ import annotations

import json
import math
import subprocess

import imageio_ffmpeg
import numpy as np
import pytest
from pydantic import ValidationError

from runner.assets import BUNDLED_URDF
from runner.render.camera import (
    OBLIQUE,
    TOP_DOWN,
    Rig,
    crop,
    fit,
    ground_point,
    look_at,
    perspective,
    plan_view,
    project,
)
from runner.render.compose import Composer
from runner.render.overlay import painted_robots
from runner.render.replay import TINY, ReplayScene
from runner.render.trails import Trails
from runner.render.video import VideoError, render_results_dir, render_video, video_camera
from runner.scenario.video_config import VideoConfig
from runner.sim.bullet import pybullet
from runner.trace.derived import CHI2_2D_95, covariance_ellipse, frame_count, pose_at
from runner.trace.record import COLUMNS, RobotTrace, Trace

SMALL = (160, 120)


def synthetic_trace(duration: float = 3.0, estimator: bool = False, events: tuple = ()) -> Trace:
    """One robot spiralling onto the unit circle at 10 Hz; with `estimator`, a drifting estimate and a
    growing covariance."""
    ticks = round(duration / 0.1)
    t = np.arange(ticks) * 0.1
    columns = COLUMNS + ("controller.g",)  # what the adaptive controller records (of it)
    data = np.zeros((ticks, len(columns)))

    def put(name, values):
        data[:, columns.index(name)] = values

    w = 2 * math.pi / 10
    radius = 1.0 + 0.4 * np.exp(-t)
    heading = w * t + math.pi / 2
    put("t", t)
    put("x_ref", np.cos(w * t))
    put("y_ref", np.sin(w * t))
    put("theta_ref", heading)
    put("x", radius * np.cos(w * t - 0.3))
    put("y", radius * np.sin(w * t - 0.3))
    put("theta", heading - 0.3)
    put("x_est", radius * np.cos(w * t - 0.3) + 0.02 * t)
    put("y_est", radius * np.sin(w * t - 0.3))
    put("theta_est", heading - 0.3)
    put("controller.g", 2.0 + 28.0 * np.exp(-t))
    put("z", 0.05)
    put("qz", np.sin((heading - 0.3) / 2))
    put("qw", np.cos((heading - 0.3) / 2))
    put("phi_l", 6.0 * t)
    put("phi_r", 6.5 * t)
    covariance = (1e-3 * (1 + t), 2e-4 * t, 5e-4 * (1 + t)) if estimator else (np.nan,) * 3
    for name, values in zip(("P_xx", "P_xy", "P_yy"), covariance, strict=True):
        put(name, values)
    robot = {
        "name": "robot",
        "color": [0.9, 0.45, 0.1],
        "urdf": str(BUNDLED_URDF),
        "left_wheel_joint": "left_wheel_joint",
        "right_wheel_joint": "right_wheel_joint",
        "path": {"type": "circle", "radius": 1.0},
        "controller": {"Ts": 0.1},
        "estimator": {"type": "ekf" if estimator else "truth"},
    }
    scenario = {"name": "synthetic", "duration": duration, "physics_hz": 240.0, "robots": [robot]}
    return Trace(scenario, (RobotTrace("robot", data, columns),), tuple(events))


def ffmpeg_info(path) -> str:
    """What ffmpeg says about a media file (its stderr)."""
    run = subprocess.run(
        [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(path)], capture_output=True
    )
    return run.stderr.decode()


def decode(path) -> tuple[dict, np.ndarray]:
    """The stream's metadata and all its frames, shape (frames, height, width, 3), uint8."""
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = reader.__next__()
    width, height = meta["size"]
    frames = [np.frombuffer(f, np.uint8).reshape(height, width, 3) for f in reader]
    return meta, np.stack(frames)


# --- the projection ---------------------------------------------------------------------------------


def test_matrices_match_pybullets_own():
    view = look_at((2.0, -3.0, 1.5), (0.2, 0.1, 0.0), (0, 0, 1))
    np.testing.assert_allclose(
        view.T.ravel(), pybullet.computeViewMatrix((2.0, -3.0, 1.5), (0.2, 0.1, 0.0), (0, 0, 1)), atol=1e-6
    )
    np.testing.assert_allclose(
        perspective(45, 4 / 3, 0.05, 50).T.ravel(),
        pybullet.computeProjectionMatrixFOV(45, 4 / 3, 0.05, 50),
        atol=1e-6,
    )


def test_projection_of_the_target_is_the_image_centre_and_points_behind_are_flagged():
    camera = Rig((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), 3.0).camera((1.0, 2.0, 0.0), 160, 120)
    points = [[1.0, 2.0, 0.0], [1.5, 2.0, 0.0], [1.0, 2.5, 0.0], [1.0, 2.0, 4.0]]
    pixels, in_front = project(camera.view, camera.projection, 160, 120, points)
    np.testing.assert_allclose(pixels[0], (79.5, 59.5))
    assert pixels[1, 0] > 79.5 and pixels[2, 1] < 59.5  # +x right, +y up in the top view
    assert in_front.tolist() == [True, True, True, False]


@pytest.mark.parametrize("view", ["oblique", "plan"])
def test_renderer_draws_a_world_point_at_its_projected_pixel_also_in_a_cropped_window(view):
    point = (0.7, -0.4, 0.03)
    if view == "plan":  # the orthographic plan view: PyBullet must draw with its depth row too
        camera = plan_view(np.array([[-0.5, -1.0, 0.0], [1.5, 1.0, 0.15]]), *SMALL)
    else:
        camera = Rig(OBLIQUE[0], OBLIQUE[1], 2.5).camera((0.3, 0.0, 0.0), *SMALL)
    (expected,), _ = camera.project([point])
    x0, y0 = int(expected[0]) - 10, int(expected[1]) - 8
    window = crop(camera, x0, y0, x0 + 24, y0 + 20, scale=2)
    with ReplayScene(synthetic_trace().scenario) as scene:
        c = scene.client
        shape = pybullet.createVisualShape(pybullet.GEOM_SPHERE, radius=0.02, physicsClientId=c)
        marker = pybullet.createMultiBody(baseVisualShapeIndex=shape, basePosition=point, physicsClientId=c)
        for cam, origin, scale in ((camera, (0, 0), 1), (window, (x0, y0), 2)):
            _, _, _, _, segmentation = pybullet.getCameraImage(
                cam.width, cam.height, cam.gl_view(), cam.gl_projection(), shadow=False,
                renderer=pybullet.ER_TINY_RENDERER, physicsClientId=c,
            )  # fmt: skip
            rows, cols = np.nonzero(np.asarray(segmentation).reshape(cam.height, cam.width) == marker)
            assert len(rows) > 3
            u, v = (
                (cols.mean() + 0.5) / scale - 0.5 + origin[0],
                (rows.mean() + 0.5) / scale - 0.5 + origin[1],
            )
            assert abs(u - expected[0]) <= 1.0 and abs(v - expected[1]) <= 1.0


def test_each_robot_body_takes_its_colour_and_its_wheels_stay_dark():
    trace = synthetic_trace()
    trace.scenario["robots"][0]["color"] = [0.1, 0.3, 0.9]
    camera = Rig(*TOP_DOWN, 0.8).camera((0.0, 0.0, 0.0), *SMALL)
    with ReplayScene(trace.scenario) as scene:
        scene.place([(np.array([0.0, 0.0, 0.05]), np.array([0.0, 0.0, 0.0, 1.0]))], [None])
        image = scene.photograph(camera).astype(int)
    robot = (image != 255).any(axis=2)
    blue = robot & (image[:, :, 2] > image[:, :, 0] + 60)
    dark = robot & (image.max(axis=2) < 60)
    orange = robot & (image[:, :, 0] > image[:, :, 2] + 60)
    assert blue.sum() > 0.5 * robot.sum() and dark.sum() > 20 and orange.sum() == 0


def test_plan_view_is_parallel_and_draws_robots_at_floor_scale():
    camera = plan_view(np.array([[-1.0, -1.0, 0.0], [1.0, 1.0, 0.15]]), *SMALL)
    (a, b, c, d), _ = camera.project([(0.5, 0.2, 0.0), (0.5, 0.2, 0.15), (-0.9, 0.8, 0.0), (-0.9, 0.8, 0.15)])
    np.testing.assert_allclose([a, c], [b, d], atol=1e-9)  # height does not move a point: a plan
    trace = synthetic_trace()
    with ReplayScene(trace.scenario) as scene:
        sizes = []
        for x in (-0.7, 0.7):  # the same robot at the centre and near the edge: the same size
            scene.place([(np.array([x, 0.0, 0.05]), np.array([0.0, 0.0, 0.0, 1.0]))], [None])
            image = scene.photograph(camera).astype(int)
            sizes.append(int((image.min(axis=2) < 200).sum()))
    assert sizes[0] > 100 and abs(sizes[0] - sizes[1]) <= 0.05 * sizes[0]


def test_ground_point_finds_the_ground_under_a_pixel_in_every_projection():
    plan = plan_view(np.array([[-1.0, -1.0, 0.0], [1.0, 1.0, 0.15]]), *SMALL)
    oblique = Rig(OBLIQUE[0], OBLIQUE[1], 2.5).camera((0.3, 0.0, 0.0), *SMALL)
    for camera in (plan, oblique):
        for point in ((0.2, -0.3, 0.0), (-0.6, 0.5, 0.0)):
            (pixel,), _ = camera.project([point])
            np.testing.assert_allclose(ground_point(camera, *pixel), point, atol=1e-9)
    assert ground_point(Rig(*TOP_DOWN, 2.0).camera((0.0, 0.0, -5.0), *SMALL), 80, 60) is None  # behind


def test_fit_keeps_the_box_inside_the_image():
    box = np.array([[-2.0, -1.0, 0.0], [3.0, 1.5, 0.15]])
    for direction, up in (OBLIQUE, TOP_DOWN):
        target, rig = fit(box, direction, up, 320, 240, margin=0.05)
        camera = rig.camera(target, 320, 240)
        corners = [[x, y, z] for x in box[:, 0] for y in box[:, 1] for z in box[:, 2]]
        pixels, in_front = camera.project(corners)
        assert in_front.all()
        assert (pixels >= 0).all() and (pixels[:, 0] < 320).all() and (pixels[:, 1] < 240).all()
        # and it is tight: some corner reaches the margin
        ndc = np.abs((pixels + 0.5) / (np.array([320, 240]) / 2) - 1)
        assert ndc.max() == pytest.approx(0.95, abs=1e-3)


# --- overlays and the trace views ---------------------------------------------------------------------


def test_trail_is_drawn_at_its_projected_pixel():
    trace = synthetic_trace(duration=1.0)
    data = trace.robots[0].data.copy()
    for name, value in (("x", 0.7), ("y", -0.4)):
        data[:, COLUMNS.index(name)] = value  # the whole trail sits on one world point
    trace = Trace(trace.scenario, (RobotTrace("robot", data, trace.robots[0].columns),))
    camera = Rig(OBLIQUE[0], OBLIQUE[1], 2.5).camera((0.0, 0.0, 0.0), 320, 240)
    trails = Trails(painted_robots(trace), 3)
    frame = trails.image(lambda cam: np.zeros((240, 320, 3), np.uint8), camera, 0.5)
    (expected,), _ = camera.project([[0.7, -0.4, 0.0]])
    rows, cols = np.nonzero(frame.any(axis=2))
    weights = frame.max(axis=2)[rows, cols].astype(float)
    assert len(rows) > 3
    assert abs(np.average(cols, weights=weights) - expected[0]) <= 1.0
    assert abs(np.average(rows, weights=weights) - expected[1]) <= 1.0


def test_trails_drawn_incrementally_equal_trails_drawn_at_once():
    trace = synthetic_trace(duration=8.0, estimator=True)
    camera = Rig(*TOP_DOWN, 4.0).camera((0.0, 0.0, 0.0), *SMALL)
    floor = lambda cam: np.full((SMALL[1], SMALL[0], 3), 200, np.uint8)  # noqa: E731
    stepped = Trails(painted_robots(trace), 2)
    for t in np.arange(0.0, 7.0, 0.3):
        stepped.image(floor, camera, t)
    at_once = Trails(painted_robots(trace), 2).image(floor, camera, 7.05)
    np.testing.assert_array_equal(stepped.image(floor, camera, 7.05), at_once)


def test_covariance_ellipse_has_the_95_percent_axes():
    outline = covariance_ellipse((1.0, 2.0), 0.04, 0.0, 0.01)
    offsets = outline - (1.0, 2.0)
    assert np.abs(offsets[:, 0]).max() == pytest.approx(0.2 * math.sqrt(CHI2_2D_95), rel=1e-3)
    assert np.abs(offsets[:, 1]).max() == pytest.approx(0.1 * math.sqrt(CHI2_2D_95), rel=1e-2)
    assert covariance_ellipse((0, 0), np.nan, 0.0, 0.01) is None
    assert covariance_ellipse((0, 0), 0.01, 0.05, 0.01) is None  # not positive semi-definite


def test_estimator_overlays_change_the_picture_and_event_labels_show_for_a_while():
    event = {
        "t": 1.0,
        "robot": "robot",
        "kind": "motor",
        "phase": "start",
        "label": "motor",
        "x": 0.3,
        "y": -0.2,
    }
    plain = synthetic_trace()
    rich = synthetic_trace(estimator=True, events=(event,))
    camera = Rig(*TOP_DOWN, 4.0).camera((0.0, 0.0, 0.0), 320, 240)
    box = np.array([[-1.5, -1.5, 0.0], [1.5, 1.5, 0.15]])
    frames = {}
    for name, trace in (("plain", plain), ("rich", rich)):
        with ReplayScene(trace.scenario) as scene:
            frames[name] = Composer(trace, scene, 320, 240, box, inset=True, plan=False).frame(camera, 1.5)
    assert (frames["rich"] != frames["plain"]).any(axis=2).sum() > 50
    overlays = {}
    for name, trace in (("with", rich), ("without", synthetic_trace(estimator=True))):
        with ReplayScene(trace.scenario) as scene:
            overlays[name] = Composer(trace, scene, 320, 240, box, inset=False, plan=False).overlay
    labels = {}
    for t in (0.9, 1.5, 2.6):
        drawn = {name: np.zeros((240, 320, 3), np.uint8) for name in overlays}
        for name, overlay in overlays.items():
            overlay.draw_over(drawn[name], camera, t)
        labels[t] = drawn["with"] != drawn["without"]  # the event's label alone
    assert not labels[0.9].any() and labels[1.5].any() and not labels[2.6].any()  # shown for 1.5 s


def test_poses_are_interpolated_between_ticks():
    robot = synthetic_trace().robots[0]
    position, quaternion = pose_at(robot, 0.25)
    np.testing.assert_allclose(position[:2], (robot["x"][2:4].mean(), robot["y"][2:4].mean()))
    assert np.linalg.norm(quaternion) == pytest.approx(1.0)
    np.testing.assert_allclose(pose_at(robot, 99.0)[0][:2], (robot["x"][-1], robot["y"][-1]))
    assert frame_count(25.0, 30.0) == 750 and frame_count(3.33, 30.0) == 99


# --- the configuration ----------------------------------------------------------------------------------


def test_config_checks_sizes_and_accepts_wxh():
    assert VideoConfig(size="320x240").size == (320, 240)
    for bad in ((641, 480), (8, 8), "640by480", (10000, 480)):
        with pytest.raises(ValidationError):
            VideoConfig(size=bad)
    with pytest.raises(ValidationError):
        VideoConfig(colour="red")
    with pytest.raises(ValidationError):
        VideoConfig(jobs=-1)


def test_follow_of_an_unknown_robot_is_an_error(tmp_path):
    with pytest.raises(VideoError, match="no robot named 'ghost'"):
        render_video(
            synthetic_trace(), tmp_path / "x.mp4", config=VideoConfig(camera="follow", follow="ghost")
        )
    assert list(tmp_path.iterdir()) == []


# --- the mp4 ------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def first_render(tmp_path_factory):
    """A 3 s video at 160 x 120 rendered from trace.npz's trace, with its info and progress calls."""
    folder = tmp_path_factory.mktemp("synthetic")
    trace = synthetic_trace(estimator=True)
    trace.save_npz(folder / "trace.npz")
    calls = []
    config = VideoConfig(size=SMALL, inset=True)
    info = render_video(
        trace, folder / "first.mp4", config=config, progress=lambda d, n: calls.append((d, n))
    )
    return folder, config, info, calls


def test_video_is_h264_of_the_configured_size_and_length(first_render):
    folder, _, info, calls = first_render
    meta, frames = decode(folder / "first.mp4")
    assert meta["codec"].startswith("h264") and meta["size"] == SMALL
    assert frames.shape == (90, SMALL[1], SMALL[0], 3) == (info["frames"], SMALL[1], SMALL[0], 3)
    assert info["renderer"] == TINY and info["segments"] == 2
    described = ffmpeg_info(folder / "first.mp4")
    assert "h264 (High)" in described and "Duration: 00:00:03.00" in described
    assert "yuv420p(tv, bt709, progressive)" in described  # matrix, primaries, transfer: all BT.709
    assert calls[0] == (0, 90) and calls[-1] == (90, 90) and len(calls) == 91
    assert sorted(p.name for p in folder.iterdir()) == ["first.mp4", "trace.npz"]  # no leftovers


def test_frames_change_over_time(first_render):
    folder, _, _, _ = first_render
    _, frames = decode(folder / "first.mp4")
    changes = np.abs(np.diff(frames.astype(np.int16), axis=0)).mean(axis=(1, 2, 3))
    assert (changes > 0.05).mean() > 0.9


def test_rerender_from_the_results_folder_gives_the_same_frames(first_render):
    folder, config, _, _ = first_render
    assert render_results_dir(folder, config) == folder / "synthetic.overview.160x120.mp4"
    np.testing.assert_array_equal(
        decode(folder / "first.mp4")[1], decode(folder / "synthetic.overview.160x120.mp4")[1]
    )


def test_parallel_render_gives_the_same_frames(first_render, tmp_path):
    folder, config, _, _ = first_render
    trace = Trace.load_npz(folder / "trace.npz")
    info = render_video(trace, tmp_path / "parallel.mp4", config=config.model_copy(update={"jobs": 2}))
    assert info["jobs"] == 2
    np.testing.assert_array_equal(decode(folder / "first.mp4")[1], decode(tmp_path / "parallel.mp4")[1])


def test_results_folder_without_a_trace_is_an_error(tmp_path):
    with pytest.raises(VideoError, match="trace.npz"):
        render_results_dir(tmp_path, VideoConfig())


def test_follow_and_top_cameras_render(tmp_path):
    trace = synthetic_trace(duration=1.0)
    for camera in ("follow", "top"):
        info = render_video(trace, tmp_path / f"{camera}.mp4", config=VideoConfig(size=SMALL, camera=camera))
        _, frames = decode(tmp_path / f"{camera}.mp4")
        assert len(frames) == info["frames"] == 30


def test_cli_writes_video_and_figures_and_no_video_writes_none(tmp_path, capsys):
    from runner.cli import main

    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(
        "duration: 2\nvideo: {size: [160, 120], fps: 10, jobs: 1}\n"
        "robot: {initial_pose: {x: 1.2, y: 0, theta: 1.57}}\npath: {type: circle, radius: 1.0, period: 20}\n"
    )
    assert main([str(scenario), "--out", str(tmp_path / "a")]) == 0
    folder = tmp_path / "a" / "tiny"
    assert (folder / "tiny.mp4").stat().st_size > 0
    assert {"trajectory.png", "gain.png", "error_x.png"} <= {p.name for p in folder.iterdir()}
    first = (folder / "tiny.mp4").read_bytes()
    assert main(["render", str(folder), "--fps", "10"]) == 0  # the same settings: the same frames
    assert (folder / "tiny.mp4").read_bytes() == first  # the run's own video is left alone
    np.testing.assert_array_equal(
        decode(folder / "tiny.mp4")[1], decode(folder / "tiny.overview.160x120.mp4")[1]
    )
    assert main(["render", str(folder), "--follow", "robot", "--output", "mine.mp4"]) == 0
    renders = json.loads((folder / "run.json").read_text())["renders"]
    assert [(r["path"], r["camera"], r["follow"]) for r in renders] == [
        ("tiny.overview.160x120.mp4", "overview", None),
        ("mine.mp4", "follow", "robot"),
    ]
    assert renders[1]["frames"] == 20 and (folder / "mine.mp4").stat().st_size > 0
    assert "the overview camera follows them" in capsys.readouterr().err  # the run's framing note
    assert main(["render", str(folder), "--video-size", "65x48"]) == 2  # odd: refused in one line
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"{folder}: cannot render: video.size: width and height must be even for H.264 in yuv420p "
                   "(got 65x48)"]  # fmt: skip
    assert main([str(scenario), "--out", str(tmp_path / "b"), "--no-video", "--no-figures"]) == 0
    assert not list((tmp_path / "b" / "tiny").glob("*.mp4")) and not list(
        (tmp_path / "b" / "tiny").glob("*.png")
    )


def test_a_zone_is_drawn_strongly_only_while_it_acts_in_every_segment(tmp_path):
    def event(t, phase):
        label = "friction 0.02/0.006" + (" ends" if phase == "end" else "")
        return {"t": t, "robot": "robot", "kind": "friction_patch", "phase": phase, "label": label,
                "x": 0.1, "y": 0.0}  # fmt: skip

    trace = synthetic_trace(events=(event(1.0, "start"), event(2.2, "end")))
    patch = {"center": [0.0, 0.0], "size": [0.5, 0.5]}  # inside the circle: no trail crosses it
    trace.scenario["disturbances"] = [
        {"type": "friction_patch", "zone": patch, "longitudinal_friction": 0.02, "lateral_friction": 0.006}
    ]
    config = VideoConfig(size=(320, 240), jobs=2)  # 2 s segments: the window spans two, in two processes
    render_video(trace, tmp_path / "zone.mp4", config=config)
    _, frames = decode(tmp_path / "zone.mp4")
    camera = video_camera(trace, config)  # at 320x240 it follows the robot: the patch's pixel moves

    def centre(frame: int) -> np.ndarray:
        ((u, v),), _ = camera(frame / config.fps).project([(0.0, 0.0, 0.0)])
        return frames[frame, round(v) - 1 : round(v) + 2, round(u) - 1 : round(u) + 2].mean(axis=(0, 1))

    before, during, after = centre(15), [centre(45), centre(62)], centre(80)  # t = 0.5, 1.5, 2.07, 2.67 s
    assert np.abs(before - after).max() < 4  # not acting: the plain floor inside the outline
    for colour in during:
        assert np.abs(colour - before).max() > 20 and colour[2] > colour[0] + 10  # filled, bluish
