"""hsplan's planners and OMPL's, side by side on one checker, edge resolution and metric.

Every run is its own process on one core (two at a time), planning to the same goal
configuration (goal seed 0) of the same scene. Part 1, on problems 1-6, `l1_flat`, `l2_house`
and `t2_tiago_door` (default 10 seeds, 10 s): solved, median initial-solution time (region
identification included) and median cost at the end, raw (the planner's own path) and
simplified (hsplan's simplifier for hsplan's planners, OMPL's for OMPL's; off the clock), an
unsolved run counting as infinite, in the project's metric; the raw state-validity-check rate
each planner achieved (states checked per second of its run); how many runs ended
INVALID_PATH (a path the final re-check rejected) and how many returned paths failed an
independent re-check at an eighth of the edge resolution. Part 2, the bars of the "ahead of
every peer" issue, on raw costs: per scene, harmonious's median cost at most the best OMPL
peer's and at most 0.9x coupled's, its median first-solution time at most 1.0x coupled's; no
INVALID_PATH from any `ompl:*` planner on p1-p6. Part 3 (unless --no-bars), the bars of the
peers issue: `decoupled` on problem 6 (10 seeds, 30 s: fails every time, the failing stage
named) and on problems 1 and 2 (solves at least 9 of 10); every `ompl:*` planner on problem 1
(10 seeds, to its first solution within 30 s: at least 8 of 10 valid paths).

    .venv/bin/python benchmarks/peers.py [--time 10] [--seeds 10] [--workers 2]
        [--scenes p1_table ...] [--planners coupled ompl:RRTConnect ...] [--no-bars]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import HOUSES, PROBLEMS, ROOT, fmt, median, ratio, run_isolated

SCENES = [*PROBLEMS, *HOUSES, "t2_tiago_door"]
OURS = ["harmonious", "coupled"]
PEERS = [
    "ompl:RRTConnect",
    "ompl:RRTstar",
    "ompl:InformedRRTstar",
    "ompl:BITstar",
    "ompl:AORRTC",
    "ompl:PRMstar",
    "ompl:FMT",
]
BAR_TIME = 30.0


def worker(scene: str, seed: int, time: float, planner: str, first: bool) -> None:
    import hsplan
    from hsplan.errors import HsplanError
    from hsplan.planning import Budget, plan
    from hsplan.planning.verify import first_invalid_segment
    from hsplan.problem import load_problem

    problem = load_problem(ROOT / "scenes" / f"{scene}.yaml", seed=0)
    try:
        result = plan(problem, planner, Budget(time=time, first=first), seed)
    except HsplanError as exc:  # a planner that refuses the robot (OMPL's, a differential base)
        record = crashed(time, str(exc))
        print(json.dumps({**record, "package": hsplan.__file__, "status": "REFUSED"}))
        return
    c = result.counters
    bad = None
    if result.path is not None:
        resolution = float(result.parameters.get("resolution", 0.01)) / 8  # type: ignore[arg-type]
        bad = first_invalid_segment(problem, json_array(result.path.waypoints), resolution)
    print(
        json.dumps(
            {
                "package": hsplan.__file__,
                "solved": result.status.value == "SUCCESS",
                "status": result.status.value,
                "message": result.message,
                "initial": result.initial_solution_time,
                "cost": result.raw_cost,
                "simplified": result.final_cost,
                "state_checks": c.state_checks,
                "time_total": c.time_total,
                "recheck_failed": bad is not None,
                "stages": [s.name for s in result.stages or []],
                "time_regions": c.time_regions,
            }
        ),
        flush=True,
    )


def json_array(rows: list[list[float]]):  # type: ignore[no-untyped-def]
    import numpy as np

    return np.asarray(rows, dtype=float)


def crashed(time: float, error: str) -> dict:  # type: ignore[type-arg]
    return {
        "solved": False,
        "status": "CRASHED",
        "message": error[-300:],
        "initial": None,
        "cost": None,
        "simplified": None,
        "state_checks": 0,
        "time_total": time,
        "recheck_failed": False,
        "stages": [],
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--worker", nargs=5, help=argparse.SUPPRESS)
    parser.add_argument("--time", type=float, default=10.0)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--scenes", nargs="+", default=SCENES)
    parser.add_argument("--planners", nargs="+", default=OURS + PEERS)
    parser.add_argument("--no-bars", action="store_true")
    args = parser.parse_args()
    if args.worker:
        scene, seed, time, planner, first = args.worker
        worker(scene, int(seed), float(time), planner, first == "first")
        return

    # (part, scene, planner, seed, time, first)
    jobs = [
        ("peers", scene, planner, seed, args.time, False)
        for scene in args.scenes
        for planner in args.planners
        for seed in range(args.seeds)
    ]
    if not args.no_bars:
        jobs += [
            ("decoupled", scene, "decoupled", seed, BAR_TIME, False)
            for scene in ("p6_narrow_passage", "p1_table", "p2_table_obstacles")
            for seed in range(10)
        ]
        jobs += [
            ("first", "p1_table", peer, seed, BAR_TIME, True)
            for peer in PEERS
            for seed in range(10)
        ]
    print(f"{len(jobs)} runs, {args.workers} at a time, one core each", flush=True)

    def one(job: tuple) -> tuple[tuple, dict]:  # type: ignore[type-arg]
        _part, scene, planner, seed, time, first = job
        flag = "first" if first else "anytime"
        try:
            record = run_isolated(__file__, [scene, str(seed), str(time), planner, flag])
        except RuntimeError as exc:  # a crashed run counts as unsolved, and is shown
            print(f"CRASHED {planner} {scene} seed {seed}: {exc}", flush=True)
            record = crashed(time, str(exc))
        return job, record

    with ThreadPoolExecutor(args.workers) as pool:
        done = list(pool.map(one, jobs))
    by: dict[tuple[str, str, str], list[dict]] = {}  # type: ignore[type-arg]
    for (part, scene, planner, *_), record in done:
        by.setdefault((part, scene, planner), []).append(record)

    print(
        f"\n{'scene':<18} {'planner':<21} {'solved':>7} {'initial s':>10} "
        f"{f'cost@{args.time:g}s':>9} {'simplified':>10} {'checks/s':>9} {'invalid':>7} "
        f"{'re-check':>8}"
    )
    rows: dict[tuple[str, str], dict[str, float | None]] = {}
    for scene in args.scenes:
        for planner in args.planners:
            records = by[("peers", scene, planner)]
            solved = sum(r["solved"] for r in records)
            row = {
                "initial": median([r["initial"] if r["solved"] else math.inf for r in records]),
                "cost": median([r["cost"] if r["solved"] else math.inf for r in records]),
                "simplified": median(
                    [r["simplified"] if r["solved"] else math.inf for r in records]
                ),
                "invalid": sum(r["status"] == "INVALID_PATH" for r in records),
                "refused": sum(r["status"] == "REFUSED" for r in records),
            }
            rows[(scene, planner)] = row
            rate = median([r["state_checks"] / max(r["time_total"], 1e-9) for r in records])
            bad = sum(r["recheck_failed"] for r in records)
            print(
                f"{scene:<18} {planner:<21} {solved:>3}/{len(records):<3} "
                f"{fmt(row['initial']):>10} {fmt(row['cost']):>9} {fmt(row['simplified']):>10} "
                f"{fmt(rate, ',.0f'):>9} {row['invalid']:>7} {bad:>4} bad"
            )
        print()
    ahead(args.scenes, args.planners, rows)
    if args.no_bars:
        return

    print("bars of the peers issue")
    p6 = by[("decoupled", "p6_narrow_passage", "decoupled")]
    failed = sum(not r["solved"] for r in p6)
    stages = sorted({r["message"].split(" failed")[0] for r in p6 if not r["solved"]})
    verdict = "met" if failed == len(p6) and all("stage '" in s for s in stages) else "NOT met"
    print(f"  decoupled fails problem 6 ({BAR_TIME:g} s): {failed}/{len(p6)}, {stages}: {verdict}")
    for scene in ("p1_table", "p2_table_obstacles"):
        records = by[("decoupled", scene, "decoupled")]
        solved = sum(r["solved"] for r in records)
        verdict = "met" if solved >= 9 else "NOT met"
        print(f"  decoupled solves {scene} ({BAR_TIME:g} s): {solved}/{len(records)}: {verdict}")
    for peer in PEERS:
        records = by[("first", "p1_table", peer)]
        valid = sum(r["solved"] and not r["recheck_failed"] for r in records)
        initial = median([r["initial"] if r["solved"] else math.inf for r in records])
        verdict = "met" if valid >= 8 else "NOT met"
        print(
            f"  {peer} on p1_table within {BAR_TIME:g} s: {valid}/{len(records)} valid paths, "
            f"median first solution {fmt(initial)} s: {verdict}"
        )


def ahead(
    scenes: list[str], planners: list[str], rows: dict[tuple[str, str], dict[str, float | None]]
) -> None:
    """The bars of the "ahead of every peer" issue, on raw costs (printed when harmonious,
    coupled and at least one OMPL peer ran)."""
    everyone = [p for p in planners if p.startswith("ompl:")]
    if "harmonious" not in planners or "coupled" not in planners or not everyone:
        return
    print("bars of the ahead-of-every-peer issue (raw costs, medians)")
    verdicts = []
    for scene in scenes:
        h, c = rows[(scene, "harmonious")], rows[(scene, "coupled")]
        h_cost = h["cost"] or math.inf
        peers = [p for p in everyone if not rows[(scene, p)]["refused"]]
        if peers:
            best = min(peers, key=lambda p: rows[(scene, p)]["cost"] or math.inf)
            b_cost = rows[(scene, best)]["cost"] or math.inf
            peer_ok = h_cost <= b_cost and math.isfinite(h_cost)
            peer_text = f"vs best peer {best} {fmt(b_cost)}: {'met' if peer_ok else 'NOT met'}"
        else:  # every OMPL peer refused the robot: nothing to compare with
            peer_ok, peer_text = True, "no OMPL peer plans this robot (refused)"
        r_cost = ratio(h["cost"], c["cost"])
        coupled_ok = (r_cost is not None and r_cost <= 0.9) or (
            math.isfinite(h_cost) and not math.isfinite(c["cost"] or math.inf)
        )
        r_time = ratio(h["initial"], c["initial"])
        time_ok = (r_time is not None and r_time <= 1.0) or (
            math.isfinite(h["initial"] or math.inf) and not math.isfinite(c["initial"] or math.inf)
        )
        verdicts += [peer_ok, coupled_ok, time_ok]
        print(
            f"  {scene:<18} cost {fmt(h['cost'])} {peer_text}; vs coupled {fmt(r_cost)}x "
            "(bar <= 0.9): "
            f"{'met' if coupled_ok else 'NOT met'}; first solution {fmt(r_time)}x coupled's "
            f"(bar <= 1.0): {'met' if time_ok else 'NOT met'}"
        )
    paper = [s for s in scenes if s[:2] in {f"p{i}" for i in range(1, 7)}]
    invalid = sum(int(rows[(s, p)]["invalid"] or 0) for s in paper for p in everyone)
    verdicts.append(invalid == 0)
    print(
        f"  INVALID_PATH from ompl:* on {len(paper)} paper problems: {invalid}: "
        f"{'met' if invalid == 0 else 'NOT met'}"
    )
    met = sum(verdicts)
    print(f"  verdict: {met}/{len(verdicts)} bars met\n")


if __name__ == "__main__":
    main()
