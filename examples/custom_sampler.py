"""A sampler of your own, plugged into the LazyPRM* engine through its parts.

    python examples/custom_sampler.py [--scene p1_table] [--samples 400] [--seeds 3]

The coupled planner is the engine with the plain parts; a planner with another sampler
subclasses it and overrides ``sampler``. Here the samples come from a scrambled Halton
sequence (quasi-random, evenly spread) instead of uniform draws. Any object with
``sample(rng, n) -> (states (n, dof), region tags (n,))`` will do: see
``hsplan.planning.engine.parts.Sampler``.
"""

from __future__ import annotations

import argparse
from statistics import median

import numpy as np
from scipy.stats import qmc

import hsplan
from hsplan.planning.planners.coupled import CoupledPlanner
from hsplan.problem import Problem


class HaltonSampler:
    """Points of a scrambled Halton sequence, scaled to the problem's bounds."""

    def __init__(self, lower: np.ndarray, upper: np.ndarray) -> None:
        self.lower, self.upper = lower, upper
        self.sequence: qmc.Halton | None = None

    def sample(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        if self.sequence is None:  # scrambled from the run's generator: seeded, reproducible
            self.sequence = qmc.Halton(d=len(self.lower), seed=rng)
        states = qmc.scale(self.sequence.random(n), self.lower, self.upper)
        return states, np.zeros(n, dtype=int)  # tag 0: no region


class HaltonPlanner(CoupledPlanner):
    name = "halton"
    summary = "LazyPRM* over a scrambled Halton sequence of the full space"

    def sampler(self, problem: Problem) -> HaltonSampler:
        return HaltonSampler(problem.lower, problem.upper)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="p1_table")
    parser.add_argument("--samples", type=int, default=400, help="sample cap of each run")
    parser.add_argument("--seeds", type=int, default=3)
    args = parser.parse_args()

    problem = hsplan.load(args.scene)
    for planner in (CoupledPlanner(), HaltonPlanner()):
        runs = [
            hsplan.plan(problem, planner, samples=args.samples, seed=seed, trajectory=False)
            for seed in range(args.seeds)
        ]
        costs = [r.raw_cost for r in runs if r.raw_cost is not None]
        shown = f"median raw cost {median(costs):.2f}" if costs else "no path"
        print(f"{planner.name}: solved {len(costs)}/{len(runs)}, {shown}")


if __name__ == "__main__":
    main()
