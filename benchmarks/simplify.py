"""Path simplification and trajectories: hsplan's simplifier against OMPL's, on the same paths.

Every run is its own process on one core (two at a time). It plans a scene with `harmonious`
or `coupled` for `--time` seconds (default 10) without simplification, then hands the same
raw path to hsplan's simplifier (:mod:`hsplan.planning.simplify`) and to OMPL's
`PathSimplifier.simplify` for the same time (default 0.5 s), both checking motions with the
engine's edge check at the verification resolution, and re-checks both results as `plan`
does. The hsplan-simplified path is then timed into a trajectory, whose samples are checked
against the applied limits by finite differences.

Scenes: the bars' eight (problems 1-6, `l1_flat`, `l2_house`), and, as scenes the simplifier
was not developed on, the two TIAGo scenes and two generated here (a kitchen with a counter
and an island, an office whose door is off-centre with the start facing away, heading near
+-pi). Printed: per scene and planner, the median raw cost, the median cost after each
simplifier and its ratio to raw, median simplification time, re-check failures, trajectory
duration; then the verdicts of issue 22's bars.

    .venv/bin/python benchmarks/simplify.py [--time 10] [--simplify-time 0.5] [--seeds 5]
        [--workers 2] [--scenes p1_table ...] [--planners harmonious coupled] [--json F]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import HOUSES, PROBLEMS, fmt, median, run_isolated

BAR_SCENES = [*PROBLEMS, *HOUSES]
UNSEEN = ["t1_tiago_table", "t2_tiago_door", "@kitchen", "@office"]
PLANNERS = ["harmonious", "coupled"]
#: Bars of issue 22: median simplified / raw cost per planner, and the time.
BAR_RATIO = {"coupled": 0.85, "harmonious": 0.92}
BAR_TIME = 0.5

KITCHEN = """\
name: bench_kitchen
description: An open kitchen (not a bundled scene) - counter along the north wall, an island.
robot: pr2_right_arm
workspace: {x: [-3.0, 3.0], y: [-2.5, 2.5]}
obstacles:
  - {name: counter, type: box, size: [3.0, 0.6, 0.9], position: [0.8, 2.1, 0.45]}
  - {name: island, type: box, size: [1.4, 0.8, 0.9], position: [0.3, 0.2, 0.45]}
  - {name: fridge, type: box, size: [0.7, 0.7, 1.8], position: [-2.55, 2.05, 0.9]}
  - {name: stool, type: cylinder, radius: 0.2, length: 0.65, position: [0.3, -0.55, 0.325]}
  - {name: cup, type: cylinder, radius: 0.04, length: 0.1, position: [1.5, 1.95, 0.95]}
start: {base: [-2.3, -1.8, 0.5], arm: tucked}
goal:
  position: [1.5, 1.62, 1.0]
  orientation: {rpy: [0.0, 0.0, 1.5708]}
predefined_posture: tucked
"""

OFFICE = """\
name: bench_office
description: Two offices joined by a 1.0 m door (not a bundled scene).
robot: pr2_right_arm
workspace: {x: [-3.0, 3.0], y: [-2.0, 2.0]}
obstacles:
  - {name: wall_south, type: box, size: [2.5, 0.1, 2.0], position: [-1.75, 0.0, 1.0]}
  - {name: wall_north, type: box, size: [2.5, 0.1, 2.0], position: [1.75, 0.0, 1.0]}
  - {name: desk, type: box, size: [1.2, 0.6, 0.05], position: [1.8, 1.6, 0.72]}
  - {name: desk_side, type: box, size: [0.05, 0.6, 0.7], position: [1.2, 1.6, 0.35]}
  - {name: cabinet, type: box, size: [0.5, 0.5, 1.2], position: [-2.6, 1.6, 0.6]}
  - {name: book, type: box, size: [0.15, 0.05, 0.2], position: [1.8, 1.55, 0.845]}
start: {base: [-2.0, -1.2, 3.0], arm: tucked}
goal:
  position: [1.8, 1.45, 0.87]
  orientation: {rpy: [0.0, 0.0, 1.5708]}
predefined_posture: tucked
"""


def worker(scene: str, seed: int, time: float, planner: str, simplify_time: float) -> None:
    import numpy as np

    from hsplan import planning
    from hsplan.config.data import resolve_scene
    from hsplan.planning import Budget, SimplifyOptions
    from hsplan.planning.planners.ompl_peers import _OMPLSimplification
    from hsplan.planning.registry import make_planner
    from hsplan.problem import load_problem
    from hsplan.robot.metric import difference
    from hsplan.trajectory.timed import add_trajectory

    problem = load_problem(resolve_scene(scene), seed=0)
    result = planning.plan(problem, planner, Budget(time=time), seed, simplify=None)
    record: dict[str, object] = {"package": str(Path(planning.__file__).parents[1])}
    if result.path is None:
        print(json.dumps({**record, "solved": False}))
        return
    raw = np.asarray(result.path.waypoints)
    instance = make_planner(planner)
    resolution = instance.verification_resolution
    options = SimplifyOptions(time=simplify_time)
    ours = instance.simplify(problem, raw, options, np.random.default_rng([seed, 0x5151]))
    ompl = _OMPLSimplification(problem, raw, resolution).run(options)
    timed = add_trajectory(
        problem,
        result.model_copy(
            update={"path": result.path.model_copy(update={"waypoints": ours.path.tolist()})}
        ),
    )
    trajectory = timed.trajectory
    excess = None
    if trajectory is not None:
        t = np.asarray(trajectory.time)
        p = np.asarray(trajectory.positions)
        dt = np.diff(t)[:, None]
        v = difference(p[:-1], p[1:], problem.wraps) / dt
        a = np.diff(v, axis=0) / (0.5 * (dt[1:] + dt[:-1]))
        excess = max(
            float((np.abs(v) / trajectory.velocity_limits).max()),
            float((np.abs(a) / trajectory.acceleration_limits).max()),
        )
    check = planning._path_problem
    print(
        json.dumps(
            {
                **record,
                "solved": True,
                "raw": float(result.final_cost or 0.0),
                "ours": ours.cost,
                "ompl": ompl.cost,
                "t_ours": ours.time,
                "t_ompl": ompl.time,
                "ok_ours": not check(problem, ours.path, resolution),
                "ok_ompl": not check(problem, ompl.path, resolution),
                "ends": bool(
                    np.array_equal(ours.path[0], raw[0]) and np.array_equal(ours.path[-1], raw[-1])
                ),
                "duration": trajectory.duration if trajectory else None,
                "t_trajectory": timed.counters.time_trajectory,
                "limit_excess": excess,
                "message": timed.message,
            }
        )
    )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--worker", nargs=5, help=argparse.SUPPRESS)
    parser.add_argument("--time", type=float, default=10.0)
    parser.add_argument("--simplify-time", type=float, default=0.5)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--scenes", nargs="+", default=BAR_SCENES + UNSEEN)
    parser.add_argument("--planners", nargs="+", default=PLANNERS)
    parser.add_argument("--json", type=Path, help="Also write every run's record here.")
    args = parser.parse_args()
    if args.worker:
        scene, seed, time, planner, simplify_time = args.worker
        worker(scene, int(seed), float(time), planner, float(simplify_time))
        return
    folder = Path(tempfile.mkdtemp(prefix="hsplan-simplify-"))
    generated = {"@kitchen": KITCHEN, "@office": OFFICE}
    paths = {}
    for name in args.scenes:
        if name in generated:
            file = folder / f"{name[1:]}.yaml"
            file.write_text(generated[name])
            paths[name] = str(file)
        else:
            paths[name] = name
    jobs = [(s, p, seed) for s in args.scenes for p in args.planners for seed in range(args.seeds)]
    print(f"{len(jobs)} runs, {args.workers} at a time, one core each", flush=True)

    def one(job: tuple[str, str, int]) -> tuple[tuple[str, str, int], dict[str, object]]:
        scene, planner, seed = job
        argv = [paths[scene], str(seed), str(args.time), planner, str(args.simplify_time)]
        try:
            return job, run_isolated(__file__, argv)
        except RuntimeError as exc:
            print(f"CRASHED {planner} {scene} seed {seed}: {exc}", flush=True)
            return job, {"solved": False, "crashed": str(exc)}

    with ThreadPoolExecutor(args.workers) as pool:
        records = list(pool.map(one, jobs))
    if args.json:
        args.json.write_text(json.dumps([[*job, rec] for job, rec in records], indent=1))
    report(records, args)


def report(
    records: list[tuple[tuple[str, str, int], dict[str, object]]], args: argparse.Namespace
) -> None:
    header = (
        f"{'scene':20} {'planner':11} {'solved':>6} {'raw':>6} {'hsplan':>7} {'ratio':>6} "
        f"{'OMPL':>7} {'ratio':>6} {'t hs':>5} {'t OMPL':>6} {'bad':>4} {'traj s':>7}"
    )
    print(header)
    ratios: dict[tuple[str, str], list[float]] = {}
    versus: dict[str, list[tuple[float, float]]] = {}
    times: dict[str, list[float]] = {}
    failures = {"ours": 0, "ompl": 0, "ends": 0, "limits": 0}
    for scene in args.scenes:
        for planner in args.planners:
            runs = [r for (s, p, _), r in records if s == scene and p == planner and r["solved"]]
            n = sum(1 for (s, p, _), _r in records if s == scene and p == planner)
            if not runs:
                print(f"{scene:20} {planner:11} {0:>3}/{n:<2}")
                continue
            raw = [float(r["raw"]) for r in runs]
            ours = [float(r["ours"]) for r in runs]
            ompl = [float(r["ompl"]) for r in runs]
            group = "bar" if scene in BAR_SCENES else "unseen"
            ratios.setdefault((group, planner), []).extend(
                o / w for o, w in zip(ours, raw, strict=True)
            )
            versus.setdefault(group, []).extend(zip(ours, ompl, strict=True))
            times.setdefault(group, []).extend(float(r["t_ours"]) for r in runs)
            bad = sum(not r["ok_ours"] for r in runs) + sum(not r["ok_ompl"] for r in runs)
            failures["ours"] += sum(not r["ok_ours"] for r in runs)
            failures["ompl"] += sum(not r["ok_ompl"] for r in runs)
            failures["ends"] += sum(not r["ends"] for r in runs)
            failures["limits"] += sum(
                r["limit_excess"] is None or float(r["limit_excess"]) > 1.01
                for r in runs  # type: ignore[arg-type]
            )
            med = median
            print(
                f"{scene:20} {planner:11} {len(runs):>3}/{n:<2} {fmt(med(raw)):>6} "
                f"{fmt(med(ours)):>7} {fmt(med([o / w for o, w in zip(ours, raw, strict=True)])):>6} "
                f"{fmt(med(ompl)):>7} {fmt(med([o / w for o, w in zip(ompl, raw, strict=True)])):>6} "
                f"{fmt(med([float(r['t_ours']) for r in runs])):>5} "
                f"{fmt(med([float(r['t_ompl']) for r in runs])):>6} {bad:>4} "
                f"{fmt(med([float(r['duration']) for r in runs if r['duration'] is not None]), '.1f'):>7}"
            )
    print()
    for group in ("bar", "unseen"):
        if group not in versus:
            continue
        pairs = versus[group]
        print(
            f"{group} scenes: median time_simplify {fmt(median(times[group]))} s "
            f"(bar {BAR_TIME}: {'PASS' if (median(times[group]) or 0) <= BAR_TIME else 'FAIL'})"
        )
        for planner in args.planners:
            values = ratios.get((group, planner), [])
            bar = BAR_RATIO.get(planner)
            verdict = (
                ""
                if bar is None
                else (f" (bar {bar}: {'PASS' if (median(values) or 9) <= bar else 'FAIL'})")
            )
            print(f"  {planner}: median simplified / raw {fmt(median(values), '.3f')}{verdict}")
        ours_med = median([o for o, _ in pairs])
        ompl_med = median([w for _, w in pairs])
        wins = sum(o <= w + 1e-9 for o, w in pairs)
        print(
            f"  same raw paths, same time: hsplan median cost {fmt(ours_med, '.3f')}, OMPL's "
            f"PathSimplifier {fmt(ompl_med, '.3f')}; hsplan at most OMPL's on {wins}/{len(pairs)} "
            f"paths ({'PASS' if (ours_med or 0) <= (ompl_med or 0) else 'FAIL'})"
        )
    print(
        f"re-check failures: hsplan {failures['ours']}, OMPL {failures['ompl']}; ends moved "
        f"{failures['ends']}; trajectories over a limit by >1% or missing {failures['limits']}"
    )


if __name__ == "__main__":
    main()
