"""The limits hsplan puts on its input: beyond them a number is a typo, not a plan.

One place for every bound that keeps memory and time finite, used by the config models, the
planner parameters and the CLI's option ranges (which ``--help`` shows).
"""

from __future__ import annotations

#: Largest magnitude of any coordinate or length [m] and of any angle [rad] in a file: a scene
#: is at most a large building, and larger numbers (1e300) overflow grids and bounds.
MAX_MAGNITUDE = 1.0e4
#: Longest planning budget [s] (a week).
MAX_TIME = 604_800.0
#: Largest sample cap of a run.
MAX_SAMPLES = 1_000_000_000
#: Largest seed (numpy's generators take any non-negative integer; results store it as JSON).
MAX_SEED = 2**63 - 1
#: Most trials of a bench entry, and most local bench workers.
MAX_TRIALS = 100_000
MAX_WORKERS = 1024
#: Most arm samples of a reachability map.
MAX_REACH_SAMPLES = 100_000_000
#: Largest scene, robot, planner or bench file read [bytes].
MAX_FILE_BYTES = 10 * 2**20
#: Deepest nesting of lists and mappings in a YAML file, and most nodes after expanding its
#: aliases (a file of a few kB can otherwise expand to billions: "billion laughs").
MAX_YAML_DEPTH = 64
MAX_YAML_NODES = 1_000_000
#: Most obstacles in a scene (the bundled house has 54). Loading grows faster than linearly
#: with them (1,000 small boxes: 3 s and 0.85 GB; 3,000: 28 s and 2.5 GB), so many more
#: would exhaust a workstation.
MAX_OBSTACLES = 100_000
#: Alternative poses of one goal, and steps of one task.
MAX_ALTERNATIVES = 64
MAX_TASK_STEPS = 32
#: A roadmap file (--roadmap): its size and vertices.
MAX_ROADMAP_BYTES = 2 * 2**30
MAX_ROADMAP_VERTICES = 5_000_000
#: The largest roadmap file a run writes unless told otherwise (--roadmap-max-mb) [MiB]: a
#: 10 s run in l2_house is about 27 MiB, written in about 0.1 s.
DEFAULT_ROADMAP_MAX_MB = 512.0
#: Most cells of any grid built over the workspace (regions, floor, GVG).
MAX_GRID_CELLS = 50_000_000


def check_grid(shape: tuple[int, ...], what: str, hint: str) -> None:
    """Refuse a grid of more than MAX_GRID_CELLS cells with a :class:`ProblemError` naming
    it and what to change (``hint``), before anything is allocated."""
    from hsplan.errors import ProblemError

    cells = 1
    for n in shape:
        cells *= int(n)
    if cells > MAX_GRID_CELLS:
        dims = " x ".join(str(int(n)) for n in shape)
        raise ProblemError(
            f"the {what} would have {dims} = {cells:.3g} cells, more than the limit of "
            f"{MAX_GRID_CELLS:.0e}; {hint}"
        )


#: Highest sampling rate of a trajectory [Hz], and most samples in one: a longer motion is
#: sampled at a lower rate (said in the result's message). 100,000 samples of a 10-dof robot
#: are ~60 MB of result JSON.
MAX_RATE = 1_000.0
MAX_TRAJECTORY_SAMPLES = 100_000
#: Largest result JSON file read (`replay`, `export`) [bytes]: it may carry a trajectory.
MAX_RESULT_BYTES = 128 * 2**20

#: Most cells of an occupancy map image (5,000 x 5,000: a 250 m square building at 5 cm).
MAX_MAP_CELLS = 25_000_000
#: Most points of a point-cloud file, and largest map image, point-cloud or mesh file read
#: [bytes] (10 million points of three doubles are 240 MB).
MAX_POINTS = 10_000_000
MAX_WORLD_FILE_BYTES = 1024 * 2**20

#: Largest MoveIt ``.scene`` text file read [bytes] (a text mesh costs about 30 bytes a
#: vertex), and most vertices, or triangles, of one of its meshes: beyond them a count is a
#: typo, refused before anything is allocated.
MAX_SCENE_TEXT_BYTES = 64 * 2**20
MAX_SCENE_MESH_ELEMENTS = 2_000_000
