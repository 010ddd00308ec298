"""Fleets in videos (issue 22, item 9): a robot too small for its mesh to show more is drawn as a
sprite where the mesh would be, a fleet's frame makes no PyBullet render call, and every robot is
sampled at once exactly as robot by robot."""

from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np
import pytest
from test_video import synthetic_trace

from runner.render import replay
from runner.render.camera import OBLIQUE, TOP_DOWN, Rig, plan_view
from runner.render.compose import Composer
from runner.render.draw import fill_all
from runner.render.replay import ReplayScene
from runner.render.timeline import Timeline
from runner.sim.bullet import pybullet
from runner.trace.derived import interpolate, pose_at
from runner.trace.record import RobotTrace, Trace

SPACING = 3.0  # m between the robots of a fleet


def fleet(robots: int) -> Trace:
    """`robots` copies of the synthetic run, SPACING apart on a square grid."""
    trace = synthetic_trace()
    record, spec = trace.robots[0], trace.scenario["robots"][0]
    side = math.ceil(math.sqrt(robots))
    records, specs = [], []
    for i in range(robots):
        data = record.data.copy()
        for axis, columns in enumerate((("x", "x_ref", "x_est"), ("y", "y_ref", "y_est"))):
            for column in columns:
                data[:, record.columns.index(column)] += SPACING * (i % side if axis == 0 else i // side)
        records.append(RobotTrace(f"robot{i:03d}", data, record.columns))
        specs.append({**spec, "name": f"robot{i:03d}"})
    return dataclasses.replace(trace, scenario={**trace.scenario, "robots": specs}, robots=tuple(records))


def silhouette(image: np.ndarray) -> np.ndarray:
    """Where a robot was drawn on white (its contact shadow, barely grey, left out)."""
    return image.min(axis=2) < 200


@pytest.mark.parametrize("view", ["oblique", "top"])
@pytest.mark.parametrize("heading", [0.0, 0.7, 2.5])
def test_a_sprite_lands_where_the_mesh_is_in_its_colours(view, heading):
    trace = synthetic_trace()
    rig = OBLIQUE if view == "oblique" else TOP_DOWN
    with ReplayScene(trace.scenario) as scene:
        pose = (
            np.array([0.3, -0.2, 0.05]),
            np.array([0.0, 0.0, math.sin(heading / 2), math.cos(heading / 2)]),
        )
        scene.place([pose], [None])
        for distance in (1.5, 5.0):  # about 110 and 30 px across
            camera = Rig(*rig, distance).camera((0.0, 0.0, 0.0), 320, 240)
            mesh, sprite = (scene.photograph(camera, sprite_below=size) for size in (0, 1e9))
            a, b = silhouette(mesh), silhouette(sprite)
            centres = [np.argwhere(m).mean(axis=0) for m in (a, b)]
            assert np.abs(centres[0] - centres[1]).max() <= 3.0  # px
            assert (a & b).sum() / (a | b).sum() > 0.75
            orange = [
                ((image[:, :, 0] > image[:, :, 2] + 60) & m).sum() / m.sum()
                for image, m in ((mesh, a), (sprite, b))
            ]
            assert (
                orange[0] > 0.4 and abs(orange[1] - orange[0]) <= 0.15
            )  # as much of it in the robot's colour


@pytest.mark.parametrize("heading", [0.3, 2.0, -2.6])
def test_a_sprite_points_where_the_mesh_points(heading):
    """Its dark nose sits ahead of its centre in the picture, along its heading, as the mesh's does."""
    trace = synthetic_trace()
    camera = Rig(*TOP_DOWN, 3.0).camera((0.0, 0.0, 0.0), 320, 240)  # about 40 px across: a sprite
    with ReplayScene(trace.scenario) as scene:
        quaternion = np.array([0.0, 0.0, math.sin(heading / 2), math.cos(heading / 2)])
        scene.place([(np.array([0.0, 0.0, 0.05]), quaternion)], [None])
        for size in (0, 1e9):
            image = scene.photograph(camera, sprite_below=size)
            robot = silhouette(image)
            inside = cv2.erode(robot.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)  # no outline
            nose = inside & (image.max(axis=2) < 70)
            (row, column), (nose_row, nose_column) = (
                np.argwhere(robot).mean(axis=0),
                np.argwhere(nose).mean(axis=0),
            )
            pointing = math.atan2(-(nose_row - row), nose_column - column)  # image rows run down
            assert nose.sum() >= 4 and abs(math.remainder(pointing - heading, 2 * math.pi)) < 0.35


def test_a_frame_of_a_hundred_robots_shows_a_hundred_outlined_robots_without_a_render_call(monkeypatch):
    trace = fleet(100)
    camera = plan_view(np.array([[-1.5, -1.5, 0.0], [28.5, 28.5, 0.15]]), 640, 480)
    with ReplayScene(trace.scenario) as scene:
        scene.place([pose_at(r, 1.0) for r in trace.robots], [None] * 100)

        def refused(*args, **kwargs):
            raise AssertionError("a fleet's frame asked PyBullet for a picture")

        monkeypatch.setattr(pybullet, "getCameraImage", refused)
        image = scene.photograph(camera)
    count, robots = cv2.connectedComponents(silhouette(image).astype(np.uint8))
    assert count - 1 == 100
    square = np.ones((3, 3), np.uint8)
    darkest = cv2.erode((image.astype(np.float32) @ np.array([0.299, 0.587, 0.114], np.float32)), square)
    orange = image[:, :, 0].astype(int) > image[:, :, 2].astype(int) + 60
    for robot in range(1, count):
        drawn = robots == robot
        rim = drawn & ~cv2.erode(drawn.astype(np.uint8), square).astype(bool)
        assert (orange & drawn).sum() > 10  # in its colour
        assert (darkest[rim] < 100).mean() > 0.95  # and outlined: a dark pixel beside each of its edge's


def test_a_robot_as_large_as_its_mesh_shows_is_still_rendered(monkeypatch):
    trace = synthetic_trace()
    camera = Rig(*OBLIQUE, 1.5).camera((0.0, 0.0, 0.0), 320, 240)
    calls = []
    original = pybullet.getCameraImage
    monkeypatch.setattr(pybullet, "getCameraImage", lambda *a, **k: calls.append(1) or original(*a, **k))
    with ReplayScene(trace.scenario) as scene:
        scene.place([(np.array([0.0, 0.0, 0.05]), np.array([0.0, 0.0, 0.0, 1.0]))], [None])
        scene.photograph(camera)
    assert calls  # over replay.SPRITE_BELOW px across: its mesh
    assert replay.SPRITE_BELOW >= 30


def test_every_robot_at_once_is_what_each_robot_alone_gives():
    trace = fleet(3)
    slow = dataclasses.replace(trace.robots[2], data=trace.robots[2].data[::2])  # other ticks
    short = dataclasses.replace(trace.robots[1], data=trace.robots[1].data[:7])  # fewer ticks
    robots = [trace.robots[0], short, slow]
    for timeline in (Timeline(robots), Timeline(trace.robots)):
        for t in (-1.0, 0.0, 0.05, 0.61, 1.23, 2.9, 5.0):
            positions, quaternions = timeline.poses(t)
            names = ("x_ref", "y_ref", "theta_est")
            for i, robot in enumerate(timeline.robots):
                position, quaternion = pose_at(robot, t)
                np.testing.assert_allclose(positions[i], position, rtol=0, atol=1e-12)
                np.testing.assert_allclose(quaternions[i], quaternion, rtol=0, atol=1e-12)
                np.testing.assert_allclose(timeline.at(t, names)[i], interpolate(robot, t, names), atol=1e-12)
                last = max(0, int(np.searchsorted(robot["t"], t, side="right")) - 1)
                assert timeline.last_ticks(t)[i] == last


def test_overlapping_polygons_are_blended_once_without_a_hole():
    frame = np.full((40, 40, 3), 200, np.uint8)
    square = np.array([[5.0, 5.0], [25.0, 5.0], [25.0, 25.0], [5.0, 25.0]])
    fill_all(frame, [square, square + 8.0], (0, 0, 0), 0.5)
    assert frame[15, 15, 0] == frame[20, 20, 0] == frame[30, 30, 0] == 100  # overlap, and each alone
    assert frame[2, 2, 0] == 200


def test_the_reference_marker_of_a_small_robot_rings_it_and_hides_none_of_it():
    trace = fleet(100)
    robots = []
    for robot in trace.robots:  # every robot exactly on its reference: its marker lies on its body
        data = robot.data.copy()
        for ref, true in (("x_ref", "x"), ("y_ref", "y")):
            data[:, robot.columns.index(ref)] = data[:, robot.columns.index(true)]
        robots.append(dataclasses.replace(robot, data=data))
    trace = dataclasses.replace(trace, robots=tuple(robots))
    box = np.array([[-1.5, -1.5, 0.0], [28.5, 28.5, 0.15]])
    camera = plan_view(box, 640, 480)
    with ReplayScene(trace.scenario) as scene:
        composer = Composer(trace, scene, 640, 480, box, inset=False, plan=True)
        composer.frame(camera, 2.0)  # places the robots
        bodies = scene.photograph(camera, (255, 255, 255))
        frame = bodies.copy()
        composer.overlay.draw_over(frame, camera, 2.0, scene.sizes(camera))
    unchanged = (np.abs(frame.astype(int) - bodies).max(axis=2) <= 8) & silhouette(bodies)
    _, drawn = cv2.connectedComponents(silhouette(bodies).astype(np.uint8))
    for robot in range(1, 101):
        body = drawn == robot
        assert unchanged[body].mean() >= 0.9  # the body, nose and wheels still show as drawn
