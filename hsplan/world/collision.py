"""Collision checking of the robot against itself and the scene's obstacles.

Two answers to the same question, which must always agree:

* the exact check: pinocchio + coal over every collision pair (the URDF's collision meshes,
  self pairs filtered by the SRDF, every robot body against every obstacle);
* the fast check used by planners: a numpy pre-filter with conservative sphere covers of
  every robot body, which finds the few pairs that *might* touch, followed by the exact
  coal check of those pairs only. A pair the filter clears cannot collide, so the fast check
  is exactly the exact check, only cheaper. Self pairs between bodies that never move
  relative to each other are checked once, when the checker is built.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from time import perf_counter

import numpy as np
import pinocchio as pin

from hsplan.errors import RobotModelError
from hsplan.robot.model import RobotModel
from hsplan.world.bodies import BodySpheres, transform_points
from hsplan.world.certify import certify_box
from hsplan.world.shapes import Shape, ShapeField
from hsplan.world.spheres import cover_geometry, merge_spheres


@dataclass(frozen=True)
class CollisionReport:
    """What collides in one configuration (exact check over all pairs)."""

    free: bool
    pairs: tuple[tuple[str, str], ...]  #: colliding (body, body) pairs; empty when free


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
    ) -> None:
        self.robot = robot
        self.shapes = shapes
        self.field = ShapeField(shapes)
        self.stats = CheckStats()
        model = robot.pin_model
        gm = robot.geom_model.copy()
        n_robot = gm.ngeoms
        self.n_robot = n_robot
        parents = np.array([g.parentJoint for g in gm.geometryObjects])
        self_pairs = [(p.first, p.second) for p in gm.collisionPairs]
        varying = [(a, b) for a, b in self_pairs if parents[a] != parents[b]]
        constant = [(a, b) for a, b in self_pairs if parents[a] == parents[b]]
        for shape in shapes:
            gm.addGeometryObject(
                pin.GeometryObject(shape.name, 0, pin.SE3(shape.pose), shape.geometry)
            )
        gm.removeAllCollisionPairs()
        # Pair order: varying self pairs, then robot x obstacle, then constant self pairs.
        for a, b in varying:
            gm.addCollisionPair(pin.CollisionPair(a, b))
        self._obstacle_pair = np.empty((n_robot, len(shapes)), dtype=int)
        for k in range(n_robot):
            for o in range(len(shapes)):
                self._obstacle_pair[k, o] = len(gm.collisionPairs)
                gm.addCollisionPair(pin.CollisionPair(k, n_robot + o))
        self._checked_pairs = len(gm.collisionPairs)
        for a, b in constant:
            gm.addCollisionPair(pin.CollisionPair(a, b))
        self.geom_model = gm
        self.geom_data = gm.createData()
        self.data = model.createData()
        self.names = [g.name for g in gm.geometryObjects]
        self._check_constant_pairs()

        # Two sphere covers per body, both in the body's parent-joint frame: a fine one
        # (radius <= sphere_radius) and a coarse one merged from it (radius <= coarse_radius).
        fine = [
            cover_geometry(g.geometry, np.asarray(g.placement.homogeneous), sphere_radius)
            for g in gm.geometryObjects[:n_robot]
        ]
        self._fine = BodySpheres(fine, parents[:n_robot])
        self._coarse = BodySpheres(
            [merge_spheres(c, r, coarse_radius) for c, r in fine], parents[:n_robot]
        )
        # Body-obstacle pair index per stored coarse body (the coarse storage order).
        self._obstacle_pair_stored = self._obstacle_pair[self._coarse.order]
        self._pin_idx = np.array([j.idx_q for j in robot.arm_joints])
        self._continuous = np.array([j.kind == "continuous" for j in robot.arm_joints])
        self._table_cells = table_cells
        self._table_cells_2d = table_cells_2d
        self._tables = self._certified_tables(varying)
        tabled = {p for pairs, _ in self._tables.values() for p in pairs.tolist()}
        # The other self pairs: every coarse sphere of one body against every coarse sphere
        # of the other, contiguous by pair so that one reduceat gives the per-pair answer.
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
        self._self_count = len(varying)
        self._self_pairs = np.asarray(pair_ids, dtype=int)
        self._self_a = np.concatenate(sa) if sa else np.zeros(0, dtype=int)
        self._self_b = np.concatenate(sb) if sb else np.zeros(0, dtype=int)
        self._self_starts = np.asarray(starts, dtype=int)
        radii = self._coarse.radius
        self._self_reach2 = (radii[self._self_a] + radii[self._self_b]) ** 2
        self._reach_center, self._reach_radius = self._reach_sphere()

    # --- public API -----------------------------------------------------------------------

    @property
    def sphere_count(self) -> tuple[int, int]:
        """Number of (coarse, fine) covering spheres."""
        return len(self._coarse), len(self._fine)

    @property
    def pair_count(self) -> int:
        """Collision pairs of the exact check (self and robot-obstacle)."""
        return len(self.geom_model.collisionPairs)

    @property
    def reach_radius(self) -> float:
        """Radius [m] around the first arm joint that contains the robot in any arm posture."""
        return self._reach_radius

    @property
    def tabled_pairs(self) -> int:
        """Self pairs answered by certified one-joint tables."""
        return sum(len(pairs) for pairs, _ in self._tables.values())

    def is_free(self, q: np.ndarray) -> bool:
        """Whether one configuration is collision-free (fast path, same answer as exact)."""
        start = perf_counter()
        qs = np.asarray(q, dtype=float)[None]
        q_pin = self.to_pin_batch(qs)
        # Pinocchio's forward kinematics beats numpy's per-call overhead for one state.
        pin.forwardKinematics(self.robot.pin_model, self.data, q_pin[0])
        placements = np.array([m.homogeneous for m in self.data.oMi])[None]
        free = self._resolve(self._suspects(qs, placements), q_pin)
        self.stats.states += 1
        self.stats.time += perf_counter() - start
        return bool(free[0])

    def are_free(self, qs: np.ndarray) -> np.ndarray:
        """Collision-freeness of a batch (N, dof) of configurations: bool array (N,)."""
        start = perf_counter()
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        free = np.ones(len(qs), dtype=bool)
        # Chunks keep the filter's temporaries in cache.
        for lo in range(0, len(qs), _CHUNK):
            chunk = qs[lo : lo + _CHUNK]
            suspects = self._suspects(chunk, self.robot.joint_placements(chunk))
            free[lo : lo + _CHUNK] = self._resolve(suspects, self.to_pin_batch(chunk))
        self.stats.states += len(qs)
        self.stats.time += perf_counter() - start
        return free

    def exact_is_free(self, q: np.ndarray) -> bool:
        """Reference answer: pinocchio's exact check over every collision pair."""
        q_pin = self.robot.to_pin(np.asarray(q, dtype=float))
        return not pin.computeCollisions(
            self.robot.pin_model, self.data, self.geom_model, self.geom_data, q_pin, True
        )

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
                hits.append((_body(self.names[pair.first]), _body(self.names[pair.second])))
        return CollisionReport(not hits, tuple(hits))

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
        return spheres.world(placements)[:, :, 0].T, spheres.radius.copy(), spheres.body.copy()

    # --- the filter -----------------------------------------------------------------------

    def _suspects(self, qs: np.ndarray, placements: np.ndarray) -> np.ndarray:
        """(N, pairs) mask of the collision pairs the sphere filter cannot clear."""
        n = len(qs)
        suspects = np.zeros((n, self._checked_pairs), dtype=bool)
        for key, (pairs, tables) in self._tables.items():
            suspects[:, pairs] = ~tables[:, self._table_index(qs, key)].T
        coarse = self._coarse
        centers = coarse.world(placements)  # (3, S, N)
        if len(self._self_pairs):
            delta = np.take(centers, self._self_a, axis=1) - np.take(centers, self._self_b, axis=1)
            d2 = delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2]
            near = np.logical_or.reduceat(
                d2 <= self._self_reach2[:, None], self._self_starts, axis=0
            )
            suspects[:, self._self_pairs] = near.T
        if self.field.count:
            self._obstacle_suspects(placements, centers, suspects)
        return suspects

    def _obstacle_suspects(
        self, placements: np.ndarray, centers: np.ndarray, suspects: np.ndarray
    ) -> None:
        # Stage 0: obstacles within the robot's reach of where the base stands.
        anchor = transform_points(placements[:, 1], self._reach_center)
        cand, cand_obstacle = np.nonzero(self.field.distances(anchor) <= self._reach_radius)
        if not len(cand):
            return
        # Stage 1: coarse spheres of every body against each nearby obstacle.
        coarse = self._coarse
        dist = self.field.distances_columns(np.take(centers, cand, axis=2), cand_obstacle)
        stored, hit_c = np.nonzero(coarse.reduce(dist <= coarse.radius[:, None]))
        if not len(hit_c):
            return
        bodies = coarse.order[stored]
        suspects[cand[hit_c], self._obstacle_pair[bodies, cand_obstacle[hit_c]]] = True

    def _resolve(self, suspects: np.ndarray, q_pin: np.ndarray) -> np.ndarray:
        """Exact coal checks of the suspect pairs; True where no suspect pair collides."""
        free = np.ones(len(suspects), dtype=bool)
        rows, cols = np.nonzero(suspects)
        if not len(rows):
            return free
        model, data, gm, gd = self.robot.pin_model, self.data, self.geom_model, self.geom_data
        bounds = np.flatnonzero(np.diff(rows)) + 1
        starts = np.concatenate([[0], bounds])
        for start, pairs in zip(starts.tolist(), np.split(cols, bounds), strict=True):
            n = int(rows[start])
            pin.updateGeometryPlacements(model, data, gm, gd, q_pin[n])
            for checked, p in enumerate(pairs.tolist(), start=1):
                if pin.computeCollision(gm, gd, p):
                    free[n] = False
                    self.stats.exact_pairs += checked
                    break
            else:
                self.stats.exact_pairs += len(pairs)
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

    def _reach_sphere(self) -> tuple[np.ndarray, float]:
        """A sphere in the base frame containing the whole robot in every arm configuration.

        Centred on the first arm joint; an arm body can be no farther from it than the sum
        of the fixed joint offsets down its chain plus its own sphere cover.
        """
        model = self.robot.pin_model
        first = self.robot.arm_joints[0].pin_id
        center = np.asarray(model.jointPlacements[first].translation)
        fine = self._fine
        radius = 0.0
        for s in range(len(fine)):
            joint = int(fine.joint[s])
            if joint <= 1:
                bound = float(np.linalg.norm(fine.local[s] - center))
            else:
                bound = float(np.linalg.norm(fine.local[s]))
                while joint != first:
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
        for p in range(self._checked_pairs, len(self.geom_model.collisionPairs)):
            if pin.computeCollision(self.geom_model, self.geom_data, p):
                pair = self.geom_model.collisionPairs[p]
                a, b = _body(self.names[pair.first]), _body(self.names[pair.second])
                raise RobotModelError(
                    f"bodies '{a}' and '{b}' are rigidly attached and always in collision at the "
                    f"locked joint values; add [{a}, {b}] to 'disable_collisions' or change "
                    "'locked_joints'",
                    source=self.robot.config_path,
                )


#: Configurations per filter pass in :meth:`CollisionChecker.are_free`.
_CHUNK = 256


def _body(geometry_name: str) -> str:
    """Link name of a pinocchio geometry name (``link_0`` -> ``link``)."""
    head, _, tail = geometry_name.rpartition("_")
    return head if head and tail.isdigit() else geometry_name
