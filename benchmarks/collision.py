"""State checks per second of the PR2 collision checker in problem 3 (the shelf).

Random configurations are uniform in the problem's bounds; collision-free ones are drawn the
same way and kept when the exact check finds them free. Every fast answer is compared with
the exact one (a mismatch is a bug and is reported). Plain text output:

    .venv/bin/python benchmarks/collision.py [--n 10000] [--seed 0] [--batch 256]
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from functools import partial
from pathlib import Path
from time import perf_counter

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hsplan.problem import Problem, load_problem  # noqa: E402
from hsplan.world.collision import CollisionChecker  # noqa: E402

#: Target rates on collision-free configurations [checks/s].
SINGLE_BAR, BATCH_BAR = 20_000, 50_000


def uniform(problem: Problem, n: int, rng: np.random.Generator) -> np.ndarray:
    """n configurations (n, dof) uniform in the problem's bounds."""
    return rng.uniform(problem.lower, problem.upper, (n, len(problem.lower)))


def timed(run: Callable[[], np.ndarray], repeat: int) -> tuple[np.ndarray, float]:
    """Answers of ``run`` and its best wall-clock time over ``repeat`` runs [s]."""
    best = np.inf
    answers = np.zeros(0, dtype=bool)
    for _ in range(repeat):
        start = perf_counter()
        answers = run()
        best = min(best, perf_counter() - start)
    return answers, best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10000, help="configurations per set")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--batch", type=int, default=256, help="configurations per are_free")
    parser.add_argument("--repeat", type=int, default=3, help="runs per fast timing (best)")
    parser.add_argument("--scene", default=str(ROOT / "scenes" / "p3_shelf.yaml"))
    args = parser.parse_args(argv)

    start = perf_counter()
    problem = load_problem(args.scene, seed=args.seed)
    load_time = perf_counter() - start
    checker: CollisionChecker = problem.checker
    rng = np.random.default_rng(args.seed)

    # The exact reference: it labels the random set and the free set.
    random_qs = uniform(problem, args.n, rng)
    exact = problem.checker.exact_is_free
    random_truth, t_exact_random = timed(
        lambda: np.array([exact(q) for q in random_qs], dtype=bool), 1
    )
    free_parts, have = [random_qs[random_truth]], int(random_truth.sum())
    while have < args.n:
        draw = uniform(problem, 2 * (args.n - have) + 64, rng)
        labels = np.array([exact(q) for q in draw], dtype=bool)
        free_parts.append(draw[labels])
        have += int(labels.sum())
    free_qs = np.concatenate(free_parts)[: args.n]
    _, t_exact_free = timed(lambda: np.array([exact(q) for q in free_qs], dtype=bool), 1)

    rows: list[tuple[str, str, float, float, int]] = [
        ("exact", "random", args.n / t_exact_random, float("nan"), 0),
        ("exact", "free", args.n / t_exact_free, float("nan"), 0),
    ]

    def single(qs: np.ndarray) -> np.ndarray:
        return np.array([checker.is_free(q) for q in qs], dtype=bool)

    def batch(qs: np.ndarray) -> np.ndarray:
        return np.concatenate(
            [checker.are_free(qs[lo : lo + args.batch]) for lo in range(0, len(qs), args.batch)]
        )

    for mode, run in (("is_free", single), (f"are_free/{args.batch}", batch)):
        for label, qs, truth in (
            ("random", random_qs, random_truth),
            ("free", free_qs, np.ones(len(free_qs), dtype=bool)),
        ):
            checker.stats.reset()
            answers, elapsed = timed(partial(run, qs), args.repeat)
            pairs = checker.stats.exact_pairs / max(checker.stats.states, 1)
            rows.append((mode, label, len(qs) / elapsed, pairs, int((answers != truth).sum())))

    coarse, fine = checker.sphere_count
    print(f"scene {Path(args.scene).name}: {len(checker.shapes)} obstacles, load {load_time:.2f} s")
    print(
        f"checker: {checker.pair_count} exact pairs, {checker.tabled_pairs} tabled self pairs, "
        f"{coarse} coarse / {fine} fine spheres"
    )
    print(
        f"configs: n {args.n}, seed {args.seed}, random free fraction "
        f"{random_truth.mean():.3f}, cpus {os.cpu_count()}"
    )
    print(f"timing: wall clock, best of {args.repeat} runs (exact: one run)")
    print()
    print(f"{'check':<14} {'configs':<12} {'checks/s':>10} {'exact pairs/check':>18} {'wrong':>6}")
    for mode, label, rate, pairs, wrong in rows:
        pair_text = "-" if np.isnan(pairs) else f"{pairs:.3f}"
        print(f"{mode:<14} {label:<12} {rate:>10.0f} {pair_text:>18} {wrong:>6}")
    rates = {(mode.split("/")[0], label): r for mode, label, r, _, _ in rows}
    for mode, bar in (("is_free", SINGLE_BAR), ("are_free", BATCH_BAR)):
        met = "met" if rates[(mode, "free")] >= bar else "NOT met"
        print(f"bar {mode} on free configurations >= {bar}/s: {met}")
    wrong_total = sum(r[4] for r in rows)
    if wrong_total:
        print(f"\nERROR: {wrong_total} fast answers differ from the exact check")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
