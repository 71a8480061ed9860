"""Many queries in one building: does a saved roadmap pay? Against the bars of issue 37.

Every run in its own process on one core, two at a time, in one sitting. Buildings:
``l1_flat``, ``l2_house`` and a generated apartment nobody tuned on
(:mod:`apartments`, seed :data:`APARTMENT_SEED`, fixed before any run); planners
``harmonious`` and ``coupled``.

1. **A second query.** A first query to the building's own target (10 s, ``--roadmap``,
   checking ahead by hsplan's default) writes the roadmap; a second query to another target
   (chosen before any run) then plans to its first path cold and warm (from a copy of that
   file), 5 seeds each, the same seeds. A warm run's time is the planner's first-path time
   plus reading the file (its guard, its arrays), since a user waits for both; the planner's
   alone is shown beside.
2. **A changed building.** The same, but between the two queries a piece of furniture moves
   (:data:`MOVED`, 0.4 m, the first way that stays clear) and a parcel (0.35 x 0.35 x 0.5 m) is
   put down where the first query's path crosses the most open floor. The warm run must use
   the roadmap (not refuse it), every path it returns must pass hsplan's final re-check and
   this script's own exact check in the changed world (every 0.0025), and so never pass
   through where the furniture now stands.
3. **Ten queries in a row** in the apartment: queries 1-9 to its targets 0-8, 5 s each,
   each loading and saving the file; then the tenth target's first path, cold and warm from
   a copy of that file, 5 seeds. The file's size and save time after every query are shown.

    .venv/bin/python benchmarks/reuse.py [--seeds 5] [--workers 2] [--parts 1 2 3]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
import apartments
from common import ROOT, exact_free, fmt, median, ratio, run_isolated

RESOLUTION = 0.0025
PLANNERS = ("harmonious", "coupled")
#: The apartment: generated with this seed, chosen before any run.
APARTMENT_SEED = 37
#: The second query's target in each bundled building (an object on the sideboard), as in
#: benchmarks/tasks.py.
SECOND = {
    "l1_flat": {"position": [3.8, -0.62, 0.98], "orientation": {"rpy": [0.0, 0.0, 1.5708]}},
    "l2_house": {"position": [9.4, -4.5, 0.98], "orientation": {"rpy": [0.0, 0.0, 0.0]}},
}
#: The furniture that moves in part 2 (fixed before any run; the apartment's: its first
#: movable piece).
MOVED = {"l1_flat": "coffee_table", "l2_house": "coffee_table"}
FIRST_TIME = 10.0
CHAIN_TIME = 5.0


def worker(spec: str) -> None:
    """One run: ``spec`` is JSON with scene, planner, seed, time, first, roadmap, exact."""
    from time import perf_counter

    import hsplan

    job = json.loads(spec)
    problem = hsplan.load(job["scene"], seed=0)
    started = perf_counter()
    result = hsplan.plan(
        problem,
        job["planner"],
        time=job["time"],
        first=job.get("first", False),
        seed=job["seed"],
        trajectory=False,
        roadmap=job.get("roadmap"),
    )
    wall = perf_counter() - started
    exact = None
    if result.path is not None and job.get("exact"):
        exact = all(
            exact_free(problem, p.waypoints, RESOLUTION)
            for p in (result.raw_path, result.path)
            if p
        )
    report = result.roadmap.model_dump() if result.roadmap is not None else None
    path = result.raw_path.waypoints if result.raw_path is not None else None
    print(
        json.dumps(
            {
                "package": hsplan.__file__,
                "status": result.status.value,
                "initial": result.initial_solution_time,
                "wall": wall,
                "recalled": result.counters.recalled,
                "vertices": result.counters.vertices,
                "exact": exact,
                "roadmap": report,
                "path": path,
            }
        ),
        flush=True,
    )


def _run(job: dict[str, object]) -> dict[str, Any]:
    return run_isolated(__file__, [json.dumps(job)])


def _buildings(folder: Path) -> dict[str, tuple[dict[str, Any], dict[str, Any]]]:
    """Each building's scene document and its second target."""
    out = {}
    for name in SECOND:
        doc = yaml.safe_load((ROOT / "scenes" / f"{name}.yaml").read_text())
        out[name] = (doc, SECOND[name])
    scene, targets, movable = apartments.apartment(APARTMENT_SEED)
    MOVED[scene["name"]] = movable[0]
    out[scene["name"]] = (scene, targets[1])
    return out


def _write(folder: Path, doc: dict[str, Any], name: str, **changes: Any) -> str:
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump({**doc, "name": name, **changes}, sort_keys=False))
    return str(path)


def _first_query(scene: str, planner: str, file: Path) -> dict[str, Any]:
    """The first query: the building's own target, FIRST_TIME s, writing ``file``."""
    job = {"scene": scene, "planner": planner, "seed": 0, "time": FIRST_TIME}
    return _run({**job, "roadmap": str(file)})


def _cold_and_warm(
    pool: ThreadPoolExecutor, scene: str, planner: str, file: Path, seeds: int, exact: bool
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    copies = []
    for s in range(seeds):
        copy = file.with_name(f"{file.stem}-{s}.npz")
        shutil.copy(file, copy)
        copies.append(copy)
    base = {"scene": scene, "planner": planner, "time": 30.0, "first": True, "exact": exact}
    cold = list(pool.map(_run, [{**base, "seed": s} for s in range(seeds)]))
    warm = list(
        pool.map(_run, [{**base, "seed": s, "roadmap": str(copies[s])} for s in range(seeds)])
    )
    return cold, warm


def _times(records: list[dict[str, Any]], with_reading: bool) -> list[float]:
    out = []
    for r in records:
        if r["initial"] is None:
            continue
        reading = r["roadmap"]["read_time"] if with_reading and r["roadmap"] else 0.0
        out.append(r["initial"] + reading)
    return out


def _row(
    name: str, planner: str, cold: list[dict[str, Any]], warm: list[dict[str, Any]]
) -> tuple[float | None, str]:
    c = median(_times(cold, False))
    w = median(_times(warm, True))
    planner_only = median(_times(warm, False))
    reading = median([r["roadmap"]["read_time"] for r in warm if r["roadmap"]])
    share = ratio(w, c)
    solved = (
        f"{sum(r['status'] == 'SUCCESS' for r in cold)} / "
        f"{sum(r['status'] == 'SUCCESS' for r in warm)}"
    )
    line = (
        f"| {name} | {planner} | {warm[0]['recalled']} | {fmt(c)} | {fmt(w)} | {fmt(share)} "
        f"| {fmt(planner_only)} ({fmt(ratio(planner_only, c))}) | {fmt(reading)} | {solved} |"
    )
    return share, line


HEADER = (
    "| building | planner | recalled vertices | cold median [s] | warm median with reading [s] "
    "| warm / cold | warm, planner's clock [s] (ratio) | reading [s] | solved cold / warm |\n"
    "|---|---|---|---|---|---|---|---|---|"
)


def part_second(seeds: int, pool: ThreadPoolExecutor, folder: Path) -> list[bool]:
    print("\n## 1. a second query on a saved roadmap (first path)")
    print(HEADER)
    shares = []
    for name, (doc, second) in _buildings(folder).items():
        first_scene = _write(folder, doc, f"{name}_q1")
        second_scene = _write(folder, doc, f"{name}_q2", goal=second)
        for planner in PLANNERS:
            file = folder / f"{name}-{planner}.npz"
            first = _first_query(first_scene, planner, file)
            cold, warm = _cold_and_warm(pool, second_scene, planner, file, seeds, False)
            share, line = _row(f"{name} (first query {first['status']})", planner, cold, warm)
            print(line)
            shares.append(share)
    held = [s is not None and s <= 0.3 for s in shares]
    print(
        f"bar: warm first path (reading included) at most 0.3x cold, median of {seeds}: "
        + ("MET" if all(held) else f"NOT met ({sum(held)} of {len(held)})")
    )
    return held


def _parcel_spot(doc: dict[str, Any], path: list[list[float]]) -> list[float]:
    """Where the path's base passes the most open floor: the waypoint (more than 1 m from the
    path's ends) farthest from every obstacle's footprint box."""
    boxes = []
    for o in doc["obstacles"]:
        x, y = o["position"][:2]
        hx, hy = (o["size"][0] / 2, o["size"][1] / 2) if o["type"] == "box" else (o["radius"],) * 2
        if o.get("orientation"):  # turned: its circumscribed square
            hx = hy = float(np.hypot(hx, hy))
        boxes.append((x - hx, y - hy, x + hx, y + hy))
    lo, hi = np.array([b[:2] for b in boxes]), np.array([b[2:] for b in boxes])
    xy = np.asarray(path)[:, :2]
    ends = np.linalg.norm(xy[:, None] - xy[[0, -1]][None], axis=2).min(axis=1)
    gap = np.maximum(lo[None] - xy[:, None], 0) + np.maximum(xy[:, None] - hi[None], 0)
    clearance = np.hypot(gap[..., 0], gap[..., 1]).min(axis=1)
    clearance[ends < 1.0] = -1.0
    return [float(v) for v in xy[int(np.argmax(clearance))]]


def _changed(
    folder: Path, doc: dict[str, Any], name: str, moved: str, spot: list[float], goal: Any
) -> tuple[str, str]:
    """The building with ``moved`` shifted 0.4 m (the first way that loads: clear of the
    start, and the goal still reachable) and a parcel at ``spot``."""
    import hsplan
    from hsplan.errors import HsplanError

    parcel = {
        "name": "parcel",
        "type": "box",
        "size": [0.35, 0.35, 0.5],
        "position": [spot[0], spot[1], 0.25],
    }
    for dx, dy in ((0.4, 0.0), (0.0, 0.4), (-0.4, 0.0), (0.0, -0.4)):
        obstacles = [
            {**o, "position": [o["position"][0] + dx, o["position"][1] + dy, o["position"][2]]}
            if o["name"] == moved
            else o
            for o in doc["obstacles"]
        ]
        scene = _write(folder, doc, f"{name}_changed", obstacles=[*obstacles, parcel], goal=goal)
        try:
            hsplan.load(scene, seed=0)
        except HsplanError:
            continue
        return (
            scene,
            f"{moved} by ({dx:+.1f}, {dy:+.1f}) m, parcel at ({spot[0]:.2f}, {spot[1]:.2f})",
        )
    raise RuntimeError(f"{name}: no way to move {moved} 0.4 m that keeps the problem valid")


def part_changed(seeds: int, pool: ThreadPoolExecutor, folder: Path) -> list[bool]:
    print("\n## 2. the same after a piece of furniture moved and a parcel was put down")
    print(HEADER)
    shares, used, clean = [], [], []
    notes = []
    for name, (doc, second) in _buildings(folder).items():
        first_scene = _write(folder, doc, f"{name}_q1")
        for planner in PLANNERS:
            file = folder / f"{name}-{planner}-changed.npz"
            first = _first_query(first_scene, planner, file)
            spot = _parcel_spot(doc, first["path"]) if first["path"] else [0.0, 0.0]
            scene, what = _changed(folder, doc, name, MOVED[name], spot, second)
            cold, warm = _cold_and_warm(pool, scene, planner, file, seeds, True)
            share, line = _row(f"{name}", planner, cold, warm)
            print(line)
            shares.append(share)
            reports = [r["roadmap"] for r in warm if r["roadmap"]]
            used.append(all(r["recalled"] and r["moved"] and r["added"] for r in reports))
            clean.append(all(r["status"] == "SUCCESS" and r["exact"] for r in warm if r["initial"]))
            r0 = reports[0] if reports else {}
            notes.append(
                f"- {name} / {planner}: {what}; refreshed: {r0.get('near_vertices')} "
                f"vertices near it, {r0.get('near_dropped')} touching it dropped (with "
                f"{r0.get('near_dropped_edges')} edges), {r0.get('suspect_vertices')} suspect, "
                f"{r0.get('unchecked_again')} edges unchecked again, "
                f"{r0.get('kept_checked')} kept as checked; at the save "
                f"{r0.get('dropped_vertices')} colliding vertices dropped; exact-free warm "
                f"paths: {sum(bool(r['exact']) for r in warm)} of {len(warm)}"
            )
    print("\n".join(notes))
    held = [s is not None and s <= 0.5 for s in shares]
    print(
        f"bar: warm first path (reading included) at most 0.5x cold, median of {seeds}: "
        + ("MET" if all(held) else f"NOT met ({sum(held)} of {len(held)})")
    )
    print(
        "bar: the roadmap is used, not refused, in every warm run: "
        + ("MET" if all(used) else f"NOT met ({sum(used)} of {len(used)})")
    )
    print(
        "bar: every warm path passes the final re-check and the exact check in the changed "
        "world: " + ("MET" if all(clean) else f"NOT met ({sum(clean)} of {len(clean)})")
    )
    return [*held, *used, *clean]


def part_chain(seeds: int, pool: ThreadPoolExecutor, folder: Path) -> list[bool]:
    scene, targets, _ = apartments.apartment(APARTMENT_SEED)
    name = scene["name"]
    print(f"\n## 3. ten queries in a row in {name} ({CHAIN_TIME:.0f} s each, then the tenth)")
    print("| planner | query | status | first path [s] | recalled | file [MiB] | save [s] |")
    print("|---|---|---|---|---|---|---|")
    rows = []
    for planner in PLANNERS:
        file = folder / f"{name}-{planner}-chain.npz"
        for q in range(9):
            query = _write(folder, scene, f"{name}_t{q}", goal=targets[q])
            r = _run(
                {
                    "scene": query,
                    "planner": planner,
                    "seed": q,
                    "time": CHAIN_TIME,
                    "roadmap": str(file),
                }
            )
            saved = r["roadmap"] or {}
            print(
                f"| {planner} | {q + 1} | {r['status']} | {fmt(r['initial'])} | {r['recalled']} "
                f"| {fmt(saved.get('saved_bytes', 0) / 2**20, '.1f')} "
                f"| {fmt(saved.get('save_time'), '.3f')} |"
            )
        tenth = _write(folder, scene, f"{name}_t9", goal=targets[9])
        cold, warm = _cold_and_warm(pool, tenth, planner, file, seeds, False)
        rows.append(_row(f"{name}, query 10", planner, cold, warm))
    print()
    print(HEADER)
    for _, line in rows:
        print(line)
    held = [s is not None and s <= 0.2 for s, _ in rows]
    print(
        f"bar: the tenth query's first path (reading included) at most 0.2x cold, median of "
        f"{seeds}: " + ("MET" if all(held) else f"NOT met ({sum(held)} of {len(held)})")
    )
    return held


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--parts", nargs="+", type=int, default=[1, 2, 3])
    args = parser.parse_args()
    if args.worker:
        worker(args.worker)
        return
    bars: list[bool] = []
    with tempfile.TemporaryDirectory() as tmp, ThreadPoolExecutor(args.workers) as pool:
        folder = Path(tmp)
        if 1 in args.parts:
            bars += part_second(args.seeds, pool, folder)
        if 2 in args.parts:
            bars += part_changed(args.seeds, pool, folder)
        if 3 in args.parts:
            bars += part_chain(args.seeds, pool, folder)
    print(f"\n{sum(bars)} of {len(bars)} bars met")


if __name__ == "__main__":
    main()
