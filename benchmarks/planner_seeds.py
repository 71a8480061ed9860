"""Success rate, initial-solution time and cost improvement of a planner over seeds.

The coupled bar of the plan issue: problems 1 and 2 solved in at least 9 of 10 seeds within
30 s, with a non-increasing cost trace that improves at least once in most runs.

    .venv/bin/python benchmarks/planner_seeds.py --planner coupled --time 30 --seeds 10 \\
        scenes/p1_table.yaml scenes/p2_table_obstacles.yaml
"""

from __future__ import annotations

import argparse

from hsplan.planning import Budget, PlanStatus, plan
from hsplan.problem import load_problem


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("scenes", nargs="+")
    parser.add_argument("--planner", default="coupled")
    parser.add_argument("--time", type=float, default=30.0)
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args()
    for scene in args.scenes:
        problem = load_problem(scene)
        print(
            f"\n{problem.name}: {args.planner}, {args.time:g} s budget, seeds 0..{args.seeds - 1}"
        )
        print(
            f"  {'seed':>4} {'status':>10} {'init s':>8} {'first cost':>10} {'final cost':>10} {'improved':>8} {'vertices':>9}"
        )
        solved = improved = 0
        inits, finals = [], []
        for seed in range(args.seeds):
            r = plan(problem, args.planner, Budget(time=args.time), seed)
            ok = r.status is PlanStatus.SUCCESS
            costs = [p.cost for p in r.cost_trace]
            assert costs == sorted(costs, reverse=True), "cost trace increased"
            solved += ok
            improved += len(costs) > 1
            if ok:
                inits.append(r.initial_solution_time or 0.0)
                finals.append(r.final_cost or 0.0)
            first = f"{costs[0]:.3f}" if costs else "-"
            final = f"{r.final_cost:.3f}" if r.final_cost is not None else "-"
            init = f"{r.initial_solution_time:.2f}" if r.initial_solution_time is not None else "-"
            print(
                f"  {seed:>4} {r.status.value:>10} {init:>8} {first:>10} {final:>10} {len(costs) - 1:>8} {r.counters.vertices:>9}"
            )
        mean_init = sum(inits) / len(inits) if inits else float("nan")
        mean_final = sum(finals) / len(finals) if finals else float("nan")
        print(
            f"  solved {solved}/{args.seeds}, cost improved after the first solution in {improved}/{args.seeds}, "
            f"mean initial time {mean_init:.2f} s, mean final cost {mean_final:.3f}"
        )


if __name__ == "__main__":
    main()
