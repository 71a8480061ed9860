"""Real worlds in: scale of box scenes, occupancy-map scenes, point clouds and room meshes.

Every run is its own process on one core (NUMBA_NUM_THREADS=1), two at a time on this
2-core machine. Worlds the repository does not bundle are made here, in a temporary folder,
so that the bars are also measured on scenes and maps the code was not written against:

1. **Scale.** Scenes of 1,000, 3,000 and 10,000 boxes (0.2-0.4 m, on a 100 m x 50 m
   floor): wall time and peak memory of ``hsplan validate`` (a process each). Bar: 10,000
   boxes within 5 s and 1 GB.
2. **Maps.** The bundled ``m1_office`` (a 30 m x 15 m map) and ``w1_warehouse``, a map drawn
   here (32 m x 16 m of shelving aisles, a scan's noise, another seed, a target 27 m from
   the start), beside ``l2_house``: ``hsplan validate`` time; ``coupled`` and
   ``harmonious`` at ``--time`` s over ``--seeds`` seeds (solved, median first solution,
   cost, samples/s, region identification). Bars: validate within 10 s; both planners
   solve 3 of 3; samples/s within 2x of l2_house's; region identification within 2x of
   l2_house's. A run counts as solved only if its path passed the planner's final re-check
   and an independent exact check of every waypoint.
3. **Point clouds.** ``p2_table_obstacles`` and ``t1_tiago_table`` (box-and-cylinder scenes)
   with every obstacle replaced by points sampled on its surface (1 cm apart, voxels of
   2 cm), written as .npy, .ply and .pcd (a format per seed): ``coupled`` on both versions,
   same seeds. Bar: the same verdicts.
4. **Room meshes.** ``l2_house``'s walls and furniture as one STL of about 300,000
   triangles (every face subdivided): ``hsplan validate`` time, and ``coupled`` on mesh
   and primitives, same seeds. Bar: loads in seconds, the same verdicts.

    .venv/bin/python benchmarks/worlds.py [--time 30] [--seeds 3] [--workers 2]
        [--parts scale maps clouds meshes]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import ROOT, fmt, median, run_isolated

PLANNERS = ("coupled", "harmonious")


# --- worlds --------------------------------------------------------------------------------


def box_scene(n: int, folder: Path) -> Path:
    """``n`` boxes on a grid over a 100 m x 50 m floor, a free strip along y = 0."""
    rng = np.random.default_rng(n)
    columns = int(np.ceil(np.sqrt(2 * n * 1.1)))
    xs = np.linspace(-49, 49, columns)
    ys = np.linspace(-24, 24, columns // 2 + 2)
    ys = ys[np.abs(ys) > 1.5]
    centres = np.array([(x, y) for x in xs for y in ys])[:n]
    assert len(centres) == n
    size = rng.uniform(0.2, 0.4, (n, 3)) * (1, 1, 3)
    lines = [
        f"name: boxes{n}",
        "robot: pr2_right_arm",
        "predefined_posture: tucked",
        "workspace: {x: [-50.0, 50.0], y: [-25.0, 25.0]}",
        "obstacles:",
    ]
    for k, ((x, y), s) in enumerate(zip(centres, size, strict=True)):
        lines.append(
            f"  - {{name: b{k}, type: box, size: [{s[0]:.3f}, {s[1]:.3f}, {s[2]:.3f}], "
            f"position: [{x:.3f}, {y:.3f}, {s[2] / 2:.3f}]}}"
        )
    lines += [
        "start: {base: [-45.0, 0.0, 0.0], arm: tucked}",
        "goal: {position: [45.0, 0.0, 0.8], orientation: {rpy: [0.0, 0.0, 0.0]}}",
    ]
    path = folder / f"boxes{n}.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def warehouse_map(folder: Path, seed: int = 7) -> Path:
    """A 32 m x 16 m warehouse (5 cm cells): four rows of shelving racks (0.6 m deep, 1.6 m
    aisles), a loading bay, columns, a scan's noise; the scene puts a table and a box on it."""
    res, width, height = 0.05, 32.0, 16.0
    nx, ny = round(width / res), round(height / res)
    grid = np.full((nx, ny), 254, dtype=np.uint8)

    def block(x0: float, y0: float, x1: float, y1: float, value: int = 0) -> None:
        grid[round(x0 / res) : round(x1 / res), round(y0 / res) : round(y1 / res)] = value

    for a, b, c, d in ((0, 0, width, 0.15), (0, height - 0.15, width, height)):
        block(a, b, c, d)
    block(0, 0, 0.15, height)
    block(width - 0.15, 0, width, height)
    # Racks run east-west from x = 4 to 26 (gaps at x = 12 and 19 to cross between aisles).
    for y in (3.0, 5.2, 7.4, 9.6, 11.8):
        for x0, x1 in ((4.0, 11.0), (13.0, 18.0), (20.0, 26.0)):
            block(x0, y, x1, y + 0.6)
    for x in (8.0, 16.0, 24.0):  # building columns in the south and north bays
        block(x - 0.2, 1.0, x + 0.2, 1.4)
        block(x - 0.2, 14.2, x + 0.2, 14.6)
    block(28.0, 12.0, 31.85, 15.85, 205)  # an office never scanned: unknown
    rng = np.random.default_rng(seed)
    occupied = grid == 0
    near = np.zeros_like(occupied)
    near[1:] |= occupied[:-1]
    near[:-1] |= occupied[1:]
    near[:, 1:] |= occupied[:, :-1]
    near[:, :-1] |= occupied[:, 1:]
    grid[near & (grid == 254) & (rng.random(grid.shape) < 0.05)] = 0
    grid[(grid == 254) & (rng.random(grid.shape) < 0.0005)] = 0  # stray returns
    image = np.ascontiguousarray(grid.T[::-1])
    (folder / "warehouse.png").write_bytes(b"")  # replaced below (PNG, not PGM: both formats)
    from PIL import Image

    Image.fromarray(image, mode="L").save(folder / "warehouse.png")
    (folder / "warehouse.yaml").write_text(
        "image: warehouse.png\nresolution: 0.05\norigin: [-16.0, -8.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n"
    )
    scene = {
        "name": "w1_warehouse",
        "robot": "pr2_right_arm",
        "workspace": {"x": [-16.0, 16.0], "y": [-8.0, 8.0]},
        "obstacles": [
            {"name": "floor", "type": "occupancy_map", "file": "warehouse.yaml", "height": 2.5},
            {
                "name": "bench",
                "type": "box",
                "size": [0.7, 1.4, 0.8],
                "position": [13.0, -4.2, 0.4],
            },
            {
                "name": "pallet",
                "type": "box",
                "size": [1.2, 1.0, 0.3],
                "position": [-9.0, 5.4, 0.15],
            },
            {
                "name": "tote",
                "type": "cylinder",
                "radius": 0.04,
                "length": 0.14,
                "position": [12.8, -4.2, 0.87],
            },
        ],
        "start": {"base": [-14.0, 6.2, 0.0], "arm": "tucked"},
        "goal": {"position": [12.72, -4.2, 0.88], "orientation": {"rpy": [0.0, 0.0, 0.0]}},
        "predefined_posture": "tucked",
    }
    path = folder / "w1_warehouse.yaml"
    path.write_text(yaml.safe_dump(scene, sort_keys=False))
    return path


def _box_surface(half: np.ndarray, step: float) -> np.ndarray:
    """Points on the surface of a box of half extents ``half`` (local frame), ``step`` apart."""
    points = []
    for axis in range(3):
        u, v = [a for a in range(3) if a != axis]
        gu = np.linspace(-half[u], half[u], max(2, int(np.ceil(2 * half[u] / step)) + 1))
        gv = np.linspace(-half[v], half[v], max(2, int(np.ceil(2 * half[v] / step)) + 1))
        mu, mv = np.meshgrid(gu, gv, indexing="ij")
        for side in (-1.0, 1.0):
            p = np.zeros((mu.size, 3))
            p[:, u], p[:, v], p[:, axis] = mu.ravel(), mv.ravel(), side * half[axis]
            points.append(p)
    return np.concatenate(points)


def _cylinder_surface(radius: float, half: float, step: float) -> np.ndarray:
    angles = np.linspace(0, 2 * np.pi, max(8, int(np.ceil(2 * np.pi * radius / step))), False)
    zs = np.linspace(-half, half, max(2, int(np.ceil(2 * half / step)) + 1))
    side = np.array([(radius * np.cos(a), radius * np.sin(a), z) for a in angles for z in zs])
    caps = []
    for r in np.arange(0.0, radius + 1e-9, step):
        n = max(1, int(np.ceil(2 * np.pi * r / step)))
        for a in np.linspace(0, 2 * np.pi, n, False):
            caps += [(r * np.cos(a), r * np.sin(a), -half), (r * np.cos(a), r * np.sin(a), half)]
    return np.concatenate([side, np.array(caps)])


def surface_points(scene_path: Path, step: float = 0.01) -> np.ndarray:
    """Points (N, 3) on the surfaces of a scene's boxes and cylinders, world frame."""
    from hsplan.config.loading import load_scene

    scene = load_scene(scene_path)
    clouds = []
    for o in scene.obstacles:
        if o.type == "box":
            local = _box_surface(0.5 * np.asarray(o.size), step)
        elif o.type == "cylinder":
            local = _cylinder_surface(o.radius, 0.5 * o.length, step)
        else:
            raise ValueError(f"{scene_path}: obstacle {o.name} is a {o.type}")
        clouds.append(local @ o.rotation().T + np.asarray(o.position))
    return np.concatenate(clouds)


def write_points(points: np.ndarray, path: Path) -> None:
    """Points as .npy, binary .ply or binary .pcd."""
    if path.suffix == ".npy":
        np.save(path, points)
    elif path.suffix == ".ply":
        header = (
            f"ply\nformat binary_little_endian 1.0\nelement vertex {len(points)}\n"
            "property float x\nproperty float y\nproperty float z\nend_header\n"
        )
        path.write_bytes(header.encode() + points.astype("<f4").tobytes())
    else:
        header = (
            "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
            f"WIDTH {len(points)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(points)}\n"
            "DATA binary\n"
        )
        path.write_bytes(header.encode() + points.astype("<f4").tobytes())


def cloud_scene(name: str, folder: Path, suffix: str, resolution: float = 0.02) -> Path:
    """Scene ``name`` with its obstacles replaced by a point cloud of their surfaces."""
    source = ROOT / "scenes" / f"{name}.yaml"
    points = surface_points(source)
    file = folder / f"{name}-points{suffix}"
    write_points(points, file)
    data = yaml.safe_load(source.read_text())
    data["name"] = f"{name}-cloud"
    data["obstacles"] = [
        {"name": "scan", "type": "point_cloud", "file": file.name, "resolution": resolution}
    ]
    path = folder / f"{name}-cloud{suffix.replace('.', '-')}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def mesh_scene(name: str, folder: Path, step: float = 0.07) -> tuple[Path, int]:
    """Scene ``name`` with every box and cylinder in one STL whose faces are subdivided into
    cells of ``step`` [m]: a room-sized mesh. Returns the scene and the triangle count."""
    from hsplan.config.loading import load_scene

    source = ROOT / "scenes" / f"{name}.yaml"
    scene = load_scene(source)
    triangles = []
    for o in scene.obstacles:
        if o.type == "box":
            tris = _box_triangles(0.5 * np.asarray(o.size), step)
        else:
            tris = _cylinder_triangles(o.radius, 0.5 * o.length, step)
        triangles.append(tris @ o.rotation().T + np.asarray(o.position))
    tri = np.concatenate(triangles)
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    record = np.zeros(len(tri), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    record["n"], record["v"] = normals, tri
    stl = folder / f"{name}.stl"
    stl.write_bytes(b"\0" * 80 + np.uint32(len(tri)).tobytes() + record.tobytes())
    data = yaml.safe_load(source.read_text())
    data["name"] = f"{name}-mesh"
    data["obstacles"] = [{"name": "rooms", "type": "mesh", "file": stl.name, "position": [0, 0, 0]}]
    path = folder / f"{name}-mesh.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path, len(tri)


def _grid_faces(corner: np.ndarray, du: np.ndarray, dv: np.ndarray, nu: int, nv: int) -> np.ndarray:
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    i, j = i.ravel()[:, None], j.ravel()[:, None]
    a = corner + i * du / nu + j * dv / nv
    b, c, d = a + du / nu, a + du / nu + dv / nv, a + dv / nv
    return np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def _box_triangles(half: np.ndarray, step: float) -> np.ndarray:
    faces = []
    for axis in range(3):
        u, v = [a for a in range(3) if a != axis]
        for side in (-1.0, 1.0):
            corner = -half.copy()
            corner[axis] = side * half[axis]
            du, dv = np.zeros(3), np.zeros(3)
            du[u], dv[v] = 2 * half[u], 2 * half[v]
            nu = max(1, int(np.ceil(2 * half[u] / step)))
            nv = max(1, int(np.ceil(2 * half[v] / step)))
            faces.append(_grid_faces(corner, du, dv, nu, nv))
    return np.concatenate(faces)


def _cylinder_triangles(radius: float, half: float, step: float) -> np.ndarray:
    """A cylinder's circumscribed 32-gon prism (contains the cylinder)."""
    n = 32
    r = radius / np.cos(np.pi / n)
    a = np.linspace(0, 2 * np.pi, n + 1)
    ring = np.column_stack([r * np.cos(a), r * np.sin(a)])
    tris = []
    for k in range(n):
        p, q = ring[k], ring[k + 1]
        lo_p, lo_q = np.append(p, -half), np.append(q, -half)
        hi_p, hi_q = np.append(p, half), np.append(q, half)
        tris += [[lo_p, lo_q, hi_q], [lo_p, hi_q, hi_p]]
        tris += [[[0, 0, -half], lo_q, lo_p], [[0, 0, half], hi_p, hi_q]]
    return np.array(tris, dtype=float)


# --- workers -------------------------------------------------------------------------------


def validate_worker(scene: str) -> None:
    """``hsplan validate`` in-process (after the CLI's imports), and the scene's load alone
    (``load_problem``: file, shapes, checker, goal) in the same process; prints both wall
    times and this process's peak RSS."""
    import resource

    from hsplan.cli import app
    from hsplan.problem import load_problem

    start = time.perf_counter()
    try:
        app(["validate", scene, "--json"], standalone_mode=False)
        code = 0
    except SystemExit as exc:
        code = int(exc.code or 0)
    elapsed = time.perf_counter() - start
    start = time.perf_counter()
    if code == 0:
        load_problem(scene if scene.endswith(".yaml") else ROOT / "scenes" / f"{scene}.yaml")
    load = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # kB -> GB
    print(
        json.dumps({"scene": scene, "exit": code, "time": elapsed, "load": load, "peak_gb": peak})
    )


def command_time(scene: str) -> float:
    """Wall time [s] of the ``hsplan validate`` command as a user runs it (a process)."""
    hsplan = Path(sys.executable).parent / "hsplan"
    start = time.perf_counter()
    subprocess.run([str(hsplan), "validate", scene], capture_output=True, check=True)
    return time.perf_counter() - start


def plan_worker(scene: str, planner: str, seed: int, budget: float) -> None:
    """One planning run; an independent exact check of the path's waypoints."""
    import hsplan
    from hsplan.planning import Budget, plan
    from hsplan.problem import load_problem

    path = Path(scene) if scene.endswith(".yaml") else ROOT / "scenes" / f"{scene}.yaml"
    start = time.perf_counter()
    problem = load_problem(path, seed=0)
    load_time = time.perf_counter() - start
    result = plan(problem, planner, Budget(time=budget), seed)
    exact = None
    if result.path is not None:
        exact = all(problem.checker.exact_is_free(q) for q in result.path.waypoints)
    c = result.counters
    print(
        json.dumps(
            {
                "package": hsplan.__file__,
                "scene": scene,
                "planner": planner,
                "seed": seed,
                "status": result.status.value,
                "solved": result.status.value == "SUCCESS" and bool(exact),
                "exact": exact,
                "first": result.initial_solution_time,
                "cost": result.final_cost,
                "samples_per_s": c.samples / c.time_total if c.time_total else None,
                "regions": c.time_regions if planner == "harmonious" else None,
                "shapes": len(problem.checker.shapes),
                "load": load_time,
            }
        )
    )


def exact_worker(scene: str, states: int = 300) -> None:
    """The fast check against the exact check on random states of a scene (seeded)."""
    from hsplan.problem import load_problem

    problem = load_problem(scene)
    rng = np.random.default_rng(0)
    ws = problem.scene.workspace
    qs = np.column_stack(
        [
            rng.uniform(*ws.x, states),
            rng.uniform(*ws.y, states),
            rng.uniform(-np.pi, np.pi, states),
            rng.uniform(
                problem.robot.arm_lower, problem.robot.arm_upper, (states, problem.robot.dof - 3)
            ),
        ]
    )
    fast = problem.checker.are_free(qs)
    exact = np.array([problem.checker.exact_is_free(q) for q in qs])
    print(
        json.dumps(
            {
                "states": states,
                "disagreements": int((fast != exact).sum()),
                "colliding": int((~exact).sum()),
            }
        )
    )


# --- the study -----------------------------------------------------------------------------


def _validate(scene: str) -> dict[str, object]:
    return run_isolated(__file__, ["validate", scene])


def _plan(scene: str, planner: str, seed: int, budget: float) -> dict[str, object]:
    return run_isolated(__file__, ["plan", scene, planner, str(seed), str(budget)])


def _plan_table(
    scenes: list[tuple[str, str]],
    planners: tuple[str, ...],
    seeds: int,
    budget: float,
    workers: int,
) -> dict[tuple[str, str], list[dict[str, object]]]:
    jobs = [(s, p, seed) for s, _ in scenes for p in planners for seed in range(seeds)]
    with ThreadPoolExecutor(workers) as pool:
        records = list(pool.map(lambda j: _plan(j[0], j[1], j[2], budget), jobs))
    table: dict[tuple[str, str], list[dict[str, object]]] = {}
    for (scene, planner, _), record in zip(jobs, records, strict=True):
        table.setdefault((scene, planner), []).append(record)
    print(f"{'scene':24} {'planner':11} solved  first[s]  cost    samples/s  regions[s] shapes")
    for (scene, planner), runs in table.items():
        label = dict(scenes)[scene]
        solved = [r for r in runs if r["solved"]]
        print(
            f"{label:24} {planner:11} {len(solved)}/{len(runs)}    "
            f"{fmt(median([float(r['first']) for r in solved]), '6.2f')}    "
            f"{fmt(median([float(r['cost']) for r in solved]), '6.2f')}  "
            f"{fmt(median([float(r['samples_per_s']) for r in runs]), '7.0f')}    "
            f"{fmt(median([float(r['regions']) for r in runs if r['regions'] is not None]), '6.2f')}"
            f"     {runs[0]['shapes']}"
        )
    return table


def scale_part(folder: Path) -> bool:
    print("\n## Scale: box scenes (a process each)")
    print("load: load_problem in-process (file, shapes, checker, goal); validate: the command")
    print("in-process after its imports; command: `hsplan validate` as a process (its fixed")
    print("cost, imports included, is the p1_table row)")
    print(f"{'boxes':>7} {'load[s]':>8} {'validate[s]':>12} {'command[s]':>11} {'peak[GB]':>9}")
    ok = True
    for n, scene in (
        (6, "p1_table"),
        *((n, str(box_scene(n, folder))) for n in (1000, 3000, 10000)),
    ):
        record = _validate(scene)
        print(
            f"{n:7d} {float(record['load']):8.2f} {float(record['time']):12.2f} "
            f"{command_time(scene):11.2f} {float(record['peak_gb']):9.2f}"
        )
        if n == 10000:
            ok = record["exit"] == 0 and float(record["load"]) <= 5.0
            ok = ok and float(record["peak_gb"]) <= 1.0
    print(f"verdict: 10,000 boxes load within 5 s and 1 GB: {'MET' if ok else 'NOT MET'}")
    return ok


def maps_part(folder: Path, seeds: int, budget: float, workers: int) -> bool:
    print("\n## Maps: hsplan validate, then planning beside l2_house")
    warehouse = str(warehouse_map(folder))
    scenes = [
        ("m1_office", "m1_office"),
        (warehouse, "w1_warehouse (unseen)"),
        ("l2_house", "l2_house"),
    ]
    ok = True
    for scene, label in scenes[:2]:
        record = _validate(scene)
        met = record["exit"] == 0 and float(record["time"]) <= 10.0
        ok &= met
        print(
            f"validate {label}: {float(record['time']):.2f} s, {float(record['peak_gb']):.2f} GB"
            f" ({'within' if met else 'NOT within'} 10 s)"
        )
    table = _plan_table(scenes, PLANNERS, seeds, budget, workers)
    house = {p: table[("l2_house", p)] for p in PLANNERS}
    house_rate = {p: median([float(r["samples_per_s"]) for r in house[p]]) for p in PLANNERS}
    house_regions = median([float(r["regions"]) for r in house["harmonious"]])
    for scene, label in scenes[:2]:
        for p in PLANNERS:
            runs = table[(scene, p)]
            solved = sum(bool(r["solved"]) for r in runs)
            rate = median([float(r["samples_per_s"]) for r in runs])
            ratio = house_rate[p] / rate if rate and house_rate[p] else float("inf")
            met = solved == len(runs) and ratio <= 2.0
            ok &= met
            print(
                f"verdict {label} {p}: {solved}/{len(runs)} solved, l2_house samples/s "
                f"{ratio:.2f}x this scene's: {'MET' if met else 'NOT MET'}"
            )
        regions = median([float(r["regions"]) for r in table[(scene, "harmonious")]])
        ratio = regions / house_regions if house_regions else float("inf")
        ok &= ratio <= 2.0
        print(
            f"verdict {label} region identification {regions:.2f} s = {ratio:.2f}x "
            f"l2_house's {house_regions:.2f} s: {'MET' if ratio <= 2.0 else 'NOT MET'}"
        )
    return ok


def _same_verdicts(jobs: list[tuple[str, str, int, str]], budget: float, workers: int) -> bool:
    """``coupled`` on (original, variant, seed, label) jobs; True if every pair's verdict
    agrees (solved: the final re-check and the exact check of the waypoints passed)."""
    runs = [(scene, seed) for original, variant, seed, _ in jobs for scene in (original, variant)]
    with ThreadPoolExecutor(workers) as pool:
        records = list(pool.map(lambda j: _plan(j[0], "coupled", j[1], budget), runs))
    ok = True
    print(
        f"{'scene':32} {'seed':>4} {'original':>9} {'variant':>9} {'cost o/v':>13} "
        f"{'samples/s o/v':>14} {'shapes':>7}"
    )
    for k, (_, _, seed, label) in enumerate(jobs):
        a, b = records[2 * k], records[2 * k + 1]
        ok &= bool(a["solved"]) == bool(b["solved"])
        cost = (
            f"{fmt(a['cost'] if a['solved'] else None)}/{fmt(b['cost'] if b['solved'] else None)}"
        )
        rates = f"{float(a['samples_per_s']):.0f}/{float(b['samples_per_s']):.0f}"
        print(
            f"{label:32} {seed:4d} {a['solved']!s:>9} {b['solved']!s:>9} "
            f"{cost:>13} {rates:>14} {b['shapes']:>7}   load {float(b['load']):.2f} s"
        )
    return ok


def clouds_part(folder: Path, seeds: int, budget: float, workers: int) -> bool:
    print("\n## Point clouds: coupled on primitives and on their surface points (2 cm voxels)")
    jobs = []
    for name in ("p2_table_obstacles", "t1_tiago_table"):
        for seed in range(seeds):
            suffix = (".npy", ".ply", ".pcd")[seed % 3]  # a format per seed
            variant = str(cloud_scene(name, folder, suffix))
            jobs.append((name, variant, seed, f"{name} {suffix}"))
    ok = _same_verdicts(jobs, budget, workers)
    print(
        f"verdict: point-cloud scenes plan with the primitives' verdicts: {'MET' if ok else 'NOT MET'}"
    )
    return ok


def meshes_part(folder: Path, seeds: int, budget: float, workers: int) -> bool:
    print("\n## Room meshes: l2_house as one subdivided STL")
    scene, triangles = mesh_scene("l2_house", folder)
    record = _validate(str(scene))
    print(
        f"{triangles:,} triangles: validate {float(record['time']):.2f} s, "
        f"{float(record['peak_gb']):.2f} GB"
    )
    exact = run_isolated(__file__, ["exact", str(scene)])
    print(
        f"fast against exact check on {exact['states']} random states (houses' workspace, "
        f"random arms): {exact['disagreements']} disagreements, {exact['colliding']} colliding"
    )
    loads = record["exit"] == 0 and float(record["time"]) <= 10.0
    ok = loads and exact["disagreements"] == 0
    print(
        f"verdict: a {triangles:,}-triangle house loads in seconds and is checked exactly: "
        f"{'MET' if ok else 'NOT MET'}"
    )
    print("planning on it beside the primitives (a mesh is a surface: no solid-floor filter):")
    jobs = [("l2_house", str(scene), seed, "l2_house mesh") for seed in range(seeds)]
    same = _same_verdicts(jobs, budget, workers)
    print(f"same verdicts as the primitives at {budget:g} s: {'yes' if same else 'NO'}")
    return ok


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--time", type=float, default=30.0)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--parts", nargs="+", default=["scale", "maps", "clouds", "meshes"])
    parser.add_argument("--keep", type=Path, help="Write the generated worlds here.")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        verdicts = {}
        if "scale" in args.parts:
            verdicts["scale"] = scale_part(folder)
        if "maps" in args.parts:
            verdicts["maps"] = maps_part(folder, args.seeds, args.time, args.workers)
        if "clouds" in args.parts:
            verdicts["clouds"] = clouds_part(folder, args.seeds, min(args.time, 10.0), args.workers)
        if "meshes" in args.parts:
            verdicts["meshes"] = meshes_part(folder, args.seeds, args.time, args.workers)
    print(
        "\nverdicts: " + ", ".join(f"{k} {'MET' if v else 'NOT MET'}" for k, v in verdicts.items())
    )


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--worker":
        kind, *rest = sys.argv[2:]
        if kind == "validate":
            validate_worker(rest[0])
        elif kind == "exact":
            exact_worker(rest[0])
        else:
            plan_worker(rest[0], rest[1], int(rest[2]), float(rest[3]))
    else:
        main()
