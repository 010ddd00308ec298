"""Camera matrices, the projection of world points to pixels, and framing. Pure numpy.

The renderer and the overlays use the same two matrices (OpenGL conventions, as PyBullet's
`computeViewMatrix` and `computeProjectionMatrixFOV`; the plan view's parallel projection has a
depth row of its own, see `orthographic`), so a world point drawn by OpenCV lands where
PyBullet rendered it. Pixel coordinates are (column, row) with the origin at the centre of the top-left
pixel: pixel (u, v) covers [u - 0.5, u + 0.5) x [v - 0.5, v + 0.5).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: Vertical field of view of every camera, degrees.
FOV_Y = 45.0
#: Near clipping distance, m: points closer to the camera plane are not drawn.
NEAR = 0.05


def look_at(eye, target, up) -> np.ndarray:
    """World-to-eye matrix (4, 4) of a camera at `eye` looking at `target` (m), `up` roughly upwards."""
    eye, target, up = (np.asarray(v, dtype=float) for v in (eye, target, up))
    forward = target - eye
    forward /= np.linalg.norm(forward)
    side = np.cross(forward, up)
    side /= np.linalg.norm(side)
    true_up = np.cross(side, forward)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = side, true_up, -forward
    view[:3, 3] = -view[:3, :3] @ eye
    return view


def perspective(fov_y: float, aspect: float, near: float, far: float) -> np.ndarray:
    """Eye-to-clip matrix (4, 4): vertical field of view in degrees, aspect = width / height, m."""
    f = 1.0 / math.tan(math.radians(fov_y) / 2.0)
    proj = np.zeros((4, 4))
    proj[0, 0], proj[1, 1] = f / aspect, f
    proj[2, 2], proj[2, 3] = (far + near) / (near - far), 2.0 * far * near / (near - far)
    proj[3, 2] = -1.0
    return proj


def project(
    view: np.ndarray, projection: np.ndarray, width: int, height: int, points
) -> tuple[np.ndarray, np.ndarray]:
    """World points (N, 3) in m to pixel coordinates (N, 2) and a mask (N,) of those in front of the
    near plane (the others' coordinates are meaningless)."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    homogeneous = np.concatenate([points, np.ones((len(points), 1))], axis=1)
    eye = homogeneous @ view.T
    clip = eye @ projection.T
    in_front = -eye[:, 2] > NEAR
    w = np.where(in_front, clip[:, 3], 1.0)
    u = (clip[:, 0] / w + 1.0) * (width / 2.0) - 0.5
    v = (1.0 - clip[:, 1] / w) * (height / 2.0) - 0.5
    return np.stack([u, v], axis=1), in_front


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: world-to-eye `view` (4, 4), eye-to-clip `projection` (4, 4), image size in px."""

    view: np.ndarray
    projection: np.ndarray
    width: int
    height: int

    def project(self, points) -> tuple[np.ndarray, np.ndarray]:
        """See `project`: pixel coordinates (N, 2) of world points (N, 3) and the in-front mask (N,)."""
        return project(self.view, self.projection, self.width, self.height, points)

    def gl_view(self) -> list[float]:
        """The view matrix as PyBullet takes it: 16 floats, column-major."""
        return self.view.T.ravel().tolist()

    def gl_projection(self) -> list[float]:
        """The projection matrix as PyBullet takes it: 16 floats, column-major."""
        return self.projection.T.ravel().tolist()


@dataclass(frozen=True)
class Rig:
    """How a camera is mounted: the unit direction from the target to the eye, the image's up vector,
    and the distance (m) at which it frames what it must show."""

    direction: tuple[float, float, float]
    up: tuple[float, float, float]
    distance: float

    def camera(self, target, width: int, height: int) -> Camera:
        """The camera looking at `target` (3,) in m, for images of width x height px."""
        target = np.asarray(target, dtype=float)
        eye = target + self.distance * np.asarray(self.direction)
        far = max(50.0, 4.0 * self.distance)
        return Camera(
            look_at(eye, target, self.up), perspective(FOV_Y, width / height, NEAR, far), width, height
        )


def oblique(elevation: float = 55.0, azimuth: float = 20.0) -> tuple[float, float, float]:
    """Unit vector from the target towards an eye `elevation` degrees above the ground, `azimuth`
    degrees anticlockwise from straight south (-y)."""
    el, az = math.radians(elevation), math.radians(azimuth)
    return (math.sin(az) * math.cos(el), -math.cos(az) * math.cos(el), math.sin(el))


#: Straight down, world +y up in the image.
TOP_DOWN = ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0))
#: Oblique, from the south-south-east, world +z up.
OBLIQUE = (oblique(), (0.0, 0.0, 1.0))


def bounds(points, pad: float = 0.0, min_size: float = 0.0) -> np.ndarray:
    """Axis-aligned box (2, 3) [[min], [max]] of finite points (N, 3), grown by `pad` m on x and y and to
    at least `min_size` m across on x and y."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    points = points[np.isfinite(points).all(axis=1)]
    if len(points) == 0:
        points = np.zeros((1, 3))
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, half = (lo + hi) / 2.0, (hi - lo) / 2.0
    half[:2] = np.maximum(half[:2] + pad, min_size / 2.0)
    return np.stack([centre - half, centre + half])


def fit(
    box: np.ndarray, direction, up, width: int, height: int, margin: float = 0.06
) -> tuple[np.ndarray, Rig]:
    """The target (3,) and rig that show all of `box` (2, 3) in m from `direction`, as close as possible
    with `margin` (fraction of the half-image) spare on each side."""
    centre = box.mean(axis=0)
    corners = np.array([[box[i, 0], box[j, 1], box[k, 2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    limit = 1.0 - margin

    def fits(distance: float) -> bool:
        camera = Rig(direction, up, distance).camera(centre, width, height)
        pixels, in_front = camera.project(corners)
        ndc = (pixels + 0.5) / (np.array([width, height]) / 2.0) - 1.0
        return bool(in_front.all() and (np.abs(ndc) <= limit).all())

    radius = float(np.linalg.norm(box[1] - box[0])) / 2.0 + NEAR
    half_fov = math.radians(FOV_Y) / 2.0 * min(1.0, width / height)
    far = radius / (limit * math.sin(half_fov)) + radius
    while not fits(far):
        far *= 2.0
    near = 0.0
    for _ in range(40):
        middle = (near + far) / 2.0
        near, far = (near, middle) if fits(middle) else (middle, far)
    return centre, Rig(direction, up, far)


#: Height of the plan view's eye above the ground, m (in a parallel projection it only has to be
#: above the robots).
PLAN_HEIGHT = 10.0


def orthographic(half_width: float, half_height: float, distance: float) -> np.ndarray:
    """Eye-to-clip matrix (4, 4) of a parallel projection showing half_width x half_height m either side
    of the axis, for scenes about `distance` m in front of the eye (anything from 0 to 2 x distance).

    The depth row is not OpenGL's: PyBullet's TinyRenderer reads near and far from the matrix as if it
    were a perspective one (far = P[2,3] / (P[2,2] + 1)), starts its depth buffer at -far and keeps a
    fragment only where -z_clip is above it. OpenGL's row (-2/(f-n), -(f+n)/(f-n)) makes that far
    negative or infinite, so nothing is drawn. With z_clip = a z_eye + b, a = -1/(2 distance) (nearer is
    smaller, as it must be) and b = 2 distance, every point from the eye to 2 x distance passes.
    """
    proj = np.eye(4)
    proj[0, 0], proj[1, 1] = 1.0 / half_width, 1.0 / half_height
    proj[2, 2], proj[2, 3] = -1.0 / (2.0 * distance), 2.0 * distance
    return proj


def plan_view(box: np.ndarray, width: int, height: int, margin: float = 0.06) -> Camera:
    """A straight-down orthographic camera (world +y up in the image) showing all of `box` (2, 3) in m
    with `margin` (fraction of the half-image) spare on each side: a true plan, the robots' tops drawn
    at the scale of the floor."""
    centre = box.mean(axis=0)
    half = (box[1] - box[0])[:2] / 2.0 / (1.0 - margin)
    half_height = max(half[1], half[0] * height / width)
    eye = np.array([centre[0], centre[1], PLAN_HEIGHT])
    view = look_at(eye, (centre[0], centre[1], 0.0), (0.0, 1.0, 0.0))
    projection = orthographic(half_height * width / height, half_height, PLAN_HEIGHT)
    return Camera(view, projection, width, height)


def window(camera: Camera, x0: float, y0: float, x1: float, y1: float, width: int, height: int) -> Camera:
    """The camera whose width x height image shows exactly the rectangle from pixel edge (x0, y0) to
    (x1, y1) of `camera`'s image (edges: pixel (u, v) spans u..u+1, v..v+1): an off-axis view."""
    left, right = 2.0 * x0 / camera.width - 1.0, 2.0 * x1 / camera.width - 1.0
    top, bottom = 1.0 - 2.0 * y0 / camera.height, 1.0 - 2.0 * y1 / camera.height
    shift = np.eye(4)
    shift[0, 0], shift[0, 3] = 2.0 / (right - left), -(right + left) / (right - left)
    shift[1, 1], shift[1, 3] = 2.0 / (top - bottom), -(top + bottom) / (top - bottom)
    return Camera(camera.view, shift @ camera.projection, width, height)


def crop(camera: Camera, x0: int, y0: int, x1: int, y1: int, scale: int = 1) -> Camera:
    """The camera that renders only columns x0..x1-1 and rows y0..y1-1 of `camera`'s image, at `scale`
    times the resolution."""
    return window(camera, x0, y0, x1, y1, (x1 - x0) * scale, (y1 - y0) * scale)


def zoom(camera: Camera, points, margin: float) -> Camera:
    """`camera` panned and zoomed in its image plane (same eye, same direction) so that the world
    points (N, 3) in front of it fill its image with `margin` (fraction of the half-image) to spare."""
    pixels, in_front = camera.project(points)
    if not in_front.any():
        return camera
    lo, hi = pixels[in_front].min(axis=0) + 0.5, pixels[in_front].max(axis=0) + 0.5  # edge coordinates
    centre, half = (lo + hi) / 2.0, np.maximum((hi - lo) / 2.0, 1.0) / (1.0 - margin)
    half = np.maximum(
        half, half[::-1] * np.array([camera.width / camera.height, camera.height / camera.width])
    )
    (x0, y0), (x1, y1) = centre - half, centre + half
    return window(camera, x0, y0, x1, y1, camera.width, camera.height)


def ground_point(camera: Camera, u: float, v: float) -> np.ndarray | None:
    """The point (3,) on the ground (z = 0) seen at pixel (u, v), m; None if that ray misses it.

    The ray is found in eye space, through the points seen at (u, v) 1 m and 2 m in front of the eye,
    so it does not depend on how the projection maps depth (the plan view's does its own way)."""
    ndc = np.array([(u + 0.5) / camera.width * 2.0 - 1.0, 1.0 - (v + 0.5) / camera.height * 2.0])
    p = camera.projection
    points = []
    for depth in (1.0, 2.0):
        # clip_x - ndc_x clip_w = 0 and clip_y - ndc_y clip_w = 0, with z_eye = -depth: linear in x, y
        rows = p[:2] - ndc[:, None] * p[3]
        a, b = rows[:, :2], -(rows[:, 2] * -depth + rows[:, 3])
        x, y = np.linalg.solve(a, b)
        points.append(np.linalg.solve(camera.view, np.array([x, y, -depth, 1.0]))[:3])
    near, far = points
    if abs(far[2] - near[2]) < 1e-12:
        return None
    s = near[2] / (near[2] - far[2])
    if s < -1.0:  # the ground is behind the eye
        return None
    return near + s * (far - near)


#: The narrowest a robot may look in the default framing, px: its body's narrower horizontal side.
MIN_ROBOT_PX = 30.0
#: Over about how long a following camera eases into and out of a pan, s (a Gaussian's sigma).
EASE = 0.5


def robot_widths(camera: Camera, centres, across: np.ndarray) -> np.ndarray:
    """How wide (px) robots `across` (N,) m wide look in `camera`'s image at `centres` (N, 3) in m: the
    image length of a horizontal segment that long through the centre, along the image's rows (in
    an oblique view the depth is foreshortened; the width is what a reader takes for the size)."""
    centres = np.asarray(centres, dtype=float).reshape(-1, 3)
    side = camera.view[0, :3] * (1.0, 1.0, 0.0)
    side = side / np.linalg.norm(side) if np.linalg.norm(side) > 1e-9 else np.array([1.0, 0.0, 0.0])
    half = np.asarray(across, dtype=float).reshape(-1, 1) / 2.0 * side
    left, _ = camera.project(centres - half)
    right, _ = camera.project(centres + half)
    return np.linalg.norm(right - left, axis=1)


def follow_group(
    camera: Camera, times: np.ndarray, bodies: np.ndarray, magnify: float, margin: float
) -> tuple[Callable[[float], Camera], float]:
    """A camera that looks through a window of `camera`'s image `magnify` times smaller, panned only
    as far as it must to keep every point of `bodies` (K, P, 3) in m at `times` (K,) s inside it with
    `margin` (fraction of the half-window) spare, and eased into and out of each pan (`_eased`): the
    calmest camera that keeps the robots in view at that size. Between times the window's position
    is interpolated, before and after held.

    Returns the camera for each instant and the magnification used: `magnify`, or less where the
    group at some time would not fit the window (the largest that keeps it whole)."""
    size = np.array([camera.width, camera.height], dtype=float)
    pixels = camera.project(np.asarray(bodies, dtype=float).reshape(-1, 3))[0].reshape(len(times), -1, 2)
    lo, hi = pixels.min(axis=1) - 0.5, pixels.max(axis=1) + 0.5  # pixel edges, (K, 2)
    spread = float(np.max((hi - lo) / size))  # of the widest moment, as a fraction of the image
    magnify = max(1.0, min(magnify, (1.0 - margin) / spread)) if spread > 0 else magnify
    window_size = size / magnify
    spare = window_size * margin / 2.0
    low, high = hi + spare - window_size, lo - spare  # where the window's origin may be at each time
    origin = (lo.min(axis=0) + hi.max(axis=0) - window_size) / 2.0  # start centred on the whole run
    origins = np.empty_like(lo)
    for k in range(len(times)):
        origin = np.clip(origin, low[k], high[k])
        origins[k] = origin
    origins = _eased(origins, low, high, times)

    def at(t: float) -> Camera:
        x0, y0 = (float(np.interp(t, times, origins[:, i])) for i in (0, 1))
        x1, y1 = x0 + window_size[0], y0 + window_size[1]
        return window(camera, x0, y0, x1, y1, camera.width, camera.height)

    return at, magnify


def _eased(origins: np.ndarray, low: np.ndarray, high: np.ndarray, times: np.ndarray) -> np.ndarray:
    """`origins` (K, 2) smoothed over about EASE s, then kept inside [low, high] at each time: a pan
    that moves only as far as it must starts at once at the robots' speed and stops dead, a jolt;
    smoothed, it picks up speed before the robots reach the window's edge and slows after. Only where
    the robots turn back against the edge does the window follow them sharply: it keeps them in view."""
    step = float(np.median(np.diff(times))) if len(times) > 2 else 0.0
    sigma = EASE / step if step > 0 else 0.0
    if sigma < 1.0:
        return origins
    offsets = np.arange(-int(3 * sigma), int(3 * sigma) + 1)
    kernel = np.exp(-0.5 * (offsets / sigma) ** 2)
    padded = np.pad(origins, ((len(offsets) // 2,) * 2, (0, 0)), mode="edge")
    smooth = np.stack([np.convolve(padded[:, i], kernel / kernel.sum(), mode="valid") for i in (0, 1)], -1)
    return np.clip(smooth, low, high)


@dataclass(frozen=True)
class Framing:
    """A video's camera at each instant (call it with t in s), and the one-line note saying why it
    does not show the whole run at once (None: it does)."""

    at: Callable[[float], Camera]
    note: str | None = None

    def __call__(self, t: float) -> Camera:
        return self.at(t)

    @staticmethod
    def still(camera: Camera) -> Framing:
        """The framing of one camera for the whole video."""
        return Framing(lambda t: camera)
