"""Roadmap files: a LazyPRM* roadmap saved at the end of a run and loaded at the start of the
next one in the same environment (``hsplan plan --roadmap FILE``), so that repeated queries in
one building start warm.

The file is a NumPy ``.npz`` archive (uncompressed, no pickles) of five arrays and a JSON header:

- ``states`` (n, dof) float64: the roadmap's collision-free configurations;
- ``edges`` (m, 2) int64: its live edges, pairs of rows of ``states``, lower first (edges found
  colliding are not in it);
- ``costs`` (m,) float64: each edge's cost;
- ``valid``, ``fine`` (m,) bool: whether the edge was found free at the edge resolution, and
  confirmed at the re-check resolution too (the others are unchecked: lazy);
- ``header``: a JSON string with ``format`` ("hsplan-roadmap"), ``version`` (1), the hsplan
  version that wrote it, the joint names, and the guard: digests of the world (workspace,
  obstacles and the files they name: :meth:`~hsplan.config.scene.Scene.world_digest`), of the
  robot (:meth:`~hsplan.robot.model.RobotModel.digest`) and of the engine parameters that
  decide which edges exist and how they are checked (edge resolution, k_rrg, max_edge, the
  floor filter). Not the start, the target or the scene's name: a roadmap of the same building
  serves another target. A file whose guard differs is refused, naming what differs; a damaged
  one is refused with what is wrong.
"""

from __future__ import annotations

import hashlib
import io
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from time import perf_counter
from typing import Any

import numpy as np

from hsplan._version import __version__
from hsplan.errors import ConfigError
from hsplan.io import is_file, not_a_file, write_atomic
from hsplan.limits import MAX_ROADMAP_BYTES, MAX_ROADMAP_VERTICES
from hsplan.planning.base import EngineParams, Planner
from hsplan.planning.engine.lazyprm import RoadmapMemory
from hsplan.planning.engine.parts import k_rrg_default
from hsplan.planning.result import PlanResult
from hsplan.problem import Problem

FORMAT = "hsplan-roadmap"
VERSION = 1
#: The engine parameters a roadmap depends on.
ENGINE_FIELDS = ("resolution", "k_rrg", "max_edge", "floor_filter")
_ARRAYS = ("states", "edges", "costs", "valid", "fine")


def guard(problem: Problem, planner: Planner) -> dict[str, str]:
    """What a roadmap is valid for: digests of the world, the robot and the engine settings."""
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
        "world": problem.scene.world_digest(problem.scene_path),
        "robot": problem.robot.digest(),
        "engine": hashlib.sha256(text).hexdigest(),
    }


def save_roadmap(path: Path, memory: RoadmapMemory, problem: Problem, planner: Planner) -> Path:
    """Write ``memory`` to ``path`` (atomically) with the guard of ``problem`` and ``planner``."""
    header = {
        "format": FORMAT,
        "version": VERSION,
        "hsplan": __version__,
        "joint_names": list(problem.robot.joint_names),
        "guard": guard(problem, planner),
        "vertices": len(memory.states),
    }
    buffer = io.BytesIO()
    np.savez(  # not compressed: 30x faster to write (1.1 s against 0.04 s for 24k vertices)
        buffer,
        header=np.array(json.dumps(header)),
        states=np.asarray(memory.states, dtype=np.float64),
        edges=np.asarray(memory.edges, dtype=np.int64).reshape(-1, 2),
        costs=np.asarray(memory.costs, dtype=np.float64),
        valid=np.asarray(memory.valid, dtype=bool),
        fine=np.asarray(memory.fine, dtype=bool),
    )
    return write_atomic(path, buffer.getvalue())


def load_roadmap(path: Path, problem: Problem, planner: Planner) -> RoadmapMemory:
    """The roadmap in ``path``, checked: its format, its arrays, and that its guard is that of
    ``problem`` and ``planner`` (a :class:`~hsplan.errors.ConfigError` naming the file and what
    is wrong otherwise)."""
    option = f"--roadmap {path}"
    expected = guard(problem, planner)  # first: refuses a planner without a roadmap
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
    _check_guard(header, expected, problem, option)
    return _memory(arrays, len(problem.robot.joint_names), option)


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
    header: dict[str, Any], expected: dict[str, str], problem: Problem, option: str
) -> None:
    found = header.get("guard")
    if not isinstance(found, dict):
        raise ConfigError(f"{option}: the roadmap file has no guard")
    differ = [k for k in ("world", "robot", "engine") if found.get(k) != expected[k]]
    if differ:
        what = {
            "world": "the workspace or obstacles (or a file they name)",
            "robot": "the robot (its config, URDF or SRDF)",
            "engine": "the engine parameters (" + ", ".join(ENGINE_FIELDS) + ")",
        }
        raise ConfigError(
            f"{option}: the roadmap was made in another environment: "
            + "; ".join(what[k] for k in differ)
            + " differ; give another file, or delete this one to start cold"
        )
    if header.get("joint_names") != list(problem.robot.joint_names):
        raise ConfigError(f"{option}: the roadmap's joints are not the robot's")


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
    if edges.dtype != np.int64 or edges.ndim != 2 or edges.shape[1] != 2:
        raise ConfigError(f"{option}: 'edges' is not an (m, 2) int64 array")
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


def recall_file(path: Path, problem: Problem, planner: Planner) -> RoadmapMemory | None:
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
    checked = RoadmapMemory(states, edges[keep], costs[keep], valid[keep], fine[keep] & valid[keep])
    left = int((~valid[keep]).sum())
    return checked, CheckedAhead(found["valid"], found["invalid"], left, perf_counter() - started)


def keep_file(
    path: Path,
    result: PlanResult,
    problem: Problem,
    planner: Planner,
    check: float | None = None,
) -> CheckedAhead | None:
    """Save the run's roadmap (``result``'s, whatever its status) to ``path``, after checking
    its edges ahead for ``check`` [s] (None: :data:`CHECK_SHARE` of the run's planning time, at
    most :data:`MAX_CHECK_TIME`; 0: not at all); None where the run has none (it never
    started)."""
    memory = result._memory
    if not isinstance(memory, RoadmapMemory):
        return None
    if check is None:
        check = min(CHECK_SHARE * result.counters.time_total, MAX_CHECK_TIME)
    roots = [problem.start]
    if result.path is not None:
        roots.append(np.asarray(result.path.waypoints)[-1])
    memory, ahead = check_ahead(memory, problem, planner, check, roots)
    save_roadmap(path, memory, problem, planner)
    return ahead
