"""Collision checking of the robot against itself and the scene's obstacles.

Two answers to the same question, which must always agree:

* the exact check: pinocchio + coal over every collision pair (the URDF's collision meshes,
  self pairs filtered by the SRDF, every robot body against every obstacle);
* the fast check used by planners: a conservative pre-filter finds the few pairs that
  *might* touch, then the exact coal check runs on those pairs only. A pair the filter
  clears cannot collide, so the fast check is exactly the exact check, only cheaper.

The filter, in the order it runs:

1. self pairs whose relative pose one or two arm joints set: certified-free tables over
   those joints (:mod:`hsplan.world.certify`), one lookup per state;
2. the other self pairs: coarse sphere covers of both bodies (:mod:`hsplan.world.spheres`),
   sphere against sphere, for a batch in one compiled call (:mod:`hsplan.world.self_spheres`);
3. robot-obstacle pairs: a floor grid lists the obstacles within the robot's reach of where
   the base stands (:class:`~hsplan.world.shapes.ReachGrid`), then every coarse sphere is
   tested against a distance lower bound of each of them, in one compiled call
   (:mod:`hsplan.world.obstacle_spheres`).

The suspects meet coal by state, most overlapping first (:mod:`hsplan.world.suspect_order`).

Self pairs between bodies that never move relative to each other (torso, head and left arm
locked onto the base) are checked once, when the checker is built, and stay in the exact
check. Self pairs depend on the arm joints alone (every body moves with the base), so an arm
configuration can be remembered (:meth:`CollisionChecker.remember_arm`): states holding exactly
that arm then skip the self pairs, whose verdict was decided once. :meth:`CollisionChecker.are_free` runs the filter in numpy over chunks of states;
:meth:`CollisionChecker.is_free` has its own one-state path, since numpy's cost per call
(about a microsecond, whatever the size) would dominate there.
"""

from __future__ import annotations

import functools
import itertools
import math
import weakref
from collections.abc import Iterator
from dataclasses import dataclass, field
from time import perf_counter
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from hsplan.errors import ProblemError, RobotModelError
from hsplan.robot.constraints import KeepLevelConstraint
from hsplan.robot.model import RobotModel
from hsplan.world import obstacle_spheres, self_spheres, suspect_order
from hsplan.world.attached import HeldBody
from hsplan.world.bodies import BodySpheres, transform_points
from hsplan.world.certify import certify_box
from hsplan.world.floor import SolidFloor, base_points
from hsplan.world.motion_certificates import Certifier, clearance_to
from hsplan.world.shapes import ReachGrid, Shape, ShapeField
from hsplan.world.spheres import cover_geometry, merge_spheres


@dataclass(frozen=True)
class CollisionReport:
    """What collides in one configuration (exact check over all pairs)."""

    free: bool
    pairs: tuple[tuple[str, str], ...]  #: colliding (body, body) pairs; empty when free

    def named(self, most: int = 5) -> str:
        """The first ``most`` colliding pairs as ``a <-> b, c <-> d`` (for messages)."""
        return ", ".join(f"{a} <-> {b}" for a, b in self.pairs[:most])


@dataclass
class CheckStats:
    """Counters of a checker's work since its creation (or the last :meth:`reset`)."""

    states: int = 0  #: configurations checked
    exact_pairs: int = 0  #: pairs handed to the exact coal check
    time: float = 0.0  #: wall-clock time in checks [s]
    extra: dict[str, float] = field(default_factory=dict)

    def reset(self) -> None:
        self.states = self.exact_pairs = 0
        self.time = 0.0


class CollisionChecker:
    """State validity for one robot in one scene.

    ``sphere_radius`` and ``coarse_radius`` [m] bound the fine and coarse covering spheres of
    the robot bodies: smaller spheres filter more tightly but cost more numpy work. Self pairs
    that depend on one (two) arm joints only are looked up in certified tables of
    ``table_cells`` (``table_cells_2d`` squared) cells over the joints' ranges (see
    :mod:`hsplan.world.certify`); both must be powers of two.

    ``held`` are the shapes of an object the robot holds (:mod:`hsplan.world.attached`): robot
    bodies after the robot's own, paired with every robot link but their touch links and with
    every obstacle (but their supports on the lift line). ``constraint`` is a path constraint
    (:class:`~hsplan.robot.constraints.KeepLevelConstraint`): a state off it is not valid,
    whatever its collisions.
    """

    def __init__(
        self,
        robot: RobotModel,
        shapes: list[Shape],
        *,
        sphere_radius: float = 0.06,
        coarse_radius: float = 0.25,
        table_cells: int = 4096,
        table_cells_2d: int = 128,
        held: tuple[HeldBody, ...] = (),
        constraint: KeepLevelConstraint | None = None,
    ) -> None:
        self.robot = robot
        self.shapes = shapes
        self.field = ShapeField(shapes)
        self.stats = CheckStats()
        self.held = tuple(held)
        self.constraint = constraint
        self._options: dict[str, Any] = {
            "sphere_radius": sphere_radius,
            "coarse_radius": coarse_radius,
            "table_cells": table_cells,
            "table_cells_2d": table_cells_2d,
        }
        model = robot.pin_model
        gm = robot.geom_model.copy()
        n_body = gm.ngeoms
        self.n_body = n_body  #: the robot's own bodies (the held ones come after them)
        self_pairs = [(p.first, p.second) for p in gm.collisionPairs]
        parents = np.array([g.parentJoint for g in gm.geometryObjects])
        varying = [(a, b) for a, b in self_pairs if parents[a] != parents[b]]
        robot_varying = len(varying)
        constant = robot.rigid_pairs()
        held_constant: list[tuple[int, int]] = []
        link = [model.frames[g.parentFrame].name for g in gm.geometryObjects]
        for body in self.held:
            k = gm.addGeometryObject(
                pin.GeometryObject(
                    body.name,
                    body.joint,
                    model.frames[robot.ee_frame_id].parentFrame,
                    pin.SE3(body.placement),
                    body.shape.geometry,
                )
            )
            for other in range(n_body):
                if link[other] in body.touch:
                    continue
                if parents[other] == body.joint:
                    held_constant.append((other, k))
                else:
                    varying.append((other, k))
        n_robot = gm.ngeoms
        self.n_robot = n_robot
        parents = np.array([g.parentJoint for g in gm.geometryObjects])
        constant = constant + held_constant
        gm.removeAllCollisionPairs()
        # Pinocchio's model holds the robot's bodies and self pairs only: varying self pairs,
        # then constant ones. Obstacles stay out of it, so that placing the bodies costs the
        # same with ten or ten thousand obstacles and no pair objects are made per body and
        # obstacle; a robot-obstacle pair is a number (_obstacle_pair) checked by coal.
        for a, b in varying:
            gm.addCollisionPair(pin.CollisionPair(a, b))
        for a, b in constant:
            gm.addCollisionPair(pin.CollisionPair(a, b))
        self._self_count = len(varying)
        self._obstacles = _Obstacles(shapes)
        n_obstacles = len(shapes)
        #: Pair number of (robot body k, obstacle o): after the varying self pairs.
        self._obstacle_pair = (
            len(varying)
            + np.arange(n_robot)[:, None] * n_obstacles
            + np.arange(n_obstacles)[None, :]
        )
        self.geom_model = gm
        self.geom_data = gm.createData()
        self.data = model.createData()
        self._body_geometry = [g.geometry for g in gm.geometryObjects]
        #: Corners (bodies, 8, 3) of each body's local AABB, in its geometry frame.
        self._body_corners = np.array([_aabb_corners(g) for g in self._body_geometry])
        self.names = [g.name for g in gm.geometryObjects] + [s.name for s in shapes]
        self._check_constant_pairs()

        # Covers and certified tables depend on the robot alone and take most of the
        # construction time: checkers of one RobotModel share them (read-only).
        robot_cache = _ROBOT_CACHE.setdefault(robot, {})
        cache_key = (sphere_radius, coarse_radius, table_cells, table_cells_2d)
        cached = robot_cache.get(cache_key)
        if cached is None:
            # Two sphere covers per body, both in the body's parent-joint frame: a fine one
            # (radius <= sphere_radius) and a coarse one merged from it (<= coarse_radius).
            fine = [
                cover_geometry(g.geometry, np.asarray(g.placement.homogeneous), sphere_radius)
                for g in gm.geometryObjects[:n_body]
            ]
            coarse = [merge_spheres(c, r, coarse_radius) for c, r in fine]
        else:
            fine, coarse, _ = cached
        robot_fine, robot_coarse = fine, coarse
        if self.held:
            held_fine = [
                cover_geometry(b.shape.geometry, b.placement, sphere_radius) for b in self.held
            ]
            fine = fine + held_fine
            coarse = coarse + [merge_spheres(c, r, coarse_radius) for c, r in held_fine]
        self._fine = BodySpheres(fine, parents[:n_robot])
        self._coarse = BodySpheres(coarse, parents[:n_robot])
        self._field_arrays = (self.field.origin, self.field.rot_t, self.field.half, self.field.rho)
        # Body-obstacle pair index per stored coarse body (the coarse storage order).
        self._obstacle_pair_stored = self._obstacle_pair[self._coarse.order]
        self._pin_idx = np.array([j.idx_q for j in robot.arm_joints])
        self._continuous = np.array([j.kind == "continuous" for j in robot.arm_joints])
        self._table_cells = table_cells
        self._table_cells_2d = table_cells_2d
        if cached is None:
            # Tables of the robot's own pairs (those of a held body are left to the spheres).
            self._tables = self._certified_tables(varying[:robot_varying])
            robot_cache[cache_key] = (robot_fine, robot_coarse, self._tables)
        else:
            self._tables = cached[2]
        # Pairs of a held body with a support, exempt on its lift line: pair number -> body.
        self._lift_pairs: dict[int, HeldBody] = {}
        for k, body in enumerate(self.held, start=n_body):
            if body.lift is None:
                continue
            for o, shape in enumerate(shapes):
                if shape.name in body.lift.supports:
                    self._lift_pairs[int(self._obstacle_pair[k, o])] = body
        # Transposed (cells + 1, pairs), True where a pair is *not* certified free: one
        # contiguous row per state.
        self._tables_t = {
            key: (pairs, np.ascontiguousarray(~table.T))
            for key, (pairs, table) in self._tables.items()
        }
        tabled = {p for pairs, _ in self._tables.values() for p in pairs.tolist()}
        # The other self pairs: every coarse sphere of one body against every coarse sphere
        # of the other, as sphere pairs (self_a[k], self_b[k]) contiguous by pair.
        sa, sb, starts, pair_ids = [], [], [], []
        total = 0
        for p, (a, b) in enumerate(varying):
            if p in tabled:
                continue
            ia, ib = self._coarse.of_body(a), self._coarse.of_body(b)
            starts.append(total)
            pair_ids.append(p)
            total += len(ia) * len(ib)
            sa.append(np.repeat(ia, len(ib)))
            sb.append(np.tile(ib, len(ia)))
        self._self_pairs = np.asarray(pair_ids, dtype=int)
        self._self_a = np.concatenate(sa) if sa else np.zeros(0, dtype=int)
        self._self_b = np.concatenate(sb) if sb else np.zeros(0, dtype=int)
        self._self_starts = np.asarray(starts, dtype=int)
        radii = self._coarse.radius
        self._self_reach = radii[self._self_a] + radii[self._self_b]  #: contact distance [m]
        self._self_reach2 = self._self_reach**2
        # Self pair of each sphere pair.
        self._self_pair_of = np.repeat(
            self._self_pairs, np.diff(np.append(self._self_starts, len(self._self_a)))
        )
        self._reach_center, self._reach_radius = self._reach_sphere()
        self._reach_grid = self._build_reach_grid()
        self._continuous_list = self._continuous.tolist()
        self._build_single_layout()
        #: Arm configurations whose self-collision verdict is known (see remember_arm).
        self._known_arms: list[tuple[list[float], bool]] = []

    # --- public API -----------------------------------------------------------------------

    @property
    def sphere_count(self) -> tuple[int, int]:
        """Number of (coarse, fine) covering spheres."""
        return len(self._coarse), len(self._fine)

    @property
    def pair_count(self) -> int:
        """Collision pairs of the exact check (self, robot-obstacle and constant self pairs)."""
        return len(self.geom_model.collisionPairs) + self.n_robot * len(self.shapes)

    def with_world(
        self,
        shapes: list[Shape],
        *,
        held: tuple[HeldBody, ...] = (),
        constraint: KeepLevelConstraint | None = None,
    ) -> CollisionChecker:
        """A checker of the same robot and parameters in another world: other obstacles, a
        held object, a path constraint (the steps of a task that carries)."""
        return CollisionChecker(
            self.robot, shapes, held=held, constraint=constraint, **self._options
        )

    @functools.cached_property
    def solid_floor(self) -> SolidFloor:
        """Where the base certainly collides with upright solid obstacles, whatever the arm
        (:mod:`hsplan.world.floor`): the lazy planner's edge pre-filter."""
        rigid = [
            (g.geometry, np.asarray(g.placement.homogeneous))
            for g in self.geom_model.geometryObjects[: self.n_robot]
            if g.parentJoint == 1
        ]
        return SolidFloor.build(self.shapes, base_points(rigid))

    @functools.cached_property
    def certifier(self) -> Certifier | None:
        """Certificates of motion segments free of collision (:mod:`hsplan.world.motion_certificates`),
        for edge checks to skip the states they prove free; None with a path constraint,
        which a clearance says nothing of."""
        if self.constraint is not None:
            return None
        return Certifier(
            self.robot,
            self._coarse,
            self.field,
            self.reach_anchors,
            self._reach_height,
            self._reach_radius,
        )

    def clearance_to(self, qs: np.ndarray, obstacles: np.ndarray) -> np.ndarray:
        """A lower bound (N,) [m] of each state's distance to the obstacles ``obstacles``
        (indices of :attr:`shapes`) alone, at most
        :data:`~hsplan.world.motion_certificates.MARGIN`: 0 or less where the robot's coarse
        spheres touch one (:func:`~hsplan.world.motion_certificates.clearance_to`)."""
        return clearance_to(self.robot, self._coarse, self.field, qs, obstacles)

    @property
    def reach_center(self) -> np.ndarray:
        """Centre (3,) of the reach sphere in the base frame [m] (see :attr:`reach_radius`)."""
        return np.asarray(self._reach_center, dtype=float).copy()

    @property
    def reach_radius(self) -> float:
        """Radius [m] around the first arm joint that contains the robot in any arm posture."""
        return self._reach_radius

    def obstacles_near(self, base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The obstacles the robot may reach standing at base poses (N, 3) [m, rad] in any arm
        configuration (a conservative floor-grid lookup), as (pose, obstacle) index pairs
        sorted by pose, then obstacle."""
        base = np.atleast_2d(base)
        ax, ay = self._floor_anchor(base[:, 0], base[:, 1], np.cos(base[:, 2]), np.sin(base[:, 2]))
        return self._reach_grid.pairs(np.column_stack([ax, ay]))

    def reach_anchors(self, base: np.ndarray) -> np.ndarray:
        """World floor positions (N, 2) of the reach sphere's centre for base poses (N, 3):
        the robot at a base pose, in any arm posture, lies within :attr:`reach_radius` of it."""
        base = np.atleast_2d(np.asarray(base, dtype=float))
        ax, ay = self._floor_anchor(base[:, 0], base[:, 1], np.cos(base[:, 2]), np.sin(base[:, 2]))
        return np.column_stack([ax, ay])

    def _floor_anchor(self, x: Any, y: Any, cos_t: Any, sin_t: Any) -> tuple[Any, Any]:
        """World floor position of the reach sphere's centre for base (x, y, theta): python
        floats (the one-state check) or arrays alike. world = root (Rz(theta) anchor + (x, y))."""
        ax = x + cos_t * self._anchor[0] - sin_t * self._anchor[1]
        ay = y + sin_t * self._anchor[0] + cos_t * self._anchor[1]
        r00, r01, r10, r11, tx, ty = self._root_xy
        return r00 * ax + r01 * ay + tx, r10 * ax + r11 * ay + ty

    @property
    def tabled_pairs(self) -> int:
        """Self pairs answered by certified one-joint tables."""
        return sum(len(pairs) for pairs, _ in self._tables.values())

    def remember_arm(self, arm: np.ndarray) -> bool:
        """Decide once whether the arm configuration ``arm`` collides with the robot itself.

        Every robot body moves with the base, so the self pairs' verdict depends on the arm
        joints alone. From now on, states whose arm equals ``arm`` exactly (a harmonious
        sampler's R_b samples and the edges between them, all at the predefined posture)
        skip the self pairs and check the obstacle pairs only. A tucked arm lies so close to
        the body that the sphere filter hands some 20-40 self pairs per state to coal; this
        is what keeps those states as cheap as any other. Returns whether it is self-free.
        """
        values = np.asarray(arm, dtype=float).tolist()
        for known, free in self._known_arms:
            if known == values:
                return free
        q = np.concatenate([np.zeros(3), np.asarray(arm, dtype=float)])
        model, data, gm, gd = self.robot.pin_model, self.data, self.geom_model, self.geom_data
        pin.updateGeometryPlacements(model, data, gm, gd, self.robot.to_pin(q))
        free = not any(pin.computeCollision(gm, gd, k) for k in range(self._self_count))
        self._known_arms.append((values, free))
        return free

    def _known_arm(self, arm: list[float]) -> bool | None:
        for known, free in self._known_arms:
            if known == arm:
                return free
        return None

    def _known_rows(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rows of ``qs`` whose arm is remembered: (known mask, self-free mask)."""
        known = np.zeros(len(qs), dtype=bool)
        self_free = np.ones(len(qs), dtype=bool)
        for arm, free in self._known_arms:
            rows = np.all(qs[:, 3:] == np.asarray(arm), axis=1)
            known |= rows
            if not free:
                self_free &= ~rows
        return known, self_free

    def warm_up(self) -> None:
        """Load the batch filter's compiled kernels (from numba's cache: some 0.02 s, once per
        process) on a made-up batch, so that a planner's first batch check does not pay for
        it: :func:`hsplan.planning.run.run_planner` calls this before any planner's clock
        starts, as the planners load the engine's kernels; the edge checks' certificates
        (:attr:`certifier`, a floor lookup of their own) are built here too. Checks nothing:
        no counts, no remembered arm."""
        q = np.concatenate([np.zeros(3), np.clip(0.0, self.robot.arm_lower, self.robot.arm_upper)])
        centers = self._coarse.world(self.robot.joint_placements(np.repeat(q[None], 2, axis=0)))
        if len(self._self_pairs):
            self._self_suspects(centers, [], [], [])
        if self.field.count:
            one = np.zeros(1, dtype=np.int64)
            obstacle_spheres.suspects(
                centers,
                self._coarse.radius,
                self._coarse.segment_starts,
                one,
                one,
                self._field_arrays,
                self._obstacle_pair_stored,
            )
        suspect_order.by_state(np.zeros(1, dtype=np.int64), np.zeros(1), 2)
        if self.certifier is not None:  # built here, and its kernel loaded
            self.certifier.clearances(np.repeat(q[None], 2, axis=0))

    def is_free(self, q: np.ndarray) -> bool:
        """Whether one configuration is collision-free (fast path, same answer as exact)."""
        start = perf_counter()
        free = self._one_free(q)
        self.stats.states += 1
        self.stats.time += perf_counter() - start
        return free

    def are_free(self, qs: np.ndarray) -> np.ndarray:
        """Collision-freeness of a batch (N, dof) of configurations: bool array (N,) (and, with
        a constraint, whether each state meets it: a state off it is not checked further)."""
        start = perf_counter()
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        if self.constraint is None:
            free = self._batch_free(qs)
        else:
            free = self.constraint.satisfied(qs)
            rows = np.flatnonzero(free)
            if len(rows):
                free[rows] = self._batch_free(qs[rows])
        self.stats.states += len(qs)
        self.stats.time += perf_counter() - start
        return free

    def _batch_free(self, qs: np.ndarray) -> np.ndarray:
        """The collision part of :meth:`are_free` (without the time and state counts)."""
        if len(qs) < _SMALL_BATCH:
            # The one-state path is cheaper than numpy's fixed cost for a few states.
            return np.array([self._one_free(q) for q in qs], dtype=bool)
        free = np.ones(len(qs), dtype=bool)
        # Chunks bound the filter's temporaries (a few MB).
        for lo in range(0, len(qs), _CHUNK):
            chunk = qs[lo : lo + _CHUNK]
            states, pairs = self._suspects(chunk, self.robot.joint_placements(chunk))
            known, self_free = self._known_rows(chunk)
            if known.any():  # remembered arms: their self pairs are decided already
                keep = ~(known[states] & (pairs < self._self_count))
                keep &= self_free[states]
                states, pairs = states[keep], pairs[keep]
            free[lo : lo + _CHUNK] = self._resolve(states, pairs, self.to_pin_batch(chunk))
            free[lo : lo + _CHUNK] &= self_free
        return free

    def _one_free(self, q: np.ndarray) -> bool:
        """The one-state fast path of :meth:`is_free` (without the time and state counts).

        Numpy costs about a microsecond per call whatever the array size, so this path uses
        pinocchio's forward kinematics, python floats for the table and floor-grid lookups,
        and a handful of numpy calls for the sphere pairs.
        """
        values = np.asarray(q, dtype=float).tolist()
        remembered = self._known_arm(values[3:]) if self._known_arms else None
        if remembered is False:
            return False
        x, y, theta = values[0], values[1], values[2]
        cos_t, sin_t = math.cos(theta), math.sin(theta)
        q_pin = [x, y, cos_t, sin_t]
        for value, continuous in zip(values[3:], self._continuous_list, strict=True):
            if continuous:
                q_pin += (math.cos(value), math.sin(value))
            else:
                q_pin.append(value)
        model, data = self.robot.pin_model, self.data
        pin.forwardKinematics(model, data, np.array(q_pin))
        if self.constraint is not None and not self.constraint.satisfied_rotation(
            data.oMi[self.robot.ee_joint].rotation
        ):
            return False

        # Self pairs in certified tables: the cell's list of pairs not certified free.
        suspects: list[int] = []
        for axes, patterns, pattern_of, outside in () if remembered else self._single_tables:
            flat = 0
            for arm_index, lower, scale, cells, continuous in axes:
                value = values[3 + arm_index]
                if continuous:
                    value = (value - lower) % _TWO_PI + lower
                cell = math.floor((value - lower) * scale)
                if not 0 <= cell < cells:
                    flat = outside
                    break
                flat = flat * cells + cell
            suspects += patterns[pattern_of[flat]]

        # Coarse sphere centres of every body: one matmul of the joint frames with the
        # spheres' homogeneous local coordinates, laid out (joint, 4, slot).
        oMi = data.oMi
        frames = np.array([oMi[j].homogeneous for j in self._single_joints])
        world = np.matmul(frames, self._single_local).ravel()
        if len(self._self_pairs) and not remembered:
            delta = world.take(self._single_a) - world.take(self._single_b)  # (3, sphere pairs)
            delta *= delta
            near = np.flatnonzero(delta.sum(axis=0) <= self._self_reach2)
            if len(near):
                suspects += dict.fromkeys(self._self_pair_of[near].tolist())

        # Obstacles: the floor grid names the few within reach of the base, if any.
        if self.field.count:
            near_obstacles = self._reach_grid.candidates(*self._floor_anchor(x, y, cos_t, sin_t))
            if len(near_obstacles):
                suspects += self._obstacle_suspects_one(world, near_obstacles)

        if not suspects:
            return True
        gm, gd = self.geom_model, self.geom_data
        pin.updateGeometryPlacements(model, data, gm, gd)  # from data.oMi above
        checked = 0
        free = True
        for p in suspects:
            checked += 1
            if self._pair_collides(p):
                free = False
                break
        self.stats.exact_pairs += checked
        return free

    def exact_is_free(self, q: np.ndarray) -> bool:
        """Reference answer: pinocchio's exact check over every self pair, coal's over every
        robot-obstacle pair (skipping only pairs whose bounding boxes are apart)."""
        q = np.asarray(q, dtype=float)
        if self.constraint is not None and not self.constraint.satisfied(q[None])[0]:
            return False
        q_pin = self.robot.to_pin(q)
        model, data, gm, gd = self.robot.pin_model, self.data, self.geom_model, self.geom_data
        if pin.computeCollisions(model, data, gm, gd, q_pin, True):
            return False
        return not any(True for _ in self._obstacle_hits(stop_at_first=True))

    def report(self, q: np.ndarray) -> CollisionReport:
        """Every colliding pair of one configuration, by body name (exact check)."""
        q_pin = self.robot.to_pin(np.asarray(q, dtype=float))
        pin.computeCollisions(
            self.robot.pin_model, self.data, self.geom_model, self.geom_data, q_pin, False
        )
        hits = []
        for k, result in enumerate(self.geom_data.collisionResults):
            if result.isCollision():
                pair = self.geom_model.collisionPairs[k]
                hits.append((self.body_name(pair.first), self.body_name(pair.second)))
        for k, o in self._obstacle_hits(stop_at_first=False):
            hits.append((self.body_name(k), self.shapes[o].name))
        if self.constraint is not None:
            tilt = float(self.constraint.tilt(np.asarray(q, dtype=float)[None])[0])
            if tilt > self.constraint.tolerance:
                name = self.held[0].object if self.held else "end effector"
                hits.append((f"{name} tilted {tilt:.3f} rad", "keep_level"))
        return CollisionReport(not hits, tuple(hits))

    def place(self, q: np.ndarray) -> None:
        """Place the robot's bodies at configuration ``q`` for :meth:`body_hits_obstacle`."""
        pin.updateGeometryPlacements(
            self.robot.pin_model,
            self.data,
            self.geom_model,
            self.geom_data,
            self.robot.to_pin(np.asarray(q, dtype=float)),
        )

    def body_hits_obstacle(self, body: int, obstacle: int) -> bool:
        """Exact check of robot body ``body`` (a geometry index below :attr:`n_robot`) against
        obstacle ``obstacle``, with the bodies where :meth:`place` last put them."""
        return self._obstacles.collide(
            self._body_geometry[body], self.geom_data.oMg[body], obstacle
        )

    def _pair_collides(self, p: int) -> bool:
        """Exact check of pair number ``p`` (a varying self pair or a robot-obstacle pair)
        with the bodies placed in :attr:`geom_data`."""
        if p < self._self_count:
            return bool(pin.computeCollision(self.geom_model, self.geom_data, p))
        body, obstacle = divmod(p - self._self_count, len(self.shapes))
        hit = self._obstacles.collide(self._body_geometry[body], self.geom_data.oMg[body], obstacle)
        return hit and not (self._lift_pairs and self._lifting(p, body))

    def _lifting(self, p: int, body: int) -> bool:
        """Whether pair ``p`` of held body ``body`` with an obstacle is a support's, the body
        placed on its lift line (where it may touch what it rested on)."""
        held = self._lift_pairs.get(p)
        if held is None:
            return False
        assert held.lift is not None
        return held.lift.on_line(np.asarray(self.geom_data.oMg[body].homogeneous))

    def _obstacle_hits(self, *, stop_at_first: bool) -> Iterator[tuple[int, int]]:
        """The (body, obstacle) pairs that collide with the bodies placed in
        :attr:`geom_data`, every pair whose world bounding boxes meet checked by coal."""
        if not self.shapes:
            return
        oMg = self.geom_data.oMg
        # World AABBs of the bodies: their local boxes' corners placed (all bodies at once).
        frames = np.array([oMg[k].homogeneous for k in range(self.n_robot)])
        corners = np.einsum("kij,kcj->kci", frames[:, :3, :3], self._body_corners)
        corners += frames[:, None, :3, 3]
        lower, upper = corners.min(axis=1), corners.max(axis=1)
        obstacles = self._obstacles
        meets = (obstacles.lower[None] <= upper[:, None] + 1e-6) & (
            obstacles.upper[None] >= lower[:, None] - 1e-6
        )
        for k, o in zip(*np.nonzero(meets.all(axis=2)), strict=True):
            if obstacles.collide(self._body_geometry[k], oMg[int(k)], int(o)):
                p = int(self._obstacle_pair[k, o])
                if self._lift_pairs and self._lifting(p, int(k)):
                    continue
                yield int(k), int(o)
                if stop_at_first:
                    return

    def body_name(self, geometry: int) -> str:
        """Name of a geometry in reports: the link of a robot body (pinocchio names robot
        geometries ``link_0``, ``link_1`` ...), the obstacle's own name otherwise."""
        name = self.names[geometry]
        if geometry >= self.n_body:  # a held body or an obstacle: its own name
            return name
        head, _, tail = name.rpartition("_")
        return head if head and tail.isdigit() else name

    def to_pin_batch(self, qs: np.ndarray) -> np.ndarray:
        """Pinocchio q vectors (N, nq) of a batch of configurations."""
        out = np.empty((len(qs), self.robot.pin_model.nq))
        out[:, 0], out[:, 1] = qs[:, 0], qs[:, 1]
        out[:, 2], out[:, 3] = np.cos(qs[:, 2]), np.sin(qs[:, 2])
        arm = qs[:, 3:]
        out[:, self._pin_idx] = np.where(self._continuous, np.cos(arm), arm)
        out[:, self._pin_idx[self._continuous] + 1] = np.sin(arm[:, self._continuous])
        return out

    def body_spheres(
        self, q: np.ndarray, *, fine: bool = True
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World centres (S, 3), radii (S,) and body index (S,) of a cover of every body."""
        spheres = self._fine if fine else self._coarse
        placements = self.robot.joint_placements(np.asarray(q, dtype=float)[None])
        return spheres.world(placements)[:, :, 0], spheres.radius.copy(), spheres.body.copy()

    # --- the filter -----------------------------------------------------------------------

    def _suspects(self, qs: np.ndarray, placements: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The (state, pair)s the filter cannot clear, as two index arrays.

        Sorted by state and, within a state, by increasing clearance of the pair's spheres
        (most overlapping first), so that a colliding state tends to stop at its first exact
        check; uncertified table cells lie within millimetres of a contact and come first of
        all. Kept sparse: there are a few suspects per state, and a dense (N, pairs) mask
        would cost more to fill and scan than the whole filter.
        """
        states: list[np.ndarray] = []
        pairs: list[np.ndarray] = []
        clearances: list[np.ndarray] = []
        for key, (tabled, tables_t) in self._tables_t.items():
            n, p = _nonzero(np.take(tables_t, self._table_index(qs, key), axis=0))
            states.append(n)
            pairs.append(tabled[p])
            clearances.append(np.full(len(n), -np.inf))
        centers = self._coarse.world(placements)  # (S, 3, N)
        if len(self._self_pairs):
            self._self_suspects(centers, states, pairs, clearances)
        if self.field.count:
            self._obstacle_suspects(placements, centers, states, pairs, clearances)
        if not states:  # nothing tabled, no self pairs left to check, no obstacles
            empty = np.zeros(0, dtype=np.int64)
            return empty, empty
        state = np.concatenate(states)
        order = suspect_order.by_state(state, np.concatenate(clearances), len(qs))
        return state[order], np.concatenate(pairs)[order]

    def _self_suspects(
        self,
        centers: np.ndarray,
        states: list[np.ndarray],
        pairs: list[np.ndarray],
        clearances: list[np.ndarray],
    ) -> None:
        """Append the untabled self pairs whose coarse spheres overlap, once per state, with
        the smallest clearance of their sphere pairs (:mod:`hsplan.world.self_spheres`)."""
        state, pair, clearance = self_spheres.suspects(
            centers,
            self._self_a,
            self._self_b,
            self._self_reach,
            self._self_starts,
            self._self_pairs,
        )
        if len(state):
            states.append(state)
            pairs.append(pair)
            clearances.append(clearance)

    def _obstacle_suspects(
        self,
        placements: np.ndarray,
        centers: np.ndarray,
        states: list[np.ndarray],
        pairs: list[np.ndarray],
        clearances: list[np.ndarray],
    ) -> None:
        """Append the robot-obstacle pairs whose coarse spheres touch the obstacle."""
        # Stage 0: obstacles within the robot's reach of where the base stands.
        anchor = transform_points(placements[:, 1, :2], self._reach_center)
        cand, cand_obstacle = self._reach_grid.pairs(anchor)
        if not len(cand):
            return
        # Stage 1: coarse spheres of every body against each nearby obstacle; per body,
        # the smallest clearance of its spheres (hsplan.world.obstacle_spheres).
        coarse = self._coarse
        state, pair, clearance = obstacle_spheres.suspects(
            centers,
            coarse.radius,
            coarse.segment_starts,
            cand,
            cand_obstacle,
            self._field_arrays,
            self._obstacle_pair_stored,
        )
        if len(state):
            states.append(state)
            pairs.append(pair)
            clearances.append(clearance)

    def _obstacle_suspects_one(self, world: np.ndarray, index: np.ndarray) -> list[int]:
        """One state's obstacle pairs the coarse spheres cannot clear.

        ``world`` is the flat (joint, 4, slot) sphere layout of :meth:`is_free`;
        ``index`` the obstacles within reach.
        """
        centers = world.take(self._single_index).T[:, :, None]  # (S, 3, 1)
        dist = self.field.distances_columns(centers, index)  # (S, K)
        stored, k = _nonzero(self._coarse.reduce(dist <= self._coarse.radius[:, None]))
        return self._obstacle_pair_stored[stored, index[k]].tolist()

    def _resolve(self, states: np.ndarray, pairs: np.ndarray, q_pin: np.ndarray) -> np.ndarray:
        """Exact coal checks of the suspect (state, pair)s, grouped by state.

        Returns True for every state of ``q_pin`` none of whose suspects collides; a state's
        checks stop at its first collision.
        """
        free = np.ones(len(q_pin), dtype=bool)
        if not len(states):
            return free
        model, data, gm, gd = self.robot.pin_model, self.data, self.geom_model, self.geom_data
        update, collide = pin.updateGeometryPlacements, pin.computeCollision
        bounds = [0, *(np.flatnonzero(np.diff(states)) + 1).tolist(), len(states)]
        state_list, pair_list = states.tolist(), pairs.tolist()
        checked = 0
        self_count, n_obstacles = self._self_count, len(self.shapes)
        bodies, obstacles, oMg = self._body_geometry, self._obstacles, gd.oMg
        lifting = bool(self._lift_pairs)
        # Plain python: numpy's per-call cost would dominate these few iterations.
        for lo, hi in itertools.pairwise(bounds):
            n = state_list[lo]
            update(model, data, gm, gd, q_pin[n])
            for p in pair_list[lo:hi]:
                checked += 1
                if p < self_count:
                    hit = collide(gm, gd, p)
                else:
                    body, obstacle = divmod(p - self_count, n_obstacles)
                    hit = obstacles.collide(bodies[body], oMg[body], obstacle)
                    if hit and lifting:
                        hit = not self._lifting(p, body)
                if hit:
                    free[n] = False
                    break
        self.stats.exact_pairs += checked
        return free

    # --- construction helpers ---------------------------------------------------------------

    def _certified_tables(
        self, varying: list[tuple[int, int]]
    ) -> dict[tuple[int, ...], tuple[np.ndarray, np.ndarray]]:
        """Certified-free tables for self pairs whose relative pose one or two arm joints set.

        Returns, per tuple of arm joint indices, the pair indices and a flat table
        (pairs, cells + 1) whose last column (out of range) is never free.
        """
        robot = self.robot
        model = robot.pin_model
        arm_of_joint = {
            j.pin_id: i for i, j in enumerate(robot.arm_joints) if j.kind != "prismatic"
        }
        parents = [g.parentJoint for g in self.geom_model.geometryObjects]
        groups: dict[tuple[int, ...], list[int]] = {}
        for p, (a, b) in enumerate(varying):
            top, deep = sorted((parents[a], parents[b]))
            chain = [deep]
            while len(chain) < 3 and int(model.parents[chain[-1]]) != top and chain[-1] != 0:
                chain.append(int(model.parents[chain[-1]]))
            if int(model.parents[chain[-1]]) != top or len(chain) > 2:
                continue
            if all(j in arm_of_joint for j in chain):
                groups.setdefault(tuple(arm_of_joint[j] for j in reversed(chain)), []).append(p)
        tables: dict[tuple[int, ...], tuple[np.ndarray, np.ndarray]] = {}
        rest = np.concatenate([[0.0, 0.0, 0.0], np.clip(0.0, robot.arm_lower, robot.arm_upper)])
        for key, pairs in groups.items():
            joints = [robot.arm_joints[i] for i in key]
            cells = self._table_cells if len(key) == 1 else (self._table_cells_2d,) * 2
            cells = tuple(np.atleast_1d(cells))
            rows = []
            for p in pairs:
                a, b = varying[p]
                moving = b if parents[b] == joints[-1].pin_id else a
                spheres = self._fine.of_body(moving)
                local, radius = self._fine.local[spheres], self._fine.radius[spheres]
                axis = joints[-1].axis
                off_axis = local - np.outer(local @ axis, axis)
                rates = [float((np.linalg.norm(off_axis, axis=1) + radius).max())]
                if len(key) == 2:
                    # Joint 1 swings the moving body's joint origin and everything around it.
                    origin = np.asarray(model.jointPlacements[joints[1].pin_id].translation)
                    arm_radius = float((np.linalg.norm(local, axis=1) + radius).max())
                    off = origin - (origin @ joints[0].axis) * joints[0].axis
                    rates.insert(0, float(np.linalg.norm(off)) + arm_radius)

                def distance(values: np.ndarray, p: int = p, key: tuple[int, ...] = key) -> float:
                    q = rest.copy()
                    q[[3 + i for i in key]] = values
                    pin.updateGeometryPlacements(
                        model, self.data, self.geom_model, self.geom_data, robot.to_pin(q)
                    )
                    pin.computeDistance(self.geom_model, self.geom_data, p)
                    return float(self.geom_data.distanceResults[p].min_distance)

                table = certify_box(
                    distance,
                    [j.lower for j in joints],
                    [j.upper for j in joints],
                    np.maximum(rates, 1e-6).tolist(),
                    cells,
                )
                rows.append(table.ravel())
            never = np.zeros((len(rows), 1), dtype=bool)
            tables[key] = (np.asarray(pairs), np.hstack([np.array(rows), never]))
        return tables

    def _table_index(self, qs: np.ndarray, key: tuple[int, ...]) -> np.ndarray:
        """Flat table cell of each configuration; the out-of-range column where outside."""
        cells = self._table_cells if len(key) == 1 else self._table_cells_2d
        flat = np.zeros(len(qs), dtype=int)
        inside = np.ones(len(qs), dtype=bool)
        for arm_index in key:
            joint = self.robot.arm_joints[arm_index]
            values = qs[:, 3 + arm_index]
            if joint.kind == "continuous":
                values = np.mod(values - joint.lower, 2 * np.pi) + joint.lower
            index = np.floor((values - joint.lower) * (cells / (joint.upper - joint.lower))).astype(
                int
            )
            inside &= (index >= 0) & (index < cells)
            flat = flat * cells + index
        return np.where(inside, flat, cells ** len(key))

    def _build_reach_grid(self) -> ReachGrid:
        """Stage 0 of the obstacle filter as a floor lookup of the reach sphere's centre.

        The planar root joint keeps the base frame at one height, so the reach sphere's
        centre moves in a horizontal plane. ``_anchor`` and ``_root_xy`` give its floor
        position in python floats: world = root (Rz(theta) anchor + (x, y)).
        """
        root = self.robot.pin_model.jointPlacements[1]
        rotation, translation = np.asarray(root.rotation), np.asarray(root.translation)
        if not np.allclose(rotation[2], [0.0, 0.0, 1.0], atol=1e-12):
            raise RobotModelError(
                "the planar base joint must move in a horizontal plane",
                source=self.robot.config_path,
            )
        center = self._reach_center
        self._anchor = (float(center[0]), float(center[1]))
        self._root_xy = (
            *(float(v) for v in rotation[:2, :2].ravel()),
            float(translation[0]),
            float(translation[1]),
        )
        height = float(center[2] + translation[2])
        self._reach_height = height
        return ReachGrid(self.field, height, self._reach_radius)

    def _build_single_layout(self) -> None:
        """Arrays of the one-state path of :meth:`is_free`.

        Coarse spheres go in a (joint, 4, slot) block of homogeneous local coordinates so
        that one matmul with the joint frames (joint, 4, 4) places all of them; flat indices
        into its result then gather the x, y, z rows of any list of spheres.
        """
        # Pinocchio's q is written in joint order: (x, y, cos, sin) of the planar base, then
        # each arm joint's value, or (cos, sin) for a continuous one.
        expected = 4
        for joint in self.robot.arm_joints:
            if joint.idx_q != expected:
                raise RobotModelError(
                    "unexpected pinocchio configuration layout", source=self.robot.config_path
                )
            expected += 2 if joint.kind == "continuous" else 1
        coarse = self._coarse
        joints, first, counts = np.unique(coarse.joint, return_index=True, return_counts=True)
        block = np.searchsorted(joints, coarse.joint)
        slot = np.arange(len(coarse)) - first[block]
        width = int(counts.max())
        local = np.zeros((len(joints), 4, width))
        local[block, :3, slot] = coarse.local
        local[block, 3, slot] = 1.0
        self._single_joints = joints.tolist()
        self._single_local = local
        self._single_index = block * 4 * width + np.arange(3)[:, None] * width + slot  # (3, S)
        self._single_a = self._single_index[:, self._self_a]
        self._single_b = self._single_index[:, self._self_b]
        # Certified tables: per table, its axes and the pairs left to check in each cell
        # (as python tuples of the few distinct cell patterns).
        self._single_tables = []
        for key, (pairs, table) in self._tables.items():
            cells = self._table_cells if len(key) == 1 else self._table_cells_2d
            axes = []
            for arm_index in key:
                joint = self.robot.arm_joints[arm_index]
                scale = cells / (joint.upper - joint.lower)
                axes.append((arm_index, joint.lower, scale, cells, joint.kind == "continuous"))
            patterns, inverse = np.unique(table.T, axis=0, return_inverse=True)
            suspect_lists = [tuple(pairs[~pattern].tolist()) for pattern in patterns]
            self._single_tables.append(
                (tuple(axes), suspect_lists, inverse.ravel().tolist(), cells ** len(key))
            )

    def _reach_sphere(self) -> tuple[np.ndarray, float]:
        """A sphere in the base frame containing the whole robot in every arm configuration.

        Centred on the first arm joint; an arm body can be no farther from it than the sum
        of the fixed joint offsets down its chain, plus the travel of any prismatic joint on
        the way, plus its own sphere cover.
        """
        model = self.robot.pin_model
        first = self.robot.arm_joints[0].pin_id
        center = np.asarray(model.jointPlacements[first].translation)
        travel = {
            j.pin_id: max(abs(j.lower), abs(j.upper))
            for j in self.robot.arm_joints
            if j.kind == "prismatic"
        }
        fine = self._fine
        radius = 0.0
        for s in range(len(fine)):
            joint = int(fine.joint[s])
            if joint <= 1:
                bound = float(np.linalg.norm(fine.local[s] - center))
            else:
                bound = float(np.linalg.norm(fine.local[s]))
                while True:
                    bound += travel.get(joint, 0.0)
                    if joint == first:
                        break
                    bound += float(np.linalg.norm(model.jointPlacements[joint].translation))
                    joint = int(model.parents[joint])
            radius = max(radius, bound + float(fine.radius[s]))
        return center, radius

    def _check_constant_pairs(self) -> None:
        """Self pairs of bodies rigid with each other collide always or never: check once."""
        q_pin = pin.neutral(self.robot.pin_model)
        pin.updateGeometryPlacements(
            self.robot.pin_model, self.data, self.geom_model, self.geom_data, q_pin
        )
        for p in range(self._self_count, len(self.geom_model.collisionPairs)):
            if pin.computeCollision(self.geom_model, self.geom_data, p):
                pair = self.geom_model.collisionPairs[p]
                a, b = self.body_name(pair.first), self.body_name(pair.second)
                if pair.second >= self.n_body:
                    held = self.held[pair.second - self.n_body]
                    raise ProblemError(
                        f"the held object '{held.object}' collides with link '{a}', which "
                        f"holds it rigidly: add '{a}' to the pick step's touch_links",
                        source=self.robot.config_path,
                    )
                raise RobotModelError(
                    f"bodies '{a}' and '{b}' are rigidly attached and always in collision at the "
                    f"locked joint values; add [{a}, {b}] to 'disable_collisions' or change "
                    "'locked_joints'",
                    source=self.robot.config_path,
                )


class _Obstacles:
    """The scene's obstacles as coal checks them: geometry, world transform, world AABB."""

    def __init__(self, shapes: list[Shape]) -> None:
        self.geometry = [s.geometry for s in shapes]
        self.transform = [coal.Transform3s(s.pose[:3, :3], s.pose[:3, 3]) for s in shapes]
        lower, upper = np.zeros((len(shapes), 3)), np.zeros((len(shapes), 3))
        for o, (geometry, transform) in enumerate(zip(self.geometry, self.transform, strict=True)):
            lower[o], upper[o] = _world_aabb(geometry, transform)
        self.lower, self.upper = lower, upper
        # Pinocchio's default request: a yes/no answer, no contact points.
        self.request = coal.CollisionRequest()
        self.request.enable_contact = False
        self.result = coal.CollisionResult()

    def collide(self, geometry: coal.CollisionGeometry, placement: Any, o: int) -> bool:
        """Exact coal check of ``geometry`` at ``placement`` (a pinocchio SE3 or coal
        transform) against obstacle ``o``."""
        self.result.clear()
        return bool(
            coal.collide(
                geometry, placement, self.geometry[o], self.transform[o], self.request, self.result
            )
        )


def _aabb_corners(geometry: coal.CollisionGeometry) -> np.ndarray:
    """The 8 corners (8, 3) of a geometry's local AABB."""
    geometry.computeLocalAABB()
    lo = np.asarray(geometry.aabb_local.min_, dtype=float)
    hi = np.asarray(geometry.aabb_local.max_, dtype=float)
    return np.array([[(lo, hi)[(c >> a) & 1][a] for a in range(3)] for c in range(8)])


def _world_aabb(geometry: coal.CollisionGeometry, placement: Any) -> tuple[np.ndarray, np.ndarray]:
    """World AABB (lower, upper) of a geometry at a pinocchio SE3 or coal transform."""
    if not isinstance(placement, coal.Transform3s):
        placement = coal.Transform3s(placement.rotation, placement.translation)
    body = coal.CollisionObject(geometry, placement)
    body.computeAABB()
    box = body.getAABB()
    return np.array(box.min_, dtype=float), np.array(box.max_, dtype=float)


#: Robot-only parts of a checker (fine and coarse covers per body, certified tables) per robot model
#: and construction parameters; they live as long as the robot model does.
_ROBOT_CACHE: weakref.WeakKeyDictionary[
    RobotModel,
    dict[
        tuple[float, float, int, int],
        tuple[
            list[tuple[np.ndarray, np.ndarray]],
            list[tuple[np.ndarray, np.ndarray]],
            dict[tuple[int, ...], tuple[np.ndarray, np.ndarray]],
        ],
    ],
] = weakref.WeakKeyDictionary()

#: Configurations per filter pass in :meth:`CollisionChecker.are_free`.
_CHUNK = 512

#: Batches smaller than this take the one-state path (faster below about ten states).
_SMALL_BATCH = 12

_TWO_PI = 2.0 * math.pi


def _nonzero(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row and column indices of the True entries of a 2-D mask, row-major.

    Same as ``np.nonzero`` for 2-D arrays, about ten times faster: numpy's n-D nonzero
    is slow, its flat one is not.
    """
    rows, cols = divmod(np.flatnonzero(mask), mask.shape[1])
    return rows, cols
