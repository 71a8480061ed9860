"""Exact k-nearest-neighbour queries per second under the PR2's wrapped, weighted metric.

Builds the roadmap the way LazyPRM* does (collision-free configurations of problem 3 added in
batches of 32, each batch querying its k = ceil(k_rrg log(n + 1)) + 1 nearest), with hsplan's
compiled k-d tree on one and on all threads, and compares one snapshot with scipy's periodic
``cKDTree`` (the previous implementation): same neighbours, and its time per query.

    .venv/bin/python benchmarks/nn.py [--n 20000] [--seed 0]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from time import perf_counter

import numba
import numpy as np
from scipy.spatial import cKDTree

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hsplan.planning.engine.nn import NearestNeighbors, warm_up  # noqa: E402
from hsplan.planning.engine.parts import k_for, k_rrg_default  # noqa: E402
from hsplan.problem import load_problem  # noqa: E402

BATCH = 32


def free_samples(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n collision-free configurations of problem 3 and the metric's weights and wraps."""
    problem = load_problem(ROOT / "scenes/p3_shelf.yaml", seed=seed)
    rng = np.random.default_rng(seed)
    kept: list[np.ndarray] = []
    while sum(map(len, kept)) < n:
        qs = rng.uniform(problem.lower, problem.upper, (4096, len(problem.lower)))
        kept.append(qs[problem.checker.are_free(qs)])
    return np.concatenate(kept)[:n], problem.weights, problem.wraps


def grow(points: np.ndarray, weights: np.ndarray, wraps: np.ndarray) -> float:
    """Seconds to add ``points`` in batches and query each batch's neighbours."""
    nn = NearestNeighbors(weights, wraps)
    k_rrg = k_rrg_default(len(weights))
    start = perf_counter()
    for first in range(0, len(points), BATCH):
        batch = points[first : first + BATCH]
        nn.add(batch)
        nn.k_nearest(batch, k_for(len(nn), k_rrg) + 1)
    return perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--n", type=int, default=20_000, help="roadmap size")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    points, weights, wraps = free_samples(args.n, args.seed)
    warm_up()
    threads = numba.get_num_threads()
    print(f"{args.n} collision-free PR2 configurations (problem 3), batches of {BATCH}")
    for count in sorted({1, threads}):
        numba.set_num_threads(count)
        seconds = grow(points, weights, wraps)
        print(
            f"  hsplan k-d tree, {count} thread(s): {seconds:.2f} s in all, "
            f"{1e6 * seconds / args.n:.1f} us per inserted vertex (add + query)"
        )
    numba.set_num_threads(threads)

    # One snapshot, 90 % stored and 1,000 queries, against scipy's periodic tree.
    split = int(0.9 * args.n)
    stored, queries = points[:split], points[split : split + 1000]
    k = k_for(split, k_rrg_default(len(weights)))
    nn = NearestNeighbors(weights, wraps, buffer=1)
    nn.add(stored)
    start = perf_counter()
    idx, dist = nn.k_nearest(queries, k)
    ours = perf_counter() - start
    tree = cKDTree(nn.embed(stored), boxsize=nn.period, balanced_tree=False, leafsize=40)
    start = perf_counter()
    ref_d, ref_i = tree.query(nn.embed(queries), k=k, workers=1)
    theirs = perf_counter() - start
    same = np.allclose(dist, ref_d) and np.array_equal(idx, ref_i)
    print(f"  snapshot: {split} stored points, {len(queries)} queries, k = {k}")
    print(f"    hsplan ({threads} threads) {1e6 * ours / len(queries):.1f} us/query")
    print(f"    scipy periodic cKDTree (1 thread) {1e6 * theirs / len(queries):.1f} us/query")
    print(f"    same neighbours: {'yes' if same else 'NO (a bug)'}")
    if not same:
        sys.exit(1)


if __name__ == "__main__":
    main()
