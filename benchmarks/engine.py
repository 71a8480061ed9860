"""LazyPRM* engine throughput on problem 3 (coupled planner): where the time goes.

Prints samples/s, nearest-neighbour queries/s and the share of time in collision checking,
nearest neighbours, graph search, sampling and the rest (roadmap bookkeeping), for a
wall-clock run (default 10 s) and for a run capped at the samples that give ~20,000 vertices.

    .venv/bin/python benchmarks/engine.py [--scene scenes/p3_shelf.yaml] [--time 10] [--samples 30000]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hsplan.planning import Budget, plan
from hsplan.problem import load_problem

ROOT = Path(__file__).resolve().parents[1]


def report(title: str, result, bar: bool = False) -> None:  # type: ignore[no-untyped-def]
    c = result.counters
    parts = {
        "collision": c.time_collision,
        "nearest neighbours": c.time_nearest,
        "graph search": c.time_search,
        "sampling": c.time_sampling,
    }
    other = c.time_total - sum(parts.values())
    print(f"\n{title}: {result.status.value}, {c.time_total:.2f} s")
    print(
        f"  samples {c.samples}, vertices {c.vertices}, edges {c.edges}, edge checks {c.edge_checks}, "
        f"searches {c.searches}, state checks {c.state_checks}"
    )
    print(
        f"  samples/s {c.samples / c.time_total:,.0f}   nearest-neighbour queries/s "
        f"{c.vertices / max(c.time_nearest, 1e-9):,.0f}   state checks/s (in collision time) "
        f"{c.state_checks / max(c.time_collision, 1e-9):,.0f}"
    )
    for name, seconds in [*parts.items(), ("roadmap bookkeeping (other)", other)]:
        print(f"  {name:<30} {seconds:7.2f} s  {100 * seconds / c.time_total:5.1f} %")
    nn_search = c.time_nearest + c.time_search
    print(
        f"  nearest neighbours + search = {nn_search:.2f} s, collision checking "
        f"{c.time_collision:.2f} s"
    )
    if bar:
        verdict = "met" if nn_search < c.time_collision else "NOT MET"
        print(
            f"  bar (nearest neighbours + search below collision checking at "
            f"{c.vertices:,} vertices): {verdict}"
        )
    if result.final_cost is not None:
        print(
            f"  initial solution {result.initial_solution_time:.2f} s, final cost {result.final_cost:.3f}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scene", default=str(ROOT / "scenes/p3_shelf.yaml"))
    parser.add_argument("--planner", default="coupled")
    parser.add_argument("--time", type=float, default=10.0)
    parser.add_argument("--samples", type=int, default=30000, help="sample cap of the second run")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    problem = load_problem(args.scene, seed=args.seed)
    report(
        f"{args.planner} on {problem.name}, {args.time:g} s budget",
        plan(problem, args.planner, Budget(time=args.time), args.seed),
    )
    report(
        f"{args.planner} on {problem.name}, {args.samples} samples",
        plan(problem, args.planner, Budget(max_samples=args.samples), args.seed),
        bar=True,
    )


if __name__ == "__main__":
    main()
