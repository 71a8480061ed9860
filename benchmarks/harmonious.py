"""The harmonious planner against the coupled baseline, side by side in one sitting.

Runs, each in its own process on one core and two at a time, with the same goal resolution,
checker, edge resolution and metric: `harmonious` (multi goals), `harmonious` (single goal),
`coupled` and `coupled` with multiple goals, on the six problems of the paper and on
`l1_flat` and `l2_house` (default 8 seeds, 20 s). Region identification is inside the
harmonious planner's clock. Per scene it prints solved/seeds, the median initial-solution time,
the median cost at 5 s and at the end (an unsolved run counts as infinite) and the ratios
harmonious/coupled; then the ablation of Table II on problem 4 (knn original vs region-specific;
volume_scale 0.2, 1, 5) with solved, median initial time, final cost and neighbour-search time
per vertex;
then the bars of the harmonious-planner issue.

    .venv/bin/python benchmarks/harmonious.py [--time 20] [--seeds 8] [--workers 2]
        [--scenes p1_table ...] [--no-ablation]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import HOUSES, PROBLEMS, ROOT, fmt, median, ratio, run_isolated

SCENES = [*PROBLEMS, *HOUSES]
#: Where the base must thread narrow or long spaces (the stricter bar).
THREADING = {"p6_narrow_passage", "l1_flat", "l2_house"}
#: label -> (planner, overrides)
ENTRIES = {
    "harmonious": ("harmonious", {}),
    "harmonious-single": ("harmonious", {"goals": "single"}),
    "coupled": ("coupled", {}),
    "coupled-multi": ("coupled", {"goals": "multi"}),
}
ABLATION = {
    "knn original": ("harmonious", {"goals": "single", "knn": "original"}),
    "region-specific (1x)": ("harmonious", {"goals": "single"}),
    "volume 0.2x": ("harmonious", {"goals": "single", "volume_scale": 0.2}),
    "volume 5x": ("harmonious", {"goals": "single", "volume_scale": 5.0}),
}
CHECKPOINT = 5.0  #: the early cost is read at this time [s]


def cost_at(trace: list[dict], time: float) -> float:  # type: ignore[type-arg]
    """The best cost found by ``time`` [s] (inf before the first solution)."""
    best = math.inf
    for point in trace:
        if point["time"] <= time:
            best = min(best, point["cost"])
    return best


def worker(scene: str, seed: int, time: float, planner: str, overrides: str) -> None:
    import hsplan
    from hsplan.planning import Budget, plan
    from hsplan.problem import load_problem

    problem = load_problem(ROOT / "scenes" / f"{scene}.yaml", seed=0)
    result = plan(problem, planner, Budget(time=time), seed, json.loads(overrides))
    c = result.counters
    path = result.path.waypoints if result.path is not None else None
    trace = [{"time": p.time, "cost": p.cost} for p in result.cost_trace]
    print(
        json.dumps(
            {
                "package": hsplan.__file__,
                "solved": result.status.value == "SUCCESS",
                "status": result.status.value,
                "initial": result.initial_solution_time,
                "cost": result.final_cost,
                "trace": trace,
                "samples": c.samples,
                "vertices": c.vertices,
                "goals": c.goals,
                "time_total": c.time_total,
                "time_regions": c.time_regions,
                "time_nearest": c.time_nearest,
                "path_hash": hashlib.sha256(json.dumps(path).encode()).hexdigest()[:16],
            }
        ),
        flush=True,
    )


def summary(records: list[dict], budget: float) -> dict[str, float | int | None]:  # type: ignore[type-arg]
    solved = [r for r in records if r["solved"]]
    return {
        "solved": len(solved),
        "seeds": len(records),
        "initial": median([r["initial"] if r["solved"] else math.inf for r in records]),
        "early": median([cost_at(r["trace"], CHECKPOINT) for r in records]),
        "final": median([r["cost"] if r["solved"] else math.inf for r in records]),
        "nearest": median([1e6 * r["time_nearest"] / max(r["vertices"], 1) for r in records]),
        "regions": median([r["time_regions"] for r in records]),
        "samples": median([r["samples"] / r["time_total"] for r in records]),
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--worker", nargs=5, help=argparse.SUPPRESS)
    parser.add_argument("--time", type=float, default=20.0)
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--scenes", nargs="+", default=SCENES)
    parser.add_argument("--no-ablation", action="store_true")
    args = parser.parse_args()
    if args.worker:
        scene, seed, time, planner, overrides = args.worker
        worker(scene, int(seed), float(time), planner, overrides)
        return
    jobs = [
        (label, scene, seed, planner, overrides)
        for scene in args.scenes
        for label, (planner, overrides) in ENTRIES.items()
        for seed in range(args.seeds)
    ]
    if not args.no_ablation:
        jobs += [
            (f"ablation/{label}", "p4_shelf_obstacles", seed, planner, overrides)
            for label, (planner, overrides) in ABLATION.items()
            if label != "region-specific (1x)" or "p4_shelf_obstacles" not in args.scenes
            for seed in range(args.seeds)
        ]
    print(
        f"{len(jobs)} runs, {args.workers} at a time, one core each, {args.time:g} s each",
        flush=True,
    )

    def one(job: tuple) -> tuple[str, str, dict]:  # type: ignore[type-arg]
        label, scene, seed, planner, overrides = job
        try:
            record = run_isolated(
                __file__, [scene, str(seed), str(args.time), planner, json.dumps(overrides)]
            )
        except RuntimeError as exc:  # a crashed run counts as unsolved, and is shown
            print(f"CRASHED {label} {scene} seed {seed}: {exc}", flush=True)
            record = {
                "solved": False,
                "status": "CRASHED",
                "initial": None,
                "cost": None,
                "trace": [],
                "samples": 0,
                "vertices": 0,
                "goals": 0,
                "time_total": args.time,
                "time_regions": 0.0,
                "time_nearest": 0.0,
            }
        return label, scene, record

    with ThreadPoolExecutor(args.workers) as pool:
        done = list(pool.map(one, jobs))
    by: dict[tuple[str, str], list[dict]] = {}  # type: ignore[type-arg]
    for label, scene, record in done:
        by.setdefault((label, scene), []).append(record)

    rows: dict[tuple[str, str], dict] = {}  # type: ignore[type-arg]
    print(
        f"\n{'scene':<20} {'planner':<18} {'solved':>7} {'initial s':>10} "
        f"{'cost@5s':>8} {f'cost@{args.time:g}s':>9} {'regions s':>9} {'samples/s':>9}"
    )
    for scene in args.scenes:
        for label in ENTRIES:
            row = summary(by[(label, scene)], args.time)
            rows[(label, scene)] = row
            print(
                f"{scene:<20} {label:<18} {row['solved']:>3}/{row['seeds']:<3} "
                f"{fmt(row['initial']):>10} {fmt(row['early']):>8} {fmt(row['final']):>9} "
                f"{fmt(row['regions']):>9} {fmt(row['samples'], ',.0f'):>9}"
            )
        h, c = rows[("harmonious", scene)], rows[("coupled", scene)]
        cm = rows[("coupled-multi", scene)]
        print(
            f"{'':<20} ratios harmonious/coupled: initial "
            f"{fmt(ratio(h['initial'], c['initial']))}, cost@5s {fmt(ratio(h['early'], c['early']))}, "
            f"cost@end {fmt(ratio(h['final'], c['final']))}; against coupled-multi: cost@end "
            f"{fmt(ratio(h['final'], cm['final']))}"
        )

    print("\nBars:")
    verdicts: list[bool] = []
    for scene in args.scenes:
        h, c = rows[("harmonious", scene)], rows[("coupled", scene)]
        single = rows[("harmonious-single", scene)]
        solved_ok = h["solved"] >= math.ceil(7 / 8 * h["seeds"])
        if scene in THREADING:
            r_cost = ratio(h["early"], c["early"])
            cost_ok = (r_cost is not None and r_cost <= 0.85) or (
                h["early"] is not None
                and math.isfinite(h["early"])
                and not math.isfinite(c["early"] or math.inf)
            )
            time_ok = (h["initial"] or math.inf) < (c["initial"] or math.inf)
            text = (
                f"cost@5s ratio {fmt(r_cost)} (bar <= 0.85), initial {fmt(h['initial'])} vs "
                f"{fmt(c['initial'])} s (bar lower)"
            )
        else:
            r_cost = ratio(h["final"], c["final"])
            r_time = ratio(h["initial"], c["initial"])
            cost_ok = r_cost is not None and r_cost <= 1.05
            time_ok = r_time is not None and r_time <= 2.0
            text = (
                f"cost@end ratio {fmt(r_cost)} (bar <= 1.05), initial ratio {fmt(r_time)} "
                "(bar <= 2)"
            )
        multi_ok = (h["final"] or math.inf) <= (single["final"] or math.inf) * 1.0 + 1e-9
        ok = solved_ok and cost_ok and time_ok and multi_ok
        verdicts.append(ok)
        print(
            f"  {scene:<20} solved {h['solved']}/{h['seeds']} (bar 7/8); {text}; multi "
            f"{fmt(h['final'])} vs single {fmt(single['final'])} (bar not worse): "
            f"{'met' if ok else 'NOT MET'}"
        )

    if not args.no_ablation:
        print("\nAblation on p4_shelf_obstacles (goals single, as Table II):")
        ab = {}
        for label in ABLATION:
            key = f"ablation/{label}"
            if label == "region-specific (1x)" and "p4_shelf_obstacles" in args.scenes:
                key = "harmonious-single"  # the same runs as the main table's
            records = by[(key, "p4_shelf_obstacles")]
            ab[label] = summary(records, args.time)
            r = ab[label]
            print(
                f"  {label:<22} solved {r['solved']}/{r['seeds']}, initial {fmt(r['initial'])} s, "
                f"final cost {fmt(r['final'])}, neighbour search {fmt(r['nearest'], '.1f')} us/vertex"
            )
        extra = ratio(ab["region-specific (1x)"]["nearest"], ab["knn original"]["nearest"])
        ok = extra is not None and extra <= 1.3
        verdicts.append(ok)
        print(
            f"  region-specific / original neighbour-search time per vertex: {fmt(extra)} "
            f"(bar <= 1.30): "
            f"{'met' if ok else 'NOT MET'}"
        )
    print(f"\nverdict: {'all bars met' if all(verdicts) else 'some bars NOT MET'}")


if __name__ == "__main__":
    main()
