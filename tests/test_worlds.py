"""Real worlds: occupancy maps as merged boxes, point clouds as octree chunks, large meshes
as chunks, and the checker's scaling (sparse reach grid, obstacles outside pinocchio).

Each representation is checked against a plain one with the same solid: the verdicts of the
fast and the exact check must be the ones of the plain scene, state by state.
"""

from __future__ import annotations

from pathlib import Path

import coal
import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from hsplan.cli import app
from hsplan.config.scene import BoxObstacle, MeshObstacle, PointCloudObstacle
from hsplan.robot.model import RobotModel
from hsplan.world.chunks import SPLIT_TRIANGLES, voxel_keys
from hsplan.world.collision import CollisionChecker
from hsplan.world.gridmap import map_boxes, merge_cells
from hsplan.world.mapfile import read_occupancy_map
from hsplan.world.shapes import ReachGrid, Shape, ShapeField, build_shape, build_shapes

from .conftest import SCENES

runner = CliRunner()


def _states(robot: RobotModel, n: int, lo: tuple[float, float], hi: tuple[float, float], seed: int):
    rng = np.random.default_rng(seed)
    base = np.column_stack(
        [rng.uniform(lo[0], hi[0], n), rng.uniform(lo[1], hi[1], n), rng.uniform(-np.pi, np.pi, n)]
    )
    arm = rng.uniform(robot.arm_lower, robot.arm_upper, (n, len(robot.arm_lower)))
    return np.hstack([base, arm])


def _agree(robot: RobotModel, a: list[Shape], b: list[Shape], qs: np.ndarray) -> np.ndarray:
    """Fast and exact verdicts of two obstacle sets on ``qs``: all four must agree."""
    first, second = CollisionChecker(robot, a), CollisionChecker(robot, b)
    fast_a, fast_b = first.are_free(qs), second.are_free(qs)
    np.testing.assert_array_equal(fast_a, fast_b)
    for k in range(0, len(qs), 7):
        assert first.exact_is_free(qs[k]) == second.exact_is_free(qs[k]) == fast_a[k]
        assert first.is_free(qs[k]) == fast_a[k]
    return fast_a


# --- occupancy maps -------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(40))
def test_merged_cells_cover_exactly_the_occupied_cells(seed: int) -> None:
    rng = np.random.default_rng(seed)
    mask = rng.random((rng.integers(1, 40), rng.integers(1, 40))) < rng.random()
    count = np.zeros(mask.shape, dtype=int)
    for i0, i1, j0, j1 in merge_cells(mask):
        assert i0 < i1 and j0 < j1
        count[i0:i1, j0:j1] += 1
    np.testing.assert_array_equal(count, mask.astype(int))  # disjoint, and nothing else


def _write_map(folder: Path, image: np.ndarray, origin: tuple[float, float, float]) -> Path:
    """A map_server map of pixel values ``image`` [x cell, y cell] (0 occupied, 254 free)."""
    rows = np.ascontiguousarray(image.T[::-1])
    header = f"P5\n{rows.shape[1]} {rows.shape[0]}\n255\n".encode()
    (folder / "m.pgm").write_bytes(header + rows.astype(np.uint8).tobytes())
    path = folder / "m.yaml"
    path.write_text(
        f"image: m.pgm\nresolution: 0.1\norigin: [{origin[0]}, {origin[1]}, {origin[2]}]\n"
    )
    return path


def test_map_boxes_sit_on_the_cells_in_the_world(tmp_path: Path) -> None:
    image = np.full((30, 20), 254)
    image[3, 4] = 0  # one cell: x in [0.3, 0.4), y in [0.4, 0.5) in the map frame
    image[10:20, 15:17] = 0
    image[25, 0] = 205  # unknown
    path = _write_map(tmp_path, image, (-1.0, 2.0, 0.5))
    grid = read_occupancy_map(path)
    centres, sizes, yaw = map_boxes(grid, 1.5, unknown_occupied=False)
    assert len(centres) == 2 and yaw == 0.5
    c, s = np.cos(0.5), np.sin(0.5)
    expected = np.array([-1.0 + c * 0.35 - s * 0.45, 2.0 + s * 0.35 + c * 0.45, 0.75])
    one = np.argmin(sizes[:, 0])
    np.testing.assert_allclose(centres[one], expected, atol=1e-12)
    np.testing.assert_allclose(sizes[one], [0.1, 0.1, 1.5], atol=1e-12)
    big = 1 - one
    np.testing.assert_allclose(sorted(sizes[big][:2]), [0.2, 1.0], atol=1e-12)
    assert len(map_boxes(grid, 1.5, unknown_occupied=True)[0]) == 3


def test_map_scene_checks_like_a_box_per_cell(pr2: RobotModel, tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    image = np.full((40, 30), 254)
    image[:, :2] = image[:2, :] = 0  # walls
    image[20:22, 5:25] = 0
    image[rng.random(image.shape) < 0.03] = 0  # clutter
    path = _write_map(tmp_path, image, (-2.0, -1.5, 0.3))
    scene = yaml.safe_load((SCENES / "p1_table.yaml").read_text())
    obstacle = {"name": "map", "type": "occupancy_map", "file": str(path), "height": 1.2}
    from hsplan.config.scene import Scene

    scene["obstacles"] = [obstacle]
    parsed = Scene.model_validate(scene)
    merged = build_shapes(parsed.obstacles[0])
    assert 0 < len(merged) < (image == 0).sum() / 2
    # The plain solid: one box per occupied cell.
    grid = read_occupancy_map(path)
    per_cell = []
    c, s = np.cos(0.3), np.sin(0.3)
    for i, j in np.argwhere(grid.occupied(True)):
        x, y = 0.1 * (i + 0.5), 0.1 * (j + 0.5)
        box = BoxObstacle(
            name="cell",
            type="box",
            size=(0.1, 0.1, 1.2),
            position=(-2.0 + c * x - s * y, -1.5 + s * x + c * y, 0.6),
            rpy=(0.0, 0.0, 0.3),
        )
        per_cell.append(build_shape(box))
    qs = _states(pr2, 600, (-2.5, -1.5), (2.5, 3.0), seed=1)
    free = _agree(pr2, merged, per_cell, qs)
    assert 0.05 < free.mean() < 0.95


def test_map_errors_name_the_file_and_the_key(tmp_path: Path) -> None:
    scene = yaml.safe_load((SCENES / "p1_table.yaml").read_text())
    scene["obstacles"] = [{"name": "floor", "type": "occupancy_map", "file": "maps/f.yaml"}]
    (tmp_path / "maps").mkdir()
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(scene))
    cases = {
        "image: f.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n": ("f.pgm",),
        "image: f.pgm\nresolution: abc\norigin: [0, 0, 0]\n": ("resolution",),
        "image: f.pgm\nresolution: 0.05\n": ("origin",),
        "image: f.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: fancy\n": ("mode", "trinary"),
    }
    (tmp_path / "maps" / "g.pgm").write_bytes(b"P5\n2 2\n255\n\x00\xfe\xfe\x00")
    for text, words in cases.items():
        (tmp_path / "maps" / "f.yaml").write_text(text)
        result = runner.invoke(app, ["validate", str(path)])
        assert result.exit_code == 2, result.output
        message = " ".join(result.output.split())
        assert "floor" in message and "f.yaml" in message, message
        for word in words:
            assert word in message, (word, message)


def test_bundled_map_scene_is_a_real_floor() -> None:
    path = SCENES / "m1_office.yaml"
    scene = yaml.safe_load(path.read_text())
    grid = read_occupancy_map(path.parent / scene["obstacles"][0]["file"])
    occupied = int((grid.state == 1).sum())
    assert grid.size == (30.0, 15.0) and 5_000 <= occupied <= 10_000
    start = np.array(scene["start"]["base"][:2])
    assert np.linalg.norm(np.array(scene["goal"]["position"][:2]) - start) > 25.0


# --- point clouds ---------------------------------------------------------------------------


def test_point_cloud_voxels_check_like_boxes(pr2: RobotModel, tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    # A table-like slab and a post, sampled densely, plus scattered points.
    slab = np.column_stack(
        [rng.uniform(0.5, 1.3, 4000), rng.uniform(-0.4, 0.4, 4000), rng.uniform(0.70, 0.74, 4000)]
    )
    post = np.column_stack(
        [rng.uniform(-0.9, -0.8, 2000), rng.uniform(0.2, 0.3, 2000), rng.uniform(0.0, 1.4, 2000)]
    )
    points = np.vstack([slab, post, rng.uniform((-1.5, -1.5, 0.0), (1.5, 1.5, 1.5), (300, 3))])
    np.save(tmp_path / "p.npy", points)
    cloud = PointCloudObstacle(
        name="scan", type="point_cloud", file=str(tmp_path / "p.npy"), resolution=0.05
    )
    octrees = build_shapes(cloud)
    assert all(isinstance(s.geometry, coal.OcTree) for s in octrees) and len(octrees) > 1
    keys = voxel_keys(points, 0.05)
    assert sum(len(s.voxels) for s in octrees) == len(keys)  # type: ignore[arg-type]
    boxes = []
    for k in keys:
        centre = (k + 0.5) * 0.05
        box = BoxObstacle(name="v", type="box", size=(0.05,) * 3, position=tuple(centre))
        boxes.append(build_shape(box))
    qs = _states(pr2, 500, (-1.8, -1.8), (1.8, 1.8), seed=4)
    free = _agree(pr2, octrees, boxes, qs)
    assert 0.05 < free.mean() < 0.95
    cut = PointCloudObstacle(
        name="scan",
        type="point_cloud",
        file=str(tmp_path / "p.npy"),
        resolution=0.05,
        floor_cut=0.6,
    )
    assert sum(len(s.voxels) for s in build_shapes(cut)) < len(keys)  # type: ignore[arg-type]


# --- large meshes ---------------------------------------------------------------------------


def _terrain_stl(path: Path, n: int) -> int:
    xs, ys = np.meshgrid(
        np.linspace(-1.5, 1.5, n + 1), np.linspace(-1.5, 1.5, n + 1), indexing="ij"
    )
    vertices = np.column_stack(
        [xs.ravel(), ys.ravel(), 0.4 + 0.3 * np.sin(2 * xs.ravel()) * np.cos(ys.ravel())]
    )
    index = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b = index[:-1, :-1].ravel(), index[1:, :-1].ravel()
    c, d = index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    tri = vertices[np.vstack([np.column_stack([a, b, c]), np.column_stack([a, c, d])])]
    record = np.zeros(len(tri), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    record["v"] = tri
    path.write_bytes(b"\0" * 80 + np.uint32(len(tri)).tobytes() + record.tobytes())
    return len(tri)


def test_large_mesh_is_split_and_checks_like_the_whole(pr2: RobotModel, tmp_path: Path) -> None:
    triangles = _terrain_stl(tmp_path / "t.stl", 60)
    assert triangles > SPLIT_TRIANGLES
    mesh = MeshObstacle(
        name="terrain",
        type="mesh",
        file=str(tmp_path / "t.stl"),
        position=(0.5, 0.0, 0.1),
        rpy=(0.0, 0.0, 0.7),
    )
    chunks = build_shapes(mesh)
    whole = [build_shape(mesh)]
    assert len(chunks) > 4
    assert sum(s.geometry.num_tris for s in chunks) == whole[0].geometry.num_tris
    qs = _states(pr2, 400, (-2.0, -2.0), (2.0, 2.0), seed=5)
    free = _agree(pr2, chunks, whole, qs)
    assert 0.05 < free.mean() < 0.95


# --- scale -----------------------------------------------------------------------------------


def test_reach_grid_lists_every_obstacle_within_reach() -> None:
    rng = np.random.default_rng(6)
    shapes = []
    for k in range(3000):
        box = BoxObstacle(
            name=f"b{k}",
            type="box",
            size=tuple(rng.uniform(0.05, 0.6, 3)),
            position=(*rng.uniform(-30, 30, 2), rng.uniform(0, 1.5)),
            rpy=(0.0, 0.0, float(rng.uniform(-3, 3))),
        )
        shapes.append(build_shape(box))
    field = ShapeField(shapes)
    grid = ReachGrid(field, 0.8, 1.2)
    anchors = rng.uniform(-32, 32, (400, 2))
    listed = np.zeros((len(anchors), len(shapes)), dtype=bool)
    rows, obstacles = grid.pairs(anchors)
    listed[rows, obstacles] = True
    points = np.column_stack([anchors, np.full(len(anchors), 0.8)])
    within = field.distances(points) <= 1.2
    assert within.any()
    assert not (within & ~listed).any()  # complete
    assert listed.sum() < 4 * within.sum() + 10 * len(anchors)  # and tight
    for n in range(0, len(anchors), 13):
        np.testing.assert_array_equal(grid.candidates(*anchors[n]), np.flatnonzero(listed[n]))


def test_obstacles_stay_out_of_pinocchio(pr2: RobotModel) -> None:
    boxes = [
        build_shape(
            BoxObstacle(name=f"b{k}", type="box", size=(0.2, 0.2, 0.5), position=(k, 0.0, 0.25))
        )
        for k in range(200)
    ]
    checker = CollisionChecker(pr2, boxes)
    assert checker.geom_model.ngeoms == checker.n_robot  # the model holds the robot only
    assert checker.pair_count == len(checker.geom_model.collisionPairs) + checker.n_robot * 200
    q = np.concatenate([[3.0, 0.0, 0.0], np.clip(0.0, pr2.arm_lower, pr2.arm_upper)])
    report = checker.report(q)
    assert not report.free and ("base_link", "b3") in report.pairs


def test_bundled_map_is_what_the_script_draws(tmp_path: Path) -> None:
    import importlib.util

    script = SCENES.parent / "scripts" / "draw_office_map.py"
    spec = importlib.util.spec_from_file_location("draw_office_map", script)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.write(tmp_path)
    for name in ("office.pgm", "office.yaml"):
        assert (tmp_path / name).read_bytes() == (SCENES / "maps" / name).read_bytes(), name
