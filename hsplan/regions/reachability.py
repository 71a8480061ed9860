"""The arm's reachability map in the base frame (Vahrenkamp et al., ICRA 2013) and its cache.

Arm configurations are sampled uniformly within the joint limits (base at the origin);
self-colliding ones are dropped; the end-effector poses of the rest are voxelised into
position bins [m] and roll-pitch-yaw bins [rad] of the base frame. Each occupied voxel keeps
its sample count (the reachability score) and one arm configuration that lands in it (a seed
for inverse kinematics). The map depends only on the robot, so it is built once and cached,
keyed by a hash of the robot config, its URDF and SRDF, the parameters and the format.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from hsplan.errors import HsplanError
from hsplan.io import write_atomic
from hsplan.regions.grid import target_in_base
from hsplan.robot.model import RobotModel
from hsplan.world.collision import CollisionChecker
from hsplan.world.spheres import cover_geometry

#: Bump when the file layout or the meaning of its arrays changes.
FORMAT_VERSION = 2
#: Environment variable overriding the default cache folder.
CACHE_ENV = "HSPLAN_CACHE_DIR"


class ReachabilityParams(BaseModel):
    """How the map is sampled and voxelised."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    samples: int = Field(default=400_000, gt=0, description="Arm configurations sampled.")
    position_resolution: float = Field(default=0.05, gt=0, description="Position voxel edge [m].")
    angle_resolution: float = Field(
        default=float(np.pi / 6), gt=0, description="Roll/pitch/yaw bin width [rad]."
    )
    seed: int = Field(default=0, description="Seed of the arm samples.")


#: Maps read in this process, by file, with the file's modification time when read.
_LOADED: dict[Path, tuple[int | None, ReachabilityMap]] = {}


class CacheError(HsplanError):
    """The cache folder cannot be used."""


def default_cache_dir() -> Path:
    """``$HSPLAN_CACHE_DIR``, else ``$XDG_CACHE_HOME/hsplan``, else ``~/.cache/hsplan``."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "hsplan"


def robot_fingerprint(robot: RobotModel, params: ReachabilityParams) -> str:
    """Hash of everything the map depends on: config (not its description), URDF, SRDF,
    parameters, format."""
    digest = hashlib.sha256()
    digest.update(robot.config.model_dump_json(exclude={"description"}).encode())
    for path in (robot.urdf_path, robot.srdf_path):
        if path is not None:
            digest.update(Path(path).read_bytes())
    digest.update(params.model_dump_json().encode())
    digest.update(str(FORMAT_VERSION).encode())
    return digest.hexdigest()


@dataclass(frozen=True)
class ReachabilityMap:
    """Sparse 6D voxel map of end-effector poses in the base frame."""

    params: ReachabilityParams
    fingerprint: str
    origin: np.ndarray  #: (3,) world... base-frame corner of voxel (0, 0, 0) [m]
    shape: tuple[int, int, int, int, int, int]  #: voxel counts per axis (x, y, z, r, p, y)
    keys: np.ndarray  #: sorted flat voxel indices (int64) of the occupied voxels
    counts: np.ndarray  #: samples per occupied voxel
    seeds: np.ndarray  #: (len(keys), arm dof) one arm configuration per voxel
    valid_samples: int  #: samples left after dropping self-collisions
    build_seconds: float
    #: Sphere covers of every body in its parent-joint frame for the region models S_b and S_m
    #: (radius ``region_spheres.max_radius``): centres (n, 3), radii (n,), spheres per body.
    cover_centers: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    cover_radii: np.ndarray = field(default_factory=lambda: np.zeros(0))
    cover_counts: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def covers(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The stored region-model covers, one (centres, radii) per body."""
        bounds = np.cumsum(self.cover_counts)[:-1]
        return list(
            zip(
                np.split(self.cover_centers, bounds),
                np.split(self.cover_radii, bounds),
                strict=True,
            )
        )

    def voxel_keys(self, poses: np.ndarray) -> np.ndarray:
        """Flat voxel index of base-frame poses (N, 4, 4); -1 outside the map's bounds."""
        return self._keys(poses[:, :3, 3], rpy_of(poses[:, :3, :3]))

    def _keys(self, position: np.ndarray, rpy: np.ndarray) -> np.ndarray:
        pos = (position - self.origin) / self.params.position_resolution
        ang = (rpy + np.array([np.pi, 0.5 * np.pi, np.pi])) / self.params.angle_resolution
        idx = np.floor(np.concatenate([pos, ang], axis=1)).astype(np.int64)
        shape = np.array(self.shape)
        # Roll and yaw wrap; pitch's upper edge (+pi/2) belongs to the last bin.
        idx[:, 3] %= shape[3]
        idx[:, 5] %= shape[5]
        idx[:, 4] = np.minimum(idx[:, 4], shape[4] - 1)
        inside = np.all((idx >= 0) & (idx < shape), axis=1)
        flat = np.ravel_multi_index(tuple(np.clip(idx, 0, shape - 1).T), self.shape)
        return np.where(inside, flat, -1)

    def lookup(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Scores (sample counts, 0 if unreachable) and the row of each pose's voxel (-1)."""
        return self._rows(self.voxel_keys(poses))

    def lookup_target(self, bases: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`lookup` of the world pose ``target`` (4x4) seen from base poses (N, 3).

        A base turns about z only, so the target's height, roll and pitch in the base frame
        are its world ones and its yaw is the world yaw minus the base's heading: every pose
        falls in one (z, roll, pitch) slice of the map, read once into a dense (x, y, yaw)
        table; no 4x4 products, no search.
        """
        bases = np.atleast_2d(bases)
        rpy = rpy_of(target[None, :3, :3])[0]
        if np.hypot(target[0, 0], target[1, 0]) < 1e-9:  # pitch +-pi/2: yaw is not defined
            return self.lookup(target_in_base(bases, target))
        res, ares = self.params.position_resolution, self.params.angle_resolution
        nx, ny, nz, nr, np_, nyaw = self.shape
        iz = int(np.floor((target[2, 3] - self.origin[2]) / res))
        ir = int(np.floor((rpy[0] + np.pi) / ares)) % nr
        ip = min(int(np.floor((rpy[1] + 0.5 * np.pi) / ares)), np_ - 1)
        none = np.zeros(len(bases), dtype=self.counts.dtype), np.full(len(bases), -1)
        if not (0 <= iz < nz and ip >= 0):
            return none
        # The occupied voxels of the slice: flat = ((((x ny + y) nz + z) nr + r) np + p) nyaw + yaw.
        rest = self.keys // nyaw
        inner = rest % (nz * nr * np_)
        picked = np.flatnonzero(inner == (iz * nr + ir) * np_ + ip)
        rows = np.full((nx, ny, nyaw), -1, dtype=np.int64)
        xy = rest[picked] // (nz * nr * np_)
        rows[xy // ny, xy % ny, self.keys[picked] % nyaw] = picked
        c, s = np.cos(bases[:, 2]), np.sin(bases[:, 2])
        dx, dy = target[0, 3] - bases[:, 0], target[1, 3] - bases[:, 1]
        ix = np.floor(((c * dx + s * dy) - self.origin[0]) / res).astype(np.int64)
        iy = np.floor(((c * dy - s * dx) - self.origin[1]) / res).astype(np.int64)
        yaw = np.mod(rpy[2] - bases[:, 2] + np.pi, 2.0 * np.pi) - np.pi
        iyaw = np.floor((yaw + np.pi) / ares).astype(np.int64) % nyaw
        inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        row = np.where(inside, rows[np.clip(ix, 0, nx - 1), np.clip(iy, 0, ny - 1), iyaw], -1)
        hit = row >= 0
        return np.where(hit, self.counts[np.maximum(row, 0)], 0), row

    def _rows(self, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        row = np.searchsorted(self.keys, keys)
        row = np.clip(row, 0, len(self.keys) - 1)
        hit = (keys >= 0) & (self.keys[row] == keys)
        return np.where(hit, self.counts[row], 0), np.where(hit, row, -1)


def rpy_of(rotations: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (R = Rz Ry Rx) of rotation matrices (N, 3, 3) [rad]."""
    pitch = np.arcsin(np.clip(-rotations[:, 2, 0], -1.0, 1.0))
    roll = np.arctan2(rotations[:, 2, 1], rotations[:, 2, 2])
    yaw = np.arctan2(rotations[:, 1, 0], rotations[:, 0, 0])
    return np.column_stack([roll, pitch, yaw])


def build_map(
    robot: RobotModel,
    params: ReachabilityParams | None = None,
    *,
    progress: Callable[[int, int], None] | None = None,
    chunk: int = 20_000,
) -> ReachabilityMap:
    """Sample, check self-collision, voxelise. ``progress(done, total)`` is called per chunk."""
    from time import perf_counter

    params = params or ReachabilityParams()
    start = perf_counter()
    rng = np.random.default_rng(params.seed)
    checker = CollisionChecker(robot, [])
    reach = checker.reach_radius
    anchor = np.asarray(robot.pin_model.jointPlacements[robot.arm_joints[0].pin_id].translation)
    origin = anchor - reach
    n_pos = int(np.ceil(2 * reach / params.position_resolution))
    n_rp = int(np.ceil(2 * np.pi / params.angle_resolution))
    n_pitch = int(np.ceil(np.pi / params.angle_resolution))
    shape = (n_pos, n_pos, n_pos, n_rp, n_pitch, n_rp)
    empty = ReachabilityMap(
        params,
        "",
        origin,
        shape,
        np.zeros(0, np.int64),
        np.zeros(0, np.int64),
        np.zeros((0, len(robot.arm_joints))),
        0,
        0.0,
    )
    keys_parts, arm_parts = [], []
    valid = 0
    for done in range(0, params.samples, chunk):
        n = min(chunk, params.samples - done)
        arm = rng.uniform(robot.arm_lower, robot.arm_upper, (n, len(robot.arm_joints)))
        qs = np.column_stack([np.zeros((n, 3)), arm])
        free = checker.are_free(qs)
        valid += int(free.sum())
        keys = empty.voxel_keys(robot.ee_poses(qs[free]))
        keys_parts.append(keys)
        arm_parts.append(arm[free])
        if progress is not None:
            progress(done + n, params.samples)
    covers = [
        cover_geometry(
            g.geometry, np.asarray(g.placement.homogeneous), robot.config.region_spheres.max_radius
        )
        for g in robot.geom_model.geometryObjects
    ]
    all_keys = np.concatenate(keys_parts)
    all_arm = np.concatenate(arm_parts)
    inside = all_keys >= 0
    keys, first, counts = np.unique(all_keys[inside], return_index=True, return_counts=True)
    return ReachabilityMap(
        params,
        robot_fingerprint(robot, params),
        origin,
        shape,
        keys,
        counts,
        all_arm[inside][first],
        valid,
        perf_counter() - start,
        np.concatenate([c for c, _ in covers]),
        np.concatenate([r for _, r in covers]),
        np.array([len(r) for _, r in covers], dtype=np.int64),
    )


def cache_path(robot: RobotModel, params: ReachabilityParams, cache_dir: Path) -> Path:
    fingerprint = robot_fingerprint(robot, params)
    return cache_dir / f"reachability-{robot.name}-{fingerprint[:16]}.npz"


def save_map(reach: ReachabilityMap, path: Path) -> Path:
    """Write the map (atomically) as an .npz with its metadata as JSON."""
    import io

    meta = {
        "format_version": FORMAT_VERSION,
        "fingerprint": reach.fingerprint,
        "params": reach.params.model_dump(),
        "shape": list(reach.shape),
        "valid_samples": reach.valid_samples,
        "build_seconds": reach.build_seconds,
    }
    buffer = io.BytesIO()
    np.savez_compressed(
        buffer,
        meta=np.array(json.dumps(meta)),
        origin=reach.origin,
        keys=reach.keys,
        counts=reach.counts,
        seeds=reach.seeds,
        cover_centers=reach.cover_centers,
        cover_radii=reach.cover_radii,
        cover_counts=reach.cover_counts,
    )
    return write_atomic(path, buffer.getvalue())


def read_map(path: Path, expected_fingerprint: str) -> ReachabilityMap | None:
    """The map in ``path`` if it is intact and current; None if missing, stale or corrupt."""
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            if (
                meta.get("format_version") != FORMAT_VERSION
                or meta.get("fingerprint") != expected_fingerprint
            ):
                return None
            keys, counts, seeds = data["keys"], data["counts"], data["seeds"]
            origin = data["origin"]
            covers = data["cover_centers"], data["cover_radii"], data["cover_counts"]
        if not (len(keys) == len(counts) == len(seeds)) or np.any(np.diff(keys) <= 0):
            return None
        return ReachabilityMap(
            ReachabilityParams.model_validate(meta["params"]),
            meta["fingerprint"],
            origin,
            tuple(meta["shape"]),
            keys,
            counts,
            seeds,
            int(meta["valid_samples"]),
            float(meta["build_seconds"]),
            *covers,
        )
    except Exception:  # any damage to the file means: rebuild
        return None


def load_or_build(
    robot: RobotModel,
    params: ReachabilityParams | None = None,
    cache_dir: Path | None = None,
    *,
    progress: Callable[[int, int], None] | None = None,
    rebuild: bool = False,
) -> tuple[ReachabilityMap, Path, bool]:
    """The cached map, rebuilt if missing, stale or corrupt. Returns (map, file, built)."""
    params = params or ReachabilityParams()
    folder = cache_dir if cache_dir is not None else default_cache_dir()
    fingerprint = robot_fingerprint(robot, params)
    path = cache_path(robot, params, folder)
    if not rebuild:
        # One read per file per process: scenes loaded one after another share the map.
        stamp = path.stat().st_mtime_ns if path.is_file() else None
        memo = _LOADED.get(path)
        if memo is not None and memo[0] == stamp and memo[1].fingerprint == fingerprint:
            return memo[1], path, False
        cached = read_map(path, fingerprint)
        if cached is not None:
            _LOADED[path] = (stamp, cached)
            return cached, path, False
    try:
        folder.mkdir(parents=True, exist_ok=True)
        # One probe per process: two processes building the same map at once (a bench's
        # workers) must not remove each other's.
        probe = folder / f".hsplan-write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink(missing_ok=True)
    except OSError as exc:
        raise CacheError(
            f"cache folder {folder} is not writable ({exc.strerror}); pass --cache DIR or set "
            f"{CACHE_ENV}"
        ) from None
    built = build_map(robot, params, progress=progress)
    save_map(built, path)
    _LOADED[path] = (path.stat().st_mtime_ns, built)
    return built, path, True
