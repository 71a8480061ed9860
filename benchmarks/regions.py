"""Manipulation-region timings for the six scenes, the reachability map's precompute time,
and how often a base pose drawn from the inverse reachability map reaches the target by IK.

    .venv/bin/python benchmarks/regions.py [--cache DIR] [--draws 200]

The precompute is timed into a fresh temporary cache; R_m is then computed from that map
(the bar: at most 0.5 s per scene once the map is cached).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
from time import perf_counter

import numpy as np

from hsplan.problem import load_problem
from hsplan.regions.grid import BaseGrid, target_in_base
from hsplan.regions.inverse import inverse_reachability
from hsplan.regions.reachability import load_or_build
from hsplan.regions.regions import compute_regions, warm_up
from hsplan.robot.ik import pose_error, solve_ik

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--draws", type=int, default=200, help="inverse-reachability draws per scene"
    )
    args = parser.parse_args()
    scenes = sorted((ROOT / "scenes").glob("p*.yaml")) + sorted((ROOT / "scenes").glob("l*.yaml"))
    with tempfile.TemporaryDirectory() as cache:
        first = load_problem(scenes[0], cache_dir=Path(cache))
        start = perf_counter()
        reach, _, _built = load_or_build(first.robot, cache_dir=Path(cache), rebuild=True)
        print(
            f"reachability map precompute: {perf_counter() - start:.1f} s "
            f"({reach.params.samples} samples, {reach.valid_samples} self-collision-free, "
            f"{len(reach.keys)} voxels)"
        )
        start = perf_counter()
        load_or_build(first.robot, cache_dir=Path(cache))
        print(f"reachability map load from cache: {perf_counter() - start:.2f} s")
        steps = [
            "inverse_reachability",
            "base_collision",
            "sphere_models",
            "occupancy",
            "gvg",
            "narrow_passages",
            "total",
        ]
        warm_up()  # compiled kernels load once per process, before anything is timed
        print("\nR_m per scene [ms] (cached map; the large scenes too)")
        print(
            f"  {'scene':<20}"
            + "".join(f"{s[:14]:>15}" for s in steps)
            + f"{'R_m cells':>10}{'narrow':>8}"
        )
        for path in scenes:
            problem = load_problem(path, robot=first.robot, cache_dir=Path(cache))
            regions = compute_regions(problem.region_inputs(), reach)
            summary = regions.summary()
            print(
                f"  {problem.name:<20}"
                + "".join(f"{1000 * regions.timings[s]:>15.0f}" for s in steps)
                + f"{summary['manipulation_cells']:>10}{summary['narrow_passage_cells']:>8}"
            )
        print(f"\nIK from inverse-reachability draws ({args.draws} per scene, 1 mm / 0.01 rad)")
        for name in ("p1_table", "p3_shelf"):
            problem = load_problem(
                ROOT / "scenes" / f"{name}.yaml", robot=first.robot, cache_dir=Path(cache)
            )
            rng = np.random.default_rng(0)
            grid = BaseGrid.cover(
                problem.scene.workspace.x, problem.scene.workspace.y, 0.1, np.pi / 6
            )
            inverse = inverse_reachability(reach, grid, problem.goal_pose, rng=rng)
            reached = free = 0
            for base in inverse.draw(rng, args.draws):
                _, row = reach.lookup(target_in_base(base[None], problem.goal_pose))
                seed = reach.seeds[row[0]] if row[0] >= 0 else None
                result = solve_ik(
                    problem.robot, base, problem.goal_pose, rng, seed_arm=seed, attempts=2
                )
                pos, rot = pose_error(
                    problem.robot.ee_pose(result.configuration), problem.goal_pose
                )
                ok = pos <= 1e-3 and rot <= 1e-2
                reached += ok
                free += ok and problem.checker.is_free(result.configuration)
            print(
                f"  {name:<12} reached {reached}/{args.draws} ({100 * reached / args.draws:.0f} %), "
                f"of which collision-free {free} ({100 * free / args.draws:.0f} % of draws)"
            )


if __name__ == "__main__":
    main()
