"""Replaying a Trace in PyBullet for the camera: the recorded robots, teleported to recorded poses.

A `ReplayScene` owns its own World (one DIRECT client, so it never disturbs a simulation) and renders
with the EGL plugin when it loads (software or hardware OpenGL, much faster at video sizes) and with
PyBullet's TinyRenderer otherwise. The EGL plugin writes banners to the process's stdout and stderr
from C; they are silenced, so the library prints nothing.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
from pathlib import Path

import numpy as np

from runner.core.geometry import Pose
from runner.render.camera import Camera
from runner.sim.bullet import pybullet
from runner.sim.world import World

EGL, TINY = "egl", "tiny"


@contextlib.contextmanager
def silenced():
    """Send what C code writes to file descriptors 1 and 2 to /dev/null meanwhile."""
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)


def _urdf(robot: dict) -> str:
    """The robot's URDF file (a loaded results folder names its own copy in robots/), which must exist."""
    if not Path(robot["urdf"]).is_file():
        raise FileNotFoundError(f"{robot['urdf']}: no such file (the robot model of this trace)")
    return robot["urdf"]


class ReplayScene:
    """The robots of a scenario (its plain-dict form, as a Trace holds it) in a fresh World.

    `renderer` is "egl" or "tiny", whichever was loaded. Shadows are drawn with EGL only (with the
    TinyRenderer they cost about 1.5x the frame time).
    """

    def __init__(self, scenario: dict, prefer_egl: bool = True):
        self.world = World(scenario.get("physics_hz", 240.0), ground=False)
        self.client = self.world.client
        self._egl_plugin = -1
        try:
            if prefer_egl:
                self._egl_plugin = self._load_egl()
            self.world.add_ground()  # after the plugin, which draws only what is loaded after it
            self._robots = [
                self.world.add_robot(
                    _urdf(r), Pose(0.0, 0.0, 0.0), r["left_wheel_joint"], r["right_wheel_joint"]
                )
                for r in scenario["robots"]
            ]
        except BaseException:
            self.close()
            raise
        self.renderer = EGL if self._egl_plugin >= 0 else TINY
        self._shadow = self.renderer == EGL
        self._warm_sizes: set[tuple[int, int]] = set()

    def _load_egl(self) -> int:
        spec = importlib.util.find_spec("eglRenderer")
        if spec is None or spec.origin is None:
            return -1
        with silenced():
            return pybullet.loadPlugin(spec.origin, "_eglRendererPlugin", physicsClientId=self.client)

    def __enter__(self) -> ReplayScene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        if self.world.client < 0:
            return
        with silenced():
            if self._egl_plugin >= 0:
                pybullet.unloadPlugin(self._egl_plugin, physicsClientId=self.client)
            self.world.close()

    def place(self, poses: list[tuple[np.ndarray, np.ndarray]], wheels: list[np.ndarray | None]) -> None:
        """Teleport every robot: one (position (3,) m, quaternion (x, y, z, w)) of its axle frame each,
        and its wheel angles (left, right) in rad where known (None leaves the wheels as they are)."""
        for robot, (position, quaternion), angles in zip(self._robots, poses, wheels, strict=True):
            robot.set_base_state(position, quaternion)
            if angles is not None:
                robot.set_wheel_angles(angles)

    def photograph(self, camera: Camera) -> np.ndarray:
        """The scene through `camera`: RGB image, shape (height, width, 3), uint8, C-contiguous.

        The EGL plugin's first two images of a size differ slightly from the later ones (it finishes
        setting up meanwhile): they are taken and dropped, so an image depends only on the poses and
        the camera, not on what this scene rendered before.
        """
        size = (camera.width, camera.height)
        if self.renderer == EGL and size not in self._warm_sizes:
            self._warm_sizes.add(size)
            self._render(camera)
            self._render(camera)
        return self._render(camera)

    def _render(self, camera: Camera) -> np.ndarray:
        renderer = pybullet.ER_BULLET_HARDWARE_OPENGL if self.renderer == EGL else pybullet.ER_TINY_RENDERER
        with silenced():
            _, _, rgba, _, _ = pybullet.getCameraImage(
                camera.width,
                camera.height,
                camera.gl_view(),
                camera.gl_projection(),
                shadow=self._shadow,
                renderer=renderer,
                flags=pybullet.ER_NO_SEGMENTATION_MASK,
                physicsClientId=self.client,
            )
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(camera.height, camera.width, 4)
        return np.ascontiguousarray(rgba[:, :, :3])
