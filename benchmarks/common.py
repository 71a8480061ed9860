"""What the benchmark scripts share: one planning run per process, on one core."""

from __future__ import annotations

import itertools
import json
import math
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The paper's six problems, and the two walled scenes beyond them.
PROBLEMS = [
    "p1_table",
    "p2_table_obstacles",
    "p3_shelf",
    "p4_shelf_obstacles",
    "p5_bad_posture",
    "p6_narrow_passage",
]
HOUSES = ["l1_flat", "l2_house"]


def run_isolated(script: str, args: list[str], pythonpath: Path | None = None) -> dict[str, object]:
    """Run ``script --worker ARGS`` in a fresh process pinned to one thread; its last JSON
    line. ``pythonpath`` puts another hsplan package first (an older engine)."""
    env = {
        **os.environ,
        "NUMBA_NUM_THREADS": "1",
        "OMP_NUM_THREADS": "1",
        "OPENBLAS_NUM_THREADS": "1",
        "HSPLAN_CONFIG_DIR": str(ROOT / "configs"),  # an older package finds configs by it
    }
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath)
    command = [sys.executable, script, "--worker", *args]
    out = subprocess.run(command, env=env, capture_output=True, text=True, check=False)
    lines = [line for line in out.stdout.splitlines() if line.startswith("{")]
    if out.returncode != 0 or not lines:
        raise RuntimeError(f"{' '.join(args)} failed:\n{out.stderr[-2000:]}")
    record: dict[str, object] = json.loads(lines[-1])
    expected = str(pythonpath) if pythonpath is not None else str(ROOT / "hsplan")
    if not str(record.get("package", expected)).startswith(expected):
        raise RuntimeError(f"the run imported {record['package']}, not {expected}")
    return record


def median(values: list[float]) -> float | None:
    """The median, None for no values (inf counts: an unsolved run's cost)."""
    return statistics.median(values) if values else None


def fmt(value: float | None, spec: str = ".2f") -> str:
    return "-" if value is None else format(value, spec)


def ratio(a: float | None, b: float | None) -> float | None:
    """a / b, None unless both are finite and b is not 0."""
    if a is None or b is None or not math.isfinite(a) or not math.isfinite(b) or b == 0:
        return None
    return a / b


def exact_free(problem: object, waypoints: list[list[float]], resolution: float) -> bool:
    """Whether states every ``resolution`` (metric units) along every straight segment of
    ``waypoints`` pass the exact check (pinocchio + coal, no sphere filter): the benchmarks'
    own re-check, independent of hsplan's."""
    import numpy as np

    wraps, weights = problem.wraps, problem.weights  # type: ignore[attr-defined]
    for p, q in itertools.pairwise(waypoints):
        a, b = np.asarray(p), np.asarray(q)
        delta = np.where(wraps, np.remainder(b - a + np.pi, 2 * np.pi) - np.pi, b - a)
        steps = max(1, math.ceil(float(np.linalg.norm(delta * weights)) / resolution))
        for t in np.linspace(0.0, 1.0, steps + 1):
            if not problem.checker.exact_is_free(a + t * delta):  # type: ignore[attr-defined]
                return False
    return True
