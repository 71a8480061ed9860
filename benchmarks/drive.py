"""Differential against holonomic planning of the TIAGo, side by side in one sitting.

Runs, each in its own process on one core and two at a time: `coupled` and `harmonious` on
`t1_tiago_table`, `t2_tiago_door` and `t3_tiago_doorway` (the last made for this issue and
used to tune nothing), default 3 seeds x 30 s, once with the bundled TIAGo (differential
base) and once with the same config made holonomic, to the same goal configuration. Every
returned path (raw and simplified) is checked here, independently of hsplan's own checks:

- *drivable*: every segment either keeps the base's position within 1e-6 m (a turn in place)
  or keeps its heading within 1e-3 rad and moves it within 1e-3 rad of that heading, forwards
  or backwards (written out below, not hsplan.robot.drive.drivable);
- *collision-free*: states every 0.0025 (the final re-check's resolution) along every
  segment pass the exact check (pinocchio + coal, no sphere filter);
- the trajectory's samples never move the base sideways by more than 1e-6 m/s.

It prints per scene, planner and drive: solved, median first-solution time, median raw and
simplified cost; the ratios differential / holonomic; then the bars of the issue.

    .venv/bin/python benchmarks/drive.py [--time 30] [--seeds 3] [--workers 2]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import itertools

from common import ROOT, exact_free, fmt, median, run_isolated

SCENES = ["t1_tiago_table", "t2_tiago_door", "t3_tiago_doorway"]
PLANNERS = ["coupled", "harmonious"]
DRIVES = ["differential", "holonomic"]
ANGLE = 1e-3  #: [rad]
PLANAR = 1e-6  #: [m]
RESOLUTION = 0.0025


def segment_ok(p: list[float], q: list[float]) -> bool:
    """A differential base can follow the straight segment p -> q (module docstring)."""
    dx, dy = q[0] - p[0], q[1] - p[1]
    if math.hypot(dx, dy) < PLANAR:
        return True
    turn = abs(math.remainder(q[2] - p[2], 2 * math.pi))
    off = abs(math.remainder(math.atan2(dy, dx) - p[2], 2 * math.pi))
    return turn <= ANGLE and min(off, math.pi - off) <= ANGLE


def worker(scene: str, seed: int, time: float, planner: str, drive: str) -> None:
    import numpy as np

    import hsplan
    from hsplan.config.loading import load_robot_config
    from hsplan.planning import Budget, plan
    from hsplan.problem import load_problem
    from hsplan.robot.model import RobotModel
    from hsplan.trajectory.timed import add_trajectory

    config, path = load_robot_config("tiago")
    base = config.base.model_copy(update={"drive": drive})
    robot = RobotModel(config.model_copy(update={"base": base}), path)
    problem = load_problem(ROOT / "scenes" / f"{scene}.yaml", seed=0, robot=robot)
    result = plan(problem, planner, Budget(time=time), seed)
    solved = result.status.value == "SUCCESS"
    drivable = exact = None
    lateral = None
    if solved:
        result = add_trajectory(problem, result)
        paths = [result.raw_path.waypoints, result.path.waypoints]  # type: ignore[union-attr]
        drivable = all(segment_ok(p, q) for w in paths for p, q in itertools.pairwise(w))
        exact = all(exact_free(problem, w, RESOLUTION) for w in paths)
        if result.trajectory is not None:
            pos = np.asarray(result.trajectory.positions)
            vel = np.asarray(result.trajectory.velocities)
            lateral = float(
                np.abs(-np.sin(pos[:, 2]) * vel[:, 0] + np.cos(pos[:, 2]) * vel[:, 1]).max()
            )
    print(
        json.dumps(
            {
                "package": hsplan.__file__,
                "solved": solved,
                "status": result.status.value,
                "message": result.message,
                "initial": result.initial_solution_time,
                "cost": result.raw_cost,
                "simplified": result.final_cost,
                "drivable": drivable,
                "exact": exact,
                "lateral": lateral,
                "timed": result.trajectory is not None,
            }
        ),
        flush=True,
    )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--worker", nargs=5, help=argparse.SUPPRESS)
    parser.add_argument("--time", type=float, default=30.0)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--scenes", nargs="+", default=SCENES)
    args = parser.parse_args()
    if args.worker:
        scene, seed, time, planner, drive = args.worker
        worker(scene, int(seed), float(time), planner, drive)
        return
    jobs = [
        (scene, planner, drive, seed)
        for scene in args.scenes
        for planner in PLANNERS
        for drive in DRIVES
        for seed in range(args.seeds)
    ]
    print(f"{len(jobs)} runs, {args.workers} at a time, one core each", flush=True)

    def one(job: tuple) -> tuple[tuple, dict]:  # type: ignore[type-arg]
        scene, planner, drive, seed = job
        try:
            record = run_isolated(__file__, [scene, str(seed), str(args.time), planner, drive])
        except RuntimeError as exc:
            print(f"CRASHED {planner} {drive} {scene} seed {seed}: {exc}", flush=True)
            record = {"solved": False, "status": "CRASHED", "initial": None, "cost": None}
        return job, record

    with ThreadPoolExecutor(args.workers) as pool:
        done = list(pool.map(one, jobs))
    by: dict[tuple[str, str, str], list[dict]] = {}  # type: ignore[type-arg]
    for (scene, planner, drive, _), record in done:
        by.setdefault((scene, planner, drive), []).append(record)

    print(
        f"\n{'scene':<18} {'planner':<11} {'drive':<13} {'solved':>7} {'initial s':>9} "
        f"{'cost':>7} {'simplified':>10} {'drivable':>8} {'exact':>6}"
    )
    verdicts = []
    for scene in args.scenes:
        for planner in PLANNERS:
            rows = {}
            for drive in DRIVES:
                records = by[(scene, planner, drive)]
                solved = [r for r in records if r["solved"]]
                row = {
                    "solved": len(solved),
                    "initial": median([r["initial"] if r["solved"] else math.inf for r in records]),
                    "cost": median([r["cost"] if r["solved"] else math.inf for r in records]),
                    "simplified": median(
                        [r["simplified"] if r["solved"] else math.inf for r in records]
                    ),
                    "drivable": sum(bool(r.get("drivable")) for r in solved),
                    "exact": sum(bool(r.get("exact")) for r in solved),
                }
                rows[drive] = row
                print(
                    f"{scene:<18} {planner:<11} {drive:<13} {row['solved']:>3}/{len(records):<3} "
                    f"{fmt(row['initial']):>9} {fmt(row['cost']):>7} {fmt(row['simplified']):>10} "
                    f"{row['drivable']:>8} {row['exact']:>6}"
                )
            d, h = rows["differential"], rows["holonomic"]
            ratio_cost = (d["cost"] or math.inf) / (h["cost"] or math.inf)
            ratio_time = (d["initial"] or math.inf) / (h["initial"] or math.inf)
            print(
                f"{'':<18} differential / holonomic: cost {ratio_cost:.2f}, first solution "
                f"{ratio_time:.2f}"
            )
            records = by[(scene, planner, "differential")]
            lateral = max((r.get("lateral") or 0.0) for r in records)
            ok = (
                d["solved"] == len(records)
                and d["drivable"] == d["solved"]
                and d["exact"] == d["solved"]
                and all(r.get("timed") for r in records if r["solved"])
                and lateral <= 1e-6
            )
            verdicts.append(ok)
            print(
                f"{'':<18} bar: {d['solved']}/{len(records)} solved, {d['drivable']} drivable, "
                f"{d['exact']} exact-free, largest sideways trajectory speed {lateral:.1e} m/s: "
                f"{'met' if ok else 'NOT met'}"
            )
    print(f"\nverdict: {'all bars met' if all(verdicts) else 'some bars NOT MET'}")


if __name__ == "__main__":
    main()
