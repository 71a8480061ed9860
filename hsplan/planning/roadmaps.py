"""Roadmap files: a LazyPRM* roadmap saved at the end of a run and loaded at the start of the
next one in the same building (``hsplan plan --roadmap FILE``), so that repeated queries in
one building start warm, also after some furniture moved.

The file is a NumPy ``.npz`` archive (uncompressed, no pickles) of five arrays and a JSON header:

- ``states`` (n, dof) float64: the roadmap's collision-free configurations;
- ``edges`` (m, 2) int32: its live edges, pairs of rows of ``states``, lower first (edges found
  colliding are not in it);
- ``costs`` (m,) float64: each edge's cost;
- ``valid``, ``fine`` (m,) bool: whether the edge was found free at the edge resolution, and
  confirmed at the re-check resolution too (the others are unchecked: lazy);
- ``header``: a JSON string with ``format`` ("hsplan-roadmap"), ``version`` (2), the hsplan
  version that wrote it, the joint names, counts, and the guard: digests of the robot
  (:meth:`~hsplan.robot.model.RobotModel.digest`), of the engine parameters that decide which
  edges exist and how they are checked (edge resolution, k_rrg, max_edge, the floor filter),
  and of the world, one for the workspace and one per obstacle with its bounding box
  (:func:`hsplan.planning.changes.world_guard`). Not the start, the target or the scene's
  name: a roadmap of the same building serves another target.

A file of another robot or engine configuration is refused, naming what differs; one whose
world differs by a few obstacles is used after :func:`hsplan.planning.changes.refresh` (near
what was added or moved: vertices suspect, checked when a path uses them, and edges unchecked
again); a mostly different world, a damaged file or one larger than the cap is refused with
what is wrong.

Before a save, :func:`check_ahead` checks edges a next query is likely to use (off the
planning clock, ``--roadmap-check``).
"""

from __future__ import annotations

import hashlib
import io
import json
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from time import perf_counter
from typing import Any

import numpy as np

from hsplan._version import __version__
from hsplan.errors import ConfigError
from hsplan.io import is_file, not_a_file, write_atomic
from hsplan.limits import MAX_ROADMAP_BYTES, MAX_ROADMAP_VERTICES
from hsplan.planning import changes
from hsplan.planning.base import EngineParams, Planner
from hsplan.planning.changes import (
    Refreshed,
    WorldChange,
    compare,
    new_boxes,
    new_shapes,
    refresh,
    settle,
    world_guard,
)
from hsplan.planning.engine.lazyprm import RoadmapMemory
from hsplan.planning.engine.parts import k_rrg_default
from hsplan.planning.result import PlanResult, RoadmapReport
from hsplan.problem import Problem

FORMAT = "hsplan-roadmap"
VERSION = 2
#: The engine parameters a roadmap depends on.
ENGINE_FIELDS = ("resolution", "k_rrg", "max_edge", "floor_filter")
_ARRAYS = ("states", "edges", "costs", "valid", "fine")


def guard(problem: Problem, planner: Planner) -> dict[str, Any]:
    """What a roadmap is valid for: digests of the robot and the engine settings, and the
    world's guard (:func:`~hsplan.planning.changes.world_guard`)."""
    params = planner.params
    if not isinstance(params, EngineParams):
        raise ConfigError(
            f"planner '{planner.name}' keeps no roadmap: --roadmap needs one built on the "
            "LazyPRM* engine (coupled, harmonious)"
        )
    engine = {name: getattr(params, name) for name in ENGINE_FIELDS}
    if engine["k_rrg"] is None:
        engine["k_rrg"] = k_rrg_default(problem.robot.dof)
    text = json.dumps(engine, sort_keys=True).encode()
    return {
        "robot": problem.robot.digest(),
        "engine": hashlib.sha256(text).hexdigest(),
        "engine_parameters": engine,
        "world": world_guard(problem),
    }


@dataclass(frozen=True)
class Saved:
    """What :func:`save_roadmap` wrote."""

    path: Path
    bytes: int
    vertices: int
    edges: int
    time: float  #: [s], checking ahead not included
    #: suspect vertices found colliding before the save, dropped with their edges
    dropped_vertices: int = 0
    dropped_edges: int = 0


def save_roadmap(
    path: Path,
    memory: RoadmapMemory,
    problem: Problem,
    planner: Planner,
    max_bytes: int = MAX_ROADMAP_BYTES,
) -> Saved:
    """Write ``memory`` to ``path`` (atomically) with the guard of ``problem`` and
    ``planner``; a :class:`~hsplan.errors.ConfigError` (nothing written) if it would be larger
    than ``max_bytes``."""
    started = perf_counter()
    edges = np.asarray(memory.edges).reshape(-1, 2)
    header = {
        "format": FORMAT,
        "version": VERSION,
        "hsplan": __version__,
        "joint_names": list(problem.robot.joint_names),
        "guard": guard(problem, planner),
        "vertices": len(memory.states),
        "edges": len(edges),
        "valid": int(np.asarray(memory.valid).sum()),
        "fine": int(np.asarray(memory.fine).sum()),
    }
    size = estimated_bytes(len(memory.states), len(edges), problem.robot.dof)
    if size > max_bytes:
        raise ConfigError(_too_large(path, memory, size, max_bytes))  # before building it
    buffer = io.BytesIO()
    np.savez(  # not compressed: 30x faster to write (1.1 s against 0.04 s for 24k vertices)
        buffer,
        header=np.array(json.dumps(header)),
        states=np.asarray(memory.states, dtype=np.float64),
        edges=edges.astype(np.int32),
        costs=np.asarray(memory.costs, dtype=np.float64),
        valid=np.asarray(memory.valid, dtype=bool),
        fine=np.asarray(memory.fine, dtype=bool),
    )
    data = buffer.getvalue()
    if len(data) > max_bytes:  # the header too (a digest per obstacle)
        raise ConfigError(_too_large(path, memory, len(data), max_bytes))
    written = write_atomic(path, data)
    return Saved(written, len(data), len(memory.states), len(edges), perf_counter() - started)


def _too_large(path: Path, memory: RoadmapMemory, size: int, max_bytes: int) -> str:
    n, m = len(memory.states), len(memory.edges)
    return (
        f"--roadmap {path}: the roadmap ({n} vertices, {m} edges) would take "
        f"{size / 2**20:.1f} MiB, more than the cap of {max_bytes / 2**20:.1f} MiB "
        "(--roadmap-max-mb): not written; plan with a shorter --time or a smaller "
        "--max-samples, or raise the cap"
    )


def estimated_bytes(vertices: int, edges: int, dof: int) -> int:
    """A file's size for a roadmap of this size, within a few kB (its arrays' bytes)."""
    return vertices * dof * 8 + edges * (2 * 4 + 8 + 2) + 4096


@dataclass(frozen=True)
class Loaded:
    """A roadmap file read for a problem: the roadmap as it holds in the problem's world, and
    what was done to it there."""

    memory: RoadmapMemory
    refreshed: Refreshed
    bytes: int
    time: float  #: [s] reading, checking and refreshing


def read_roadmap(path: Path, option: str | None = None) -> tuple[dict[str, Any], RoadmapMemory]:
    """The header and roadmap in ``path``, checked for format and shape only (no guard): a
    :class:`~hsplan.errors.ConfigError` naming the file and what is wrong otherwise."""
    option = option or f"--roadmap {path}"
    if not is_file(path):
        raise ConfigError(f"{option}: the file {not_a_file(path)}")
    try:
        size = path.stat().st_size
        if size > MAX_ROADMAP_BYTES:
            raise ConfigError(f"{option}: the file is larger than {MAX_ROADMAP_BYTES} bytes")
        with np.load(path, allow_pickle=False) as archive:
            missing = [k for k in ("header", *_ARRAYS) if k not in archive.files]
            if missing:
                raise ConfigError(
                    f"{option}: not a roadmap file of hsplan (no {', '.join(missing)})"
                )
            header = _header(archive["header"], option)
            arrays = {name: archive[name] for name in _ARRAYS}
    except ConfigError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise ConfigError(f"{option}: the file is damaged or not a roadmap ({exc})") from None
    names = header.get("joint_names")
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise ConfigError(f"{option}: the roadmap's header has no joint names")
    return header, _memory(arrays, len(names), option)


def roadmap_info(path: Path, problem: Problem | None = None) -> dict[str, Any]:
    """What the roadmap file ``path`` holds (``hsplan roadmap info``): its header, counts and
    guard; with ``problem``, what differs between the file's world and robot and the
    problem's (``changes``, or ``refused`` with the reason)."""
    option = str(path)
    header, memory = read_roadmap(path, option)
    found: dict[str, Any] = header["guard"] if isinstance(header.get("guard"), dict) else {}
    valid = np.asarray(memory.valid, dtype=bool)
    info: dict[str, Any] = {
        "file": str(path),
        "bytes": path.stat().st_size,
        "format": header.get("format"),
        "version": header.get("version"),
        "hsplan": header.get("hsplan"),
        "joint_names": header.get("joint_names"),
        "vertices": len(memory.states),
        "edges": len(memory.edges),
        "checked": int(valid.sum()),
        "confirmed": int(np.asarray(memory.fine, dtype=bool).sum()),
        "unchecked": int((~valid).sum()),
        "guard": found,
    }
    if problem is not None:
        expected = {"robot": problem.robot.digest(), "world": world_guard(problem)}
        try:
            change = _check_guard(header, expected, problem, option)
            info["changes"] = {
                "added": list(change.added),
                "moved": list(change.moved),
                "removed": list(change.removed),
            }
        except ConfigError as refused:
            info["refused"] = str(refused)
    return info


def load_roadmap(path: Path, problem: Problem, planner: Planner) -> Loaded:
    """The roadmap in ``path``, checked: its format, its arrays, and that its guard is that of
    ``problem`` and ``planner`` or differs in a few obstacles only (then refreshed there); a
    :class:`~hsplan.errors.ConfigError` naming the file and what is wrong otherwise."""
    started = perf_counter()
    option = f"--roadmap {path}"
    expected = guard(problem, planner)  # first: refuses a planner without a roadmap
    header, memory = read_roadmap(path, option)
    change = _check_guard(header, expected, problem, option)
    boxes = new_boxes(change, expected["world"])
    fresh = new_shapes(change, problem)
    memory, refreshed = refresh(memory, problem.checker, change, boxes, option, fresh)
    return Loaded(memory, refreshed, path.stat().st_size, perf_counter() - started)


def _header(value: np.ndarray, option: str) -> dict[str, Any]:
    try:
        header = json.loads(str(value))
    except (ValueError, TypeError):
        header = None
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise ConfigError(f"{option}: not a roadmap file of hsplan (its header is not one)")
    if header.get("version") != VERSION:
        raise ConfigError(
            f"{option}: roadmap format version {header.get('version')!r}; this hsplan reads "
            f"version {VERSION} (plan once without the file to write a new one)"
        )
    return header


def _check_guard(
    header: dict[str, Any], expected: dict[str, Any], problem: Problem, option: str
) -> WorldChange:
    """What changed in the world since the roadmap's, after its robot, joints and engine
    (those of ``expected``: without ``engine``, not checked) are found the same; a
    :class:`~hsplan.errors.ConfigError` naming what differs otherwise."""
    found = header.get("guard")
    if not isinstance(found, dict) or not isinstance(found.get("world"), dict):
        raise ConfigError(f"{option}: the roadmap file has no guard")
    differ = [k for k in ("robot", "engine") if k in expected and found.get(k) != expected[k]]
    if differ:
        what = {
            "robot": "the robot (its config, URDF or SRDF)",
            "engine": "the engine parameters (" + ", ".join(ENGINE_FIELDS) + ")",
        }
        raise ConfigError(
            f"{option}: the roadmap was made for another "
            + " and ".join(k for k in differ)
            + ": "
            + "; ".join(what[k] for k in differ)
            + " differ; give another file, or delete this one to start cold"
        )
    if header.get("joint_names") != list(problem.robot.joint_names):
        raise ConfigError(f"{option}: the roadmap's joints are not the robot's")
    return compare(found["world"], expected["world"], option)


def _memory(arrays: dict[str, np.ndarray], dof: int, option: str) -> RoadmapMemory:
    states = arrays["states"]
    if states.dtype != np.float64 or states.ndim != 2 or states.shape[1] != dof:
        raise ConfigError(f"{option}: 'states' is not an (n, {dof}) float64 array")
    n = len(states)
    if n > MAX_ROADMAP_VERTICES:
        raise ConfigError(f"{option}: {n} vertices, more than {MAX_ROADMAP_VERTICES}")
    if not np.isfinite(states).all():
        raise ConfigError(f"{option}: 'states' holds non-finite values")
    edges, costs = arrays["edges"], arrays["costs"]
    if edges.dtype != np.int32 or edges.ndim != 2 or edges.shape[1] != 2:
        raise ConfigError(f"{option}: 'edges' is not an (m, 2) int32 array")
    edges = edges.astype(np.int64)
    m = len(edges)
    if m and (edges.min() < 0 or edges.max() >= n or (edges[:, 0] >= edges[:, 1]).any()):
        raise ConfigError(
            f"{option}: 'edges' holds a pair that is not two rows of 'states', lower first"
        )
    if costs.dtype != np.float64 or costs.shape != (m,):
        raise ConfigError(f"{option}: 'costs' is not an ({m},) float64 array")
    if not (np.isfinite(costs).all() and (costs >= 0).all()):
        raise ConfigError(f"{option}: 'costs' holds a negative or non-finite value")
    flags = {}
    for name in ("valid", "fine"):
        if arrays[name].dtype != np.bool_ or arrays[name].shape != (m,):
            raise ConfigError(f"{option}: '{name}' is not an ({m},) bool array")
        flags[name] = arrays[name]
    return RoadmapMemory(states, edges, costs, flags["valid"], flags["fine"] & flags["valid"])


def recall_file(path: Path, problem: Problem, planner: Planner) -> Loaded | None:
    """The roadmap to start from: the file's, or None where there is no file yet (the first
    run in this environment writes it)."""
    if path.exists():
        return load_roadmap(path, problem, planner)
    guard(problem, planner)  # refuses a planner without a roadmap, file or not
    return None


#: Checking ahead before a save (:func:`check_ahead`): by default this share of the run's
#: planning time, at most :data:`MAX_CHECK_TIME` [s].
CHECK_SHARE = 0.5
MAX_CHECK_TIME = 30.0
#: Edges checked together ahead.
CHECK_CHUNK = 256
#: Chunks of the shortest-path tree checked before it is grown again without what collided.
REGROW = 8


@dataclass(frozen=True)
class CheckedAhead:
    """What :func:`check_ahead` did: edges found free, found colliding (dropped), left."""

    valid: int
    invalid: int
    unchecked: int
    time: float


def check_ahead(
    memory: RoadmapMemory,
    problem: Problem,
    planner: Planner,
    budget: float,
    roots: list[np.ndarray],
) -> tuple[RoadmapMemory, CheckedAhead]:
    """``memory`` with edges checked ahead, off the planning clock, for at most ``budget`` [s]
    (one chunk of :data:`CHECK_CHUNK` edges at least), so that a next query meets checked
    edges first.

    First the roadmap's shortest-path tree from the ``roots`` (the run's start and goal): its
    edges, nearest the roots first, are checked at the engine's edge resolution and then at the
    verification resolution (what the engine confirms a path with); a colliding edge is dropped
    and the tree is grown again without it. A next query to anywhere the tree reaches then
    finds a checked and confirmed path back to the roots, which the search (weighing unchecked
    recalled edges at more than their cost) prefers. When the whole tree is checked, the rest
    of the unchecked edges follow, nearest the roots first, at the edge resolution. Each edge
    is checked whole (its motion, for a differential base)."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    from hsplan.planning.engine.edges import VALID, check_edges
    from hsplan.planning.engine.lazyprm import VERIFY_FACTOR
    from hsplan.robot.metric import distance

    started = perf_counter()
    params = planner.params
    assert isinstance(params, EngineParams)
    states, edges, costs = memory.states, memory.edges, memory.costs
    valid = np.asarray(memory.valid, dtype=bool).copy()
    fine = np.asarray(memory.fine, dtype=bool) & valid
    if budget <= 0 or not len(edges) or bool(fine.all()):
        return memory, CheckedAhead(0, 0, int((~valid).sum()), 0.0)
    n = len(states)
    keep = np.ones(len(edges), dtype=bool)
    drive = problem.robot.drive
    certifier = problem.checker.certifier
    found = {"valid": 0, "invalid": 0}

    def check(ids: np.ndarray, resolution: float) -> np.ndarray:
        """Check edges ``ids``; drop the colliding ones; whether each is free."""
        verdicts = check_edges(
            problem.checker.are_free,
            states[edges[ids, 0]],
            states[edges[ids, 1]],
            resolution,
            problem.weights,
            problem.wraps,
            drive=None if drive.straight else drive,
            certify=None if certifier is None else certifier.free_segments,
        ).verdicts
        free = verdicts == VALID
        keep[ids[~free]] = False
        found["invalid"] += int((~free).sum())
        return free

    def out_of_time() -> bool:
        return perf_counter() - started >= budget

    sources = sorted(
        {int(np.argmin(distance(states, r[None], problem.weights, problem.wraps))) for r in roots}
    )
    keys = edges[:, 0] * n + edges[:, 1]  # lower first: one key per edge
    by_key = np.argsort(keys, kind="stable")
    first = True
    while first or not out_of_time():
        live = np.flatnonzero(keep)
        graph = csr_matrix((costs[live] + 1e-12, (edges[live, 0], edges[live, 1])), shape=(n, n))
        reach, parent = dijkstra(
            graph, directed=False, indices=sources, min_only=True, return_predecessors=True
        )[:2]
        child = np.flatnonzero(parent >= 0)
        low, high = np.minimum(parent[child], child), np.maximum(parent[child], child)
        tree = by_key[np.searchsorted(keys, low * n + high, sorter=by_key)]
        todo = np.argsort(reach[child][~fine[tree]], kind="stable")
        todo = tree[~fine[tree]][todo]
        if not len(todo):
            break
        dropped = False
        for lo in range(0, len(todo), CHECK_CHUNK):
            if not first and out_of_time():
                break
            first = False
            chunk = todo[lo : lo + CHECK_CHUNK]
            coarse = chunk[~valid[chunk]]
            if len(coarse):
                free = check(coarse, params.resolution)
                valid[coarse[free]] = True
                found["valid"] += int(free.sum())
            chunk = chunk[keep[chunk]]
            if len(chunk):
                fine[chunk[check(chunk, params.resolution / VERIFY_FACTOR)]] = True
            regrow = lo + CHECK_CHUNK >= REGROW * CHECK_CHUNK
            if regrow and not keep[todo[: lo + CHECK_CHUNK]].all():
                dropped = True  # the tree changed: grow it again
                break
        if not dropped:
            break
    # The whole tree is confirmed: the other unchecked edges, nearest the roots first.
    if not out_of_time():
        rest = np.flatnonzero(keep & ~valid)
        near = np.minimum(reach[edges[rest, 0]], reach[edges[rest, 1]])
        rest = rest[np.argsort(near, kind="stable")]
        for lo in range(0, len(rest), CHECK_CHUNK):
            if out_of_time():
                break
            chunk = rest[lo : lo + CHECK_CHUNK]
            free = check(chunk, params.resolution)
            valid[chunk[free]] = True
            found["valid"] += int(free.sum())
    checked = memory.with_edges(keep, valid=valid[keep], fine=fine[keep])
    left = int((~valid[keep]).sum())
    return checked, CheckedAhead(found["valid"], found["invalid"], left, perf_counter() - started)


#: A saved roadmap keeps every checked edge and, of the unchecked ones, each vertex's this
#: many shortest (an edge stays if it is among either end's). LazyPRM* gives each vertex
#: k_rrg log n candidate edges (about 40 in a 10 s run); a next query needs the roadmap's
#: connectivity more than all of them, and every new sample still connects to its k_rrg log n
#: nearest, old vertices included. Measured on 10 s runs, coupled, second query 10 s, 3 seeds
#: (medians): the file shrinks from 30 to 6.5 MB (l2_house) and 23.5 to 5.1 MB (l1_flat); the
#: warm first path comes at 0.21 s instead of 0.29 s, and 0.10 s instead of 0.17 s; the
#: simplified cost after 10 s is 25.81 against 25.22 (+2 %) and 8.80 against 8.85 (-1 %).
UNCHECKED_PER_VERTEX = 8


def sparsify(memory: RoadmapMemory, per_vertex: int = UNCHECKED_PER_VERTEX) -> RoadmapMemory:
    """``memory`` with every checked edge and each vertex's ``per_vertex`` shortest unchecked
    ones (ties by edge order)."""
    edges = np.asarray(memory.edges, dtype=np.int64).reshape(-1, 2)
    costs = np.asarray(memory.costs, dtype=float)
    valid = np.asarray(memory.valid, dtype=bool)
    unchecked = np.flatnonzero(~valid)
    keep = valid.copy()
    n = len(memory.states)
    # Every (vertex, unchecked edge) incidence, by vertex, then cost, then edge.
    ends = np.concatenate([edges[unchecked, 0], edges[unchecked, 1]])
    ids = np.concatenate([unchecked, unchecked])
    order = np.lexsort((ids, costs[ids], ends))
    first = np.searchsorted(ends[order], np.arange(n))
    rank = np.arange(len(order)) - first[ends[order]]
    keep[ids[order[rank < per_vertex]]] = True
    if keep.all():
        return memory
    return memory.with_edges(keep)


#: A saved roadmap keeps at most this many vertices: every vertex of a checked edge, and of
#: the others a uniform draw (:func:`thin`). Each query in one building adds its samples; a
#: tenth query of a chain of 5 s queries in an apartment recalled 134,000 vertices, and its
#: first path took 0.61 s (eight searches over them), against 0.10 s from the same file
#: thinned to 50,000 (one search) and 0.30 s cold. The first query's roadmap (10 s: 27,000-
#: 37,000 vertices in l1_flat and l2_house) is kept whole.
MAX_SAVED_VERTICES = 50_000
#: Seed stream of the thinning draw (its generator is ``default_rng([seed, THIN_STREAM])``).
THIN_STREAM = 0x7419


def thin(memory: RoadmapMemory, max_vertices: int, rng: np.random.Generator) -> RoadmapMemory:
    """``memory`` with at most ``max_vertices`` vertices (or, where the vertices of its
    checked edges are more, those): every vertex of a checked edge, and a uniform draw of the
    others; the dropped vertices' edges go with them."""
    n = len(memory.states)
    if n <= max_vertices:
        return memory
    keep = np.zeros(n, dtype=bool)
    keep[np.asarray(memory.edges)[np.asarray(memory.valid, dtype=bool)].ravel()] = True
    rest = np.flatnonzero(~keep)
    room = max(0, max_vertices - int(keep.sum()))
    keep[np.sort(rng.choice(rest, size=min(room, len(rest)), replace=False))] = True
    return memory.without_vertices(~keep)


def keep_file(
    path: Path,
    result: PlanResult,
    problem: Problem,
    planner: Planner,
    check: float | None = None,
    max_bytes: int = MAX_ROADMAP_BYTES,
) -> tuple[CheckedAhead, Saved] | str | None:
    """Save the run's roadmap (``result``'s, whatever its status) to ``path``, thinned
    (:func:`thin`), sparsified (:func:`sparsify`) and after checking its edges ahead for ``check`` [s] (None: :data:`CHECK_SHARE` of the run's planning time, at
    most :data:`MAX_CHECK_TIME`; 0: not at all): what was checked and saved, why nothing was
    (a roadmap over ``max_bytes``), or None where the run has none (it never started)."""
    memory = result._memory
    if not isinstance(memory, RoadmapMemory):
        return None
    memory, dropped, dropped_edges = settle(memory, problem.checker)
    memory = sparsify(
        thin(memory, MAX_SAVED_VERTICES, np.random.default_rng([result.seed, THIN_STREAM]))
    )
    size = estimated_bytes(len(memory.states), len(memory.edges), problem.robot.dof)
    if size > max_bytes:  # refused before checking ahead, whose time would be lost
        return _too_large(path, memory, size, max_bytes)
    if check is None:
        check = min(CHECK_SHARE * result.counters.time_total, MAX_CHECK_TIME)
    roots = [problem.start]
    if result.path is not None:
        roots.append(np.asarray(result.path.waypoints)[-1])
    memory, ahead = check_ahead(memory, problem, planner, check, roots)
    try:
        saved = save_roadmap(path, memory, problem, planner, max_bytes)
    except ConfigError as refused:
        return str(refused)
    return ahead, replace(saved, dropped_vertices=dropped, dropped_edges=dropped_edges)


def plan_with_file(
    path: Path,
    problem: Problem,
    planner: Planner,
    run: Callable[[RoadmapMemory | None], PlanResult],
    check: float | None = None,
    max_bytes: int = MAX_ROADMAP_BYTES,
) -> PlanResult:
    """``run`` (a planning call given the roadmap to start from) with the roadmap of ``path``
    recalled, refreshed for this world, and the run's roadmap saved back: the result with its
    :class:`~hsplan.planning.result.RoadmapReport`."""
    # Compiled kernels load first (once per process), as before any planner's clock.
    problem.checker.warm_up()
    changes.warm_up()
    loaded = recall_file(path, problem, planner)
    result = run(loaded.memory if loaded is not None else None)
    report: dict[str, Any] = {"file": str(path), "recalled": loaded is not None}
    if loaded is not None:
        report.update(loaded.refreshed.as_dict())
        report.update(read_bytes=loaded.bytes, read_time=loaded.time)
    kept = keep_file(path, result, problem, planner, check, max_bytes)
    if isinstance(kept, str):
        report["not_saved"] = kept
    elif kept is not None:
        ahead, saved = kept
        report.update(
            ahead_valid=ahead.valid,
            ahead_dropped=ahead.invalid,
            ahead_time=ahead.time,
            saved_bytes=saved.bytes,
            saved_vertices=saved.vertices,
            saved_edges=saved.edges,
            save_time=saved.time,
            dropped_vertices=saved.dropped_vertices,
            dropped_edges=saved.dropped_edges,
        )
    return result.model_copy(update={"roadmap": RoadmapReport(**report)})
