"""Replaying a Trace in PyBullet for the camera: the recorded robots, teleported to recorded poses.

A `ReplayScene` owns its own World (one DIRECT client, so it never disturbs a simulation) holding the
robots only: the floor and everything on it are drawn by the overlays. Each frame PyBullet's
TinyRenderer rasterises just the window around each robot (an off-axis crop of the frame's camera)
at `SUPERSAMPLE` times the resolution; the crop is shrunk back (anti-aliasing) and blended into the
frame through the renderer's segmentation mask, so robots sit above whatever was drawn before, each
inside a thin dark outline grown from that mask.
Without the floor and without shadows, the cost is that of the robots' pixels (see README, Videos).

A robot whose picture would be less than `SPRITE_BELOW` px across (at 480 rows) is drawn instead as
the flat-shaded polyhedra of its visual shapes (`runner.render.sprites`), through the same camera:
at that size a mesh shows nothing more, and a fleet of them costs no PyBullet call (the renderer
would go through every body of the scene for every window).
"""

from __future__ import annotations

import collections
import itertools
from pathlib import Path

import cv2
import numpy as np

from runner.core.geometry import Pose
from runner.render.camera import Camera, crop
from runner.render.draw import fill_all
from runner.render.quiet import quiet
from runner.render.sprites import Polyhedra, Sprites, robot_polyhedra
from runner.sim.bullet import pybullet
from runner.sim.world import World, robot_model_of

TINY = "tiny"
#: Rendering resolution of the robot windows relative to the frame (2: 4 samples per pixel).
SUPERSAMPLE = 2
#: Pixels of margin around each robot's projected box.
PAD = 3
#: What one more robot in the scene costs each TinyRenderer call, in frame pixels of window: the
#: renderer goes through every body whatever it shows (measured here: 0.12 ms a body against
#: 0.045 us a supersampled pixel). Many robots are rendered in one window around them all.
BODY_PIXELS = 650
#: Chassis shapes at least this bright (mean of RGB, 0..1) take the robot's colour; darker ones
#: (tyres, the nose) keep theirs.
TINTED_ABOVE = 0.3
#: The colour and width (px at 480 rows) of the thin outline around each robot's silhouette, which
#: sets the chassis off from its own trail, drawn in the same colour.
OUTLINE, OUTLINE_WIDTH = (35, 35, 35), 2.0
#: The contact shadow under each robot: its radius (share of the robot's), offset (m) and opacity.
SHADOW_SIZE, SHADOW_OFFSET, SHADOW_OPACITY = 0.75, np.array([-0.02, 0.03, 0.0]), 0.12
#: Robots whose projected box is narrower and lower than this (px, at 480 rows) are drawn as sprites.
SPRITE_BELOW = 48
#: The light: direction towards it (world), and the ambient/diffuse/specular shares of the TinyRenderer.
LIGHT = {
    "lightDirection": [0.4, -0.6, 1.0],
    "lightAmbientCoeff": 0.55,
    "lightDiffuseCoeff": 0.5,
    "lightSpecularCoeff": 0.0,
}


def require_urdf(robot: dict) -> None:
    """The robot's URDF file (a loaded results folder names its own copy in robots/) must exist."""
    if not Path(robot["urdf"]).is_file():
        raise FileNotFoundError(f"{robot['urdf']}: no such file (the robot model of this trace)")


class ReplayScene:
    """The robots of a scenario (its plain-dict form, as a Trace holds it) in a fresh World, each
    chassis in its scenario colour (`color`, RGB 0..1); `reach` holds each robot's (horizontal radius,
    height) around its base, m, and `across` its body's narrower horizontal side, m."""

    renderer = TINY

    def __init__(self, scenario: dict):
        with quiet():
            self.world = World(scenario.get("physics_hz", 240.0), ground=False)
        self.client = self.world.client
        try:
            self._robots, colors = [], []
            packages = scenario.get("packages") or {}
            for spec in scenario["robots"]:
                require_urdf(spec)
                robot = self.world.add_robot(robot_model_of(spec, packages), Pose(0.0, 0.0, 0.0))
                colors.append(self._paint(robot.body, spec.get("color")))
                self._robots.append(robot)
            self.reach = [self._reach(robot.body) for robot in self._robots]
            self.across = [float(np.ptp(self._extent(r.body)[:, :2], axis=0).min()) for r in self._robots]
            made: dict[tuple, Polyhedra] = {}  # a fleet is mostly copies of one model in one colour
            shapes = [
                self._polyhedra(robot, spec, painted, made)
                for robot, spec, painted in zip(self._robots, scenario["robots"], colors, strict=True)
            ]
            self.sprites = Sprites(shapes, LIGHT, OUTLINE, OUTLINE_WIDTH)
        except BaseException:
            self.close()
            raise
        origin = (np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.0, 1.0]))
        self._poses: list[tuple[np.ndarray, np.ndarray]] = [origin] * len(self._robots)
        self._wheels: list[np.ndarray | None] = [None] * len(self._robots)
        self._teleported = False
        self._boxes_of: tuple[Camera, list] | None = None

    def _polyhedra(self, robot, spec: dict, colors: list[tuple], made: dict[tuple, Polyhedra]) -> Polyhedra:
        """The robot's sprite in its visual shapes' `colors`, its axle frame posed at the origin for it;
        the one in `made` of a robot of the same model file and colours, if any (then kept there)."""
        key = (str(spec["urdf"]), tuple(colors))
        if key not in made:
            robot.set_base_state((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
            made[key] = robot_polyhedra(robot.body, self.client, colors)
        return made[key]

    def _paint(self, body: int, color) -> list[tuple]:
        """Tint the bright visual shapes of `body`'s base (the chassis) `color`, one by one (the dark
        ones, a nose, keep theirs); none glints (no specular). Returns each visual shape's RGBA as
        painted, in getVisualShapeData's order (which reports a link's last tint for all its shapes)."""
        painted: list[tuple] = []
        counted: collections.Counter[int] = collections.Counter()
        for shape in pybullet.getVisualShapeData(body, physicsClientId=self.client):
            link, rgba = shape[1], tuple(shape[7])
            change = {"specularColor": [0.0, 0.0, 0.0]}
            if color is not None and link == -1 and sum(rgba[:3]) / 3.0 >= TINTED_ABOVE:
                rgba = (*map(float, color), 1.0)
                change["rgbaColor"] = list(rgba)
            pybullet.changeVisualShape(
                body, link, shapeIndex=counted[link], physicsClientId=self.client, **change
            )
            counted[link] += 1
            painted.append(rgba)
        return painted

    def _reach(self, body: int) -> tuple[float, float]:
        """(horizontal radius, height) in m of `body` posed at the origin, around its base."""
        lo, hi = self._extent(body)
        corners = np.array(list(itertools.product((lo[0], hi[0]), (lo[1], hi[1]))))
        return float(np.linalg.norm(corners, axis=1).max()), float(hi[2])

    def _extent(self, body: int) -> np.ndarray:
        """The box [[min], [max]] (2, 3) in m around every link of `body` posed at the origin."""
        links = range(-1, pybullet.getNumJoints(body, physicsClientId=self.client))
        boxes = np.array([pybullet.getAABB(body, link, physicsClientId=self.client) for link in links])
        return np.stack([boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)])

    def __enter__(self) -> ReplayScene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        if self.world.client < 0:
            return
        with quiet():
            self.world.close()

    def place(self, poses: list[tuple[np.ndarray, np.ndarray]], wheels: list[np.ndarray | None]) -> None:
        """Pose every robot: one (position (3,) m, quaternion (x, y, z, w)) of its axle frame each,
        and its wheel angles (left, right) in rad where known (None leaves the wheels as they are).
        PyBullet's bodies are moved only when a frame renders a mesh."""
        self._poses = [
            (np.asarray(p, dtype=float), np.asarray(q, dtype=float))
            for (p, q), _ in zip(poses, self._robots, strict=True)
        ]
        self._wheels = [w if w is not None else old for w, old in zip(wheels, self._wheels, strict=True)]
        self._teleported, self._boxes_of = False, None

    def _teleport(self) -> None:
        """Move PyBullet's bodies to the poses last placed, once."""
        if self._teleported:
            return
        for robot, (position, quaternion), angles in zip(
            self._robots, self._poses, self._wheels, strict=True
        ):
            robot.set_base_state(position, quaternion)
            if angles is not None:
                robot.set_wheel_angles(angles)
        self._teleported = True

    def _boxes(self, camera: Camera) -> list[tuple[tuple[int, int, int, int], int] | None]:
        """Each robot's pixel box (x0, y0, x1, y1) in the frame, padded by PAD and clipped to it, with
        its size before clipping (px, the longer side); None for a robot partly behind the camera or
        wholly outside the frame. Kept for the camera of the robots' last placing."""
        if self._boxes_of is not None and self._boxes_of[0] is camera:
            return self._boxes_of[1]
        corners = np.array(list(itertools.product((-1, 1), (-1, 1), (0, 1))), dtype=float)
        reach = np.array(self.reach)
        positions = np.array([position for position, _ in self._poses])
        lower = np.where(corners[:, 2] == 0, -positions[:, None, 2], reach[:, None, 1])  # ground to top
        offsets = np.stack(
            [corners[None, :, 0] * reach[:, None, 0], corners[None, :, 1] * reach[:, None, 0], lower], axis=2
        )
        pixels, in_front = camera.project(positions[:, None, :] + offsets)
        pixels, in_front = pixels.reshape(len(positions), -1, 2), in_front.reshape(len(positions), -1)
        low = np.floor(pixels.min(axis=1)).astype(int) - PAD
        high = np.ceil(pixels.max(axis=1)).astype(int) + PAD + 1
        sizes = (high - low).max(axis=1)
        boxes: list[tuple[tuple[int, int, int, int], int] | None] = []
        seen_whole = np.all(in_front, axis=1).tolist()
        for (x0, y0), (x1, y1), size, seen in zip(low, high, sizes, seen_whole, strict=True):
            x0, y0, x1, y1 = max(0, x0), max(0, y0), min(camera.width, x1), min(camera.height, y1)
            visible = seen and x0 < x1 and y0 < y1
            boxes.append(((int(x0), int(y0), int(x1), int(y1)), int(size)) if visible else None)
        self._boxes_of = (camera, boxes)
        return boxes

    def sizes(self, camera: Camera) -> list[float]:
        """Each robot's size in the frame (px, the longer side of its box, without PAD); 0 for one
        out of view."""
        return [0.0 if found is None else float(found[1] - 2 * PAD) for found in self._boxes(camera)]

    def _split(self, camera: Camera, sprite_below: float | None) -> tuple[list[int], list[tuple]]:
        """The robots drawn as sprites (indices), and the pixel boxes (x0, y0, x1, y1) of the frame to
        render the others in, overlapping ones merged (`sprite_below`: see `compose`)."""
        least = (SPRITE_BELOW if sprite_below is None else sprite_below) * camera.height / 480
        small, meshes = [], []
        for i, found in enumerate(self._boxes(camera)):
            if found is not None:
                box, size = found
                if size < least:
                    small.append(i)
                else:
                    meshes.append(box)
        return small, _cheaper(_merged(meshes), len(self._robots))

    def compose(self, frame: np.ndarray, camera: Camera, sprite_below: float | None = None) -> None:
        """Draw the robots through `camera` into `frame` (height, width, 3), in place, each over a soft
        contact shadow: those whose box is under `sprite_below` px across (at 480 rows; default
        SPRITE_BELOW) as sprites, then the others rendered by PyBullet and blended in."""
        if not self._robots:
            return
        angle = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
        ring = np.stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)], axis=1)
        grounds = np.array([position * (1, 1, 0) for position, _ in self._poses]) + SHADOW_OFFSET
        radii = SHADOW_SIZE * np.array([radius for radius, _ in self.reach])
        pixels, in_front = camera.project(grounds[:, None, :] + radii[:, None, None] * ring)
        pixels, in_front = pixels.reshape(len(grounds), len(ring), 2), in_front.reshape(len(grounds), -1)
        fill_all(frame, list(pixels[in_front.all(axis=1)]), (0, 0, 0), SHADOW_OPACITY)
        small, windows = self._split(camera, sprite_below)
        self.sprites.draw(frame, camera, small, self._poses)
        if windows:
            self._teleport()
        for x0, y0, x1, y1 in windows:
            rgb, alpha = self._render(crop(camera, x0, y0, x1, y1, SUPERSAMPLE))
            ring = cv2.dilate(alpha, self._kernel(camera.height)) - alpha
            size = (x1 - x0, y1 - y0)
            if SUPERSAMPLE > 1:
                shrunk = (cv2.resize(a, size, interpolation=cv2.INTER_AREA) for a in (rgb, alpha, ring))
                rgb, alpha, ring = shrunk
            touched = (alpha > 0.0) | (
                ring > 0.0
            )  # blend only there: a window round many robots is mostly floor
            region = frame[y0:y1, x0:x1]
            ring, a = ring[touched][:, None], alpha[touched][:, None]
            outlined = region[touched] * (1.0 - ring) + np.asarray(OUTLINE, np.float32) * ring
            region[touched] = (outlined * (1.0 - a) + rgb[touched] * a + 0.5).astype(np.uint8)

    @staticmethod
    def _kernel(height: int) -> np.ndarray:
        """The disc that grows a robot's silhouette, rendered at SUPERSAMPLE times a frame `height` px
        tall, into its outline: OUTLINE_WIDTH frame px for every 480 rows, anti-aliased as the robot."""
        radius = max(1, round(OUTLINE_WIDTH * SUPERSAMPLE * height / 480))
        return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))

    def photograph(
        self, camera: Camera, background=(255, 255, 255), sprite_below: float | None = None
    ) -> np.ndarray:
        """The robots alone through `camera` on a plain `background`: RGB (height, width, 3), uint8."""
        frame = np.empty((camera.height, camera.width, 3), np.uint8)
        frame[:] = background
        self.compose(frame, camera, sprite_below)
        return frame

    def _render(self, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
        """RGB (h, w, 3) uint8 and robot coverage (h, w) float32 0..1 of one window."""
        _, _, rgba, _, segmentation = pybullet.getCameraImage(  # the TinyRenderer prints nothing
            camera.width,
            camera.height,
            camera.gl_view(),
            camera.gl_projection(),
            shadow=0,
            renderer=pybullet.ER_TINY_RENDERER,
            physicsClientId=self.client,
            **LIGHT,
        )
        shape = (camera.height, camera.width)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(*shape, 4)[:, :, :3]
        alpha = (np.asarray(segmentation).reshape(shape) >= 0).astype(np.float32)
        return np.ascontiguousarray(rgb), alpha


def _area(box: tuple[int, int, int, int]) -> int:
    return (box[2] - box[0]) * (box[3] - box[1])


def _cheaper(boxes: list[tuple[int, int, int, int]], bodies: int) -> list[tuple[int, int, int, int]]:
    """`boxes`, or the one box around them all when rendering that once costs less: every render
    rasterises every one of the scene's `bodies` (BODY_PIXELS each), wherever the window is."""
    if len(boxes) < 2:
        return boxes
    union = (
        min(b[0] for b in boxes),
        min(b[1] for b in boxes),
        max(b[2] for b in boxes),
        max(b[3] for b in boxes),
    )
    apart = sum(_area(b) + bodies * BODY_PIXELS for b in boxes)
    return [union] if _area(union) + bodies * BODY_PIXELS < apart else boxes


def _merged(boxes: list[tuple[int, int, int, int]]) -> list[tuple[int, int, int, int]]:
    """Boxes (x0, y0, x1, y1) with every overlapping pair replaced by the box around both."""
    boxes = list(boxes)
    merged = True
    while merged:
        merged = False
        for i, j in itertools.combinations(range(len(boxes)), 2):
            a, b = boxes[i], boxes[j]
            if a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]:
                boxes[i] = (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))
                del boxes[j]
                merged = True
                break
    return boxes
