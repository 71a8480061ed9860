"""Plan a bundled scene from Python, then look at the result.

    python examples/plan_and_plot.py [--scene p1_table] [--planner harmonious] [--out DIR]

Writes DIR/result.json (what ``hsplan plan`` writes) and DIR/plan.png (``--plot``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import hsplan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="p1_table")
    parser.add_argument("--planner", default="harmonious")
    parser.add_argument("--time", type=float, default=5.0, help="time limit [s]")
    parser.add_argument("--samples", type=int, help="a sample cap instead (deterministic)")
    parser.add_argument("--out", type=Path, default=Path("results/example"))
    args = parser.parse_args()

    problem = hsplan.load(args.scene, seed=0)
    budget = {"samples": args.samples} if args.samples else {"time": args.time}
    result = hsplan.plan(problem, args.planner, seed=0, **budget)
    print(f"{result.scene} / {result.planner}: {result.status}")
    if result.waypoints is None:
        raise SystemExit(result.status.exit_code)

    # The path and the cost trace as arrays; the trajectory timed under the robot's limits.
    print(f"  {len(result.waypoints)} waypoints of {result.waypoints.shape[1]} joints")
    print(f"  cost {result.raw_cost:.2f} as planned, {result.final_cost:.2f} simplified")
    for time, cost, samples in result.costs:
        print(f"  improved to {cost:.2f} at {time:.2f} s ({samples:.0f} samples)")
    if result.trajectory is not None:
        print(f"  trajectory: {result.trajectory.duration:.1f} s")

    args.out.mkdir(parents=True, exist_ok=True)
    saved = result.save(args.out / "result.json")
    assert hsplan.PlanResult.load(saved).final_cost == result.final_cost
    print(f"  wrote {saved} and {hsplan.plot(result, args.out / 'plan.png', problem=problem)}")


if __name__ == "__main__":
    main()
