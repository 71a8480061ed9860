"""The arm's reachability map in the base frame (Vahrenkamp et al., ICRA 2013) and its cache.

Arm configurations are sampled uniformly within the joint limits (base at the origin);
self-colliding ones are dropped; the end-effector poses of the rest are voxelised into
position bins [m] and roll-pitch-yaw bins [rad] of the base frame. Each occupied voxel keeps
its sample count (the reachability score) and one arm configuration that lands in it (a seed
for inverse kinematics). The map depends only on the robot, so it is built once and cached,
keyed by a hash of the robot config, its URDF and SRDF, the parameters, the format and the
code that builds it (the source of :data:`BUILDER_MODULES` and the versions of the libraries
that compute its numbers), so that a map built by other code is never served. A cache
file carries the sha256 of its arrays: a damaged one is rebuilt with a :class:`CacheWarning`,
never used; processes building the same file at once take turns on a lock file next to it.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.util
import json
import logging
import os
import warnings
import zipfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from hsplan.errors import HsplanError
from hsplan.io import probe_folder, write_atomic
from hsplan.limits import MAX_REACH_SAMPLES
from hsplan.regions.grid import target_in_base
from hsplan.robot.model import RobotModel
from hsplan.world.collision import CollisionChecker
from hsplan.world.spheres import cover_geometry

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: caches are built without a lock
    fcntl = None  # type: ignore[assignment]

#: Bump when the file layout or the meaning of its arrays changes (3: sha256 in the metadata).
FORMAT_VERSION = 3
#: Environment variable overriding the default cache folder.
CACHE_ENV = "HSPLAN_CACHE_DIR"
#: hsplan's modules whose code decides what a map holds (arm samples, the self-collision
#: check that drops some, end-effector poses, voxels, sphere covers). Their source is part of
#: the fingerprint; tests/test_reachability_cache.py checks that building a map runs the code
#: of no other hsplan module.
BUILDER_MODULES = (
    "hsplan.regions.reachability",
    "hsplan.regions.grid",
    "hsplan.robot.kinematics",
    "hsplan.robot.model",
    "hsplan.robot.limits",
    "hsplan.world.bodies",
    "hsplan.world.certify",
    "hsplan.world.collision",
    "hsplan.world.edt",
    "hsplan.world.floor",
    "hsplan.world.obstacle_spheres",
    "hsplan.world.self_spheres",
    "hsplan.world.shapes",
    "hsplan.world.spheres",
    "hsplan.world.suspect_order",
)
#: Libraries whose arithmetic a map holds: poses (pinocchio), contacts (coal), the rest.
BUILDER_LIBRARIES = ("numpy", "pinocchio", "coal", "numba")


class ReachabilityParams(BaseModel):
    """How the map is sampled and voxelised."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    samples: int = Field(
        default=400_000, gt=0, le=MAX_REACH_SAMPLES, description="Arm configurations sampled."
    )
    position_resolution: float = Field(
        default=0.05, ge=0.005, le=1.0, description="Position voxel edge [m]."
    )
    angle_resolution: float = Field(
        default=float(np.pi / 6),
        ge=0.01,
        le=float(np.pi),
        description="Roll/pitch/yaw bin width [rad].",
    )
    seed: int = Field(default=0, description="Seed of the arm samples.")


#: Maps read in this process, by file, with the file's :func:`_stamp` when read.
_LOADED: dict[Path, tuple[tuple[int, int, int] | None, ReachabilityMap]] = {}
_log = logging.getLogger(__name__)

#: The arrays of a cache file besides its JSON ``meta``, in checksum order.
_ARRAYS = ("origin", "keys", "counts", "seeds", "cover_centers", "cover_radii", "cover_counts")
#: Metadata every current cache file has.
_META_KEYS = ("params", "shape", "valid_samples", "build_seconds", "sha256")


class CacheError(HsplanError):
    """The cache folder cannot be used."""


class CacheWarning(UserWarning):
    """A cache file is damaged (unreadable, truncated, checksum mismatch) and is rebuilt."""


def default_cache_dir() -> Path:
    """``$HSPLAN_CACHE_DIR``, else ``$XDG_CACHE_HOME/hsplan``, else ``~/.cache/hsplan``."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "hsplan"


@functools.cache
def builder_digest() -> str:
    """sha256 of the code that builds a map: the source of each of :data:`BUILDER_MODULES`
    and the version of each of :data:`BUILDER_LIBRARIES`."""
    digest = hashlib.sha256()
    for name in BUILDER_MODULES:
        spec = importlib.util.find_spec(name)
        origin = spec.origin if spec is not None else None
        digest.update(name.encode())
        digest.update(Path(origin).read_bytes() if origin else b"(no source)")
    for library in BUILDER_LIBRARIES:
        module = importlib.import_module(library)
        digest.update(f"{library} {getattr(module, '__version__', '?')}".encode())
    return digest.hexdigest()


def robot_fingerprint(robot: RobotModel, params: ReachabilityParams) -> str:
    """Hash of everything the map depends on: config (not its description), URDF, SRDF,
    parameters, format and the code that builds it (:func:`builder_digest`)."""
    digest = hashlib.sha256()
    # The drive does not change where the arm reaches: a config differing only by it shares
    # the map (and configs written before drives existed keep theirs).
    digest.update(
        robot.config.model_dump_json(exclude={"description": True, "base": {"drive"}}).encode()
    )
    for path in (robot.urdf_path, robot.srdf_path):
        if path is not None:
            digest.update(Path(path).read_bytes())
    digest.update(params.model_dump_json().encode())
    digest.update(str(FORMAT_VERSION).encode())
    digest.update(builder_digest().encode())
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
    """The cache file of the map of ``robot`` with ``params`` in ``cache_dir``."""
    fingerprint = robot_fingerprint(robot, params)
    return cache_dir / f"reachability-{robot.name}-{fingerprint[:16]}.npz"


def lock_path(path: Path) -> Path:
    """The lock file next to the cache file ``path``: ``<path>.lock``."""
    return path.with_name(f"{path.name}.lock")


def array_digest(arrays: dict[str, np.ndarray]) -> str:
    """sha256 of the arrays (name, dtype, shape and bytes of each, in :data:`_ARRAYS` order)."""
    digest = hashlib.sha256()
    for name in _ARRAYS:
        array = np.ascontiguousarray(arrays[name])
        digest.update(f"{name}:{array.dtype.str}:{array.shape};".encode())
        digest.update(array.data)
    return digest.hexdigest()


def _arrays_of(reach: ReachabilityMap) -> dict[str, np.ndarray]:
    return {name: np.asarray(getattr(reach, name)) for name in _ARRAYS}


def save_map(reach: ReachabilityMap, path: Path) -> Path:
    """Write the map (atomically) as an .npz with its metadata, and the sha256 of its arrays,
    as JSON."""
    import io

    arrays = _arrays_of(reach)
    meta = {
        "format_version": FORMAT_VERSION,
        "fingerprint": reach.fingerprint,
        "params": reach.params.model_dump(),
        "shape": list(reach.shape),
        "valid_samples": reach.valid_samples,
        "build_seconds": reach.build_seconds,
        "sha256": array_digest(arrays),
    }
    buffer = io.BytesIO()
    payload: dict[str, Any] = {"meta": np.array(json.dumps(meta)), **arrays}
    np.savez_compressed(buffer, **payload)
    return write_atomic(path, buffer.getvalue())


@dataclass(frozen=True)
class _Check:
    """What a cache file holds: ``status`` is ``ok`` (then ``reach`` is set), ``missing``,
    ``stale`` (another fingerprint or format version) or ``damaged``; ``reason`` says why."""

    status: Literal["ok", "missing", "stale", "damaged"]
    reason: str = ""
    reach: ReachabilityMap | None = None


class _Damaged(Exception):
    """The cache file cannot be trusted; the message says why."""


def _read_member(archive: zipfile.ZipFile, name: str) -> np.ndarray:
    """Array ``name`` of an .npz archive, read to the end so that its CRC is checked."""
    try:
        with archive.open(f"{name}.npy") as handle:
            array = np.lib.format.read_array(handle, allow_pickle=False)
            if handle.read(1):
                raise _Damaged(f"array {name!r} has trailing bytes")
    except KeyError:
        raise _Damaged(f"array {name!r} is missing") from None
    except _Damaged:
        raise
    except Exception as exc:  # BadZipFile (bad CRC-32), zlib.error, ValueError of a bad header
        raise _Damaged(f"array {name!r} is unreadable ({_describe(exc)})") from None
    return np.asarray(array)


def _read_meta(archive: zipfile.ZipFile) -> dict[str, Any]:
    meta = json.loads(str(_read_member(archive, "meta")))
    if not isinstance(meta, dict):
        raise _Damaged("its metadata is not a JSON object")
    return meta


def _inconsistency(shape: tuple[int, ...], arrays: dict[str, np.ndarray]) -> str | None:
    """Why the arrays of a map cannot belong together, or None."""
    keys, counts, seeds = arrays["keys"], arrays["counts"], arrays["seeds"]
    centers, radii, per_body = (
        arrays["cover_centers"],
        arrays["cover_radii"],
        arrays["cover_counts"],
    )
    if len(shape) != 6 or min(shape) <= 0:
        return f"voxel shape {list(shape)} is not 6 positive counts"
    if arrays["origin"].shape != (3,):
        return f"origin has shape {arrays['origin'].shape}, expected (3,)"
    if keys.ndim != 1 or counts.ndim != 1 or seeds.ndim != 2:
        return "keys, counts or seeds have the wrong number of dimensions"
    if not (len(keys) == len(counts) == len(seeds)):
        return f"keys, counts and seeds differ in length ({len(keys)}, {len(counts)}, {len(seeds)})"
    if keys.dtype.kind != "i" or np.any(np.diff(keys) <= 0):
        return "voxel keys are not strictly increasing integers"
    if len(keys) and (keys[0] < 0 or keys[-1] >= np.prod(shape, dtype=np.int64)):
        return "voxel keys lie outside the voxel grid"
    if np.any(counts <= 0):
        return "a voxel has no samples"
    if centers.shape != (len(radii), 3) or per_body.ndim != 1 or per_body.sum() != len(radii):
        return "sphere covers: centres, radii and spheres per body disagree"
    return None


def _check_map(path: Path, expected_fingerprint: str) -> _Check:
    """Read and verify ``path``: the format version and fingerprint in its metadata, the CRC
    of every member, the sha256 of the arrays and their consistency."""
    if not path.is_file():
        return _Check("missing")
    try:
        with zipfile.ZipFile(path) as archive:
            meta = _read_meta(archive)
            version, fingerprint = meta.get("format_version"), meta.get("fingerprint")
            if version != FORMAT_VERSION:
                return _Check("stale", f"format version {version}, expected {FORMAT_VERSION}")
            if fingerprint != expected_fingerprint:
                return _Check("stale", "it was built for another robot or other parameters")
            missing = [key for key in _META_KEYS if key not in meta]
            if missing:
                raise _Damaged(f"its metadata lacks {', '.join(missing)}")
            arrays = {name: _read_member(archive, name) for name in _ARRAYS}
        if array_digest(arrays) != meta["sha256"]:
            raise _Damaged("sha256 checksum mismatch")
        shape = tuple(int(n) for n in meta["shape"])
        problem = _inconsistency(shape, arrays)
        if problem is not None:
            raise _Damaged(problem)
        reach = ReachabilityMap(
            ReachabilityParams.model_validate(meta["params"]),
            fingerprint,
            arrays["origin"],
            shape,  # type: ignore[arg-type]  # six entries, checked above
            arrays["keys"],
            arrays["counts"],
            arrays["seeds"],
            int(meta["valid_samples"]),
            float(meta["build_seconds"]),
            arrays["cover_centers"],
            arrays["cover_radii"],
            arrays["cover_counts"],
        )
    except FileNotFoundError:  # removed since is_file()
        return _Check("missing")
    except _Damaged as exc:
        return _Check("damaged", str(exc))
    except zipfile.BadZipFile as exc:
        return _Check("damaged", f"not a readable .npz archive ({_describe(exc)})")
    except Exception as exc:  # OSError, bad JSON or parameters, ...: any damage means rebuild
        return _Check("damaged", _describe(exc))
    return _Check("ok", reach=reach)


def _describe(exc: BaseException) -> str:
    """``module.Type: message`` of an exception (no module for builtins)."""
    kind = type(exc)
    name = kind.__name__ if kind.__module__ == "builtins" else f"{kind.__module__}.{kind.__name__}"
    return f"{name}: {exc}"


def _damage_message(path: Path, reason: str, action: str) -> str:
    """The text of the :class:`CacheWarning` for the damaged cache file ``path``."""
    return f"reachability cache {path} is damaged: {reason}; {action}"


def read_map(path: Path, expected_fingerprint: str) -> ReachabilityMap | None:
    """The map in ``path`` if it is intact and current; None if it is missing or stale (another
    fingerprint or format version), and None with a :class:`CacheWarning` if it is damaged
    (unreadable archive, bad CRC, sha256 mismatch, inconsistent arrays)."""
    check = _check_map(path, expected_fingerprint)
    if check.status == "damaged":
        warnings.warn(
            _damage_message(path, check.reason, "ignoring it"), CacheWarning, stacklevel=2
        )
    return check.reach


def _ensure_writable(folder: Path) -> None:
    """Create ``folder`` and write a probe file; :class:`CacheError` if it cannot be."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe_folder(folder)
    except OSError as exc:
        raise CacheError(
            f"cache folder {folder} is not writable ({exc.strerror}); pass --cache DIR or set "
            f"{CACHE_ENV}"
        ) from None


@contextmanager
def build_lock(path: Path) -> Iterator[bool]:
    """Hold an exclusive ``flock`` on :func:`lock_path` of the cache file ``path``, waiting
    for another process that holds it. Yields whether the lock is held: False, and no lock,
    where ``fcntl`` is missing or the lock file can be neither created nor opened. The lock
    file stays after the lock is released (as is usual for ``flock``)."""
    lock = lock_path(path)
    fd = _open_lock(lock) if fcntl is not None else None
    if fd is None:
        _log.info("building without a lock: cannot open %s", lock)
        yield False
        return
    try:
        yield _flock(fd, lock)
    finally:
        os.close(fd)  # releases the lock


def _flock(fd: int, lock: Path) -> bool:
    """Lock ``fd`` exclusively, waiting if another process holds it; False if the file
    system cannot lock (ENOLCK on some network file systems)."""
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            _log.info("waiting for %s: another process is building the reachability map", lock)
            fcntl.flock(fd, fcntl.LOCK_EX)
    except OSError as exc:
        _log.info("building without a lock: cannot lock %s (%s)", lock, exc.strerror)
        return False
    return True


def _open_lock(lock: Path) -> int | None:
    """A descriptor of ``lock`` (created if missing, read-only if not ours to write), or None."""
    for flags in (os.O_RDWR | os.O_CREAT, os.O_RDONLY):
        try:
            return os.open(lock, flags, 0o666)
        except OSError:
            continue
    return None


def load_or_build(
    robot: RobotModel,
    params: ReachabilityParams | None = None,
    cache_dir: Path | None = None,
    *,
    progress: Callable[[int, int], None] | None = None,
    rebuild: bool = False,
) -> tuple[ReachabilityMap, Path, bool]:
    """The cached map, rebuilt if missing, stale or damaged. Returns (map, file, built).

    An intact, current file is read without any lock, so readers never wait. A missing file
    is built silently, a stale one (other robot, parameters or format) with an info log, a
    damaged one with a :class:`CacheWarning` naming the file and the damage. Building
    happens under :func:`build_lock`: the cache is checked again once the lock is held, so of
    processes building the same map at once only the first builds and the others wait and
    load its file; the file is written atomically, so an interrupted build or write leaves no
    partial or temporary file (the empty lock file ``<file>.lock`` stays).
    """
    params = params or ReachabilityParams()
    folder = cache_dir if cache_dir is not None else default_cache_dir()
    fingerprint = robot_fingerprint(robot, params)
    path = cache_path(robot, params, folder)
    check: _Check | None = None
    if not rebuild:
        # One read per file per process: scenes loaded one after another share the map.
        memo = _LOADED.get(path)
        if memo is not None and memo[0] == _stamp(path) and memo[1].fingerprint == fingerprint:
            return memo[1], path, False
        check = _loaded(path, fingerprint)
        if check.reach is not None:
            return check.reach, path, False
    _ensure_writable(folder)
    with build_lock(path) as locked:
        if locked and check is not None:  # another process may have built it meanwhile
            check = _loaded(path, fingerprint)
            if check.reach is not None:
                return check.reach, path, False
        if check is not None and check.status == "damaged":
            warnings.warn(
                _damage_message(path, check.reason, "rebuilding it"), CacheWarning, stacklevel=2
            )
        elif check is not None and check.status == "stale":
            _log.info("reachability cache %s is stale (%s); rebuilding", path, check.reason)
        built = build_map(robot, params, progress=progress)
        save_map(built, path)
    _LOADED[path] = (_stamp(path), built)
    return built, path, True


def _stamp(path: Path) -> tuple[int, int, int] | None:
    """Inode, size and modification time [ns] of ``path``, None if missing: an atomic rewrite
    changes the inode, an in-place one the size or time (which alone may not tick)."""
    try:
        stat = path.stat()
    except OSError:
        return None
    return stat.st_ino, stat.st_size, stat.st_mtime_ns


def _loaded(path: Path, fingerprint: str) -> _Check:
    """:func:`_check_map`, remembering an intact map in :data:`_LOADED`."""
    stamp = _stamp(path)
    check = _check_map(path, fingerprint)
    if check.reach is not None:
        _LOADED[path] = (stamp, check.reach)
    return check
