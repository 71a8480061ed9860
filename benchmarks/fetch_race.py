"""A race against a compiled peer: hsplan against fetch-planning (OMPL + VAMP) on a Fetch.

The peer is the ``fetch-planning`` wheel on PyPI: OMPL's planners over VAMP's SIMD sphere
checks of a whole-body Fetch, all in C++ (its base is Reeds-Shepp, turning radius 0.2 m,
reverse allowed; its world is a point cloud). hsplan plans the same robot made by ``hsplan
robots init`` from the URDF and SRDF the wheel ships, its base differential. Both get the
same start and goal configuration (base x, y, theta and the seven arm joints, the torso locked
at hsplan's value), the same base bounds and:

* ``doorway``: a wall across the room with a 0.9 m door; the arm starts tucked (the peer's
  home posture) and ends reaching forward on the other side;
* ``corridor``: a 0.75 m wide, 2 m long corridor between 1.5 m walls; the arm starts and ends
  stretched out (1.16 m footprint radius), so it must fold to pass (a narrow passage).

World: the boxes for hsplan; the same boxes as surface points 2 cm apart for the peer (its
point radius is 1 cm); and hsplan on those points too (a 2 cm voxel cloud). Each run is a
process of its own on one core. Figures: first-path time (hsplan's ``initial_solution_time``,
regions included; the peer's ``planning_time_ns``, its simplification included) as medians
over seeds with solved counts, the setup each needs before planning (hsplan: loading the
problem; the peer: building its point structure), and whether each path passes hsplan's
exact mesh check (states every 1 cm along the path; the peer checks spheres, not meshes), and
its length in hsplan's metric (both simplified, each by its own simplifier). The peer's OMPL
is linked into its extension and seeds itself: its runs are not repeatable.

Needs the optional peer: ``.venv/bin/pip install '.[race]'`` (fetch-planning, Linux,
CPython 3.11). Run: ``.venv/bin/python benchmarks/fetch_race.py --seeds 5 --time 20``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import exact_free, fmt, median, ratio, run_isolated
from worlds import surface_points, write_points

ARM = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "upperarm_roll_joint",
    "elbow_flex_joint",
    "forearm_roll_joint",
    "wrist_flex_joint",
    "wrist_roll_joint",
]
#: The peer's home arm (tucked) and two reaching arms.
TUCKED = [1.32, 1.40, -0.20, 1.72, 0.0, 1.66, 0.0]
REACH = [0.0, -0.5, 0.0, 0.8, 0.0, 0.5, 0.0]  # the hand 0.98 m ahead, 0.64 m high
STRETCHED = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

#: Half the rooms' width [m]: the walls run from the room's sides to the opening.
ROOM_HALF_WIDTH = 2.0


def walls(length: float, opening: float, height: float) -> list[dict[str, object]]:
    """Two walls across the room at x = 0, ``length`` deep along x, leaving an ``opening``
    [m] wide around y = 0."""
    side = ROOM_HALF_WIDTH - opening / 2
    middle = (ROOM_HALF_WIDTH + opening / 2) / 2
    return [
        {
            "name": f"wall_{name}",
            "type": "box",
            "size": [length, side, height],
            "position": [0.0, sign * middle, height / 2],
        }
        for name, sign in (("south", -1.0), ("north", 1.0))
    ]


SCENES: dict[str, dict[str, object]] = {
    "doorway": {
        "workspace": {"x": [-3.0, 3.0], "y": [-ROOM_HALF_WIDTH, ROOM_HALF_WIDTH]},
        "obstacles": [
            *walls(length=0.1, opening=0.9, height=2.0),
            {"name": "shelf", "type": "box", "size": [0.4, 1.0, 0.8], "position": [2.9, 0.8, 0.4]},
        ],
        "start": [-1.5, -0.8, 0.0, *TUCKED],
        "goal": [1.6, 0.8, 0.0, *REACH],
    },
    "corridor": {
        "workspace": {"x": [-3.4, 3.4], "y": [-ROOM_HALF_WIDTH, ROOM_HALF_WIDTH]},
        "obstacles": walls(length=2.0, opening=0.75, height=1.5),
        "start": [-2.6, 0.0, 0.0, *STRETCHED],
        "goal": [2.6, 0.3, 0.0, *STRETCHED],
    },
}
HSPLAN_PLANNERS = ["harmonious", "coupled"]
PEER_PLANNER = "rrtc"  # the wheel's default: RRT-Connect, simplified
#: Spacing of the surface points [m]: the peer inflates each by 1 cm, so 2 cm leaves no gap
#: a Fetch sphere (several cm) slips through, at a quarter of the points of 1 cm.
POINT_STEP = 0.02


def peer_files() -> Path:
    """The wheel's Fetch resources (URDF, SRDF, meshes)."""
    import fetch_planning

    return Path(fetch_planning.__file__).parent / "resources" / "robot" / "fetch"


def setup(folder: Path) -> dict[str, object]:
    """Robot config, scenes (boxes and points) and point files in ``folder``."""
    import subprocess

    from hsplan.config.loading import load_robot_config
    from hsplan.robot.model import RobotModel

    files = peer_files()
    config_file = folder / "fetch.yaml"
    started = time.perf_counter()
    subprocess.run(
        [
            sys.executable,
            "-m",
            "hsplan",
            "robots",
            "init",
            "--urdf",
            str(files / "fetch.urdf"),
            "--srdf",
            str(files / "fetch.srdf"),
            "--arm-joints",
            ",".join(ARM),
            "--end-effector",
            "gripper_link",
            "--drive",
            "differential",
            "--name",
            "fetch_race",
            "--out",
            str(config_file),
            "--force",
        ],
        check=True,
        capture_output=True,
    )
    init_seconds = time.perf_counter() - started
    config, path = load_robot_config(str(config_file))
    robot = RobotModel(config, path)
    torso = float(config.locked_joints.get("torso_lift_joint", 0.0))
    out: dict[str, object] = {"init_seconds": init_seconds, "torso": torso, "scenes": {}}
    import pinocchio as pin

    for name, spec in SCENES.items():
        goal = np.asarray(spec["goal"], dtype=float)
        pose = robot.ee_pose(goal)
        x, y, z, w = pin.Quaternion(pose[:3, :3]).coeffs().tolist()
        scene = {
            "name": f"race_{name}",
            "description": f"benchmarks/fetch_race.py: the {name}",
            "robot": str(config_file),
            "workspace": spec["workspace"],
            "obstacles": spec["obstacles"],
            "start": {"base": list(spec["start"])[:3], "arm": list(spec["start"])[3:]},
            "predefined_posture": "tucked",  # hsplan robots init's
            "goal": {
                "position": pose[:3, 3].tolist(),
                "orientation": {"quaternion": [w, x, y, z]},
                "configuration": goal.tolist(),
            },
        }
        boxes = folder / f"{name}-boxes.yaml"
        boxes.write_text(yaml.safe_dump(scene, sort_keys=False))
        points = surface_points(boxes, step=POINT_STEP)
        write_points(points, folder / f"{name}-points.npy")
        cloud = dict(scene, name=f"race_{name}_points")
        cloud["obstacles"] = [
            {"name": "scan", "type": "point_cloud", "file": f"{name}-points.npy",
             "resolution": 0.02}
        ]  # fmt: skip
        (folder / f"{name}-points.yaml").write_text(yaml.safe_dump(cloud, sort_keys=False))
        out["scenes"][name] = {"points": len(points)}  # type: ignore[index]
    return out


def hsplan_worker(
    folder: str, scene: str, world: str, planner: str, seed: int, limit: float
) -> None:
    """One hsplan run: first path, re-checked."""
    import hsplan
    from hsplan.planning import Budget, plan
    from hsplan.problem import load_problem

    started = time.perf_counter()
    problem = load_problem(Path(folder) / f"{scene}-{world}.yaml", seed=0)
    setup_seconds = time.perf_counter() - started
    result = plan(problem, planner, Budget(time=limit, first=True), seed)
    solved = result.status.value == "SUCCESS"
    waypoints = result.path.waypoints if result.path is not None else []
    # The exact check against the boxes, whichever world the planner saw.
    boxes = load_problem(Path(folder) / f"{scene}-boxes.yaml", seed=0)
    record = {
        "package": hsplan.__file__,
        "solved": solved,
        "first": result.initial_solution_time if solved else None,
        "setup": setup_seconds,
        "raw_cost": result.raw_cost,
        "simplified_cost": result.final_cost,
        "exact_ok": bool(exact_free(boxes, waypoints, 0.01)) if solved else None,
        "length": _length(boxes, waypoints) if solved else None,
    }
    print(json.dumps(record), flush=True)


def _length(problem: object, waypoints: list[list[float]]) -> float:
    """A path's length in hsplan's metric (Eq. 3's weights; angles wrapped): the one measure
    of both planners' paths (the peer's own cost is its Reeds-Shepp length)."""
    from hsplan.robot.metric import path_length

    robot = problem.robot  # type: ignore[attr-defined]
    return path_length(np.asarray(waypoints, dtype=float), robot.weights, robot.wraps)


def peer_worker(folder: str, scene: str, seed: int, limit: float, torso: float) -> None:
    """One fetch-planning run (RRT-Connect; ``seed`` only names the run: the peer seeds
    itself), re-checked by hsplan."""
    from fetch_planning.fetch import HOME_JOINTS
    from fetch_planning.planning import create_planner
    from fetch_planning.types import PlannerConfig

    from hsplan.problem import load_problem

    spec = SCENES[scene]
    base_config = np.array(HOME_JOINTS, dtype=float)
    base_config[3] = torso
    bounds = spec["workspace"]
    config = PlannerConfig(
        planner_name=PEER_PLANNER,
        time_limit=limit,
        joint_limits={"base_x_joint": tuple(bounds["x"]), "base_y_joint": tuple(bounds["y"])},  # type: ignore[index]
    )
    points = np.load(Path(folder) / f"{scene}-points.npy").astype(np.float32)
    started = time.perf_counter()
    planner = create_planner(
        "fetch_base_arm", config=config, pointcloud=points, base_config=base_config
    )
    setup_seconds = time.perf_counter() - started
    start = np.asarray(spec["start"], dtype=float)
    goal = np.asarray(spec["goal"], dtype=float)
    started = time.perf_counter()
    result = planner.plan(start, goal)
    wall = time.perf_counter() - started
    solved = result.status.value == "success"
    record: dict[str, object] = {
        "solved": solved,
        "status": result.status.value,
        "first": result.planning_time_ns / 1e9 if solved else None,
        "wall": wall,
        "setup": setup_seconds,
        "simplified_cost": float(result.path_cost) if solved else None,
    }
    if solved:
        boxes = load_problem(Path(folder) / f"{scene}-boxes.yaml", seed=0)
        record["exact_ok"] = bool(exact_free(boxes, np.asarray(result.path).tolist(), 0.01))
        record["length"] = _length(boxes, np.asarray(result.path).tolist())
        record["waypoints"] = len(result.path)
    print(json.dumps(record), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worker", nargs="+")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--time", type=float, default=20.0)
    parser.add_argument("--scenes", default=",".join(SCENES))
    args = parser.parse_args()
    if args.worker:
        kind, folder, scene, *rest = args.worker
        if kind == "hsplan":
            world, planner, seed, limit = rest
            hsplan_worker(folder, scene, world, planner, int(seed), float(limit))
        else:
            seed, limit, torso = rest
            peer_worker(folder, scene, int(seed), float(limit), float(torso))
        return
    try:
        peer_files()
    except ImportError:
        sys.exit("fetch_race: the peer is not installed: .venv/bin/pip install '.[race]'")
    script = str(Path(__file__).resolve())
    with tempfile.TemporaryDirectory(prefix="fetch-race-") as tmp:
        folder = Path(tmp)
        made = setup(folder)
        print(
            f"fetch config by `hsplan robots init` in {made['init_seconds']:.1f} s; torso "
            f"locked at {made['torso']}; points: {made['scenes']}"
        )
        verdicts = []
        for scene in args.scenes.split(","):
            rows: dict[str, list[dict[str, object]]] = {}
            for seed in range(args.seeds):
                key = "fetch-planning rrtc (points)"
                rows.setdefault(key, []).append(
                    run_isolated(
                        script, ["peer", tmp, scene, str(seed), str(args.time), str(made["torso"])]
                    )
                )
                for planner in HSPLAN_PLANNERS:
                    for world in ("boxes", "points"):
                        rows.setdefault(f"hsplan {planner} ({world})", []).append(
                            run_isolated(
                                script,
                                ["hsplan", tmp, scene, world, planner, str(seed), str(args.time)],
                            )
                        )
            verdicts += report(scene, rows, args.seeds)
        print()
        for line in verdicts:
            print(line)


def report(scene: str, rows: dict[str, list[dict[str, object]]], seeds: int) -> list[str]:
    """The scene's table and its verdicts (hsplan's median first path at most the peer's)."""
    print(f"\n{scene}: median over {seeds} seeds (unsolved runs count as the time limit)")
    print(
        f"{'planner':34s} {'solved':>6s} {'first [s]':>10s} {'setup [s]':>10s} "
        f"{'length':>7s} {'exact ok':>9s}"
    )
    firsts: dict[str, float | None] = {}
    for name, runs in rows.items():
        solved = [r for r in runs if r["solved"]]
        times = [float(r["first"]) if r["solved"] else math.inf for r in runs]  # type: ignore[arg-type]
        middle = median(times)
        firsts[name] = middle if middle is not None and math.isfinite(middle) else None
        exact = [r["exact_ok"] for r in solved]
        print(
            f"{name:34s} {len(solved):>3d}/{len(runs):<2d} {fmt(firsts[name], '.3f'):>10s} "
            f"{fmt(median([float(r['setup']) for r in runs]), '.2f'):>10s} "  # type: ignore[arg-type]
            f"{fmt(median([float(r['length']) for r in solved]), '.2f'):>7s} "  # type: ignore[arg-type]
            f"{sum(bool(e) for e in exact):>5d}/{len(exact):<3d}"
        )
    peer = firsts["fetch-planning rrtc (points)"]
    lines = []
    for name, first in firsts.items():
        if name.startswith("hsplan"):
            r = ratio(first, peer)
            if peer is None:
                verdict = "MET (the peer's median is unsolved)" if first is not None else "neither"
            elif first is None:
                verdict = "NOT MET (hsplan's median is unsolved)"
            else:
                verdict = "MET" if first <= peer else "NOT MET"
            lines.append(f"{scene}: {name} first path / peer's = {fmt(r)}: {verdict}")
    return lines


if __name__ == "__main__":
    main()
