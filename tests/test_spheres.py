"""The conservative pieces of the fast collision check: sphere covers, obstacle distance
lower bounds, the floor reach grid and the certified self-collision tables.

Each must only ever err on the safe side: a cover contains its body, a distance bound is
at most the true distance, a certified-free table cell holds no contact.
"""

from __future__ import annotations

import struct
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest

from hsplan.config.loading import load_robot_config
from hsplan.config.scene import (
    BoxObstacle,
    CylinderObstacle,
    MeshObstacle,
    Obstacle,
    SphereObstacle,
)
from hsplan.robot.model import RobotModel
from hsplan.world.certify import certify_box
from hsplan.world.collision import CollisionChecker
from hsplan.world.shapes import ReachGrid, Shape, ShapeField, build_shape
from hsplan.world.spheres import (
    cover_geometry,
    cover_triangles,
    cover_triangles_reference,
    merge_spheres,
)


@pytest.fixture(scope="module")
def checker(pr2: RobotModel) -> CollisionChecker:
    return CollisionChecker(pr2, [])


def _triangles(geometry: coal.BVHModelBase) -> np.ndarray:
    vertices = np.asarray(geometry.vertices())
    index = np.array(
        [[geometry.tri_indices(i)[k] for k in range(3)] for i in range(geometry.num_tris)]
    )
    return vertices[index]


def _surface_samples(triangles: np.ndarray, per_triangle: int, seed: int) -> np.ndarray:
    """Vertices, edge midpoints and uniform random points of every triangle (P, 3)."""
    rng = np.random.default_rng(seed)
    u, v = rng.random((2, len(triangles), per_triangle))
    flip = u + v > 1.0
    u[flip], v[flip] = 1.0 - u[flip], 1.0 - v[flip]
    a, b, c = triangles[:, 0, None], triangles[:, 1, None], triangles[:, 2, None]
    inner = a + u[..., None] * (b - a) + v[..., None] * (c - a)
    mids = 0.5 * (triangles + np.roll(triangles, 1, axis=1))
    return np.concatenate([triangles.reshape(-1, 3), mids.reshape(-1, 3), inner.reshape(-1, 3)])


def _solid_samples(geometry: coal.CollisionGeometry, n: int, seed: int) -> np.ndarray:
    """Points (n, 3) in a coal primitive (box, sphere, cylinder, capsule), its surface included."""
    rng = np.random.default_rng(seed)
    if isinstance(geometry, coal.Box):
        half = np.asarray(geometry.halfSide)
        points = rng.uniform(-half, half, (n, 3))
        # Corners and face points too: the extremes are what a cover may miss.
        corners = np.array(np.meshgrid(*[[-h, h] for h in half], indexing="ij")).reshape(3, -1).T
        face = points.copy()
        axis = rng.integers(0, 3, n)
        face[np.arange(n), axis] = half[axis] * rng.choice([-1.0, 1.0], n)
        return np.vstack([points, corners, face])
    if isinstance(geometry, coal.Sphere):
        d = rng.normal(size=(n, 3))
        return geometry.radius * d / np.linalg.norm(d, axis=1)[:, None]  # the surface
    radius, half_length = float(geometry.radius), float(geometry.halfLength)
    angle = rng.uniform(0, 2 * np.pi, n)
    r = radius * np.sqrt(rng.random(n))
    r[: n // 2] = radius  # half of them on the mantle
    z = rng.uniform(-half_length, half_length, n)
    points = np.column_stack([r * np.cos(angle), r * np.sin(angle), z])
    if isinstance(geometry, coal.Capsule):
        d = rng.normal(size=(n, 3))
        cap = radius * d / np.linalg.norm(d, axis=1)[:, None]
        cap[:, 2] += np.where(cap[:, 2] > 0, half_length, -half_length)
        points = np.vstack([points, cap])
    return points


def _assert_covered(points: np.ndarray, centers: np.ndarray, radii: np.ndarray, what: str) -> None:
    """Every point lies in at least one sphere."""
    worst = np.full(len(points), np.inf)
    for lo in range(0, len(centers), 256):
        d = np.linalg.norm(points[:, None] - centers[None, lo : lo + 256], axis=2)
        worst = np.minimum(worst, (d - radii[lo : lo + 256]).min(axis=1))
    assert worst.max() <= 0.0, f"{what}: a point lies {worst.max():.3g} m outside every sphere"


# --- sphere covers -----------------------------------------------------------------------------


def test_every_pr2_body_is_covered(checker: CollisionChecker) -> None:
    """Fine and coarse covers (in the parent-joint frame) contain every mesh surface point."""
    for k, obj in enumerate(checker.geom_model.geometryObjects[: checker.n_robot]):
        placement = np.asarray(obj.placement.homogeneous)
        if isinstance(obj.geometry, coal.BVHModelBase):
            local = _surface_samples(_triangles(obj.geometry), 20, seed=k)
        else:
            local = _solid_samples(obj.geometry, 500, seed=k)
        points = local @ placement[:3, :3].T + placement[:3, 3]
        for name, spheres in (("fine", checker._fine), ("coarse", checker._coarse)):
            index = spheres.of_body(k)
            assert len(index), f"{obj.name} has no {name} spheres"
            _assert_covered(
                points, spheres.local[index], spheres.radius[index], f"{obj.name} {name}"
            )
    # The fine cover respects its radius bound (plus the round-off pad).
    assert checker._fine.radius.max() <= 0.06 + 1e-5


@pytest.mark.parametrize("radius", [0.02, 0.05, 0.3])
def test_cover_triangles_of_random_meshes(radius: float) -> None:
    rng = np.random.default_rng(int(radius * 100))
    triangles = rng.normal(scale=0.2, size=(60, 3, 3))  # large, overlapping, sliver triangles
    triangles[:5] = triangles[:5, :1] + 1e-4 * rng.random((5, 3, 3))  # nearly degenerate ones
    centers, radii = cover_triangles(triangles, radius)
    assert radii.max() <= radius + 1e-12
    _assert_covered(_surface_samples(triangles, 40, seed=1), centers, radii, f"r={radius}")


@pytest.mark.parametrize("radius", [0.03, 0.06, 0.25])
def test_the_compiled_cover_is_the_reference(radius: float) -> None:
    """Same spheres in the same order as the numpy bisection, on random soups (degenerate
    spreads included: coincident triangles force the median split) and the PR2's meshes."""
    rng = np.random.default_rng(7)
    soups = [rng.normal(scale=0.2, size=(n, 3, 3)) for n in (1, 2, 17, 60)]
    soups.append(np.repeat(rng.normal(scale=0.01, size=(1, 3, 3)), 9, axis=0))
    config, path = load_robot_config("pr2_right_arm")
    for g in RobotModel(config, path).geom_model.geometryObjects[:12]:
        if isinstance(g.geometry, coal.BVHModelBase) and radius > 0.05:  # numpy's is slow below
            mesh = g.geometry
            vertices = np.asarray(mesh.vertices(), dtype=float)
            tris = [[mesh.tri_indices(i)[k] for k in range(3)] for i in range(mesh.num_tris)]
            soups.append(vertices[np.array(tris)])
    for soup in soups:
        got, expected = cover_triangles(soup, radius), cover_triangles_reference(soup, radius)
        assert got[0].shape == expected[0].shape
        np.testing.assert_allclose(got[0], expected[0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(got[1], expected[1], rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "geometry",
    [
        coal.Box(0.3, 0.1, 0.05),
        coal.Sphere(0.07),
        coal.Cylinder(0.04, 0.3),
        coal.Capsule(0.05, 0.2),
    ],
    ids=["box", "sphere", "cylinder", "capsule"],
)
def test_cover_of_primitives(geometry: coal.CollisionGeometry) -> None:
    placement = np.eye(4)
    placement[:3, :3] = pin.rpy.rpyToMatrix(0.3, -0.7, 1.1)
    placement[:3, 3] = (0.1, -0.2, 0.3)
    centers, radii = cover_geometry(geometry, placement, 0.04)
    local = _solid_samples(geometry, 2000, seed=2)
    _assert_covered(local @ placement[:3, :3].T + placement[:3, 3], centers, radii, "primitive")


def test_merge_spheres_contains_its_input() -> None:
    rng = np.random.default_rng(3)
    for max_radius in (0.05, 0.2, 1.0):
        centers = rng.normal(scale=0.3, size=(200, 3))
        radii = rng.uniform(0.001, 0.08, 200)
        out_c, out_r = merge_spheres(centers, radii, max_radius)
        assert len(out_r) <= len(radii)
        # Sphere i lies in sphere j iff |c_i - c_j| + r_i <= r_j: some j for every i.
        inside = np.linalg.norm(centers[:, None] - out_c[None], axis=2) + radii[:, None] <= (
            out_r[None] + 1e-12
        )
        assert inside.any(axis=1).all(), max_radius
        # Merging only stops at max_radius, or at a single (larger) input sphere.
        assert out_r.max() <= max(max_radius, radii.max()) + 1e-12


def test_coarse_spheres_contain_fine_spheres(checker: CollisionChecker) -> None:
    fine, coarse = checker._fine, checker._coarse
    for k in range(checker.n_robot):
        f, c = fine.of_body(k), coarse.of_body(k)
        gap = (
            np.linalg.norm(fine.local[f, None] - coarse.local[None, c], axis=2)
            + fine.radius[f, None]
        )
        assert (gap <= coarse.radius[None, c] + 1e-12).any(axis=1).all(), checker.names[k]


# --- obstacle distance lower bounds ------------------------------------------------------------


def _write_tetrahedron(path: Path) -> None:
    vertices = np.array([[0.0, 0, 0], [0.4, 0, 0], [0, 0.3, 0], [0.1, 0.1, 0.5]])
    faces = [(0, 2, 1), (0, 1, 3), (1, 2, 3), (0, 3, 2)]
    with path.open("wb") as f:
        f.write(b"tetrahedron".ljust(80, b" "))
        f.write(struct.pack("<I", len(faces)))
        for face in faces:
            f.write(
                struct.pack("<12fH", 0, 0, 0, *vertices[list(face)].astype(np.float32).ravel(), 0)
            )


def _true_distance(shape: Shape, points: np.ndarray) -> np.ndarray:
    """Distance [m] from points (P, 3) to a shape: analytic for primitives, coal for meshes
    (to the surface); 0 inside a primitive."""
    local = (points - shape.pose[:3, 3]) @ shape.pose[:3, :3]
    if shape.kind == "box" and isinstance(shape.geometry, coal.Box):
        return np.linalg.norm(np.maximum(np.abs(local) - shape.half, 0.0), axis=1)
    if shape.kind == "sphere":
        return np.maximum(np.linalg.norm(local, axis=1) - shape.half[0], 0.0)
    if shape.kind == "cylinder":
        radial = np.maximum(np.linalg.norm(local[:, :2], axis=1) - shape.half[0], 0.0)
        axial = np.maximum(np.abs(local[:, 2]) - shape.half[2], 0.0)
        return np.hypot(radial, axial)
    probe = coal.Sphere(1e-9)
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    pose = coal.Transform3s(shape.pose[:3, :3], shape.pose[:3, 3])
    out = []
    for p in points:
        result.clear()
        out.append(
            coal.distance(
                shape.geometry, pose, probe, coal.Transform3s(np.eye(3), p), request, result
            )
        )
    return np.array(out) + 1e-9


@pytest.fixture(scope="module")
def shapes(tmp_path_factory: pytest.TempPathFactory) -> list[Shape]:
    folder = tmp_path_factory.mktemp("mesh")
    _write_tetrahedron(folder / "tet.stl")
    obstacles: list[Obstacle] = [
        BoxObstacle(
            name="box",
            type="box",
            size=(0.4, 0.2, 0.6),
            position=(0.1, 0.2, 0.3),
            rpy=(0.4, -0.3, 1.2),
        ),
        BoxObstacle(name="flat", type="box", size=(1.0, 0.8, 0.02), position=(-0.5, 0, 0.7)),
        SphereObstacle(name="ball", type="sphere", radius=0.15, position=(-0.3, 0.5, 0.4)),
        CylinderObstacle(
            name="pipe",
            type="cylinder",
            radius=0.05,
            length=0.8,
            position=(0.4, -0.4, 0.5),
            rpy=(1.1, 0.2, -0.6),
        ),
        MeshObstacle(
            name="tet",
            type="mesh",
            file="tet.stl",
            position=(-0.2, -0.5, 0.2),
            rpy=(0.5, 0.9, 0.1),
            scale=(1, 1.5, 0.8),
        ),
    ]
    return [build_shape(o, folder) for o in obstacles]


def test_shape_distances_are_lower_bounds(shapes: list[Shape]) -> None:
    field = ShapeField(shapes)
    points = np.random.default_rng(4).uniform(-1.2, 1.2, (3000, 3))
    bounds = field.distances(points)  # (P, count)
    for o, shape in enumerate(shapes):
        true = _true_distance(shape, points)
        excess = bounds[:, o] - true
        assert excess.max() <= 1e-9, (
            f"{shape.name}: bound exceeds the distance by {excess.max():.3g} m"
        )
        if shape.kind in ("box", "sphere") and not isinstance(shape.geometry, coal.BVHModelBase):
            assert np.allclose(np.maximum(bounds[:, o], 0.0), true, atol=1e-9)  # exact there
    # The per-column and per-index forms give the same numbers.
    index = np.arange(len(points)) % len(shapes)
    assert np.allclose(field.distances_to(points, index), bounds[np.arange(len(points)), index])
    columns = field.distances_columns(points[:50, :, None], np.array([index[0]]))
    assert np.allclose(columns[:, 0], bounds[:50, index[0]])


def test_reach_grid_is_conservative(shapes: list[Shape]) -> None:
    field = ShapeField(shapes)
    height, reach = 0.9, 0.6
    grid = ReachGrid(field, height, reach)
    rng = np.random.default_rng(5)
    xy = rng.uniform(-2.5, 2.5, (20000, 2))
    within = field.distances(np.column_stack([xy, np.full(len(xy), height)])) <= reach
    listed = np.zeros(within.shape, dtype=bool)
    rows, obstacles = grid.pairs(xy)
    listed[rows, obstacles] = True
    assert not (within & ~listed).any()
    for (x, y), row, mask in zip(xy[:2000], within[:2000], listed[:2000], strict=True):
        candidates = grid.candidates(float(x), float(y)).tolist()
        assert set(np.flatnonzero(row)) <= set(candidates)
        assert candidates == np.flatnonzero(mask).tolist()  # both lookups agree
    # Far from every obstacle, nothing is listed; the grid is not trivially "everything".
    assert len(grid.candidates(50.0, 50.0)) == 0
    assert listed.mean() < 0.5


# --- certified tables --------------------------------------------------------------------------


def test_certify_box_on_known_functions() -> None:
    # 1-D: |q - 0.3| - 0.1, Lipschitz 1: free exactly away from [0.2, 0.4].
    table = certify_box(lambda q: abs(q[0] - 0.3) - 0.1, [-1.0], [1.0], [1.0], [64])
    edges = np.linspace(-1.0, 1.0, 65)
    for k in np.flatnonzero(table):
        q = np.linspace(edges[k], edges[k + 1], 50)
        assert (np.abs(q - 0.3) - 0.1 > 0).all(), k
    assert table.sum() > 50  # the bound is not vacuous

    # 2-D: a disc of radius 0.4 around (0.5, -0.2); rates 1 per axis bound |grad| <= 1.
    def disc(q: np.ndarray) -> float:
        return float(np.hypot(q[0] - 0.5, q[1] + 0.2) - 0.4)

    table = certify_box(disc, [-1.0, -1.0], [1.0, 1.0], [1.0, 1.0], [32, 32])
    grid = np.linspace(-1.0, 1.0, 33)
    rng = np.random.default_rng(6)
    for i, j in zip(*np.nonzero(table), strict=True):
        q = rng.uniform([grid[i], grid[j]], [grid[i + 1], grid[j + 1]], (20, 2))
        corners = np.array([[grid[a], grid[b]] for a in (i, i + 1) for b in (j, j + 1)])
        assert all(disc(p) > 0 for p in np.vstack([q, corners])), (i, j)
    assert table.mean() > 0.6


#: A locked left-arm posture that puts the left shoulder in reach of the right one: the
#: certified tables of the PR2's default config are all free (its tabled pairs never touch),
#: these have real contact regions.
CROSSED_LEFT_ARM = [-0.337, -0.471, 2.742, -1.072, -1.07, -0.443, -1.237]


@pytest.fixture(scope="module")
def crossed(pr2: RobotModel) -> CollisionChecker:
    config = pr2.config
    left = [j.replace("r_", "l_", 1) for j in config.arm_joints]
    locked = {**config.locked_joints, **dict(zip(left, CROSSED_LEFT_ARM, strict=True))}
    robot = RobotModel(config.model_copy(update={"locked_joints": locked}), pr2.config_path)
    return CollisionChecker(robot, [])


@pytest.mark.parametrize("which", ["default", "crossed"])
def test_certified_tables_never_hide_a_contact(
    which: str, checker: CollisionChecker, crossed: CollisionChecker
) -> None:
    """Sample joint values in certified-free cells, mostly next to uncertified ones, with every
    other joint random: the pair's exact distance stays positive. In uncertified cells of the
    crossed posture, contacts do occur (the test is not vacuous)."""
    checker = checker if which == "default" else crossed
    robot = checker.robot
    rng = np.random.default_rng(7)
    gm, gd = checker.geom_model, checker.geom_model.createData()
    data = robot.pin_model.createData()
    assert checker.tabled_pairs > 0

    def distance(pair: int, key: tuple[int, ...], values: np.ndarray) -> float:
        q = np.concatenate(
            [
                rng.uniform([-2, -2, -np.pi], [2, 2, np.pi]),
                rng.uniform(robot.arm_lower, robot.arm_upper),
            ]
        )
        q[[3 + i for i in key]] = values
        pin.updateGeometryPlacements(robot.pin_model, data, gm, gd, robot.to_pin(q))
        pin.computeDistance(gm, gd, pair)
        collides = pin.computeCollision(gm, gd, pair)
        d = float(gd.distanceResults[pair].min_distance)
        assert collides == (d <= 0.0) or abs(d) < 1e-6, (d, collides)
        return d

    contacts = 0
    for key, (pairs, table) in checker._tables.items():
        cells = checker._table_cells if len(key) == 1 else checker._table_cells_2d
        shape = (cells,) * len(key)
        joints = [robot.arm_joints[i] for i in key]
        lower = np.array([j.lower for j in joints])
        width = (np.array([j.upper for j in joints]) - lower) / cells
        for row, pair in zip(table[:, :-1], pairs.tolist(), strict=True):
            free = row.reshape(shape)
            a, b = gm.collisionPairs[pair].first, gm.collisionPairs[pair].second
            names = (checker.names[a], checker.names[b])
            # Certified cells with an uncertified neighbour: where an error would show.
            edge = np.zeros_like(free)
            for axis in range(len(key)):
                for step in (1, -1):
                    edge |= np.roll(~free, step, axis=axis)
            chosen = np.argwhere(free & edge)
            chosen = chosen[rng.permutation(len(chosen))[:200]]
            chosen = np.vstack([chosen, np.argwhere(free)[rng.integers(0, free.sum(), 20)]])
            for cell in chosen:
                for fraction in (np.zeros(len(key)), np.ones(len(key)), rng.random(len(key))):
                    d = distance(pair, key, lower + (cell + fraction) * width)
                    assert d > 0.0, (names, cell.tolist(), d)
            blocked = np.argwhere(~free)
            for cell in blocked[rng.permutation(len(blocked))[:50]]:
                contacts += distance(pair, key, lower + (cell + 0.5) * width) <= 0.0
    if which == "crossed":
        assert contacts > 10
