"""The floor occupancy grid and its generalized Voronoi graph (Sec. IV-A, narrow passages)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy import ndimage

from hsplan.config.scene import BoxObstacle, CylinderObstacle, SphereObstacle
from hsplan.regions.gvg import FloorGrid, Voronoi, generalized_voronoi, occupancy_grid
from hsplan.world.shapes import Shape, build_shape

RES = 0.05


def box(
    name: str,
    size: tuple[float, float, float],
    position: tuple[float, float, float],
    rpy: tuple[float, float, float] | None = None,
) -> Shape:
    return build_shape(BoxObstacle(name=name, type="box", size=size, position=position, rpy=rpy))


def neighbour_pairs(cells: np.ndarray) -> set[tuple[int, int]]:
    """The links of the GVG graph, recomputed from the cells alone."""
    where = {tuple(c): k for k, c in enumerate(cells.tolist())}
    pairs = set()
    for k, (i, j) in enumerate(cells.tolist()):
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                n = where.get((i + di, j + dj))
                if n is None or n == k:
                    continue
                if di and dj and ((i + di, j) in where or (i, j + dj) in where):
                    continue  # a diagonal with a corner cell: two 4-steps
                pairs.add((min(k, n), max(k, n)))
    return pairs


def check_graph(voronoi: Voronoi, grid: FloorGrid) -> None:
    """Edges are neighbour chains covering every link once; vertices are the cells of degree != 2."""
    cells = voronoi.cells
    m = len(cells)
    assert cells.shape == (m, 2) and voronoi.points.shape == (m, 2)
    assert voronoi.clearance.shape == (m,)
    assert not grid.occupied[cells[:, 0], cells[:, 1]].any()
    np.testing.assert_allclose(voronoi.points, grid.world(cells))
    pairs = neighbour_pairs(cells)
    degree = np.zeros(m, dtype=int)
    for a, b in pairs:
        degree[a] += 1
        degree[b] += 1
    assert set(voronoi.vertices.tolist()) == set(np.flatnonzero(degree != 2).tolist())
    is_vertex = np.zeros(m, dtype=bool)
    is_vertex[voronoi.vertices] = True
    seen: list[tuple[int, int]] = []
    covered = np.zeros(m, dtype=bool)
    for edge in voronoi.edges:
        assert edge.ndim == 1 and edge.dtype.kind == "i" and len(edge) >= 1
        covered[edge] = True
        if len(edge) == 1:
            assert degree[edge[0]] == 0
            continue
        steps = np.abs(np.diff(cells[edge], axis=0)).max(axis=1)
        assert (steps == 1).all(), "consecutive cells are 8-adjacent"
        seen += [(min(a, b), max(a, b)) for a, b in itertools.pairwise(edge.tolist())]
        assert not is_vertex[edge[1:-1]].any(), "vertices only at the ends"
        if not is_vertex[edge[0]]:  # a loop without vertices
            assert edge[0] == edge[-1] and not is_vertex[edge].any()
        else:
            assert is_vertex[edge[-1]]
    assert covered.all(), "edges cover every cell"
    assert len(seen) == len(set(seen)) and set(seen) == pairs, "every link in exactly one edge"


@pytest.mark.parametrize(("width", "offset"), [(0.6, 0.0), (0.65, 0.0), (0.6, 0.013)])
def test_corridor_centre_line(width: float, offset: float) -> None:
    """Two long boxes leave a straight corridor: the GVG inside is its centre line."""
    lower = 1.2 + offset
    upper = lower + width
    shapes = [
        box("south", (3.0, 0.7, 1.0), (2.0, lower - 0.35, 0.5)),
        box("north", (3.0, 0.7, 1.0), (2.0, upper + 0.35, 0.5)),
    ]
    grid = occupancy_grid(shapes, (0.0, 4.0), (0.0, 3.0), RES, (0.0, 0.5))
    voronoi = generalized_voronoi(grid)
    check_graph(voronoi, grid)
    centre = 0.5 * (lower + upper)
    x, y = voronoi.points.T
    middle = (x > 1.0) & (x < 3.0)
    inside = middle & (y > lower) & (y < upper)
    assert inside.sum() > 0
    # Every GVG point in the corridor's middle stretch is on the centre line (within a cell)...
    assert np.abs(y[inside] - centre).max() <= RES
    # ... which is covered along its length, one cell wide: one GVG cell per column.
    columns = voronoi.cells[inside, 0]
    column_x = grid.centers()[:, 0, 0]
    expected = np.flatnonzero((column_x > 1.0) & (column_x < 3.0))
    assert sorted(columns.tolist()) == expected.tolist()
    # The clearance there is half the corridor width.
    assert np.abs(voronoi.clearance[inside] - 0.5 * width).max() <= RES


def test_loop_around_single_box() -> None:
    """A box in a room: the GVG surrounds it, far from it and from the walls."""
    shapes = [box("table", (1.0, 0.8, 0.7), (2.0, 1.5, 0.35), rpy=(0.0, 0.0, 0.3))]
    grid = occupancy_grid(shapes, (0.0, 4.0), (0.0, 3.0), RES, (0.0, 1.0))
    voronoi = generalized_voronoi(grid)
    check_graph(voronoi, grid)
    ridge = np.zeros(grid.shape, dtype=bool)
    ridge[voronoi.cells[:, 0], voronoi.cells[:, 1]] = True
    # The ridge separates the box from the room border (4-connected complement).
    parts, _ = ndimage.label(~ridge)
    box_part = parts[grid.cell_of(np.array([2.0, 1.5]))[0], grid.cell_of(np.array([2.0, 1.5]))[1]]
    border = np.concatenate([parts[0], parts[-1], parts[:, 0], parts[:, -1]])
    assert box_part not in set(border.tolist())
    # The graph has a cycle: links - cells + components >= 1.
    links = sum(len(e) - 1 for e in voronoi.edges)
    _, components = ndimage.label(ridge, structure=np.ones((3, 3)))
    assert links - len(voronoi.cells) + components >= 1
    # The loop part (clearance above the corner spurs) stays away from box and walls.
    loop = voronoi.clearance > 0.3
    assert loop.sum() > 100


def test_min_clearance_drops_cells() -> None:
    shapes = [box("table", (1.0, 0.8, 0.7), (2.0, 1.5, 0.35))]
    grid = occupancy_grid(shapes, (0.0, 4.0), (0.0, 3.0), RES, (0.0, 1.0))
    full = generalized_voronoi(grid)
    pruned = generalized_voronoi(grid, min_clearance=0.3)
    check_graph(pruned, grid)
    assert len(pruned.cells) < len(full.cells)
    assert (pruned.clearance >= 0.3).all()
    kept = {tuple(c) for c in full.cells[full.clearance >= 0.3].tolist()}
    assert {tuple(c) for c in pruned.cells.tolist()} == kept


def test_graph_invariants_cluttered_room() -> None:
    """Rotated boxes, cylinders and spheres: the graph is well formed and deterministic."""
    rng = np.random.default_rng(3)
    shapes = [
        box(
            f"b{k}",
            tuple(rng.uniform(0.2, 0.9, 3)),
            (*rng.uniform(0.3, 4.7, 2), 0.3),
            rpy=(0.0, 0.0, float(rng.uniform(-np.pi, np.pi))),
        )
        for k in range(8)
    ]
    shapes += [
        build_shape(
            CylinderObstacle(
                name=f"c{k}",
                type="cylinder",
                radius=0.2,
                length=1.0,
                position=(*rng.uniform(0.3, 4.7, 2), 0.5),
            )
        )
        for k in range(3)
    ]
    shapes.append(
        build_shape(SphereObstacle(name="s", type="sphere", radius=0.3, position=(2.5, 2.5, 0.2)))
    )
    grid = occupancy_grid(shapes, (0.0, 5.0), (0.0, 4.0), RES, (0.0, 0.6))
    voronoi = generalized_voronoi(grid)
    check_graph(voronoi, grid)
    assert len(voronoi.vertices) > 4 and (voronoi.clearance > 0).all()
    again = generalized_voronoi(grid)
    np.testing.assert_array_equal(again.cells, voronoi.cells)
    assert all(np.array_equal(a, b) for a, b in zip(again.edges, voronoi.edges, strict=True))


def test_empty_room() -> None:
    grid = occupancy_grid([], (0.0, 2.0), (0.0, 1.0), 0.1, (0.0, 1.0))
    assert grid.shape == (20, 10) and not grid.occupied.any()
    voronoi = generalized_voronoi(grid)
    check_graph(voronoi, grid)
    # The ridge between the two long walls runs along y = 0.5 (lower side of the tie).
    mid = (voronoi.points[:, 0] > 0.6) & (voronoi.points[:, 0] < 1.4)
    np.testing.assert_allclose(voronoi.points[mid, 1], 0.45)


# --------------------------------------------------------------------------------------------
# Occupancy


def test_grid_helpers() -> None:
    grid = occupancy_grid([], (-1.0, 1.0), (0.5, 1.5), 0.1, (0.0, 1.0))
    assert grid.shape == (20, 10) and (grid.x0, grid.y0) == (-1.0, 0.5)
    centers = grid.centers()
    assert centers.shape == (20, 10, 2)
    np.testing.assert_allclose(centers[0, 0], (-0.95, 0.55))
    np.testing.assert_allclose(centers[3, 4], grid.world(np.array([3, 4])))
    np.testing.assert_array_equal(grid.cell_of(centers), np.indices((20, 10)).transpose(1, 2, 0))
    np.testing.assert_array_equal(grid.cell_of(np.array([[5.0, -5.0]])), [[19, 0]])


def test_box_outside_slab_is_not_rasterised() -> None:
    shelf = [box("shelf", (1.0, 1.0, 0.2), (1.0, 1.0, 1.5))]
    below = occupancy_grid(shelf, (0.0, 2.0), (0.0, 2.0), RES, (0.0, 1.2))
    assert not below.occupied.any()
    through = occupancy_grid(shelf, (0.0, 2.0), (0.0, 2.0), RES, (0.0, 1.45))
    assert through.occupied.sum() == 20 * 20  # aligned on the grid: exactly its 20 x 20 cells


def _local_distance(
    grid: FloorGrid, center: np.ndarray, yaw: float, half: np.ndarray
) -> np.ndarray:
    """Distance (nx, ny) of each cell centre to a yawed rectangle [m] (0 inside)."""
    c, s = np.cos(yaw), np.sin(yaw)
    d = grid.centers() - center
    local = np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)
    return np.linalg.norm(np.maximum(np.abs(local) - half, 0.0), axis=-1)


def test_rotated_box_footprint() -> None:
    yaw = 0.6
    shapes = [box("crate", (1.2, 0.4, 0.5), (1.0, 1.0, 0.25), rpy=(0.0, 0.0, yaw))]
    grid = occupancy_grid(shapes, (0.0, 2.0), (0.0, 2.0), RES, (0.0, 0.3))
    distance = _local_distance(grid, np.array([1.0, 1.0]), yaw, np.array([0.6, 0.2]))
    assert grid.occupied[distance == 0.0].all()
    assert not grid.occupied[distance > RES / np.sqrt(2.0)].any()


def test_tilted_box_is_clipped_by_the_slab() -> None:
    """A bar pitched 45 degrees: only its part inside the slab is rasterised."""
    shapes = [box("bar", (2.0, 0.2, 0.2), (2.0, 1.0, 1.0), rpy=(0.0, np.pi / 4, 0.0))]
    grid = occupancy_grid(shapes, (0.0, 4.0), (0.0, 2.0), 0.01, (0.9, 1.1))
    xs = grid.centers()[..., 0][grid.occupied]
    # x - 2 = (a + w) / sqrt 2 with |w - a| <= 0.1 sqrt 2, |w| <= 0.1: |x - 2| <= 0.2414.
    extent = 0.1 + 0.1 * np.sqrt(2.0)
    assert xs.min() == pytest.approx(2.0 - extent, abs=0.01)
    assert xs.max() == pytest.approx(2.0 + extent, abs=0.01)
    whole = occupancy_grid(shapes, (0.0, 4.0), (0.0, 2.0), 0.01, (0.0, 2.0))
    assert grid.centers()[..., 0][whole.occupied].min() == pytest.approx(
        2.0 - 1.1 / np.sqrt(2.0), abs=0.01
    )


def _disc_check(grid: FloorGrid, center: tuple[float, float], radius: float) -> None:
    distance = np.linalg.norm(grid.centers() - np.array(center), axis=-1)
    assert grid.occupied[distance <= radius].all()
    assert not grid.occupied[distance > radius + RES / np.sqrt(2.0)].any()


def test_sphere_and_cylinder_footprints_are_discs() -> None:
    sphere = build_shape(
        SphereObstacle(name="ball", type="sphere", radius=0.5, position=(1.0, 1.0, 0.5))
    )
    grid = occupancy_grid([sphere], (0.0, 2.0), (0.0, 2.0), RES, (0.0, 0.3))
    _disc_check(grid, (1.0, 1.0), np.sqrt(0.5**2 - 0.2**2))  # the section at z = 0.3
    assert not occupancy_grid([sphere], (0.0, 2.0), (0.0, 2.0), RES, (1.01, 2.0)).occupied.any()
    post = build_shape(
        CylinderObstacle(
            name="post", type="cylinder", radius=0.3, length=1.0, position=(0.7, 1.2, 0.5)
        )
    )
    grid = occupancy_grid([post], (0.0, 2.0), (0.0, 2.0), RES, (0.2, 0.4))
    _disc_check(grid, (0.7, 1.2), 0.3)
    assert not occupancy_grid([post], (0.0, 2.0), (0.0, 2.0), RES, (1.1, 2.0)).occupied.any()


def test_lying_cylinder_footprint_is_conservative() -> None:
    log = build_shape(
        CylinderObstacle(
            name="log",
            type="cylinder",
            radius=0.2,
            length=1.2,
            position=(1.0, 1.0, 0.2),
            rpy=(np.pi / 2, 0.0, 0.0),
        )
    )
    grid = occupancy_grid([log], (0.0, 2.0), (0.0, 2.0), RES, (0.0, 0.5))
    distance = _local_distance(grid, np.array([1.0, 1.0]), 0.0, np.array([0.2, 0.6]))
    assert grid.occupied[distance == 0.0].all()
    assert not grid.occupied[distance > 0.02 + RES / np.sqrt(2.0)].any()


def test_bad_arguments() -> None:
    with pytest.raises(ValueError):
        occupancy_grid([], (0.0, 1.0), (0.0, 1.0), 0.0, (0.0, 1.0))
    with pytest.raises(ValueError):
        occupancy_grid([], (1.0, 0.0), (0.0, 1.0), 0.1, (0.0, 1.0))
    with pytest.raises(ValueError):
        occupancy_grid([], (0.0, 1.0), (0.0, 1.0), 0.1, (1.0, 0.0))
