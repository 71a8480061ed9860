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
from pathlib import Path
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


def keep_file(path: Path, result: PlanResult, problem: Problem, planner: Planner) -> Path | None:
    """Save the run's roadmap (``result``'s, whatever its status) to ``path``; None where the
    run has none (it never started)."""
    memory = result._memory
    if not isinstance(memory, RoadmapMemory):
        return None
    return save_roadmap(path, memory, problem, planner)
