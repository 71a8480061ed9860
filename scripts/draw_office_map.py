"""Draw the bundled office floor map (scenes/maps/office.pgm + office.yaml), as ROS
map_server writes maps: 5 cm cells, free 254, occupied 0, unknown 205.

A 30 m x 15 m floor: a 2 m corridor east-west through the middle, five offices south of it
and four north, 1 m doors, square pillars along the corridor, a store room left unscanned
(unknown), and a scan's ragged wall faces (cells added or missing at random along the
walls, seeded). The scene scenes/m1_office.yaml puts furniture and a target on it.

    .venv/bin/python scripts/draw_office_map.py [--out scenes/maps]
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np

from hsplan.io import write_atomic

RES = 0.05
WIDTH, HEIGHT = 30.0, 15.0
FREE, OCCUPIED, UNKNOWN = 254, 0, 205


def cells(value: float) -> int:
    return round(value / RES)


def draw(seed: int = 0) -> np.ndarray:
    """The map as an (nx, ny) array of pixel values, indexed [x cell, y cell] from the
    lower-left corner."""
    nx, ny = cells(WIDTH), cells(HEIGHT)
    grid = np.full((nx, ny), FREE, dtype=np.uint8)

    def wall(x0: float, y0: float, x1: float, y1: float, value: int = OCCUPIED) -> None:
        grid[cells(x0) : cells(x1), cells(y0) : cells(y1)] = value

    t = 0.1  # wall thickness [m]
    # Exterior walls.
    wall(0, 0, WIDTH, t)
    wall(0, HEIGHT - t, WIDTH, HEIGHT)
    wall(0, 0, t, HEIGHT)
    wall(WIDTH - t, 0, WIDTH, HEIGHT)
    # Corridor walls at y = 6.4 .. 6.5 and 8.5 .. 8.6, with a 1 m door into every room.
    south, north = (0.0, 6.0, 12.0, 18.0, 24.0, 30.0), (0.0, 7.5, 15.0, 22.5, 30.0)
    for lo_y, rooms in ((6.4, south), (8.5, north)):
        doors = [0.5 * (a + b) for a, b in itertools.pairwise(rooms)]
        edges = [0.0] + [d + s for d in doors for s in (-0.5, 0.5)] + [WIDTH]
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            wall(a, lo_y, b, lo_y + t)
    # Partitions between the rooms.
    for x in south[1:-1]:
        wall(x - 0.05, 0, x + 0.05, 6.5)
    for x in north[1:-1]:
        wall(x - 0.05, 8.5, x + 0.05, HEIGHT)
    # Pillars (0.3 m square) along the corridor's walls, between the doors.
    for x in (6.0, 13.0, 17.0, 23.5, 29.0):  # clear of the doors
        wall(x - 0.15, 6.5, x + 0.15, 6.8)
        wall(x - 0.15, 8.2, x + 0.15, 8.5)
    # A store room in the north-west office, never scanned: unknown.
    wall(0.1, 12.5, 2.6, 14.9, UNKNOWN)
    # A scan's ragged wall faces: free cells next to a wall become occupied at random, and
    # wall-face cells go missing (never through the wall: the inner cell stays).
    rng = np.random.default_rng(seed)
    occupied = grid == OCCUPIED
    face = np.zeros_like(occupied)
    face[1:] |= occupied[:-1]
    face[:-1] |= occupied[1:]
    face[:, 1:] |= occupied[:, :-1]
    face[:, :-1] |= occupied[:, 1:]
    bumps = face & (grid == FREE) & (rng.random(grid.shape) < 0.04)
    grid[bumps] = OCCUPIED
    return grid


def write(folder: Path, seed: int = 0) -> tuple[Path, int]:
    """Write office.pgm and office.yaml into ``folder``; returns the YAML and the number of
    occupied cells."""
    grid = draw(seed)
    image = np.ascontiguousarray(grid.T[::-1])  # rows from the top (max y), columns x
    folder.mkdir(parents=True, exist_ok=True)
    header = "P5\n# hsplan office floor, drawn by scripts/draw_office_map.py\n"
    header += f"{image.shape[1]} {image.shape[0]}\n255\n"
    write_atomic(folder / "office.pgm", header.encode() + image.tobytes())
    yaml_path = folder / "office.yaml"
    write_atomic(
        yaml_path,
        "# A 30 m x 15 m office floor as ROS map_server reads it (drawn by\n"
        "# scripts/draw_office_map.py). Origin: the map's lower-left corner in the world.\n"
        "image: office.pgm\n"
        f"resolution: {RES}\n"
        f"origin: [{-WIDTH / 2}, {-HEIGHT / 2}, 0.0]\n"
        "negate: 0\n"
        "occupied_thresh: 0.65\n"
        "free_thresh: 0.196\n"
        "mode: trinary\n",
    )
    return yaml_path, int((grid == OCCUPIED).sum())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).parents[1] / "scenes" / "maps")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    path, occupied = write(args.out, args.seed)
    print(f"wrote {path} and its image: {occupied} occupied cells")


if __name__ == "__main__":
    main()
