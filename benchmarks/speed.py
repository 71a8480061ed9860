"""The speed issue's figures, A/B: this checkout against a baseline checkout, in one run.

Each side runs in its own processes (one core: NUMBA_NUM_THREADS=1) with the other's code
nowhere on its path, the same scenes, seeds, states and budgets:

* collision: ``are_free`` in chunks of 256 and ``is_free`` over uniform random states of a
  scene (a mix of free and colliding) and over free ones, every answer compared with the
  exact check;
* engine: samples per second of harmonious under a sample cap (samples / planning time);
* the command: wall time of ``hsplan --version`` and ``hsplan plan p1_table --first``
  (median of five, warm caches);
* anytime (``--anytime``): harmonious's simplified cost on p1-p6 with 1 s against the
  baseline's with 10 s, median over seeds (two runs at a time, one core each).

The baseline is a worktree of the release before the speed work::

    git worktree add /tmp/release 56a31a0
    .venv/bin/python benchmarks/speed.py --baseline /tmp/release

Prints a table per part with the ratio this / baseline, and the issue's bars as verdicts.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import PROBLEMS, ROOT

#: Run inside a side's process: prints one JSON line of figures.
CHILD = r"""
import json, sys, time
import numpy as np
from hsplan.problem import load_problem
from hsplan.planning import Budget, plan

part, scene, n, seed = sys.argv[1], sys.argv[2], int(float(sys.argv[3])), int(sys.argv[4])
problem = load_problem(f"{sys.argv[5]}/scenes/{scene}.yaml", seed=seed)
if part == "collision":
    checker = problem.checker
    rng = np.random.default_rng(seed)
    qs = rng.uniform(problem.lower, problem.upper, (n, len(problem.lower)))
    truth = np.array([checker.exact_is_free(q) for q in qs])
    free = qs[truth]
    out = {"free_share": float(truth.mean())}
    for name, states in (("random", qs), ("free", free)):
        checker.are_free(states[:256])  # compiled kernels loaded
        best = np.inf
        for _ in range(3):
            start = time.perf_counter()
            answers = np.concatenate(
                [checker.are_free(states[lo : lo + 256]) for lo in range(0, len(states), 256)]
            )
            best = min(best, time.perf_counter() - start)
        wrong = int((answers != truth[: len(states)] if name == "random" else ~answers).sum())
        out[f"are_free_{name}"] = len(states) / best
        start = time.perf_counter()
        single = np.array([checker.is_free(q) for q in states])
        out[f"is_free_{name}"] = len(states) / (time.perf_counter() - start)
        wrong += int((single != (truth if name == "random" else True)).sum())
        out[f"wrong_{name}"] = wrong
elif part == "anytime":  # n is the budget [s]; the simplified cost as `hsplan plan` gives it
    result = plan(problem, "harmonious", Budget(time=float(n)), seed)
    out = {"solved": result.status.value == "SUCCESS", "cost": result.final_cost}
else:
    plan(problem, "harmonious", Budget(max_samples=200), seed)  # kernels loaded
    result = plan(problem, "harmonious", Budget(max_samples=n), seed)
    out = {"samples": result.counters.samples, "seconds": result.counters.time_total}
    out["samples_per_s"] = out["samples"] / out["seconds"]
print(json.dumps(out))
"""


def _env(checkout: Path) -> dict[str, str]:
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "PYTHONPATH": str(checkout)}
    return env


def _child(checkout: Path, *args: str) -> dict[str, float]:
    done = subprocess.run(
        [sys.executable, "-c", CHILD, *args, str(checkout)],
        capture_output=True,
        text=True,
        env=_env(checkout),
        cwd=checkout,
        check=False,
    )
    if done.returncode != 0:
        raise SystemExit(f"{checkout}: {' '.join(args)} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def _wall(checkout: Path, args: list[str], repeat: int) -> float:
    """Median wall time [s] of ``python -m hsplan ARGS`` run from the checkout."""
    times = []
    for _ in range(repeat + 1):  # the first run warms the caches
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "hsplan", *args],
            capture_output=True,
            env=_env(checkout),
            cwd=checkout,
            check=True,
        )
        times.append(time.perf_counter() - start)
    return statistics.median(times[1:])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, required=True, help="baseline checkout")
    parser.add_argument("--states", type=int, default=5000, help="random states per scene")
    parser.add_argument("--samples", type=int, default=3000, help="sample cap per engine run")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=5, help="command runs (median)")
    parser.add_argument("--collision-scenes", nargs="+", default=["p1_table", "p3_shelf"])
    parser.add_argument(
        "--engine-scenes",
        nargs="+",
        default=["p1_table", "p6_narrow_passage", "l2_house", "m1_office"],
    )
    parser.add_argument("--skip-command", action="store_true")
    parser.add_argument("--anytime", action="store_true", help="also the anytime part")
    parser.add_argument("--anytime-seeds", type=int, default=5)
    parser.add_argument("--anytime-only", action="store_true", help="the anytime part alone")
    args = parser.parse_args(argv)
    sides = {"this": ROOT, "baseline": args.baseline.resolve()}
    print(f"this {sides['this']}, baseline {sides['baseline']}; one core per run")
    if args.anytime_only:
        met = _anytime(sides, args.anytime_seeds)
        print(
            f"\nbar: harmonious at 1 s <= the baseline's at 10 s on p1-p6: {'met' if met else 'NOT met'}"
        )
        return 0

    print("\ncollision [states/s]   (this / baseline)")
    worst = {"are_free_random": float("inf"), "is_free_random": float("inf")}
    for scene in args.collision_scenes:
        rows = {
            side: _child(path, "collision", scene, str(args.states), str(args.seed))
            for side, path in sides.items()
        }
        for key in ("are_free_random", "are_free_free", "is_free_random", "is_free_free"):
            this, base = rows["this"][key], rows["baseline"][key]
            print(f"  {scene:18s} {key:16s} {this:9.0f} {base:9.0f}  {this / base:5.2f}x")
            if key in worst:
                worst[key] = min(worst[key], this)
        wrong = sum(rows["this"][k] for k in ("wrong_random", "wrong_free"))
        print(f"  {scene:18s} wrong verdicts (this): {wrong:.0f}")

    print(f"\nengine, harmonious, {args.samples} samples [samples/s]   (this / baseline)")
    ratios = []
    for scene in args.engine_scenes:
        rows = {
            side: _child(path, "engine", scene, str(args.samples), str(args.seed))
            for side, path in sides.items()
        }
        this, base = rows["this"]["samples_per_s"], rows["baseline"]["samples_per_s"]
        ratios.append(this / base)
        print(f"  {scene:18s} {this:9.0f} {base:9.0f}  {this / base:5.2f}x")

    walls: dict[str, float] = {}
    if not args.skip_command:
        print(f"\nthe command [s], median of {args.repeat}   (this / baseline)")
        commands = {
            "--version": ["--version"],
            "plan p1_table --first": ["plan", "p1_table", "--first", "--quiet", "--out"],
        }
        for label, command in commands.items():
            times = {}
            for side, path in sides.items():
                extra = (
                    [str(Path("/tmp") / f"hsplan-speed-{side}.json")] if "--out" in command else []
                )
                times[side] = _wall(path, command + extra, args.repeat)
            walls[label] = times["this"]
            ratio = times["this"] / times["baseline"]
            print(f"  {label:24s} {times['this']:6.2f} {times['baseline']:6.2f}  {ratio:5.2f}x")

    anytime_met = None
    if args.anytime:
        anytime_met = _anytime(sides, args.anytime_seeds)

    print("\nbars")
    verdict = {True: "met", False: "NOT met"}
    print(f"  are_free >= 400,000/s on random states: {verdict[worst['are_free_random'] >= 4e5]}")
    print(f"  is_free >= 100,000/s on random states: {verdict[worst['is_free_random'] >= 1e5]}")
    print(f"  engine samples/s >= 5x the baseline's: {verdict[min(ratios) >= 5.0]}")
    if walls:
        print(f"  hsplan --version <= 0.3 s: {verdict[walls['--version'] <= 0.3]}")
        print(
            f"  hsplan plan p1_table --first <= 1.0 s: {verdict[walls['plan p1_table --first'] <= 1.0]}"
        )
    if anytime_met is not None:
        print(f"  harmonious at 1 s <= the baseline's at 10 s on p1-p6: {verdict[anytime_met]}")
    return 0


def _anytime(sides: dict[str, Path], seeds: int) -> bool:
    """Median simplified cost per problem, this side at 1 s and the baseline at 10 s."""
    from concurrent.futures import ThreadPoolExecutor

    budgets = {"this": 1.0, "baseline": 10.0}
    jobs = [(side, scene, seed) for scene in PROBLEMS for seed in range(seeds) for side in sides]
    with ThreadPoolExecutor(2) as pool:
        runs = list(
            pool.map(
                lambda job: _child(
                    sides[job[0]], "anytime", job[1], str(budgets[job[0]]), str(job[2])
                ),
                jobs,
            )
        )
    print(f"\nanytime: harmonious's simplified cost, median of {seeds} seeds (unsolved: inf)")
    print("  scene                this @1 s   baseline @10 s   this / baseline")
    met = True
    for scene in PROBLEMS:
        costs = {
            side: statistics.median(
                [
                    float(r["cost"]) if r["solved"] else float("inf")
                    for (s, sc, _), r in zip(jobs, runs, strict=True)
                    if s == side and sc == scene
                ]
            )
            for side in sides
        }
        met &= costs["this"] <= costs["baseline"]
        ratio = costs["this"] / costs["baseline"]
        print(f"  {scene:20s} {costs['this']:9.3f} {costs['baseline']:14.3f} {ratio:14.3f}")
    return met


if __name__ == "__main__":
    raise SystemExit(main())
