"""Write tests/data/holonomic_reference.json: holonomic plans as a given checkout computes them.

The test ``test_holonomic_results_are_as_before_drives`` compares today's plans of problems 1
and 4 (coupled, harmonious, decoupled; 600 samples, seed 0, path simplified and timed) with
this file, which was written by the code before differential drives existed (commit 998b655)::

    git worktree add /tmp/before 998b655
    PYTHONPATH=/tmp/before python scripts/holonomic_reference.py

Counts and statuses are compared exactly; waypoints, costs and the trajectory's duration
within tolerances, because the last bits of a float differ between CPUs (OpenBLAS and numpy
pick their SIMD kernels by the CPU they run on), so a digest of the floats holds only on the
machine that wrote it.
"""

from __future__ import annotations

import json
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

from hsplan.planning import Budget, plan
from hsplan.problem import load_problem
from hsplan.trajectory.timed import add_trajectory

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "tests" / "data" / "holonomic_reference.json"
KEYS = [
    f"{scene}/{planner}"
    for scene in ("p1_table", "p4_shelf_obstacles")
    for planner in ("coupled", "decoupled", "harmonious")
]
#: Counters that are exact by construction (integers), compared exactly.
COUNTS = (
    "samples",
    "vertices",
    "edges",
    "state_checks",
    "edge_checks",
    "invalid_edges",
    "searches",
    "expansions",
    "goals",
)


def snapshot(scene: str, planner: str) -> dict[str, Any]:
    """One plan as the test compares it (the scene as the checkout that plans it has it)."""
    import hsplan

    scenes = Path(hsplan.__file__).resolve().parents[1] / "scenes"
    problem = load_problem(scenes / f"{scene}.yaml")
    result = plan(problem, planner, Budget(max_samples=600), 0)
    if result.status.value == "SUCCESS":
        result = add_trajectory(problem, result)
    return {
        "status": result.status.value,
        "counts": {name: getattr(result.counters, name) for name in COUNTS},
        "raw_waypoints": result.raw_path.waypoints if result.raw_path else None,
        "waypoints": result.path.waypoints if result.path else None,
        "raw_cost": result.raw_cost,
        "final_cost": result.final_cost,
        "duration": result.trajectory.duration if result.trajectory else None,
    }


def main() -> None:
    import hsplan

    commit = subprocess.run(
        ["git", "-C", str(Path(hsplan.__file__).parent), "rev-parse", "--short", "HEAD"],
        capture_output=True,
        text=True,
        check=False,
    ).stdout.strip()
    data = {
        "made_by": {"commit": commit, "machine": platform.machine(), "python": sys.version},
        "budget": {"max_samples": 600, "seed": 0},
        "runs": {key: snapshot(*key.split("/")) for key in KEYS},
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {OUT} from commit {commit or '(unknown)'}")


if __name__ == "__main__":
    main()
