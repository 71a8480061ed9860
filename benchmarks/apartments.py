"""Apartments nobody tuned on: seeded scenes of 4-6 furnished rooms, for roadmap reuse.

``apartment(seed)`` draws one from ``numpy.random.default_rng(seed)``: a 9-12 m x 7-10 m
floor split recursively into 4-6 rooms (living room, kitchen, bedroom, ... by size, the
smallest a bathroom), interior walls 0.1 m thick and 2 m high with one 0.9-1.1 m door in
every split (so the door graph is connected by construction), exterior walls just outside
the workspace as in ``l1_flat``, and 2-4 pieces of furniture per room (0.4-1.0 m high, never
within 0.8 m of a door, either side). Ten targets, spread over the rooms, are cups on the
furniture's tops, each reached as ``l1_flat``'s cup: gripper horizontal, 5 cm in front of the
cup, pointing from the room into the furniture. A room's furniture is drawn again until an
occupancy grid (5 cm cells, everything inflated by 0.4 m for the 0.7 m wide base) joins its
doors, the spots in front of its targets and (in the start's room) a spot for the tucked
robot; the whole floor's grid is checked last. ``write`` puts a scene in a folder with any of
the ten targets as its goal, furniture moved and obstacles added (the changed worlds of a
roadmap-reuse benchmark).

    .venv/bin/python benchmarks/apartments.py --seed 3 [--out results/apartments]
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
import yaml
from scipy import ndimage

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import ROOT

#: Targets per apartment; the first is the scene's goal.
TARGETS = 10
#: Wall thickness and height [m].
WALL, WALL_HEIGHT = 0.1, 2.0
#: Shortest side of a room [m].
MIN_ROOM = 2.6
#: Gap [m] between furniture and a wall's centre line (half the wall and 2 cm).
GAP = 0.07
#: Free floor kept in front of each door, either side [m], and beside its frame.
DOOR_DEPTH, DOOR_MARGIN = 0.8, 0.25
#: Occupancy grid: cell edge, inflation (the base's half width and 5 cm) [m].
CELL, INFLATION = 0.05, 0.4
#: Clearance [m] of the start's base centre: the tucked robot (base 0.67 m square) turns.
START_CLEARANCE = 0.6
#: Target geometry as l1_flat's cup: the cup's centre behind the front edge, the gripper's
#: point behind it, both above the top; the robot's spot in front of the edge [m].
CUP_DEPTH, GRASP_DEPTH, GRASP_HEIGHT, APPROACH = 0.15, 0.07, 0.075, 0.7
CUP_RADIUS, CUP_HEIGHT = 0.03, 0.12
#: Spacing of cups along a front [m], and their least distance from its ends.
SLOT_SPACING, SLOT_MARGIN = 0.4, 0.15
#: Tries at one room's furniture, at placing one piece, at a split's line.
ROOM_TRIES, PIECE_TRIES, SPLIT_TRIES = 300, 40, 40
#: Room names by size, largest first (and the smallest is the bathroom).
ROLES = ("living", "kitchen", "bedroom", "study", "dining")
#: Suffixes of wall and cup names (obstacle names avoid a trailing "_<digit>").
LETTERS = "abcdefghijklmnopqrstuvwxyz"


@dataclass(frozen=True)
class Kind:
    """A kind of furniture: ranges [m] of its height, its length along the wall it stands
    against and its depth from that wall (``depth`` None: a cylinder ``length`` across)."""

    name: str
    height: tuple[float, float]
    length: tuple[float, float]
    depth: tuple[float, float] | None = None
    wall: bool = True  #: stands against a wall (else anywhere 0.3 m off the walls)
    holds: bool = False  #: its flat top holds the cups targets reach for
    fixed: bool = False  #: built in: never among the furniture that may be moved


KINDS = {
    k.name: k
    for k in (
        Kind("counter", (0.88, 0.92), (1.6, 2.6), (0.6, 0.6), holds=True, fixed=True),
        Kind("vanity", (0.82, 0.88), (0.6, 1.0), (0.45, 0.5), holds=True, fixed=True),
        Kind("sideboard", (0.8, 0.95), (1.0, 1.6), (0.4, 0.5), holds=True),
        Kind("shelf", (0.9, 1.0), (0.8, 1.4), (0.3, 0.4), holds=True),
        Kind("desk", (0.72, 0.76), (1.0, 1.4), (0.6, 0.7), holds=True),
        Kind("nightstand", (0.5, 0.6), (0.4, 0.5), (0.4, 0.45), holds=True),
        Kind("bed", (0.45, 0.55), (1.4, 1.8), (2.0, 2.1)),
        Kind("sofa", (0.75, 0.85), (1.6, 2.2), (0.85, 0.95)),
        Kind("armchair", (0.8, 0.9), (0.8, 0.9), (0.8, 0.9)),
        Kind("bathtub", (0.55, 0.6), (1.5, 1.7), (0.7, 0.75), fixed=True),
        Kind("table", (0.72, 0.78), (1.0, 1.6), (0.7, 0.9), wall=False),
        Kind("round_table", (0.72, 0.76), (0.8, 1.0), wall=False),
        Kind("coffee_table", (0.4, 0.45), (0.7, 0.9), wall=False),
        Kind("stool", (0.45, 0.65), (0.35, 0.45), wall=False),
        Kind("plant", (0.6, 1.0), (0.4, 0.6)),
    )
}
#: Each room's furniture: the kinds whose tops may hold its targets (one of them is always
#: drawn), then the others it may have.
FURNISHING = {
    "living": (("sideboard", "shelf"), ("sofa", "coffee_table", "armchair", "plant")),
    "kitchen": (("counter",), ("table", "round_table", "stool", "sideboard")),
    "bedroom": (("nightstand", "sideboard", "desk"), ("bed", "shelf", "plant")),
    "study": (("desk", "shelf"), ("armchair", "plant", "sideboard", "stool")),
    "dining": (("sideboard",), ("table", "round_table", "plant", "shelf")),
    "bathroom": (("vanity", "shelf"), ("bathtub", "stool", "plant")),
}

Rect = tuple[float, float, float, float]  # x0, y0, x1, y1 [m]


def _overlap(a: Rect, b: Rect) -> bool:
    """Whether two rectangles share more than an edge."""
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _box_distance(x: np.ndarray, y: np.ndarray, centre: np.ndarray, half: np.ndarray):
    """Distance [m] of points (broadcast ``x``, ``y``) to an axis-aligned rectangle."""
    dx = np.maximum(np.abs(x - centre[0]) - half[0], 0.0)
    dy = np.maximum(np.abs(y - centre[1]) - half[1], 0.0)
    return np.hypot(dx, dy)


def _rounded(value: float, step: float = 0.05) -> float:
    """``value`` to the nearest multiple of ``step`` (to the millimetre: no float noise)."""
    return round(round(value / step) * step, 3)


@dataclass(frozen=True)
class Door:
    """A gap in an interior wall: the wall's line ``axis`` = ``line`` (axis 0: a wall along y
    at x = line), the gap's centre ``at`` along the wall and its ``width`` [m]."""

    axis: int
    line: float
    at: float
    width: float

    def point(self, offset: float) -> np.ndarray:
        """The point ``offset`` [m] across the wall from the gap's centre (towards +axis)."""
        p = np.array([self.at, self.at])
        p[self.axis] = self.line + offset
        return p

    def zone(self) -> Rect:
        """The floor kept free of furniture: DOOR_DEPTH either side, DOOR_MARGIN beside."""
        across = (self.line - WALL / 2 - DOOR_DEPTH, self.line + WALL / 2 + DOOR_DEPTH)
        along = (self.at - self.width / 2 - DOOR_MARGIN, self.at + self.width / 2 + DOOR_MARGIN)
        if self.axis == 0:
            return (across[0], along[0], across[1], along[1])
        return (along[0], across[0], along[1], across[1])


#: A split's wall: its axis and line (as a door's), its extent along the line, its door.
Split = tuple[int, float, float, float, Door]


@dataclass(frozen=True)
class Room:
    """A room: its name and extent between the walls' centre lines (or the workspace's edge)."""

    name: str
    rect: Rect

    def contains(self, p: np.ndarray) -> bool:
        """Whether point ``p`` lies strictly inside the room."""
        x0, y0, x1, y1 = self.rect
        return x0 < p[0] < x1 and y0 < p[1] < y1

    def doors(self, doors: list[Door]) -> list[Door]:
        """The doors in this room's walls."""
        return [
            d
            for d in doors
            if d.line in (self.rect[d.axis], self.rect[d.axis + 2])
            and self.rect[1 - d.axis] < d.at < self.rect[3 - d.axis]
        ]

    def inside(self, door: Door, offset: float) -> np.ndarray:
        """The point ``offset`` [m] into this room from ``door``'s centre."""
        sign = 1.0 if door.line == self.rect[door.axis] else -1.0
        return door.point(sign * offset)


@dataclass(frozen=True)
class Piece:
    """A piece of furniture: its kind, name, footprint (centre and half extents along x, y;
    a cylinder: its radius twice) and height [m]; against a wall, ``front`` is the unit normal
    of its front, pointing into the room."""

    kind: Kind
    name: str
    centre: np.ndarray
    half: np.ndarray
    height: float
    front: np.ndarray | None

    @property
    def footprint(self) -> Rect:
        """The footprint's bounding rectangle."""
        (x, y), (hx, hy) = self.centre, self.half
        return (x - hx, y - hy, x + hx, y + hy)

    def distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Distance [m] of points to the footprint."""
        if self.kind.depth is None:
            return np.maximum(np.hypot(x - self.centre[0], y - self.centre[1]) - self.half[0], 0)
        return _box_distance(x, y, self.centre, self.half)

    def slots(self) -> list[np.ndarray]:
        """Points [m] of the front edge (a holder's) where cups may stand in front of,
        SLOT_SPACING apart and SLOT_MARGIN from its ends."""
        if not self.kind.holds or self.front is None:
            return []
        n = self.front
        lateral = np.array([-n[1], n[0]])
        length = 2 * float(self.half @ np.abs(lateral))
        count = 1 + int((length - 2 * SLOT_MARGIN) // SLOT_SPACING)
        face = self.centre + n * float(self.half @ np.abs(n))
        return [face + lateral * (k - (count - 1) / 2) * SLOT_SPACING for k in range(count)]

    def obstacle(self) -> dict[str, object]:
        """The scene's obstacle entry."""
        position = [float(self.centre[0]), float(self.centre[1]), round(self.height / 2, 3)]
        if self.kind.depth is None:
            return {
                "name": self.name,
                "type": "cylinder",
                "radius": float(self.half[0]),
                "length": self.height,
                "position": position,
            }
        size = [round(2 * float(h), 3) for h in self.half] + [self.height]
        return {"name": self.name, "type": "box", "size": size, "position": position}


@dataclass(frozen=True)
class Target:
    """A cup on a piece's top and the pose reaching it: gripper point, yaw [rad] (the
    approach direction, from the room into the piece) and the spot [m] the robot would
    stand on."""

    piece: Piece
    cup: dict[str, object]
    position: list[float]
    yaw: float
    approach: np.ndarray

    def goal(self) -> dict[str, object]:
        """The scene's goal entry."""
        return {"position": self.position, "orientation": {"rpy": [0.0, 0.0, self.yaw]}}


class Grid:
    """The workspace's occupancy grid: CELL cells, each cell centre's clearance [m] from the
    walls (furniture is added per room, or for the whole floor)."""

    def __init__(self, width: float, height: float, walls: list[dict[str, object]]) -> None:
        self.origin = np.array([-width / 2, -height / 2])
        self.x = self.origin[0] + (np.arange(round(width / CELL)) + 0.5) * CELL
        self.y = self.origin[1] + (np.arange(round(height / CELL)) + 0.5) * CELL
        x, y = self.x[:, None], self.y[None, :]
        self.walls = np.full((len(self.x), len(self.y)), np.inf)
        for wall in walls:
            half = np.asarray(wall["size"][:2]) / 2  # type: ignore[index]
            centre = np.asarray(wall["position"][:2])  # type: ignore[index]
            self.walls = np.minimum(self.walls, _box_distance(x, y, centre, half))

    def window(self, rect: Rect) -> tuple[slice, slice]:
        """The cells whose centres lie in ``rect``."""
        i0, j0 = np.searchsorted(self.x, rect[0]), np.searchsorted(self.y, rect[1])
        i1, j1 = np.searchsorted(self.x, rect[2]), np.searchsorted(self.y, rect[3])
        return slice(int(i0), int(i1)), slice(int(j0), int(j1))

    def cell(self, p: np.ndarray) -> tuple[int, int]:
        """The indices of the cell holding point ``p``."""
        i, j = np.floor((p - self.origin) / CELL).astype(int)
        return int(i), int(j)

    def clearance(self, window: tuple[slice, slice], pieces: list[Piece]) -> np.ndarray:
        """Clearance of the window's cells from the walls and ``pieces``."""
        x, y = self.x[window[0], None], self.y[None, window[1]]
        clear = self.walls[window].copy()
        for piece in pieces:
            clear = np.minimum(clear, piece.distance(x, y))
        return clear


def _split_line(
    rng: np.random.Generator, rect: Rect, doors: list[Door]
) -> tuple[int, float] | None:
    """Where a wall may split ``rect`` (axis and line, as a door's; across its longer side if
    it can): both rooms MIN_ROOM deep, the wall 0.6 m clear of the doors in the walls it
    meets. None if nowhere."""
    for axis in sorted((0, 1), key=lambda a: rect[a] - rect[a + 2]):
        lo, hi = rect[axis], rect[axis + 2]
        if hi - lo < 2 * MIN_ROOM + 0.05:  # (+ 5 cm: no float noise in the draw below)
            continue
        across = (rect[1 - axis], rect[3 - axis])
        near = [d for d in doors if d.axis == 1 - axis and d.line in across and lo < d.at < hi]
        for _ in range(SPLIT_TRIES):
            line = _rounded(rng.uniform(lo + MIN_ROOM, hi - MIN_ROOM))
            if all(abs(line - d.at) >= d.width / 2 + WALL / 2 + 0.6 for d in near):
                return axis, line
    return None


def _split(
    rng: np.random.Generator, width: float, height: float, n: int
) -> tuple[list[Rect], list[Door], list[Split]]:
    """``n`` room extents, the doors joining them and the splits' walls: the largest room
    that can be split (:func:`_split_line`) is split by a wall with one door, so every room
    stays reachable; a floor that cannot be split into ``n`` is drawn again."""
    for _ in range(SPLIT_TRIES):
        rects: list[Rect] = [(-width / 2, -height / 2, width / 2, height / 2)]
        doors: list[Door] = []
        splits: list[Split] = []
        while len(rects) < n:
            by_size = sorted(rects, key=lambda r: (r[0] - r[2]) * (r[3] - r[1]))
            found = next(((r, cut) for r in by_size if (cut := _split_line(rng, r, doors))), None)
            if found is None:
                break
            rect, (axis, line) = found
            across = (rect[1 - axis], rect[3 - axis])
            gap = _rounded(rng.uniform(0.9, 1.1))
            at = _rounded(rng.uniform(across[0] + gap / 2 + 0.6, across[1] - gap / 2 - 0.6))
            door = Door(axis, line, at, gap)
            doors.append(door)
            splits.append((axis, line, *across, door))
            rects.remove(rect)
            a, b = list(rect), list(rect)
            a[axis + 2], b[axis] = line, line
            rects += [tuple(a), tuple(b)]  # type: ignore[list-item]
        else:
            return rects, doors, splits
    raise RuntimeError(f"a {width} m x {height} m floor does not split into {n} rooms")


def _walls(width: float, height: float, splits: list[Split]) -> list[dict[str, object]]:
    """Exterior walls just outside the workspace, and each split's wall as two segments
    beside its door."""
    t, h, z = WALL, WALL_HEIGHT, WALL_HEIGHT / 2
    x, y = round(width / 2 + t / 2, 3), round(height / 2 + t / 2, 3)
    boxes = [
        ("wall_west", [t, height + 2 * t, h], [-x, 0.0, z]),
        ("wall_east", [t, height + 2 * t, h], [x, 0.0, z]),
        ("wall_south", [width, t, h], [0.0, -y, z]),
        ("wall_north", [width, t, h], [0.0, y, z]),
    ]
    letters = iter(LETTERS)
    for axis, line, lo, hi, door in splits:
        for a, b in ((lo, door.at - door.width / 2), (door.at + door.width / 2, hi)):
            size, position = [t, round(b - a, 3), h], [line, round((a + b) / 2, 3), z]
            if axis == 1:
                size[:2], position[:2] = size[1::-1], position[1::-1]
            boxes.append((f"wall_{next(letters)}", size, position))
    return [{"name": n, "type": "box", "size": s, "position": p} for n, s, p in boxes]


def _place(rng: np.random.Generator, kind: Kind, name: str, room: Room) -> Piece | None:
    """One draw of a piece of ``kind`` in ``room``: against a random wall (front facing the
    room) or anywhere 0.3 m off the walls; None if it does not fit."""
    x0, y0, x1, y1 = room.rect
    length = _rounded(rng.uniform(*kind.length))
    depth = length if kind.depth is None else _rounded(rng.uniform(*kind.depth))
    height = round(float(rng.uniform(*kind.height)), 2)
    front = None
    if kind.wall:
        side = int(rng.integers(4))  # the wall it stands against: west, south, east, north
        front = np.array(((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[side])
        half = np.array([depth, length] if side % 2 == 0 else [length, depth]) / 2
        lo = np.array([x0, y0]) + GAP + half
        hi = np.array([x1, y1]) - GAP - half
        if np.any(lo > hi):
            return None
        centre = rng.uniform(lo, hi)
        across = side % 2  # the axis across the wall: 0 (x) for west and east
        centre[across] = (lo if side < 2 else hi)[across]
    else:
        half = np.array([length, depth] if rng.random() < 0.5 else [depth, length]) / 2
        lo = np.array([x0, y0]) + WALL / 2 + 0.3 + half
        hi = np.array([x1, y1]) - WALL / 2 - 0.3 - half
        if np.any(lo > hi):
            return None
        centre = rng.uniform(lo, hi)
    return Piece(kind, name, np.round(centre, 3), half, height, front)


def _component(
    labels: np.ndarray, grid: Grid, window: tuple[slice, slice], room: Room, p: np.ndarray
) -> int:
    """The label of ``room``'s free component holding point ``p`` (``labels``: the room's
    window of the grid), 0 for none."""
    if not room.contains(p):
        return 0
    i, j = grid.cell(p)
    return int(labels[i - window[0].start, j - window[1].start])


def _furnish(
    rng: np.random.Generator,
    room: Room,
    doors: list[Door],
    grid: Grid,
    needed: int,
    start: bool,
) -> tuple[list[Piece], list[tuple[Piece, np.ndarray]], np.ndarray | None]:
    """2-4 pieces for ``room``, drawn again until its grid joins its doors, ``needed`` spots
    in front of cup slots and, for the ``start`` room, a spot START_CLEARANCE from everything.
    Returns the pieces, the slots (piece, front point) reached from the doors, and the start
    spot (None unless ``start``)."""
    holders, others = FURNISHING[room.name]
    own = room.doors(doors)
    zones = [d.zone() for d in doors]
    window = grid.window(room.rect)
    for _ in range(ROOM_TRIES):
        first = str(rng.choice(holders))
        pool = [k for k in holders + others if k != first]
        kinds = [first] + [str(k) for k in rng.choice(pool, int(rng.integers(1, 4)), False)]
        pieces: list[Piece] = []
        for kind in kinds:
            name = f"{room.name}_{kind}"
            for _ in range(PIECE_TRIES):
                piece = _place(rng, KINDS[kind], name, room)
                if piece is None:
                    continue
                grown = tuple(
                    v + s * 0.05 for v, s in zip(piece.footprint, (-1, -1, 1, 1), strict=True)
                )
                if not any(_overlap(piece.footprint, z) for z in zones) and not any(
                    _overlap(grown, p.footprint) for p in pieces
                ):
                    pieces.append(piece)
                    break
            else:
                break
        if len(pieces) < len(kinds):
            continue
        clear = grid.clearance(window, pieces)
        labels, _ = ndimage.label(clear > INFLATION)
        label = partial(_component, labels, grid, window, room)
        door_labels = {label(room.inside(d, 0.2)) for d in own}
        if len(door_labels) != 1 or 0 in door_labels:
            continue
        main = door_labels.pop()
        slots = [
            (p, s)
            for p in pieces
            for s in p.slots()
            if label(s + p.front * APPROACH) == main  # type: ignore[operator]
        ]
        if len(slots) < needed:
            continue
        spot = None
        if start:
            cells = np.argwhere((labels == main) & (clear >= START_CLEARANCE))
            if not len(cells):
                continue
            i, j = cells[rng.integers(len(cells))]
            spot = np.array([grid.x[window[0]][i], grid.y[window[1]][j]])
        return pieces, slots, spot
    raise RuntimeError(f"{room.name}: no furniture in {ROOM_TRIES} tries joins its floor")


@dataclass(frozen=True)
class Apartment:
    """A drawn apartment: its seed, size [m], rooms, doors, walls, furniture, start base pose
    (x, y, theta) and targets."""

    seed: int
    size: tuple[float, float]
    rooms: list[Room]
    doors: list[Door]
    walls: list[dict[str, object]]
    furniture: list[Piece]
    start: list[float]
    targets: list[Target]

    @property
    def name(self) -> str:
        """The scene's name."""
        return f"a{self.seed}_apartment"

    def room_of(self, p: np.ndarray) -> str:
        """The name of the room holding point ``p``."""
        return next(r.name for r in self.rooms if r.contains(p))

    def joins(self, door: Door) -> tuple[str, str]:
        """The names of the two rooms ``door`` joins."""
        return self.room_of(door.point(-0.2)), self.room_of(door.point(0.2))

    def movable(self) -> list[str]:
        """Free-standing furniture holding no target: what a changed world may move."""
        held = {t.piece.name for t in self.targets}
        return [p.name for p in self.furniture if not p.kind.fixed and p.name not in held]

    def scene(self) -> dict[str, object]:
        """The scene, its goal the first target."""
        width, height = self.size
        return {
            "name": self.name,
            "description": (
                f"A generated apartment (benchmarks/apartments.py, seed {self.seed}): "
                f"{width:g} m x {height:g} m, {len(self.rooms)} rooms "
                f"({', '.join(r.name for r in self.rooms)}) joined by {len(self.doors)} doors, "
                f"{len(self.furniture)} pieces of furniture, {len(self.targets)} cups on them "
                "(cup_a, cup_b, ...: the targets, each reached 5 cm in front, gripper "
                "horizontal). The robot starts tucked."
            ),
            "robot": "pr2_right_arm",
            "workspace": {"x": [-width / 2, width / 2], "y": [-height / 2, height / 2]},
            "obstacles": self.walls
            + [p.obstacle() for p in self.furniture]
            + [t.cup for t in self.targets],
            "start": {"base": self.start, "arm": "tucked"},
            "goal": self.targets[0].goal(),
            "predefined_posture": "tucked",
        }


def build(seed: int) -> Apartment:
    """The apartment of ``seed`` (see the module docstring)."""
    rng = np.random.default_rng(seed)
    width, height = _rounded(rng.uniform(9.0, 12.0), 0.1), _rounded(rng.uniform(7.0, 10.0), 0.1)
    n = int(rng.integers(4, 7))
    rects, doors, splits = _split(rng, width, height, n)
    by_size = sorted(rects, key=lambda r: -(r[2] - r[0]) * (r[3] - r[1]))
    rooms = [
        Room(name, rect) for name, rect in zip((*ROLES[: n - 1], "bathroom"), by_size, strict=True)
    ]
    walls = _walls(width, height, splits)
    grid = Grid(width, height, walls)
    start_room = int(rng.integers(n))
    furniture: list[Piece] = []
    slots: dict[str, list[tuple[Piece, np.ndarray]]] = {}
    for k, room in enumerate(rooms):
        pieces, slots[room.name], spot = _furnish(
            rng, room, doors, grid, math.ceil(TARGETS / n), k == start_room
        )
        furniture += pieces
        if spot is not None:
            theta = float(rng.uniform(-np.pi, np.pi))
            start = [round(float(spot[0]), 3), round(float(spot[1]), 3), round(theta, 3)]
    # Round robin over the rooms, the start's last: the first target is in another room.
    order = [rooms[k].name for k in rng.permutation(n) if k != start_room]
    order.append(rooms[start_room].name)
    for name in order:
        rng.shuffle(slots[name])  # type: ignore[arg-type]
    picks = [slots[name][r] for r in range(TARGETS) for name in order if r < len(slots[name])]
    targets = [_target(k, *pick) for k, pick in enumerate(picks[:TARGETS])]
    apartment = Apartment(seed, (width, height), rooms, doors, walls, furniture, start, targets)
    _check_floor(apartment, grid)
    return apartment


def _target(k: int, piece: Piece, point: np.ndarray) -> Target:
    """The ``k``-th target: a cup on ``piece`` behind its front ``point``."""
    n = piece.front
    assert n is not None
    cup = point - n * CUP_DEPTH
    grasp = point - n * GRASP_DEPTH
    cup_z, grasp_z = piece.height + CUP_HEIGHT / 2, piece.height + GRASP_HEIGHT
    return Target(
        piece,
        {
            "name": f"cup_{LETTERS[k]}",
            "type": "cylinder",
            "radius": CUP_RADIUS,
            "length": CUP_HEIGHT,
            "position": [round(float(cup[0]), 3), round(float(cup[1]), 3), round(cup_z, 3)],
        },
        [round(float(grasp[0]), 3), round(float(grasp[1]), 3), round(grasp_z, 3)],
        round(math.atan2(0.0 - n[1], 0.0 - n[0]), 6),  # 0.0 - x, not -x: never -0 or -pi
        point + n * APPROACH,
    )


def _check_floor(apartment: Apartment, grid: Grid) -> None:
    """Raise unless the whole floor's grid joins the start to every target's spot."""
    window = (slice(0, len(grid.x)), slice(0, len(grid.y)))
    labels, _ = ndimage.label(grid.clearance(window, apartment.furniture) > INFLATION)
    start = labels[grid.cell(np.array(apartment.start[:2]))]
    for target in apartment.targets:
        if not start or labels[grid.cell(target.approach)] != start:
            raise RuntimeError(f"{apartment.name}: {target.cup['name']} is cut off from the start")


def apartment(seed: int) -> tuple[dict[str, object], list[dict[str, object]], list[str]]:
    """The scene of ``seed`` (its goal the first target), its 10 targets (goal entries), and
    the furniture a changed world may move."""
    drawn = build(seed)
    return drawn.scene(), [t.goal() for t in drawn.targets], drawn.movable()


def write(
    folder: Path,
    seed: int,
    goal_index: int = 0,
    moved: dict[str, list[float]] | None = None,
    added: list[dict[str, object]] | None = None,
) -> Path:
    """Write the scene of ``seed`` to ``folder`` as ``a<seed>_apartment-g<goal_index>.yaml``
    with target ``goal_index`` as its goal, the furniture in ``moved`` at new [x, y] (z kept)
    and the obstacles ``added`` appended; returns the file. (Changed worlds of one goal share
    a file name: give each its own folder.)"""
    scene, targets, _ = apartment(seed)
    scene["goal"] = targets[goal_index]
    moved = moved or {}
    obstacles: list[dict[str, object]] = scene["obstacles"]  # type: ignore[assignment]
    for o in obstacles:
        if o["name"] in moved:
            o["position"] = [*map(float, moved[o["name"]]), o["position"][2]]  # type: ignore[index]
    missing = set(moved) - {o["name"] for o in obstacles}
    if missing:
        raise KeyError(f"no obstacles {sorted(missing)} in {scene['name']}")
    scene["obstacles"] = obstacles + list(added or [])
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{scene['name']}-g{goal_index}.yaml"
    path.write_text(yaml.safe_dump(scene, sort_keys=False))
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "apartments")
    args = parser.parse_args()
    drawn = build(args.seed)
    path = write(args.out, args.seed)
    print(f"{path}: {drawn.size[0]:g} m x {drawn.size[1]:g} m")
    print(f"rooms ({len(drawn.rooms)}):")
    for room in drawn.rooms:
        x0, y0, x1, y1 = room.rect
        print(f"  {room.name:9} x {x0:6.2f}..{x1:6.2f}  y {y0:6.2f}..{y1:6.2f}")
    print(f"doors ({len(drawn.doors)}):")
    for door in drawn.doors:
        a, b = drawn.joins(door)
        centre = door.point(0.0)
        print(f"  {a} <-> {b}: {door.width:.2f} m at ({centre[0]:.2f}, {centre[1]:.2f})")
    print(f"furniture: {len(drawn.furniture)} pieces, movable: {', '.join(drawn.movable())}")
    print(f"start: {drawn.start} in the {drawn.room_of(np.array(drawn.start[:2]))}")
    print("targets:")
    for k, t in enumerate(drawn.targets):
        print(f"  {k}: {t.cup['name']} on the {t.piece.name}: {t.position}, yaw {t.yaw:+.3f}")


if __name__ == "__main__":
    main()
