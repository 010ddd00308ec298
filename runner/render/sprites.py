"""Robots too small in a frame for their meshes to show more: drawn by OpenCV as flat-shaded polygons.

A robot whose picture would be under `ReplayScene`'s sprite size is drawn without PyBullet: each
visual shape of its URDF (box; cylinder and capsule as a prism of `SIDES` sides; sphere as a short
prism; a mesh as its link's box) becomes a convex polyhedron in the robot's axle frame, built once.
Each frame moves every robot's polyhedra to its pose and projects all of them with the frame's own
camera in one numpy pass; the faces turned towards the camera are shaded by the renderer's light
(ambient + diffuse), painted far to near, each robot over a dark outline round its silhouette like
the one a rendered robot gets. So a sprite keeps the mesh's colours, shape, heading and place.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from runner.render.camera import Camera
from runner.render.draw import SHIFT, fixed
from runner.sim.bullet import pybullet

#: Sides of the prism that stands for a cylinder (a wheel a few pixels across).
SIDES = 8
#: Faces smaller than this on screen (px²) are not drawn: they would not change a pixel.
LEAST_FACE = 0.25
#: Directions (robot frame, towards the eye) for which each robot's painting order is worked out:
#: spread evenly over the sphere (a Fibonacci lattice); a frame uses the one nearest its own.
VIEWS = 200
_GOLDEN = np.pi * (3.0 - np.sqrt(5.0))
_Z = 1.0 - 2.0 * (np.arange(VIEWS) + 0.5) / VIEWS
DIRECTIONS = np.stack(
    [
        np.sqrt(1 - _Z**2) * np.cos(_GOLDEN * np.arange(VIEWS)),
        np.sqrt(1 - _Z**2) * np.sin(_GOLDEN * np.arange(VIEWS)),
        _Z,
    ],
    axis=1,
)
#: A sprite's outline is at most this share of its size (and at least 1 px), so a robot a few
#: pixels across is not all outline.
THINNEST_OUTLINE = 0.08
#: A sprite smaller than this (px) is outlined as a whole (the hull of its pieces), a larger one piece
#: by piece (its notches, between wheel and chassis, stay open).
ONE_OUTLINE_BELOW = 24
#: How far (m) a corner may lie on the wrong side of a face's plane and still count as beyond it.
TOUCHING = 1e-6


@dataclass(frozen=True)
class Polyhedra:
    """The convex pieces of one robot in its axle frame: corners (P, 3) m, the corners of each piece;
    faces as lists of corner indices, anticlockwise seen from outside; each face's outward normal
    (F, 3), RGB colour (F, 3) and piece (F,); and for each of VIEWS the order (pieces,) to paint the
    pieces in, seen from there (a piece's faces turned to the eye never overlap one another)."""

    points: np.ndarray
    pieces: list[slice]
    faces: list[np.ndarray]
    normals: np.ndarray
    colors: np.ndarray
    face_piece: np.ndarray
    orders: np.ndarray


def _transform(position, orientation, points: np.ndarray) -> np.ndarray:
    rotation = np.array(pybullet.getMatrixFromQuaternion(orientation)).reshape(3, 3)
    return points @ rotation.T + np.asarray(position)


def _rotation(quaternions: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) of unit quaternions (N, 4) (x, y, z, w)."""
    x, y, z, w = quaternions.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=1),
        ],
        axis=1,
    )


def _box(half) -> tuple[np.ndarray, list[np.ndarray]]:
    """Corners (8, 3) and the six faces of a box of half extents `half` centred on the origin."""
    hx, hy, hz = half
    corners = np.array([[sx * hx, sy * hy, sz * hz] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)])
    faces = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    return corners, [np.array(f) for f in faces]


def _prism(radius: float, length: float, sides: int = SIDES) -> tuple[np.ndarray, list[np.ndarray]]:
    """Corners (2 sides, 3) and faces of a prism round the z axis standing for a cylinder."""
    angle = 2.0 * np.pi * np.arange(sides) / sides
    ring = np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=1)
    corners = np.concatenate(
        [
            np.column_stack([ring, np.full(sides, -length / 2)]),
            np.column_stack([ring, np.full(sides, length / 2)]),
        ]
    )
    k = np.arange(sides)
    faces = [k[::-1], k + sides] + [
        np.array([i, (i + 1) % sides, sides + (i + 1) % sides, sides + i]) for i in k
    ]
    return corners, faces


def _shape(kind: int, dimensions) -> tuple[np.ndarray, list[np.ndarray]] | None:
    """The polyhedron of one visual shape in its own frame; None for a mesh (or anything else)."""
    if kind == pybullet.GEOM_BOX:
        return _box(np.asarray(dimensions) / 2.0)
    if kind == pybullet.GEOM_CYLINDER:
        return _prism(dimensions[1], dimensions[0])
    if kind == pybullet.GEOM_CAPSULE:
        return _prism(dimensions[1], dimensions[0] + 2.0 * dimensions[1])
    if kind == pybullet.GEOM_SPHERE:
        return _prism(dimensions[0], dimensions[0])
    return None


def _link_frame(body: int, link: int, client: int):
    """Position and orientation of a link's URDF frame, which its visual shapes are placed in."""
    if link >= 0:
        state = pybullet.getLinkState(body, link, physicsClientId=client)
        return state[4], state[5]
    inertial = pybullet.getDynamicsInfo(body, -1, physicsClientId=client)[3:5]
    com = pybullet.getBasePositionAndOrientation(body, physicsClientId=client)
    return pybullet.multiplyTransforms(*com, *pybullet.invertTransform(*inertial))


def robot_polyhedra(body: int, client: int, painted: list[tuple]) -> Polyhedra:
    """The visual shapes of `body`, as posed now (its axle frame at the world origin), as Polyhedra;
    `painted`: each shape's RGBA as painted (PyBullet reports one per link)."""
    points: list[np.ndarray] = []
    pieces: list[slice] = []
    faces: list[np.ndarray] = []
    normals: list[np.ndarray] = []
    colors: list[np.ndarray] = []
    face_piece: list[int] = []
    count = 0
    shapes = pybullet.getVisualShapeData(body, physicsClientId=client)
    for shape, rgba in zip(shapes, painted, strict=True):
        link, kind, dimensions, local_position, local_orientation = shape[1:4] + shape[5:7]
        if rgba[3] <= 0.0:
            continue
        made = _shape(kind, dimensions)
        if made is None:
            lo, hi = (np.asarray(c) for c in pybullet.getAABB(body, link, physicsClientId=client))
            corners, polygons = _box((hi - lo) / 2.0)
            corners = corners + (lo + hi) / 2.0
        else:
            corners, polygons = made
            position, orientation = pybullet.multiplyTransforms(
                *_link_frame(body, link, client), local_position, local_orientation
            )
            corners = _transform(position, orientation, corners)
        centre = corners.mean(axis=0)
        for polygon in polygons:
            a, b, c = corners[polygon[:3]]
            normal = np.cross(b - a, c - a)
            normal /= np.linalg.norm(normal)
            if np.dot(normal, corners[polygon].mean(axis=0) - centre) < 0.0:
                normal = -normal  # keep it outward whatever the winding
                polygon = polygon[::-1]
            faces.append(polygon + count)
            normals.append(normal)
            colors.append(255.0 * np.asarray(rgba[:3]))
            face_piece.append(len(pieces))
        points.append(corners)
        pieces.append(slice(count, count + len(corners)))
        count += len(corners)
    corners, piece_of_face = np.concatenate(points), np.array(face_piece)
    orders = _orders(corners, pieces, faces, np.array(normals), piece_of_face)
    return Polyhedra(corners, pieces, faces, np.array(normals), np.array(colors), piece_of_face, orders)


def _beyond(corners: np.ndarray, pieces: list[slice], faces, normals, face_piece, a: int, b: int):
    """The outward normal of a face of piece `a` whose plane has all of piece `b` on its outer side
    (so from that side b hides a, never the other way), or None."""
    for face in np.flatnonzero(face_piece == a):
        normal = normals[face]
        if (corners[pieces[b]] @ normal >= corners[faces[face][0]] @ normal - TOUCHING).all():
            return normal
    return None


def _orders(corners: np.ndarray, pieces: list[slice], faces, normals, face_piece) -> np.ndarray:
    """For each of DIRECTIONS, the pieces' painting ranks (pieces,): a piece beyond a face plane of
    another is painted after it when the eye is on that side, before it when not; pieces without such
    a plane between them (touching ones inside each other) far to near by their centres."""
    count = len(pieces)
    planes = {}  # (a, b): normal n such that, seen from where n points, b is in front of a
    for a in range(count):
        for b in range(count):
            if a != b:
                normal = _beyond(corners, pieces, faces, normals, face_piece, a, b)
                if normal is not None:
                    planes[a, b] = normal
    centres = np.array([corners[piece].mean(axis=0) for piece in pieces])
    ranks = np.zeros((VIEWS, count), int)
    for view, direction in enumerate(DIRECTIONS):
        before: dict[int, set[int]] = {k: set() for k in range(count)}  # pieces to paint before k
        for (a, b), normal in planes.items():
            first, second = (a, b) if normal @ direction > 0.0 else (b, a)
            before[second].add(first)
        nearness = centres @ direction
        left, order = set(range(count)), []
        while left:
            free = [k for k in left if not (before[k] & left)] or list(left)  # a cycle: by depth alone
            chosen = min(free, key=lambda k: nearness[k])
            order.append(chosen)
            left.remove(chosen)
        ranks[view, order] = np.arange(count)
    return ranks


@dataclass(frozen=True)
class _Table:
    """Several robots' Polyhedra side by side, corner indices into their concatenated corners: the
    faces grouped by corner count (per group (F, n) indices, and per face its robot (its position in
    the drawn list), outward normal (F, 3), colour (F, 3) and piece (its index in its robot)); the
    pieces' corners (pieces, most), padded by repeating a corner, and each piece's robot; each
    robot's corners (robots, most), padded alike; and each robot's painting orders (robots, VIEWS,
    most pieces)."""

    corners: list[np.ndarray]
    owner: list[np.ndarray]
    normals: list[np.ndarray]
    colors: list[np.ndarray]
    face_piece: list[np.ndarray]
    pieces: np.ndarray
    piece_owner: np.ndarray
    robot_corners: np.ndarray
    orders: np.ndarray


def _table(shapes: list[Polyhedra]) -> _Table:
    groups: dict[int, list[tuple[np.ndarray, int, np.ndarray, np.ndarray, int]]] = {}
    pieces, piece_owner = [], []
    offset = 0
    for k, shape in enumerate(shapes):
        for face, normal, color, piece in zip(
            shape.faces, shape.normals, shape.colors, shape.face_piece, strict=True
        ):
            groups.setdefault(len(face), []).append((face + offset, k, normal, color, piece))
        pieces += [np.arange(piece.start, piece.stop) + offset for piece in shape.pieces]
        piece_owner += [k] * len(shape.pieces)
        offset += len(shape.points)
    widest = max(len(shape.pieces) for shape in shapes)
    starts = np.cumsum([0] + [len(shape.points) for shape in shapes])
    rows = list(groups.values())
    corners, owner, normals, colors, face_piece = (
        [np.array([face[i] for face in g]) for g in rows] for i in range(5)
    )
    return _Table(
        corners,
        owner,
        normals,
        colors,
        face_piece,
        _padded(pieces),
        np.array(piece_owner),
        _padded([np.arange(a, b) for a, b in zip(starts[:-1], starts[1:], strict=True)]),
        np.stack([np.pad(shape.orders, ((0, 0), (0, widest - len(shape.pieces)))) for shape in shapes]),
    )


def _padded(rows: list[np.ndarray]) -> np.ndarray:
    """Index arrays as one (rows, longest) array, each padded by repeating its last index."""
    longest = max(len(r) for r in rows)
    return np.array([np.pad(r, (0, longest - len(r)), mode="edge") for r in rows])


class Sprites:
    """Draws robots as their shaded Polyhedra (one per robot, in the scene's order)."""

    def __init__(self, robots: list[Polyhedra], light: dict, outline, outline_width: float):
        self.robots, self.outline, self.outline_width = robots, outline, outline_width
        direction = np.asarray(light["lightDirection"], dtype=float)
        self.light = direction / np.linalg.norm(direction)
        self.ambient, self.diffuse = light["lightAmbientCoeff"], light["lightDiffuseCoeff"]
        self._tables: dict[tuple[int, ...], _Table] = {}

    def draw(self, frame: np.ndarray, camera: Camera, which: list[int], poses) -> None:
        """Draw robots `which` (indices) at `poses` (position (3,), quaternion (x, y, z, w) of each
        robot's axle frame, all robots) into `frame`, in place, far to near."""
        if not which:
            return
        shapes = [self.robots[i] for i in which]
        key = tuple(which)
        if key not in self._tables:
            self._tables = {key: _table(shapes)}  # the same robots, frame after frame
        table = self._tables[key]
        rotations = _rotation(np.array([poses[i][1] for i in which], dtype=float))
        sizes = [len(s.points) for s in shapes]
        owner = np.repeat(np.arange(len(which)), sizes)
        local = np.concatenate([s.points for s in shapes])
        world = np.einsum("nij,nj->ni", rotations[owner], local)
        world += np.array([poses[i][0] for i in which], dtype=float)[owner]
        pixels, in_front = camera.project(world)
        depth = -(np.column_stack([world, np.ones(len(world))]) @ camera.view[2])  # distance ahead, m
        starts = np.concatenate([[0], np.cumsum(sizes)])
        seen = np.logical_and.reduceat(in_front, starts[:-1])
        rank = np.empty(len(which), int)
        rank[np.argsort(-np.add.reduceat(depth, starts[:-1]) / sizes, kind="stable")] = np.arange(len(which))
        views = self._views(camera, rotations, world[starts[:-1]])
        points = fixed(pixels)
        drawn = []  # per group: its faces turned to the camera: their robots' rank, their pieces' rank
        for g, corners in enumerate(table.corners):
            u, v = pixels[corners, 0], pixels[corners, 1]
            area = 0.5 * ((u * np.roll(v, -1, axis=1)).sum(axis=1) - (v * np.roll(u, -1, axis=1)).sum(axis=1))
            rows = np.flatnonzero((area < -LEAST_FACE) & seen[table.owner[g]])  # anticlockwise from
            robots = table.owner[g][rows]  # outside shows clockwise with rows downwards
            color = self._shaded(rotations[robots], table.normals[g][rows], table.colors[g][rows])
            polygons = list(points[corners[rows]])
            pieces = table.orders[robots, views[robots], table.face_piece[g][rows]]
            drawn.append((rank[robots], pieces, robots, polygons, color))
        ranks, pieces, robots = (np.concatenate([d[i] for d in drawn]) for i in range(3))
        robots = robots.tolist()
        polygons = [p for d in drawn for p in d[3]]
        colors = [c for d in drawn for c in d[4]]
        extent = np.maximum.reduceat(pixels, starts[:-1]) - np.minimum.reduceat(pixels, starts[:-1])
        widths = np.clip(extent.max(axis=1) * THINNEST_OUTLINE, 1.0, self.outline_width * camera.height / 480)
        outlines = _outlines(pixels, table, extent.max(axis=1) < ONE_OUTLINE_BELOW, widths)
        outlined = -1
        for i in np.lexsort((pieces, ranks)).tolist():
            if robots[i] != outlined:  # a robot's first face: its outline first, over what is farther
                outlined = robots[i]
                for outline in outlines[outlined]:
                    cv2.fillConvexPoly(frame, outline, self.outline, cv2.LINE_AA, SHIFT)
            cv2.fillConvexPoly(frame, polygons[i], colors[i], cv2.LINE_AA, SHIFT)

    @staticmethod
    def _views(camera: Camera, rotations: np.ndarray, positions: np.ndarray) -> np.ndarray:
        """For each robot (its rotation (3, 3) and a point of it (3,)), the index of the one of
        DIRECTIONS nearest to where the eye is seen from it, in its own frame."""
        if camera.projection[3, 3] != 0.0:  # a parallel projection: one direction for all
            towards = np.broadcast_to(camera.view[2, :3], positions.shape)
        else:
            eye = -camera.view[:3, :3].T @ camera.view[:3, 3]
            towards = eye - positions
        local = np.einsum("nji,nj->ni", rotations, towards)  # R^T v
        return np.argmax(local @ DIRECTIONS.T, axis=1)

    def _shaded(self, rotations: np.ndarray, normals: np.ndarray, colors: np.ndarray) -> list:
        """Faces' colours (F, 3) lit as the renderer lights them, their normals (F, 3) turned by
        `rotations` (F, 3, 3): ambient plus diffuse, no specular."""
        facing_light = np.clip(np.einsum("fij,fj->fi", rotations, normals) @ self.light, 0.0, None)
        return np.clip(colors * (self.ambient + self.diffuse * facing_light)[:, None], 0.0, 255.0).tolist()


def _outlines(
    pixels: np.ndarray, table: _Table, whole: np.ndarray, widths: np.ndarray
) -> list[list[np.ndarray]]:
    """Each robot's outline polygons: the hull of all its corners grown by its width (px) where
    `whole` (robots,), else each piece's."""
    outlines: list[list[np.ndarray]] = [[] for _ in whole]
    robots = np.flatnonzero(whole)
    owners = table.piece_owner[~whole[table.piece_owner]]
    hulls = _grown(pixels[table.robot_corners[robots]], widths[robots])
    pieces = _grown(pixels[table.pieces[~whole[table.piece_owner]]], widths[owners])
    for k, grown in [*zip(robots, hulls, strict=True), *zip(owners, pieces, strict=True)]:
        outlines[k].append(grown)
    return outlines


def _grown(corners: np.ndarray, widths: np.ndarray, directions: int = 12) -> np.ndarray:
    """Convex sets of pixel corners (N, most, 2) grown by `widths` (N,) px, as fixed-point convex
    polygons (N, directions, 2): their support points in `directions` directions, pushed out along
    them."""
    angle = 2.0 * np.pi * np.arange(directions) / directions
    unit = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    extreme = np.argmax(corners @ unit.T, axis=1)  # (N, directions)
    support = np.take_along_axis(corners, extreme[:, :, None], axis=1)
    return fixed(support + widths[:, None, None] * unit)
