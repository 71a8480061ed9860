"""The engine at apartment scale: `coupled` on p3, p6, l1_flat and l2_house, side by side.

Every run is its own process on one core (NUMBA_NUM_THREADS=1), two at a time on this
2-core machine, with the same budget. Per scene it prints solved/seeds, the median initial
solution time, the median final cost, the samples drawn per second over the whole budget,
vertices, invalid edges, edge states checked and skipped by early exit, and the median time
shares (collision, nearest neighbours, search, sampling, bookkeeping). Then the bars of the
engine-at-scale issue:

- l1_flat: at least 3,000 samples/s sustained over the budget, and 5/5 solved;
- l2_house: at least 4/5 solved;
- p3: samples/s not lower than the engine before this change (``--baseline``, a git revision
  checked out into a temporary folder and run in the same sitting, same seeds and budget);
- p3 at a fixed sample cap and seed: final cost no worse than the old engine's, and the path
  byte-identical over two runs of the new one.

    .venv/bin/python benchmarks/scale.py [--time 60] [--seeds 5] [--workers 2]
        [--baseline 969dcb8] [--cap 30000] [--scenes p3_shelf p6_narrow_passage ...]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tarfile
import tempfile
from concurrent.futures import ThreadPoolExecutor
from io import BytesIO
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import ROOT, fmt, median, run_isolated

SCENES = ["p3_shelf", "p6_narrow_passage", "l1_flat", "l2_house"]
#: The last commit of the engine before early-exit edge checks, bounded edges and LPA*.
BASELINE = "969dcb8"
SHARES = ("collision", "nearest", "search", "sampling", "bookkeeping")


def worker(scene: str, seed: int, time: float | None, cap: int | None) -> None:
    """One planning run; prints one JSON line. Runs against whichever hsplan is importable
    (the old engine too), so it touches only what both expose."""
    import hsplan
    from hsplan.planning import Budget, plan
    from hsplan.problem import load_problem

    problem = load_problem(ROOT / "scenes" / f"{scene}.yaml", seed=0)
    result = plan(problem, "coupled", Budget(time=time, max_samples=cap), seed)
    c = result.counters
    known = c.time_collision + c.time_nearest + c.time_search + c.time_sampling
    path = result.path.waypoints if result.path is not None else None
    print(
        json.dumps(
            {
                "package": hsplan.__file__,
                "scene": scene,
                "seed": seed,
                "solved": result.status.value == "SUCCESS",
                "initial": result.initial_solution_time,
                "cost": result.final_cost,
                "samples": c.samples,
                "vertices": c.vertices,
                "invalid_edges": c.invalid_edges,
                "searches": c.searches,
                "edge_states": getattr(c, "edge_states", None),
                "edge_states_saved": getattr(c, "edge_states_saved", None),
                "time_total": c.time_total,
                "collision": c.time_collision,
                "nearest": c.time_nearest,
                "search": c.time_search,
                "sampling": c.time_sampling,
                "bookkeeping": c.time_total - known,
                "path_hash": hashlib.sha256(json.dumps(path).encode()).hexdigest()[:16],
            }
        ),
        flush=True,
    )


def run(
    scene: str, seed: int, time: float | None, cap: int | None, pythonpath: Path | None
) -> dict[str, object]:
    args = [scene, str(seed)]
    args += ["--time", str(time)] if time is not None else []
    args += ["--cap", str(cap)] if cap is not None else []
    return run_isolated(__file__, args, pythonpath)


def checkout(revision: str, into: Path) -> Path:
    """The package of ``revision`` unpacked into ``into`` (git archive: no worktree left)."""
    data = subprocess.run(
        ["git", "-C", str(ROOT), "archive", revision, "hsplan"], capture_output=True, check=True
    ).stdout
    with tarfile.open(fileobj=BytesIO(data)) as archive:
        archive.extractall(into, filter="data")
    return into


def summarise(label: str, records: list[dict]) -> dict[str, float | int | None]:  # type: ignore[type-arg]
    solved = [r for r in records if r["solved"]]
    rate = median([r["samples"] / r["time_total"] for r in records])
    row = {
        "solved": len(solved),
        "seeds": len(records),
        "initial": median([r["initial"] for r in solved]),
        "cost": median([r["cost"] for r in solved]),
        "rate": rate,
        "vertices": median([r["vertices"] for r in records]),
        "invalid": median([r["invalid_edges"] for r in records]),
        "edge_states": median([r["edge_states"] for r in records if r["edge_states"] is not None]),
        "saved": median(
            [r["edge_states_saved"] for r in records if r["edge_states_saved"] is not None]
        ),
    }
    shares = {s: median([r[s] / r["time_total"] for r in records]) for s in SHARES}
    print(
        f"{label:<28} solved {row['solved']}/{row['seeds']}  initial {fmt(row['initial'])} s  "
        f"cost {fmt(row['cost'], '.3f')}  samples/s {fmt(rate, ',.0f')}  vertices "
        f"{fmt(row['vertices'], ',.0f')}  invalid edges {fmt(row['invalid'], ',.0f')}"
    )
    if row["edge_states"] is not None:
        print(
            f"{'':<28} edge states checked {fmt(row['edge_states'], ',.0f')}, skipped by early "
            f"exit {fmt(row['saved'], ',.0f')}"
        )
    print(
        f"{'':<28} time shares: "
        + ", ".join(f"{s} {fmt(100 * (v or 0), '.0f')}%" for s, v in shares.items())
    )
    return row


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--worker", nargs=2, metavar=("SCENE", "SEED"), help=argparse.SUPPRESS)
    parser.add_argument("--time", type=float, default=None)
    parser.add_argument("--cap", type=int, default=None, help="sample cap of the fixed-cap runs")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--baseline", default=BASELINE, help="git revision of the old engine")
    parser.add_argument("--scenes", nargs="+", default=SCENES)
    args = parser.parse_args()
    if args.worker:
        worker(args.worker[0], int(args.worker[1]), args.time, args.cap)
        return
    budget = args.time if args.time is not None else 60.0
    cap = args.cap if args.cap is not None else 30000
    seeds = range(args.seeds)
    with tempfile.TemporaryDirectory() as tmp:
        old = checkout(args.baseline, Path(tmp))
        jobs: list[tuple[str, str, int, float | None, int | None, Path | None]] = []
        for scene in args.scenes:
            jobs += [("new", scene, s, budget, None, None) for s in seeds]
        if "p3_shelf" in args.scenes:
            jobs += [("old", "p3_shelf", s, budget, None, old) for s in seeds]
        jobs += [("cap-new", "p3_shelf", 0, None, cap, None)] * 2
        jobs += [("cap-old", "p3_shelf", 0, None, cap, old)]
        print(
            f"{len(jobs)} runs, {args.workers} at a time, one core each; budget {budget:g} s, "
            f"baseline {args.baseline}",
            flush=True,
        )
        with ThreadPoolExecutor(args.workers) as pool:
            records = list(pool.map(lambda job: (job[0], run(*job[1:])), jobs))
    by: dict[tuple[str, str], list[dict]] = {}  # type: ignore[type-arg]
    for kind, record in records:
        by.setdefault((kind, str(record["scene"])), []).append(record)
    rows = {}
    for scene in args.scenes:
        rows[scene] = summarise(f"{scene} (coupled)", by[("new", scene)])
        if ("old", scene) in by:
            rows[f"{scene}-old"] = summarise(f"{scene} (old engine)", by[("old", scene)])
    print("\nBars:")
    verdicts = []
    if "l1_flat" in rows:
        r = rows["l1_flat"]
        ok = (r["rate"] or 0) >= 3000 and r["solved"] == r["seeds"]
        verdicts.append(ok)
        print(
            f"  l1_flat: {fmt(r['rate'], ',.0f')} samples/s (bar 3,000), solved "
            f"{r['solved']}/{r['seeds']} (bar all): {'met' if ok else 'NOT MET'}"
        )
    if "l2_house" in rows:
        r = rows["l2_house"]
        ok = (
            r["solved"] >= min(4, r["seeds"])
            if r["seeds"] == 5
            else r["solved"] >= 0.8 * r["seeds"]
        )
        verdicts.append(ok)
        print(
            f"  l2_house: solved {r['solved']}/{r['seeds']} (bar 4/5): {'met' if ok else 'NOT MET'}"
        )
    if "p3_shelf-old" in rows:
        new, old_row = rows["p3_shelf"], rows["p3_shelf-old"]
        ok = (new["rate"] or 0) >= (old_row["rate"] or 0)
        verdicts.append(ok)
        print(
            f"  p3: {fmt(new['rate'], ',.0f')} samples/s vs {fmt(old_row['rate'], ',.0f')} with "
            f"the old engine (ratio {(new['rate'] or 0) / max(old_row['rate'] or 1, 1):.2f}): "
            f"{'met' if ok else 'NOT MET'}"
        )
    capped_new, capped_old = by[("cap-new", "p3_shelf")], by[("cap-old", "p3_shelf")]
    same = capped_new[0]["path_hash"] == capped_new[1]["path_hash"]
    cost_new, cost_old = capped_new[0]["cost"], capped_old[0]["cost"]
    ok = same and cost_new is not None and (cost_old is None or cost_new <= cost_old + 1e-9)
    verdicts.append(ok)
    print(
        f"  p3, {cap} samples, seed 0: final cost {fmt(cost_new, '.4f')} vs {fmt(cost_old, '.4f')} "
        f"with the old engine; path identical over two runs: {same}: {'met' if ok else 'NOT MET'}"
    )
    print(f"\nverdict: {'all bars met' if all(verdicts) else 'some bars NOT MET'}")


if __name__ == "__main__":
    main()
