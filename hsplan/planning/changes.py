"""A changed building: a roadmap made in a world that differs by a few obstacles, used again.

A saved roadmap (:mod:`hsplan.planning.roadmaps`) and a task step's roadmap in memory know
which world they were checked in by a guard: a digest of the workspace and one per obstacle
(its validated content and the files it names), with each obstacle's bounding box. When the
world a new run plans in differs from the roadmap's by a few obstacles (a chair moved, a
parcel put down, a box taken away), :func:`compare` names what was added, moved (changed) and
removed, and :func:`refresh` makes the roadmap true in the new world:

- Only what is new in the world can make a free vertex or edge collide: an added obstacle, or
  a moved one where it stands now. Removing an obstacle frees space and leaves every vertex
  and edge as free as it was (the edges found colliding with it are gone; new samples grow
  new ones).
- The robot at a vertex lies inside its reach sphere
  (:attr:`~hsplan.world.collision.CollisionChecker.reach_radius`, about the first arm joint,
  whatever the arm does), and along an edge inside the sphere swept along the edge; so a
  vertex whose sphere misses every new box, and an edge whose swept sphere does (the chord
  between its end points' sphere centres, widened by the radius and twice the centre's
  offset from the base axis), are as free as they were checked. The test is on the floor
  plane, conservative in height.
- The vertices near a new box become *suspect* and the edges near one unchecked again: the
  lazy search checks a suspect vertex when a path first uses it (removing every edge of one
  that collides, as it removes a colliding edge), and an unchecked edge likewise. So a warm
  query pays only for what its paths touch. Before a roadmap is saved the suspects left are
  checked off the clock (:func:`settle`) and those colliding dropped with their edges.
- A world that differs in its workspace, or in more than half its obstacles, or where more
  than half the roadmap lies near what changed, is "mostly different": refused (a file) or
  not recalled (a task step), naming what differs.

:class:`Refreshed` says what was kept, re-checked and dropped; ``hsplan plan`` prints it and
the result's ``roadmap`` record holds it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit

from hsplan.errors import ConfigError

if TYPE_CHECKING:
    from hsplan.planning.engine.lazyprm import RoadmapMemory
    from hsplan.problem import Problem
    from hsplan.world.collision import CollisionChecker
    from hsplan.world.shapes import Shape

#: Share of the obstacles, and of the roadmap's vertices near a change, above which a world
#: is mostly different.
MOSTLY = 0.5


def shape_box(shape: Shape) -> np.ndarray:
    """World axis-aligned bounding box (2, 3) of a shape's filter primitive [m]."""
    half = np.asarray(shape.half, dtype=float)
    if shape.kind == "sphere":
        half = np.full(3, half[0])
    corners = np.array(np.meshgrid(*[(-h, h) for h in half], indexing="ij")).reshape(3, -1).T
    world = (corners + shape.center) @ shape.pose[:3, :3].T + shape.pose[:3, 3]
    return np.stack([world.min(axis=0), world.max(axis=0)])


def world_guard(problem: Problem) -> dict[str, Any]:
    """The guard of ``problem``'s world: the workspace's digest and, per obstacle (by name),
    its digest and bounding box ``[xmin, ymin, zmin, xmax, ymax, zmax]``."""
    scene, path = problem.scene, problem.scene_path
    shapes = problem.checker.shapes
    counts = problem.obstacle_shapes
    if len(counts) != len(scene.obstacles):  # built by hand: one obstacle's boxes unknown
        counts = ()
    obstacles: dict[str, dict[str, Any]] = {}
    first = 0
    for i, obstacle in enumerate(scene.obstacles):
        entry: dict[str, Any] = {"digest": scene.obstacle_digest(obstacle, path)}
        if counts:
            mine = shapes[first : first + counts[i]]
            first += counts[i]
            if mine:
                boxes = np.stack([shape_box(s) for s in mine])
                box = np.concatenate([boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)])
                entry["box"] = [float(v) for v in box]
        obstacles[obstacle.name] = entry
    return {"workspace": scene.workspace_digest(), "obstacles": obstacles}


@dataclass(frozen=True)
class WorldChange:
    """What differs between a roadmap's world and a problem's: obstacles by name."""

    added: tuple[str, ...] = ()
    moved: tuple[str, ...] = ()  #: changed in place, shape, size or file
    removed: tuple[str, ...] = ()

    @property
    def none(self) -> bool:
        return not (self.added or self.moved or self.removed)

    @property
    def new(self) -> tuple[str, ...]:
        """Obstacles that stand where they did not: added or moved."""
        return self.added + self.moved

    def describe(self) -> str:
        """``added A, B, moved C, removed D`` (moved: moved or changed otherwise)."""
        parts = [
            f"{what} {', '.join(names)}"
            for what, names in (
                ("added", self.added),
                ("moved", self.moved),
                ("removed", self.removed),
            )
            if names
        ]
        return ", ".join(parts) or "nothing"


def compare(found: dict[str, Any], expected: dict[str, Any], what: str) -> WorldChange:
    """What changed from the roadmap's world guard ``found`` to the problem's ``expected``;
    a :class:`~hsplan.errors.ConfigError` starting with ``what`` if the workspace differs or
    most obstacles do."""
    old = found.get("obstacles")
    if not isinstance(old, dict) or not all(
        isinstance(v, dict) and isinstance(v.get("digest"), str) for v in old.values()
    ):
        raise ConfigError(f"{what}: the roadmap's guard has no obstacle digests")
    if found.get("workspace") != expected["workspace"]:
        raise ConfigError(
            f"{what}: the roadmap was made in another environment: the workspace differs; "
            "give another file, or delete this one to start cold"
        )
    new = expected["obstacles"]
    change = WorldChange(
        added=tuple(n for n in new if n not in old),
        moved=tuple(n for n in new if n in old and old[n]["digest"] != new[n]["digest"]),
        removed=tuple(n for n in old if n not in new),
    )
    changed = len(change.added) + len(change.moved) + len(change.removed)
    if changed > MOSTLY * max(len(old), len(new), 1):
        raise ConfigError(
            f"{what}: the roadmap was made in another environment: {changed} of "
            f"{max(len(old), len(new))} obstacles differ ({_short(change)}), more than "
            f"{MOSTLY:.0%}; give another file, or delete this one to start cold"
        )
    return change


def _short(change: WorldChange, limit: int = 6) -> str:
    text = change.describe()
    names = change.added + change.moved + change.removed
    if len(names) <= limit:
        return text
    return (
        f"{len(change.added)} added, {len(change.moved)} moved or changed, "
        f"{len(change.removed)} removed"
    )


@dataclass(frozen=True)
class Refreshed:
    """What :func:`refresh` did to a roadmap for a changed world."""

    change: WorldChange = field(default_factory=WorldChange)
    vertices: int = 0  #: in the roadmap
    edges: int = 0  #: live edges
    #: near a new obstacle's box (the robot's reach sphere on the floor plane)
    near_vertices: int = 0
    #: of those, touching a new obstacle (the robot's coarse spheres), dropped with their
    #: edges: some may be free, and the roadmap loses only density there
    dropped_vertices: int = 0
    dropped_edges: int = 0
    #: near a new box (where the problem does not say which shapes each obstacle is):
    #: checked again before a path uses them
    suspect_vertices: int = 0
    unchecked_again: int = 0  #: checked edges near a new box, marked unchecked
    kept_checked: int = 0  #: checked edges kept as checked
    time: float = 0.0  #: [s]

    def as_dict(self) -> dict[str, Any]:
        """The fields of :class:`~hsplan.planning.result.RoadmapReport` it fills."""
        return {
            "added": list(self.change.added),
            "moved": list(self.change.moved),
            "removed": list(self.change.removed),
            "vertices": self.vertices,
            "edges": self.edges,
            "near_vertices": self.near_vertices,
            "near_dropped": self.dropped_vertices,
            "near_dropped_edges": self.dropped_edges,
            "suspect_vertices": self.suspect_vertices,
            "unchecked_again": self.unchecked_again,
            "kept_checked": self.kept_checked,
        }


def new_boxes(change: WorldChange, expected: dict[str, Any]) -> np.ndarray:
    """Bounding boxes (k, 2, 3) of the obstacles that stand where they did not."""
    boxes = [
        np.asarray(expected["obstacles"][n]["box"], dtype=float).reshape(2, 3)
        for n in change.new
        if "box" in expected["obstacles"][n]
    ]
    return np.stack(boxes) if boxes else np.zeros((0, 2, 3))


def new_shapes(change: WorldChange, problem: Problem) -> np.ndarray | None:
    """Indices (of ``problem.checker.shapes``) of the obstacles that stand where they did
    not; None where the problem does not say which shapes each obstacle is."""
    counts = problem.obstacle_shapes
    obstacles = problem.scene.obstacles
    if len(counts) != len(obstacles):
        return None
    first = np.cumsum(counts) - np.asarray(counts, dtype=np.int64)
    new = set(change.new)
    rows = [
        np.arange(first[i], first[i] + counts[i])
        for i, obstacle in enumerate(obstacles)
        if obstacle.name in new
    ]
    return np.concatenate(rows).astype(np.int64) if rows else np.zeros(0, dtype=np.int64)


def refresh(
    memory: RoadmapMemory,
    checker: CollisionChecker,
    change: WorldChange,
    boxes: np.ndarray,
    what: str,
    fresh: np.ndarray | None = None,
) -> tuple[RoadmapMemory, Refreshed]:
    """``memory`` made true in the world of ``checker``, which differs from the roadmap's by
    ``change``; ``boxes`` (k, 2, 3) bound the obstacles that are new where they stand, and
    ``fresh`` are those obstacles (indices of ``checker.shapes``; None: not known). A
    :class:`~hsplan.errors.ConfigError` starting with ``what`` if more than half the roadmap
    is near them (the world is mostly different).

    A vertex near a new box (its reach sphere meets the box on the floor plane) is looked at
    again: where the robot's coarse spheres there touch no new obstacle it is free as
    before (the rest of the world did not change, and removed obstacles only free space);
    where they touch one it is dropped with its edges, unchecked (the ones that collide
    would each cost the search a round, checking them all would cost more than planning
    there afresh, and a free one dropped costs only density). Without ``fresh`` every near
    vertex is suspect instead, for the search to check when a path first uses it. A checked
    edge whose swept reach sphere may meet a new box is unchecked again; the rest is kept
    as checked."""
    from time import perf_counter

    started = perf_counter()
    states, edges = memory.states, memory.edges
    n, m = len(states), len(edges)
    if change.none or not len(boxes) or not n:
        kept = int(np.asarray(memory.valid).sum())
        report = Refreshed(change, n, m, kept_checked=kept, time=perf_counter() - started)
        return memory, report
    radius = checker.reach_radius
    anchors = checker.reach_anchors(states[:, :3])
    offset = float(np.hypot(*checker.reach_center[:2]))
    lo, hi = boxes[:, 0, :2], boxes[:, 1, :2]
    # Vertices whose reach sphere meets a new box (on the floor plane).
    near_vertex = np.asarray((_point_box_distance(anchors, lo, hi) <= radius).any(axis=1))
    if near_vertex.sum() > MOSTLY * n:
        raise ConfigError(
            f"{what}: {int(near_vertex.sum())} of the roadmap's {n} vertices are near what "
            f"changed ({_short(change)}), more than {MOSTLY:.0%}: the world is mostly "
            "different; give another file, or delete this one to start cold"
        )
    # Edges whose swept reach sphere may meet one: along an edge the sphere's centre stays
    # within twice its offset from the base axis of the chord between the end points'
    # centres, so the chord widened by that and the radius holds the edge's robot.
    reach = radius + 2 * offset
    edges = np.asarray(edges, dtype=np.int64)
    near_edge = _edges_near_boxes(
        np.ascontiguousarray(anchors),
        np.ascontiguousarray(edges[:, 0]),
        np.ascontiguousarray(edges[:, 1]),
        np.ascontiguousarray(lo),
        np.ascontiguousarray(hi),
        float(reach),
    )
    valid = np.asarray(memory.valid, dtype=bool) & ~near_edge
    drop = np.zeros(n, dtype=bool)
    if fresh is None:
        suspect: np.ndarray = near_vertex.copy()
    else:
        suspect = np.zeros(n, dtype=bool)
        rows = np.flatnonzero(near_vertex)
        drop[rows[checker.clearance_to(states[rows], fresh) <= 0.0]] = True
    if memory.suspect is not None:
        suspect |= np.asarray(memory.suspect, dtype=bool)
    refreshed = replace(
        memory,
        valid=valid,
        fine=np.asarray(memory.fine, dtype=bool) & valid,
        suspect=suspect if suspect.any() else None,
    ).without_vertices(drop)
    was_valid = np.asarray(memory.valid, dtype=bool)
    report = Refreshed(
        change,
        n,
        m,
        near_vertices=int(near_vertex.sum()),
        dropped_vertices=int(drop.sum()),
        dropped_edges=m - len(refreshed.edges),
        suspect_vertices=int((suspect & ~drop).sum()),
        unchecked_again=int((was_valid & near_edge).sum()),
        kept_checked=int(np.asarray(refreshed.valid).sum()),
        time=perf_counter() - started,
    )
    return refreshed, report


def warm_up() -> None:
    """Compile (or load from numba's cache) the refresh's kernel, once per process: a roadmap
    file is read after this, so that its reading time is the file's."""
    one = np.zeros(1, dtype=np.int64)
    _edges_near_boxes(np.zeros((1, 2)), one, one, np.zeros((1, 2)), np.ones((1, 2)), 0.1)


def _point_box_distance(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Distance (n, k) from each point (n, 2) to each box [lo, hi] (k, 2) on the plane."""
    gap = np.maximum(lo[None] - points[:, None], 0.0) + np.maximum(points[:, None] - hi[None], 0.0)
    return np.hypot(gap[..., 0], gap[..., 1])


@njit(cache=True)
def _segments_near_boxes(
    a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray, reach: float
) -> np.ndarray:
    """Whether each segment a[i]-b[i] (m, 2) comes within ``reach`` of a box (k, 2) on the
    plane: the compiled :func:`_segment_box_distance` (which the tests compare it with)."""
    out = np.zeros(a.shape[0], dtype=np.bool_)
    for i in range(a.shape[0]):
        out[i] = _near(a[i, 0], a[i, 1], b[i, 0], b[i, 1], lo, hi, reach)
    return out


@njit(cache=True)
def _edges_near_boxes(
    points: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    reach: float,
) -> np.ndarray:
    """:func:`_segments_near_boxes` of the segments ``points[low[i]]-points[high[i]]``, each
    first tested by its bounding box grown by ``reach`` (no temporaries per edge)."""
    out = np.zeros(low.shape[0], dtype=np.bool_)
    for i in range(low.shape[0]):
        ax, ay = points[low[i], 0], points[low[i], 1]
        bx, by = points[high[i], 0], points[high[i], 1]
        for j in range(lo.shape[0]):
            if (
                min(ax, bx) - reach <= hi[j, 0]
                and max(ax, bx) + reach >= lo[j, 0]
                and min(ay, by) - reach <= hi[j, 1]
                and max(ay, by) + reach >= lo[j, 1]
            ):
                out[i] = _near(ax, ay, bx, by, lo, hi, reach)
                break
    return out


@njit(cache=True)
def _near(
    ax: float, ay: float, bx: float, by: float, lo: np.ndarray, hi: np.ndarray, reach: float
) -> bool:
    """Whether the segment (ax, ay)-(bx, by) comes within ``reach`` of a box [lo, hi]."""
    dx, dy = bx - ax, by - ay
    length2 = max(dx * dx + dy * dy, 1e-300)
    for j in range(lo.shape[0]):
        # Liang-Barsky: does the segment enter the box?
        t0, t1 = 0.0, 1.0
        for start, d, low, high in ((ax, dx, lo[j, 0], hi[j, 0]), (ay, dy, lo[j, 1], hi[j, 1])):
            if d == 0.0:
                if start < low or start > high:
                    t0, t1 = 1.0, 0.0
            else:
                u, v = (low - start) / d, (high - start) / d
                t0, t1 = max(t0, min(u, v)), min(t1, max(u, v))
        if t0 <= t1:
            return True
        best = np.inf
        for px, py in ((ax, ay), (bx, by)):  # the end points to the box
            gx = max(lo[j, 0] - px, 0.0) + max(px - hi[j, 0], 0.0)
            gy = max(lo[j, 1] - py, 0.0) + max(py - hi[j, 1], 0.0)
            best = min(best, np.hypot(gx, gy))
        for cx, cy in (
            (lo[j, 0], lo[j, 1]),
            (lo[j, 0], hi[j, 1]),
            (hi[j, 0], hi[j, 1]),
            (hi[j, 0], lo[j, 1]),
        ):
            t = min(max(((cx - ax) * dx + (cy - ay) * dy) / length2, 0.0), 1.0)
            best = min(best, np.hypot(cx - ax - t * dx, cy - ay - t * dy))
        if best <= reach:
            return True
    return False


def _segment_box_distance(
    a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> np.ndarray:
    """Distance (m, k) from each segment a[i]-b[i] (m, 2) to each box [lo, hi] (k, 2) on the
    plane: 0 where the segment enters the box (Liang-Barsky clipping), else the least of its
    end points' distances to the box and the box corners' distances to it (two disjoint
    convex polygons are nearest at a vertex of one of them)."""
    d = (b - a)[:, None]  # (m, 1, 2)
    start = a[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        t_lo = (lo[None] - start) / d
        t_hi = (hi[None] - start) / d
    parallel = d == 0
    inside_slab = (start >= lo[None]) & (start <= hi[None])
    enter = np.where(parallel, np.where(inside_slab, -np.inf, np.inf), np.minimum(t_lo, t_hi))
    leave = np.where(parallel, np.where(inside_slab, np.inf, -np.inf), np.maximum(t_lo, t_hi))
    t0 = np.maximum(enter.max(axis=2), 0.0)
    t1 = np.minimum(leave.min(axis=2), 1.0)
    crosses = t0 <= t1
    ends = np.minimum(_point_box_distance(a, lo, hi), _point_box_distance(b, lo, hi))
    corners = np.stack(
        [lo, np.column_stack([lo[:, 0], hi[:, 1]]), hi, np.column_stack([hi[:, 0], lo[:, 1]])],
        axis=1,
    )  # (k, 4, 2)
    seg = b - a
    length2 = np.maximum((seg**2).sum(axis=1), 1e-300)[:, None, None]
    rel = corners[None] - a[:, None, None]  # (m, k, 4, 2)
    t = np.clip((rel * seg[:, None, None]).sum(axis=3) / length2, 0.0, 1.0)
    nearest = a[:, None, None] + t[..., None] * seg[:, None, None]
    to_corner = np.hypot(*(corners[None] - nearest).transpose(3, 0, 1, 2)).min(axis=2)
    return np.where(crosses, 0.0, np.minimum(ends, to_corner))


def shape_change(old: list[Shape], new: list[Shape]) -> tuple[WorldChange, np.ndarray, np.ndarray]:
    """What differs between two worlds given as shapes (a task's steps: an object picked or
    placed), by name, geometry and pose: the change by name, and the boxes and indices (in
    ``new``) of the shapes that stand where they did not."""

    def key(shape: Shape) -> tuple[object, ...]:
        return (
            shape.name,
            id(shape.geometry),
            shape.kind,
            shape.pose.tobytes(),
            shape.half.tobytes(),
            shape.center.tobytes(),
        )

    before = {key(s) for s in old}
    after = {key(s) for s in new}
    rows = [i for i, s in enumerate(new) if key(s) not in before]
    fresh = [new[i] for i in rows]
    gone = {s.name for s in old if key(s) not in after}
    names_before = {s.name for s in old}
    change = WorldChange(
        added=tuple(dict.fromkeys(s.name for s in fresh if s.name not in names_before)),
        moved=tuple(dict.fromkeys(s.name for s in fresh if s.name in names_before)),
        removed=tuple(sorted(gone - {s.name for s in new})),
    )
    boxes = np.stack([shape_box(s) for s in fresh]) if fresh else np.zeros((0, 2, 3))
    return change, boxes, np.asarray(rows, dtype=np.int64)


def settle(memory: RoadmapMemory, checker: CollisionChecker) -> tuple[RoadmapMemory, int, int]:
    """``memory`` with its suspect vertices checked: the colliding ones dropped with their
    edges, the others no longer suspect; and how many vertices and edges were dropped."""
    if memory.suspect is None or not np.asarray(memory.suspect).any():
        return memory, 0, 0
    suspect = np.flatnonzero(memory.suspect)
    drop = np.zeros(len(memory.states), dtype=bool)
    drop[suspect[~checker.are_free(memory.states[suspect])]] = True
    kept = replace(memory, suspect=None).without_vertices(drop)
    return kept, int(drop.sum()), len(memory.edges) - len(kept.edges)
