"""Reading world files: ROS map_server occupancy maps (hsplan.world.mapfile) and point clouds
(hsplan.world.pointfile).

Maps are checked against map_server's semantics key by key (defaults, modes, negate, the
thresholds at their boundaries, the image's orientation) over PGM and PNG images; clouds give
the same array in every format and encoding. Every refusal is a ConfigError naming the file
and the key or header line at fault; the fuzz tests (hypothesis, derandomised by the ``ci``
profile of conftest.py) damage valid files and require a result or such an error, never
another exception.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from hsplan.errors import ConfigError
from hsplan.world import mapfile, pointfile
from hsplan.world.mapfile import OccupancyMap, read_occupancy_map
from hsplan.world.pointfile import FORMATS, read_points

# -- writing maps -----------------------------------------------------------------------------

#: map_saver's three greys: occupied (p = 1), free (p = 1/255), unknown (p = 50/255 = 0.196...)
OCC, FREE, UNKNOWN = 0, 254, 205


def write_pgm(
    path: Path, pixels: np.ndarray, *, maxval: int = 255, plain: bool = False, comment: str = ""
) -> Path:
    """A PGM file of ``pixels`` (rows top to bottom): P5, or P2 with ``plain``."""
    height, width = pixels.shape
    note = f"# {comment}\n" if comment else ""
    header = f"{'P2' if plain else 'P5'}\n{note}{width} {height}\n{note}{maxval}\n".encode()
    if plain:
        rows = [" ".join(str(int(v)) for v in row) for row in pixels]
        body = ("\n".join(rows) + (f"\n# {comment}\n" if comment else "\n")).encode()
    else:
        body = pixels.astype(np.uint8 if maxval < 256 else ">u2").tobytes()
    path.write_bytes(header + body)
    return path


def write_map(folder: Path, image: str = "map.pgm", **keys: Any) -> Path:
    """A map YAML file naming ``image`` (resolution 0.05, origin [0, 0, 0] unless given)."""
    doc = {"image": image, "resolution": 0.05, "origin": [0.0, 0.0, 0.0], **keys}
    path = folder / "map.yaml"
    path.write_text(yaml.safe_dump({k: v for k, v in doc.items() if v is not None}))
    return path


def pgm_map(folder: Path, pixels: list[list[int]] | np.ndarray, **keys: Any) -> OccupancyMap:
    write_pgm(folder / "map.pgm", np.asarray(pixels))
    return read_occupancy_map(write_map(folder, **keys))


def png_map(folder: Path, pixels: np.ndarray, colour: str, **keys: Any) -> OccupancyMap:
    image = Image.fromarray(np.asarray(pixels, np.uint8))
    assert image.mode == colour
    image.save(folder / "map.png")
    return read_occupancy_map(write_map(folder, "map.png", **keys))


def image_rows(state: np.ndarray) -> np.ndarray:
    """A state array back in the image's layout (rows top to bottom), to compare with pixels."""
    return state.T[::-1]


def refusal(call: Callable[[], object], *fragments: str) -> str:
    """The message of the ConfigError ``call`` raises, checked to hold every fragment."""
    with pytest.raises(ConfigError) as info:
        call()
    message = str(info.value)
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in: {message}"
    assert "\n" not in message, message
    return message


# -- maps: keys and semantics -----------------------------------------------------------------


def test_defaults_are_map_savers_trinary_thresholds(tmp_path: Path) -> None:
    # 205 is unknown (p = 0.19608 >= 0.196), 206 free (p = 0.19216 < 0.196),
    # 90 unknown (p = 0.647 <= 0.65), 89 occupied (p = 0.651), 0 occupied, 254 free.
    grid = pgm_map(tmp_path, [[OCC, FREE, UNKNOWN, 206, 90, 89]])
    assert image_rows(grid.state).tolist() == [[1, 0, -1, 0, -1, 1]]
    assert grid.state.dtype == np.int8


def test_every_key_is_read(tmp_path: Path) -> None:
    write_pgm(tmp_path / "floor.pgm", np.full((2, 4), FREE))
    path = write_map(tmp_path, "floor.pgm", resolution=0.1, origin=[-1.5, 2.0, 0.25], extra=1)
    grid = read_occupancy_map(path)
    assert grid.yaml_path == path and grid.image_path == tmp_path / "floor.pgm"
    assert grid.resolution == 0.1 and grid.origin == (-1.5, 2.0, 0.25)
    assert grid.state.shape == (4, 2) and grid.size == pytest.approx((0.4, 0.2))


def test_image_paths_relative_to_the_yaml_or_absolute(tmp_path: Path) -> None:
    (tmp_path / "maps").mkdir()
    write_pgm(tmp_path / "maps" / "a.pgm", np.full((1, 1), OCC))
    assert read_occupancy_map(write_map(tmp_path, "maps/a.pgm")).state.tolist() == [[1]]
    absolute = write_map(tmp_path, str(tmp_path / "maps" / "a.pgm"))
    assert read_occupancy_map(absolute).image_path == tmp_path / "maps" / "a.pgm"


def test_numbers_written_as_text_are_numbers(tmp_path: Path) -> None:
    # YAML 1.1 reads 5e-2 as text; map_server's yaml-cpp reads it as a number.
    write_pgm(tmp_path / "map.pgm", np.full((1, 1), FREE))
    (tmp_path / "map.yaml").write_text("image: map.pgm\nresolution: 5e-2\norigin: [1e1, 0, 0]\n")
    grid = read_occupancy_map(tmp_path / "map.yaml")
    assert grid.resolution == 0.05 and grid.origin == (10.0, 0.0, 0.0)


def test_orientation_top_left_pixel_is_at_i0_j_top(tmp_path: Path) -> None:
    pixels = np.full((3, 4), FREE)
    pixels[0, 0] = OCC  # image row 0 is the map's far (+y) edge
    grid = pgm_map(tmp_path, pixels)
    nx, ny = grid.state.shape
    assert (nx, ny) == (4, 3)
    assert grid.state[0, ny - 1] == 1
    assert np.count_nonzero(grid.state) == 1
    assert grid.state.flags.c_contiguous and not grid.state.flags.writeable


def test_occupied_with_and_without_unknown(tmp_path: Path) -> None:
    grid = pgm_map(tmp_path, [[OCC, FREE, UNKNOWN]])
    assert image_rows(grid.occupied(False)).tolist() == [[True, False, False]]
    assert image_rows(grid.occupied(True)).tolist() == [[True, False, True]]


@pytest.mark.parametrize("negate", [1, True])
def test_negate_swaps_black_and_white(tmp_path: Path, negate: object) -> None:
    grid = pgm_map(tmp_path, [[0, 255, 128]], negate=negate)
    assert image_rows(grid.state).tolist() == [[0, 1, -1]]


def test_thresholds_are_strict(tmp_path: Path) -> None:
    # p = (255 - v) / 255: v = 51 gives p = 0.8 exactly, v = 204 gives p = 0.2 exactly.
    grid = pgm_map(tmp_path, [[50, 51, 52, 203, 204, 205]], occupied_thresh=0.8, free_thresh=0.2)
    assert image_rows(grid.state).tolist() == [[1, -1, -1, -1, -1, 0]]


def test_equal_thresholds_leave_only_the_threshold_unknown(tmp_path: Path) -> None:
    grid = pgm_map(tmp_path, [[50, 51, 52]], occupied_thresh=0.8, free_thresh=0.8)
    assert image_rows(grid.state).tolist() == [[1, -1, 0]]


def test_scale_mode_in_between_values_are_unknown(tmp_path: Path) -> None:
    grid = pgm_map(tmp_path, [[OCC, 128, FREE]], mode="scale")
    assert image_rows(grid.state).tolist() == [[1, -1, 0]]


def test_raw_mode_reads_percentages(tmp_path: Path) -> None:
    # v / 100 against 0.65 and 0.196; above 100 (and 255, map_server's unknown): unknown.
    pixels = [[0, 19, 20, 65, 66, 100, 101, 180, 255]]
    grid = pgm_map(tmp_path, pixels, mode="raw")
    assert image_rows(grid.state).tolist() == [[0, 0, -1, -1, 1, 1, -1, -1, -1]]
    negated = pgm_map(tmp_path, pixels, mode="raw", negate=1)  # 255 - v: 180 -> 75, 255 -> 0
    assert image_rows(negated.state).tolist() == [[-1, -1, -1, -1, -1, -1, -1, 1, 0]]


def test_rgba_alpha_counts_in_trinary_mode_only(tmp_path: Path) -> None:
    # map_server averages alpha in trinary mode: white transparent = 191.25 (p = 0.25).
    pixels = np.array([[[255, 255, 255, 0], [0, 0, 0, 255], [254, 254, 254, 255]]], np.uint8)
    trinary = png_map(tmp_path, pixels, "RGBA")
    assert image_rows(trinary.state).tolist() == [[-1, 1, 0]]
    scale = png_map(tmp_path, pixels, "RGBA", mode="scale")
    assert image_rows(scale.state).tolist() == [[0, 1, 0]]


def test_rgb_is_the_mean_of_its_channels(tmp_path: Path) -> None:
    # (0 + 0 + 255) / 3 = 85 (p = 0.667: occupied); (255 + 255 + 0) / 3 = 170 (p = 0.333).
    pixels = np.array([[[0, 0, 255], [255, 255, 0], [254, 254, 254]]], np.uint8)
    grid = png_map(tmp_path, pixels, "RGB")
    assert image_rows(grid.state).tolist() == [[1, -1, 0]]


def test_grey_alpha_is_rgba_with_equal_colours(tmp_path: Path) -> None:
    pixels = np.array([[[255, 0], [0, 255], [FREE, 255]]], np.uint8)
    assert image_rows(png_map(tmp_path, pixels, "LA").state).tolist() == [[-1, 1, 0]]
    scale = png_map(tmp_path, pixels, "LA", mode="scale")
    assert image_rows(scale.state).tolist() == [[0, 1, 0]]


def test_png_grey_palette_and_16_bit(tmp_path: Path) -> None:
    grey = np.array([[OCC, FREE, UNKNOWN]], np.uint8)
    expected = [[1, 0, -1]]
    assert image_rows(png_map(tmp_path, grey, "L").state).tolist() == expected
    Image.fromarray(grey, "L").convert("P").save(tmp_path / "map.png")
    assert image_rows(read_occupancy_map(write_map(tmp_path, "map.png")).state).tolist() == expected
    deep = (grey.astype(np.uint16) * 257).astype(np.uint16)  # 0..255 -> 0..65535
    Image.fromarray(deep).save(tmp_path / "map.png")
    with Image.open(tmp_path / "map.png") as check:
        assert check.mode.startswith("I")
    assert image_rows(read_occupancy_map(write_map(tmp_path, "map.png")).state).tolist() == expected


def test_pgm_encodings_agree(tmp_path: Path) -> None:
    pixels = np.array([[OCC, FREE, UNKNOWN], [FREE, 100, OCC]])
    expected = image_rows(pgm_map(tmp_path, pixels).state).tolist()
    assert expected == [[1, 0, -1], [0, -1, 1]]
    write_pgm(tmp_path / "map.pgm", pixels, plain=True, comment="made by hand # twice")
    assert image_rows(read_occupancy_map(write_map(tmp_path)).state).tolist() == expected
    write_pgm(tmp_path / "map.pgm", pixels * 257, maxval=65535)  # 16-bit, big-endian
    assert image_rows(read_occupancy_map(write_map(tmp_path)).state).tolist() == expected
    write_pgm(tmp_path / "map.pgm", pixels * 257, maxval=65535, plain=True)
    assert image_rows(read_occupancy_map(write_map(tmp_path)).state).tolist() == expected


def test_pgm_small_maxval_scales_to_255(tmp_path: Path) -> None:
    # maxval 15: 15 is white (free), 0 black (occupied), 12 is 204 (p = 0.2: unknown).
    write_pgm(tmp_path / "map.pgm", np.array([[0, 15, 12]]), maxval=15)
    grid = read_occupancy_map(write_map(tmp_path))
    assert image_rows(grid.state).tolist() == [[1, 0, -1]]


@pytest.mark.parametrize("shape", [(300, 513), (1, 700), (700, 1), (257, 256)])
def test_cells_are_the_image_flipped_and_transposed(tmp_path: Path, shape: tuple[int, int]) -> None:
    # The transposition runs in tiles; every shape must give the plain numpy answer.
    pixels = np.random.default_rng(sum(shape)).choice([OCC, FREE, UNKNOWN], shape)
    grid = pgm_map(tmp_path, pixels)
    expected = np.select([pixels == OCC, pixels == FREE], [1, 0], -1)[::-1].T
    assert np.array_equal(grid.state, expected), shape


def test_png_and_pgm_give_the_same_map(tmp_path: Path) -> None:
    pixels = np.random.default_rng(3).integers(0, 256, (17, 23)).astype(np.uint8)
    from_pgm = pgm_map(tmp_path, pixels).state
    from_png = png_map(tmp_path, pixels, "L").state
    assert np.array_equal(from_pgm, from_png)
    rgb = png_map(tmp_path, np.repeat(pixels[..., None], 3, axis=2), "RGB").state
    assert np.array_equal(from_pgm, rgb)


# -- maps: refusals ---------------------------------------------------------------------------


def test_errors_start_with_where_and_carry_the_source(tmp_path: Path) -> None:
    yaml_path = tmp_path / "nope.yaml"
    with pytest.raises(ConfigError) as info:
        read_occupancy_map(yaml_path, source=Path("scene.yaml"), where="obstacle 'floor2': ")
    assert info.value.source == "scene.yaml"
    assert info.value.message == f"obstacle 'floor2': map {yaml_path} not found"


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("- 1\n- 2\n", ["expected a mapping at the top level, got list", "image, resolution"]),
        ("", ["the file is empty", "origin"]),
        ("image: [unclosed\n", ["malformed YAML", "map.yaml:"]),
        ("resolution: 0.05\norigin: [0, 0, 0]\n", ["key 'image' is missing", "(required)"]),
        ("image: map.pgm\norigin: [0, 0, 0]\n", ["key 'resolution' is missing"]),
        ("image: map.pgm\nresolution: 0.05\n", ["key 'origin' is missing"]),
        ("image: 12\nresolution: 0.05\norigin: [0, 0, 0]\n", ["key 'image': 12 is not a file"]),
        ("image: ''\nresolution: 0.05\norigin: [0, 0, 0]\n", ["key 'image'"]),
    ],
)
def test_malformed_yaml_documents(tmp_path: Path, text: str, fragments: list[str]) -> None:
    write_pgm(tmp_path / "map.pgm", np.full((1, 1), FREE))
    (tmp_path / "map.yaml").write_text(text)
    refusal(lambda: read_occupancy_map(tmp_path / "map.yaml"), "map.yaml", *fragments)


def test_not_utf8_and_too_large_yaml(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "map.yaml").write_bytes(b"image: \xff\xfe\n")
    refusal(lambda: read_occupancy_map(tmp_path / "map.yaml"), "map.yaml", "not UTF-8")
    monkeypatch.setattr(mapfile, "MAX_FILE_BYTES", 4)
    refusal(lambda: read_occupancy_map(tmp_path / "map.yaml"), "map.yaml", "larger than")


@pytest.mark.parametrize(
    ("keys", "fragments"),
    [
        ({"resolution": "abc"}, ["key 'resolution': 'abc' is not a number"]),
        ({"resolution": True}, ["key 'resolution': True is not a number"]),
        ({"resolution": 0}, ["key 'resolution': 0 is not positive"]),
        ({"resolution": -0.05}, ["key 'resolution': -0.05 is not positive"]),
        ({"resolution": math.nan}, ["key 'resolution'", "is not a finite number"]),
        ({"resolution": 1e5}, ["key 'resolution': 100000 is larger in magnitude than 10000"]),
        ({"origin": [0, 0]}, ["key 'origin': [0, 0] is not a list of 3 numbers"]),
        ({"origin": "0 0 0"}, ["key 'origin'", "list of 3 numbers [x, y, yaw]"]),
        ({"origin": [0, "x", 0]}, ["key 'origin[1]': 'x' is not a number"]),
        ({"origin": [0, 0, math.inf]}, ["key 'origin[2]'", "finite"]),
        ({"origin": [2e4, 0, 0]}, ["key 'origin[0]': 20000 is larger in magnitude"]),
        ({"negate": 2}, ["key 'negate': 2 is not one of 0, 1, true, false"]),
        ({"negate": "yes please"}, ["key 'negate'"]),
        ({"occupied_thresh": 1.5}, ["key 'occupied_thresh': 1.5 is outside [0, 1]"]),
        ({"free_thresh": -0.1}, ["key 'free_thresh': -0.1 is outside [0, 1]"]),
        ({"free_thresh": "low"}, ["key 'free_thresh': 'low' is not a number"]),
        ({"free_thresh": 0.7}, ["key 'free_thresh': 0.7 is above occupied_thresh 0.65"]),
        ({"mode": "Trinary"}, ["key 'mode': 'Trinary'", "valid choices: trinary, scale, raw"]),
        ({"mode": 3}, ["key 'mode': 3 is not a mode"]),
    ],
)
def test_bad_keys(tmp_path: Path, keys: dict[str, Any], fragments: list[str]) -> None:
    write_pgm(tmp_path / "map.pgm", np.full((1, 1), FREE))
    path = write_map(tmp_path, **keys)
    refusal(lambda: read_occupancy_map(path, where="obstacle 'f': "), f"map {path}: ", *fragments)


def test_image_missing_or_a_folder(tmp_path: Path) -> None:
    path = write_map(tmp_path, "gone.pgm")
    refusal(lambda: read_occupancy_map(path), f"map {path}: key 'image': image ", "gone.pgm")
    (tmp_path / "dir.png").mkdir()
    path = write_map(tmp_path, "dir.png")
    refusal(lambda: read_occupancy_map(path), "key 'image'", "dir.png is a folder")


def test_image_not_an_image(tmp_path: Path) -> None:
    (tmp_path / "map.png").write_bytes(b"this is text, not pixels\n" * 4)
    path = write_map(tmp_path, "map.png")
    refusal(lambda: read_occupancy_map(path), "map.png", "not an image file", "PGM, PNG")


def test_image_damaged_png(tmp_path: Path) -> None:
    Image.fromarray(np.zeros((64, 64), np.uint8)).save(tmp_path / "map.png")
    data = (tmp_path / "map.png").read_bytes()
    (tmp_path / "map.png").write_bytes(data[: len(data) // 2])
    refusal(lambda: read_occupancy_map(write_map(tmp_path, "map.png")), "key 'image'", "map.png")


@pytest.mark.parametrize(
    ("data", "fragments"),
    [
        (b"P5\n0 5\n255\n", ["0 x 5 pixels: it has no cells"]),
        (b"P5\n3 2\n255\n\x00\x00", ["truncated PGM", "6 bytes"]),
        (b"P2\n3 2\n255\n0 0 0 0\n", ["truncated PGM: 6 samples expected, the file has 4"]),
        (b"P2\n2 1\n9\n0 10\n", ["PGM sample value 10 is above the header's maxval 9"]),
        (b"P2\n2 1\n9\n0 x\n", ["P2 PGM: byte b'x'"]),
        (b"P5\n2 1\n0\n\x00\x00", ["maxval 0 is outside 1..65535"]),
        (b"P5\n2 1\n70000\n", ["maxval 70000 is outside 1..65535"]),
        (b"P5\nwide 1\n255\n", ["PGM header: 'wide 1\\n255\\n' is not a number where the width"]),
        (b"P5\n2", ["PGM header"]),
        (b"P5\n2 1\n255", ["maxval is not followed by whitespace"]),
    ],
)
def test_damaged_pgm(tmp_path: Path, data: bytes, fragments: list[str]) -> None:
    (tmp_path / "map.pgm").write_bytes(data)
    path = write_map(tmp_path)
    refusal(lambda: read_occupancy_map(path), "key 'image': image", "map.pgm", *fragments)


def test_too_many_cells_refused_before_decoding(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(mapfile, "MAX_MAP_CELLS", 99)
    # The PGM's samples are missing: decoding would fail with another message.
    (tmp_path / "map.pgm").write_bytes(b"P5\n10 10\n255\n")
    refusal(lambda: read_occupancy_map(write_map(tmp_path)), "10 x 10 = 100 pixels", "99 cells")

    def no_decoding(self: Image.Image) -> None:
        raise AssertionError("decoded")

    Image.fromarray(np.zeros((10, 10), np.uint8)).save(tmp_path / "map.png")
    monkeypatch.setattr(Image.Image, "load", no_decoding)
    monkeypatch.setattr("PIL.ImageFile.ImageFile.load", no_decoding)
    path = write_map(tmp_path, "map.png")
    refusal(lambda: read_occupancy_map(path), "map.png", "100 pixels, more than the limit of 99")


def test_image_file_too_large(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(mapfile, "MAX_WORLD_FILE_BYTES", 10)
    write_pgm(tmp_path / "map.pgm", np.zeros((4, 4)))
    refusal(lambda: read_occupancy_map(write_map(tmp_path)), "map.pgm", "more than the limit")


def test_decompression_bomb_check_is_an_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 10)  # Pillow refuses 2 x 10 and more
    Image.fromarray(np.zeros((8, 8), np.uint8)).save(tmp_path / "map.png")
    refusal(lambda: read_occupancy_map(write_map(tmp_path, "map.png")), "decompression bomb")


def test_map_beyond_max_magnitude(tmp_path: Path) -> None:
    write_pgm(tmp_path / "map.pgm", np.zeros((1, 30)))
    path = write_map(tmp_path, resolution=500.0)  # 30 pixels of 500 m reach 15 km
    refusal(lambda: read_occupancy_map(path), "map reaches (15000, 0) m", "'resolution'")


# -- writing point clouds ---------------------------------------------------------------------

#: Points exact in float32 and int16 (multiples of 1/4 would do for floats; integers for both).
POINTS = np.array([[0, 1, 2], [-3, 4, 5], [6, -7, 8], [9, 10, -11], [120, 13, 14]], np.float64)


def ply_bytes(
    points: np.ndarray,
    form: str,
    *,
    types: tuple[str, str, str] = ("float", "double", "short"),
    before: bool = False,
    list_in_vertex: bool = False,
) -> bytes:
    """A PLY file of ``points`` with colour and normal properties around x, y, z, a face
    element with a list after the vertices and, with ``before``, an element holding a list
    before them; ``list_in_vertex`` puts a list property before the vertex's x."""
    n = len(points)
    codes = {"float": "f4", "double": "f8", "short": "i2", "int": "i4", "uchar": "u1"}
    endian = {"ascii": "<", "binary_little_endian": "<", "binary_big_endian": ">"}[form]
    lines = ["ply", f"format {form} 1.0", "comment made by a test", "obj_info nothing"]
    if before:
        lines += ["element camera 2", "property list uchar int ids", "property float focal"]
    lines.append(f"element vertex {n}")
    if list_in_vertex:
        lines.append("property list uchar float tags")
    lines += ["property uchar red", f"property {types[0]} x", f"property {types[1]} y"]
    lines += ["property float nx", f"property {types[2]} z", "property uchar blue"]
    lines += ["element face 2", "property list uchar int vertex_indices", "end_header"]
    header = ("\n".join(lines) + "\n").encode()
    rows = [(7, x, y, 0.5, z, 9) for x, y, z in points]
    if form == "ascii":
        text = []
        if before:
            text += ["3 1 2 3 0.5", "0 1.5"]
        for k, (red, x, y, nx, z, blue) in enumerate(rows):
            tags = f"{k % 3} " + " ".join(["2.5"] * (k % 3)) + " " if list_in_vertex else ""
            text.append(f"{tags}{red} {x:g} {y:g} {nx} {z:g} {blue}")
        text += ["3 0 1 2", "3 2 3 4"]
        return header + ("\n".join(text) + "\n").encode()
    body = b""
    if before:
        body += struct.pack(f"{endian}B3if", 3, 1, 2, 3, 0.5) + struct.pack(f"{endian}Bf", 0, 1.5)
    c = [codes[t] for t in types]
    for k, (red, x, y, nx, z, blue) in enumerate(rows):
        if list_in_vertex:
            body += struct.pack(f"{endian}B{k % 3}f", k % 3, *([2.5] * (k % 3)))
        body += np.array(red, np.uint8).tobytes()
        body += np.array(x, endian + c[0]).tobytes() + np.array(y, endian + c[1]).tobytes()
        body += np.array(nx, endian + "f4").tobytes() + np.array(z, endian + c[2]).tobytes()
        body += np.array(blue, np.uint8).tobytes()
    body += struct.pack(f"{endian}B3i", 3, 0, 1, 2) + struct.pack(f"{endian}B3i", 3, 2, 3, 4)
    return header + body


def lzf_compress(data: bytes) -> bytes:
    """A small LZF compressor (liblzf's format): literal runs of up to 32 bytes and back
    references of 3 to 264 bytes up to 8192 bytes back, found through the last position of
    each 3-byte sequence."""
    out, literal, last = bytearray(), bytearray(), {}

    def flush() -> None:
        for start in range(0, len(literal), 32):
            chunk = literal[start : start + 32]
            out.append(len(chunk) - 1)
            out.extend(chunk)
        literal.clear()

    i = 0
    while i < len(data):
        key = data[i : i + 3]
        ref = last.get(key) if len(key) == 3 else None
        if len(key) == 3:
            last[key] = i
        if ref is not None and i - ref - 1 < 8192:
            length = 3
            while (
                i + length < len(data) and length < 264 and data[ref + length] == data[i + length]
            ):
                length += 1
            flush()
            offset, extra = i - ref - 1, length - 2
            if extra < 7:
                out.append((extra << 5) | (offset >> 8))
            else:
                out += bytes([(7 << 5) | (offset >> 8), extra - 7])
            out.append(offset & 0xFF)
            i += length
        else:
            literal.append(data[i])
            i += 1
    flush()
    return bytes(out)


#: PCD fields around x, y, z: a 3-value normal, an F8 x, a U1 label, an I2 z.
PCD_FIELDS = [("x", "F", 8, 1), ("normal", "F", 4, 3), ("y", "F", 4, 1), ("label", "U", 1, 1),
              ("z", "I", 2, 1), ("rgb", "F", 4, 1)]  # fmt: skip


def pcd_bytes(points: np.ndarray, data: str, *, width: int | None = None) -> bytes:
    n = len(points)
    names = " ".join(f[0] for f in PCD_FIELDS)
    sizes = " ".join(str(f[2]) for f in PCD_FIELDS)
    kinds = " ".join(f[1] for f in PCD_FIELDS)
    counts = " ".join(str(f[3]) for f in PCD_FIELDS)
    width = n if width is None else width
    header = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
        f"FIELDS {names}\nSIZE {sizes}\nTYPE {kinds}\nCOUNT {counts}\n"
        f"WIDTH {width}\nHEIGHT {n // width}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n"
    ).encode()
    z = np.nan_to_num(points[:, 2]).astype("<i2")  # NaN rows: marked by x and y
    columns = {
        "x": points[:, 0].astype("<f8"),
        "normal": np.tile(np.float32([0.0, 0.0, 1.0]), (n, 1)).astype("<f4"),
        "y": points[:, 1].astype("<f4"),
        "label": np.full(n, 3, np.uint8),
        "z": z,
        "rgb": np.full(n, 1.5, "<f4"),
    }
    if data == "ascii":
        lines = []
        for k in range(n):
            values = [columns[f[0]][k] for f in PCD_FIELDS]
            lines.append(" ".join(" ".join(map(str, np.atleast_1d(v))) for v in values))
        return header + ("\n".join(lines) + "\n").encode()
    if data == "binary":
        record = np.dtype([(f[0], columns[f[0]].dtype, (f[3],)) for f in PCD_FIELDS])
        rows = np.zeros(n, record)
        for f in PCD_FIELDS:
            rows[f[0]] = columns[f[0]].reshape(n, f[3])
        return header + rows.tobytes()
    raw = b"".join(columns[f[0]].tobytes() for f in PCD_FIELDS)
    packed = lzf_compress(raw)
    return header + struct.pack("<II", len(packed), len(raw)) + packed


def write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


# -- point clouds -----------------------------------------------------------------------------


@pytest.mark.parametrize("form", ["ascii", "binary_little_endian", "binary_big_endian"])
@pytest.mark.parametrize(
    "layout",
    [{}, {"before": True}, {"list_in_vertex": True}, {"types": ("double", "int", "float")}],
    ids=["plain", "element-before", "list-in-vertex", "other-types"],
)
def test_ply_encodings_give_the_points(tmp_path: Path, form: str, layout: dict[str, Any]) -> None:
    points = read_points(write(tmp_path / "c.ply", ply_bytes(POINTS, form, **layout)))
    assert points.dtype == np.float64 and points.flags.c_contiguous
    assert np.array_equal(points, POINTS), f"{form} {layout}"


@pytest.mark.parametrize("form", ["ascii", "binary_little_endian", "binary_big_endian"])
def test_ply_element_without_lists_before_the_vertices(tmp_path: Path, form: str) -> None:
    data = ply_bytes(POINTS, form)
    extra = b"element material 2\nproperty uchar r\nproperty float s\n"
    data = data.replace(b"element vertex", extra + b"element vertex", 1)
    head, body = data.split(b"end_header\n")
    if form == "ascii":
        records = b"1 0.5\n2 0.25\n"
    else:
        records = struct.pack(("<" if "little" in form else ">") + "BfBf", 1, 0.5, 2, 0.25)
    path = write(tmp_path / "c.ply", head + b"end_header\n" + records + body)
    assert np.array_equal(read_points(path), POINTS), form


@pytest.mark.parametrize("data", ["ascii", "binary", "binary_compressed"])
def test_pcd_encodings_give_the_points(tmp_path: Path, data: str) -> None:
    points = read_points(write(tmp_path / "c.pcd", pcd_bytes(POINTS, data)))
    assert points.dtype == np.float64 and points.flags.c_contiguous
    assert np.array_equal(points, POINTS), data


@pytest.mark.parametrize("dtype", ["<f8", ">f4", "<i2", "u1"])
@pytest.mark.parametrize("order", ["C", "F"])
def test_npy_gives_the_points(tmp_path: Path, dtype: str, order: str) -> None:
    values = np.abs(POINTS) if dtype == "u1" else POINTS
    np.save(tmp_path / "c.npy", np.asarray(values, dtype=dtype, order=order))
    points = read_points(tmp_path / "c.npy")
    assert points.dtype == np.float64 and points.flags.c_contiguous
    assert np.array_equal(points, values), f"{dtype} {order}"


def test_all_formats_agree_on_a_larger_cloud(tmp_path: Path) -> None:
    rng = np.random.default_rng(5)
    points = (rng.integers(-4000, 4000, (2000, 3)) / 4.0).astype(np.float64)
    np.save(tmp_path / "c.npy", points)
    files = [tmp_path / "c.npy"]
    for form in ("ascii", "binary_little_endian", "binary_big_endian"):
        files.append(
            write(tmp_path / f"{form}.ply", ply_bytes(points, form, types=("double",) * 3))
        )
    for data in ("ascii", "binary", "binary_compressed"):
        files.append(write(tmp_path / f"{data}.pcd", pcd_bytes_f8(points, data)))
    for path in files:
        assert np.array_equal(read_points(path), points), path.name


def pcd_bytes_f8(points: np.ndarray, data: str) -> bytes:
    """A PCD file of x, y, z as F8 and an extra F4 intensity."""
    n = len(points)
    header = (
        f"FIELDS x y z intensity\nSIZE 8 8 8 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH {n}\n"
        f"HEIGHT 1\nPOINTS {n}\nDATA {data}\n"
    ).encode()
    record = np.dtype([("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("i", "<f4")])
    rows = np.zeros(n, record)
    rows["x"], rows["y"], rows["z"] = points.T
    if data == "ascii":
        return header + "".join(f"{r[0]!r} {r[1]!r} {r[2]!r} 0\n" for r in points.tolist()).encode()
    if data == "binary":
        return header + rows.tobytes()
    raw = b"".join(rows[name].tobytes() for name in record.names)
    packed = lzf_compress(raw)
    return header + struct.pack("<II", len(packed), len(raw)) + packed


def test_compressor_emits_literals_and_back_references() -> None:
    raw = bytes(range(40)) + b"xyzQxyzR" + b"abcabcabcabc" + b"\x00" * 400
    packed = lzf_compress(raw)
    controls = _lzf_controls(packed)
    assert {"literal", "reference", "long reference"} <= set(controls)
    out = np.empty(len(raw), np.uint8)
    assert pointfile._lzf_decompress(np.frombuffer(packed, np.uint8), out) == len(raw)
    assert out.tobytes() == raw


def _lzf_controls(packed: bytes) -> list[str]:
    kinds, i = [], 0
    while i < len(packed):
        ctrl = packed[i]
        if ctrl < 32:
            kinds.append("literal")
            i += ctrl + 2
        elif ctrl >> 5 == 7:
            kinds.append("long reference")
            i += 3
        else:
            kinds.append("reference")
            i += 2
    return kinds


def test_lzf_long_back_reference_by_hand() -> None:
    # One literal byte 'a', then a reference 1 back of (7 + 3) + 2 = 12 bytes: 13 'a's.
    stream = np.frombuffer(bytes([0, ord("a"), 7 << 5, 3, 0]), np.uint8)
    out = np.empty(13, np.uint8)
    assert pointfile._lzf_decompress(stream, out) == 13
    assert out.tobytes() == b"a" * 13


@pytest.mark.parametrize(
    ("stream", "code"),
    [
        (bytes([5, 1, 2]), -1),  # literal run past the input
        (bytes([0, 1, 7 << 5]), -1),  # reference without its length byte
        (bytes([0, 1, 1 << 5]), -1),  # reference without its offset byte
        (bytes([0, 1, 1 << 5, 5]), -3),  # reference before the output's start
        (bytes([0, 1, 7 << 5, 250, 0]), -2),  # reference past the output's end
        (bytes([31, *range(32)]), -2),  # literal past the output's end
    ],
)
def test_lzf_damaged_streams_stop_in_bounds(stream: bytes, code: int) -> None:
    out = np.zeros(16, np.uint8)
    assert pointfile._lzf_decompress(np.frombuffer(stream, np.uint8), out) == code


def test_nan_points_are_dropped(tmp_path: Path) -> None:
    organised = POINTS.copy()
    organised[[1, 3], :2] = np.nan  # an organised cloud's missing returns
    for data in ("ascii", "binary", "binary_compressed"):
        points = read_points(write(tmp_path / "c.pcd", pcd_bytes(organised, data)))
        assert np.array_equal(points, POINTS[[0, 2, 4]]), data
    np.save(tmp_path / "c.npy", organised)
    assert np.array_equal(read_points(tmp_path / "c.npy"), POINTS[[0, 2, 4]])


def test_organised_width_and_height(tmp_path: Path) -> None:
    points = np.tile(POINTS[:2], (3, 1))  # 6 points, 3 x 2
    assert len(read_points(write(tmp_path / "c.pcd", pcd_bytes(points, "binary", width=3)))) == 6


# -- point clouds: refusals -------------------------------------------------------------------


def test_extension_and_missing_file(tmp_path: Path) -> None:
    path = write(tmp_path / "c.xyz", b"0 0 0\n")
    refusal(lambda: read_points(path), "c.xyz", "unknown extension '.xyz'", ".ply, .pcd, .npy")
    assert FORMATS == (".ply", ".pcd", ".npy")
    message = refusal(
        lambda: read_points(tmp_path / "gone.ply", source=Path("s.yaml"), where="obstacle 'a': ")
    )
    assert message == f"s.yaml: obstacle 'a': point cloud {tmp_path / 'gone.ply'} not found"


@pytest.mark.parametrize(
    ("values", "fragments"),
    [
        (np.zeros((0, 3)), ["no points"]),
        (np.full((2, 3), np.nan), ["no points (all 2 have NaN coordinates"]),
        (np.array([[0.0, 0, 0], [1, np.inf, 0]]), ["coordinate y of point 1", "is infinite"]),
        (np.array([[0.0, 0, -2e4]]), ["coordinate z of point 0 (counting from 0) is -20000"]),
        (np.zeros((2, 2)), ["shape is (2, 2); valid: (N, 3)"]),
        (np.zeros(3), ["shape is (3,)"]),
        (np.zeros((2, 3), complex), ["dtype is <c16", "valid: integers or floats"]),
        (np.zeros((2, 3), bool), ["dtype is |b1"]),
        (np.zeros(2, [("x", "f8"), ("y", "f8"), ("z", "f8")]), ["dtype is structured"]),
    ],
)
def test_npy_refusals(tmp_path: Path, values: np.ndarray, fragments: list[str]) -> None:
    np.save(tmp_path / "c.npy", values)
    refusal(lambda: read_points(tmp_path / "c.npy"), "c.npy", *fragments)


def test_npy_pickles_truncation_and_garbage(tmp_path: Path) -> None:
    np.save(tmp_path / "c.npy", np.array([[1, 2, 3]], dtype=object), allow_pickle=True)
    refusal(lambda: read_points(tmp_path / "c.npy"), "c.npy", "dtype is |O")
    np.save(tmp_path / "c.npy", np.zeros((10, 3)))
    data = (tmp_path / "c.npy").read_bytes()
    write(tmp_path / "c.npy", data[:-8])
    refusal(lambda: read_points(tmp_path / "c.npy"), "truncated", "240 bytes")
    write(tmp_path / "c.npy", b"not numpy at all")
    refusal(lambda: read_points(tmp_path / "c.npy"), "c.npy", "not a valid .npy file")


def test_too_many_points_refused_from_the_header(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(pointfile, "MAX_POINTS", 4)
    for path in (
        write(tmp_path / "c.ply", ply_bytes(POINTS, "binary_little_endian")),
        write(tmp_path / "c.pcd", pcd_bytes(POINTS, "binary")),
    ):
        refusal(partial(read_points, path), path.name, "5 points, more than the limit of 4")
    np.save(tmp_path / "c.npy", POINTS)
    refusal(lambda: read_points(tmp_path / "c.npy"), "5 points, more than the limit of 4")


def test_file_too_large(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(pointfile, "MAX_WORLD_FILE_BYTES", 100)
    path = write(tmp_path / "c.pcd", pcd_bytes(POINTS, "binary"))
    refusal(lambda: read_points(path), "c.pcd", "more than the limit")


PLY_ASCII = ply_bytes(POINTS, "ascii").decode()


@pytest.mark.parametrize(
    ("old", "new", "fragments"),
    [
        ("ply\n", "PLY\n", ["PLY header line 1: 'PLY' is not 'ply'"]),
        ("format ascii 1.0", "format ascii 2.0", ["line 2", "valid choices: ascii 1.0"]),
        ("format ascii 1.0", "comment", ["no 'format' line"]),
        ("property float x", "property float32x x", ["unknown type 'float32x'", "uchar"]),
        ("property float x", "property float", ["expected 'property TYPE NAME'"]),
        ("property float x", "property float u", ["property 'x' of element 'vertex' is missing"]),
        (
            "property float nx",
            "property float x",
            ["property 'x' of element 'vertex' appears twice"],
        ),
        ("element vertex 5", "element vertex five", ["expected 'element NAME COUNT'"]),
        ("element vertex 5", "element point 5", ["no 'vertex' element (elements: point, face)"]),
        ("element vertex 5", "element vertex 6", ["PLY vertex data: invalid column index 4"]),
        ("element vertex 5", "element vertex 9", ["truncated: element 'vertex'"]),
        ("comment made", "remark made", ["unknown keyword 'remark'", "valid: format"]),
        ("end_header", "end_head", ["no 'end_header' line"]),
        ("list uchar int", "list float int", ["a list's length type must be an integer type"]),
        ("ply\nformat ascii 1.0\n", "ply\nproperty float w\nformat ascii 1.0\n", ["before any"]),
        ("\n7 0 1 0.5 2 9\n", "\n7 0 one 0.5 2 9\n", ["PLY vertex data", "'one'"]),
    ],
)
def test_ply_refusals(tmp_path: Path, old: str, new: str, fragments: list[str]) -> None:
    assert old in PLY_ASCII
    path = write(tmp_path / "c.ply", PLY_ASCII.replace(old, new, 1).encode())
    refusal(lambda: read_points(path), f"point cloud {path}: ", *fragments)


def test_ply_binary_truncated(tmp_path: Path) -> None:
    for layout in ({}, {"before": True}, {"list_in_vertex": True}):
        data = ply_bytes(POINTS, "binary_little_endian", **layout)
        cut = data.index(b"end_header\n") + 11 + 20
        path = write(tmp_path / "c.ply", data[:cut])
        refusal(partial(read_points, path), "c.ply", "truncated: element", "runs past the end")


def test_ply_binary_negative_list_length(tmp_path: Path) -> None:
    data = ply_bytes(POINTS, "binary_little_endian", before=True)
    data = data.replace(b"property list uchar int ids", b"property list char int ids")
    body = data.index(b"end_header\n") + 11
    path = write(tmp_path / "c.ply", data[:body] + b"\xff" + data[body + 1 :])
    refusal(lambda: read_points(path), "element 'camera': a list has a negative length")


PCD_ASCII = pcd_bytes(POINTS, "ascii").decode()


@pytest.mark.parametrize(
    ("old", "new", "fragments"),
    [
        ("FIELDS x normal", "FIELDS u normal", ["field 'x' is missing; x, y and z are needed"]),
        ("TYPE F F F U I F", "TYPE F F F U Q F", ["type 'Q' of field 'z'; valid: I, U, F"]),
        ("SIZE 8 4 4 1 2 4", "SIZE 8 4 4 1 3 4", ["size '3' of field 'z' (type I); valid: 1, 2"]),
        ("SIZE 8 4 4 1 2 4", "SIZE 8 4 2 1 2 4", ["size '2' of field 'y' (type F); valid: 4, 8"]),
        ("SIZE 8 4 4 1 2 4", "SIZE 8 4 4 1 2", ["5 values for 6 FIELDS"]),
        ("COUNT 1 3 1 1 1 1", "COUNT 3 1 1 1 1 1", ["field 'x' has COUNT 3; valid: 1"]),
        ("COUNT 1 3 1 1 1 1", "COUNT 1 0 1 1 1 1", ["count '0' of field 'normal'"]),
        ("POINTS 5", "POINTS 6", ["POINTS 6 is not WIDTH x HEIGHT = 5 x 1"]),
        ("POINTS 5", "POINTS -5", ["line 10 'POINTS -5': expected one whole number"]),
        ("WIDTH 5\nHEIGHT 1\n", "WIDTH 6\n", ["POINTS 5 is not WIDTH x HEIGHT = 6 x 1"]),
        ("DATA ascii", "DATA text", ["unknown DATA; valid: ascii, binary, binary_compressed"]),
        ("DATA ascii", "DATUM ascii", ["no 'DATA' line"]),
        ("VERSION 0.7", "VERSION 0.7\nVERSION 0.7", ["a second VERSION line"]),
        ("VERSION 0.7", "SPEED 9", ["unknown keyword 'SPEED'; valid: VERSION, FIELDS"]),
        ("TYPE F F F U I F\n", "", ["no TYPE line"]),
        ("\n0.0 0.0 0.0 1.0 1.0", "\n0.0 0.0 0.0 1.0 x", ["DATA ascii", "'x'"]),
    ],
)
def test_pcd_refusals(tmp_path: Path, old: str, new: str, fragments: list[str]) -> None:
    assert old in PCD_ASCII
    path = write(tmp_path / "c.pcd", PCD_ASCII.replace(old, new, 1).encode())
    refusal(lambda: read_points(path), f"point cloud {path}: ", *fragments)


def test_pcd_truncated_data(tmp_path: Path) -> None:
    for data, fragment in [
        ("ascii", "DATA ascii has 4"),
        ("binary", "need 155 bytes of DATA binary"),
        ("binary_compressed", "compressed bytes"),
    ]:
        good = pcd_bytes(POINTS, data)
        cut = good.rstrip(b"\n").rindex(b"\n") + 1 if data == "ascii" else len(good) - 3
        path = write(tmp_path / "c.pcd", good[:cut])
        refusal(partial(read_points, path), "c.pcd", "truncated", fragment)


def test_pcd_compressed_damage(tmp_path: Path) -> None:
    good = pcd_bytes(POINTS, "binary_compressed")
    body = good.index(b"DATA binary_compressed\n") + 23
    packed, raw = struct.unpack_from("<II", good, body)
    wrong_size = good[:body] + struct.pack("<II", packed, raw + 1) + good[body + 8 :]
    path = write(tmp_path / "c.pcd", wrong_size)
    refusal(lambda: read_points(path), "size is 156 bytes, the header's points and fields make 155")
    short = good[:body] + struct.pack("<II", packed - 2, raw) + good[body + 8 :]
    path = write(tmp_path / "c.pcd", short)
    refusal(lambda: read_points(path), "c.pcd", "damaged LZF data")
    write(tmp_path / "c.pcd", good[:body] + b"\x00")
    refusal(lambda: read_points(tmp_path / "c.pcd"), "has no size words")


# -- fuzzing ----------------------------------------------------------------------------------

FUZZ = 150


#: Header lines and words a damaged file may hold instead of its own.
ODD_LINES = [b"", b"#", b"x", b"-1", b"nan", b"1e999", b"9" * 30, b"\xff\xfe",
             b"element vertex 99999999999", b"DATA binary_compressed", b"end_header"]  # fmt: skip
ODD_WORDS = [b"0", b"-3", b"4294967296", b"double", b"list", b"F", b"U 8"]


@st.composite
def damaged(draw: st.DrawFn, data: bytes, lines: list[bytes]) -> bytes:
    """``data`` with one to three of: a truncation, a byte flipped, bytes inserted or removed,
    a header line replaced (by another line of the file, a mutation of itself, or odd text)."""
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["truncate", "flip", "insert", "delete", "line"]))
        if not data:
            break
        at = draw(st.integers(0, len(data) - 1))
        if op == "truncate":
            data = data[:at]
        elif op == "flip":
            data = data[:at] + bytes([data[at] ^ draw(st.integers(1, 255))]) + data[at + 1 :]
        elif op == "insert":
            data = data[:at] + draw(st.binary(min_size=1, max_size=8)) + data[at:]
        elif op == "delete":
            data = data[:at] + data[at + draw(st.integers(1, 16)) :]
        else:
            old = draw(st.sampled_from(lines))
            words = st.sampled_from(old.split() or [b"x"])
            mutated = st.builds(lambda w, n: w + b" " + n, words, st.sampled_from(ODD_WORDS))
            new = draw(st.one_of(st.sampled_from(lines), st.sampled_from(ODD_LINES), mutated))
            data = data.replace(old, new, 1)
    return data


def header_lines(data: bytes, end: bytes) -> list[bytes]:
    return [line for line in data[: data.index(end) + len(end)].split(b"\n") if line]


def must_read_or_refuse(read: Callable[[], object], name: str) -> None:
    try:
        read()
    except ConfigError as exc:
        assert name in str(exc), str(exc)


@pytest.fixture(scope="module")
def fuzz_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("world_fuzz")


MAP_PIXELS = np.array([[OCC, FREE, UNKNOWN, 100], [FREE, FREE, OCC, 30], [0, 255, 128, 7]])


def map_yaml_text() -> bytes:
    return (
        b"image: map.pgm\nresolution: 0.05\norigin: [-1.0, 2.5, 0.1]\nnegate: 0\n"
        b"occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n"
    )


@settings(max_examples=FUZZ)
@given(st.data())
def test_fuzz_map_yaml(fuzz_dir: Path, data: st.DataObject) -> None:
    write_pgm(fuzz_dir / "map.pgm", MAP_PIXELS)
    text = map_yaml_text()
    write(fuzz_dir / "map.yaml", data.draw(damaged(text, text.splitlines())))
    must_read_or_refuse(lambda: read_occupancy_map(fuzz_dir / "map.yaml"), "map.yaml")


def _images() -> dict[str, bytes]:
    import io

    images = {}
    for name, plain, maxval in (("p5", False, 255), ("p2", True, 255), ("p5_16", False, 65535)):
        buffer = io.BytesIO()
        pixels = MAP_PIXELS * (257 if maxval > 255 else 1)
        height, width = pixels.shape
        kind = "P2" if plain else "P5"
        header = f"{kind}\n# comment\n{width} {height}\n{maxval}\n".encode()
        if plain:
            body = " ".join(str(v) for v in pixels.ravel()).encode() + b"\n"
        else:
            body = pixels.astype(np.uint8 if maxval < 256 else ">u2").tobytes()
        buffer.write(header + body)
        images[name] = buffer.getvalue()
    for mode in ("L", "RGBA"):
        buffer = io.BytesIO()
        pixels = MAP_PIXELS.astype(np.uint8)
        if mode == "RGBA":
            pixels = np.stack([pixels, pixels, pixels, np.full_like(pixels, 200)], axis=2)
        Image.fromarray(pixels, mode).save(buffer, format="PNG")
        images[f"png_{mode}"] = buffer.getvalue()
    return images


IMAGES = _images()


@settings(max_examples=FUZZ)
@given(st.sampled_from(sorted(IMAGES)), st.data())
def test_fuzz_map_images(fuzz_dir: Path, kind: str, data: st.DataObject) -> None:
    image = IMAGES[kind]
    lines = image.split(b"\n")[:4] if kind.startswith("p") else [image[:16], image[16:33]]
    name = "map.png" if kind.startswith("png") else "map.pgm"
    write(fuzz_dir / name, data.draw(damaged(image, [line for line in lines if line])))
    (fuzz_dir / "map.yaml").write_text(f"image: {name}\nresolution: 0.05\norigin: [0, 0, 0]\n")
    must_read_or_refuse(lambda: read_occupancy_map(fuzz_dir / "map.yaml"), "map.yaml")


CLOUDS = {
    "ply_ascii": ply_bytes(POINTS, "ascii", before=True),
    "ply_le": ply_bytes(POINTS, "binary_little_endian", before=True),
    "ply_be_lists": ply_bytes(POINTS, "binary_big_endian", list_in_vertex=True),
    "ply_ascii_lists": ply_bytes(POINTS, "ascii", list_in_vertex=True),
}
PCDS = {data: pcd_bytes(POINTS, data) for data in ("ascii", "binary", "binary_compressed")}


@settings(max_examples=FUZZ)
@given(st.sampled_from(sorted(CLOUDS)), st.data())
def test_fuzz_ply(fuzz_dir: Path, kind: str, data: st.DataObject) -> None:
    good = CLOUDS[kind]
    path = write(
        fuzz_dir / "cloud.ply", data.draw(damaged(good, header_lines(good, b"end_header")))
    )
    must_read_or_refuse(lambda: read_points(path), "cloud.ply")


@settings(max_examples=FUZZ)
@given(st.sampled_from(sorted(PCDS)), st.data())
def test_fuzz_pcd(fuzz_dir: Path, kind: str, data: st.DataObject) -> None:
    good = PCDS[kind]
    path = write(fuzz_dir / "cloud.pcd", data.draw(damaged(good, header_lines(good, b"DATA"))))
    must_read_or_refuse(lambda: read_points(path), "cloud.pcd")


def _npy(values: np.ndarray) -> bytes:
    import io

    buffer = io.BytesIO()
    np.save(buffer, values)
    return buffer.getvalue()


NPYS = [_npy(POINTS), _npy(POINTS.astype(">f4")), _npy(np.asfortranarray(POINTS.astype("<i2")))]


@settings(max_examples=FUZZ)
@given(st.sampled_from(range(len(NPYS))), st.data())
def test_fuzz_npy(fuzz_dir: Path, kind: int, data: st.DataObject) -> None:
    good = NPYS[kind]
    header = good[10 : good.index(b"\n", 10)]
    pieces = [p for p in header.split(b" ") if p]
    path = write(fuzz_dir / "cloud.npy", data.draw(damaged(good, pieces)))
    must_read_or_refuse(lambda: read_points(path), "cloud.npy")
