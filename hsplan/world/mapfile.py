"""Reading ROS map_server occupancy maps: a YAML file naming an image, read into cells.

The question answered: which floor cells are occupied, free or unknown, exactly as ROS's
map_server loads the same files (ROS 1 ``map_server/src/image_loader.cpp``, ROS 2
``nav2_map_server/src/map_io.cpp``), so that a map made for a ROS robot means the same here.

The YAML file holds map_server's keys; others are ignored, as map_server ignores them:

* ``image`` (required): the image file, relative to the YAML file's folder unless absolute;
* ``resolution`` (required): the edge of a cell [m], positive;
* ``origin`` (required): ``[x, y, yaw]``, the pose in the world of the lower-left corner of the
  lower-left pixel ([m], [m], [rad]);
* ``negate`` (0, 1, true or false; default 0): white means occupied instead of free;
* ``occupied_thresh`` and ``free_thresh`` (in [0, 1], free <= occupied; defaults 0.65 and
  0.196, the values map_saver writes; map_server itself requires them);
* ``mode``: ``trinary`` (default), ``scale`` or ``raw``.

Numbers may be written as text (``5e-2``, which YAML 1.1 reads as a string but map_server's
yaml-cpp reads as a number). The image is a PGM (P5 binary or P2 text, any maxval up to
65535, read here) or any PNG, PPM, BMP, GIF, JPEG, TIFF or WEBP file Pillow opens.

Each pixel, in the order map_server computes it:

1. ``v``, its value in 0..255: the mean of its channels. The channels averaged are the
   colour channels, plus the alpha channel in trinary mode (map_server's "existing
   behaviour"). Grey+alpha counts as RGBA with R = G = B (as both loaders expand it: the
   trinary mean is (3 grey + alpha) / 4); a palette image counts as its colours (ROS 2's
   reading; ROS 1 would read the palette index); 16-bit samples are scaled by 255 / maxval.
2. With ``negate``, ``v`` becomes ``255 - v``.
3. Its occupancy probability ``p``: in raw mode ``v`` is a percentage (truncated to an
   integer, as ROS 1 stores it): ``p = v / 100`` for 0..100, unknown otherwise (255 is
   map_server's "unknown"); in trinary and scale modes ``p = (255 - v) / 255``.
4. Occupied if ``p > occupied_thresh``, free if ``p < free_thresh``, otherwise unknown. In
   scale mode map_server writes the cells in between as graded values 1..99 (and a
   transparent one as unknown); for planning a graded cell is unknown as well.

The image's top row is the map's far edge (larger y): cell ``[i, j]`` is the pixel in column
``i`` and row ``height - 1 - j``, so ``[0, 0]`` is the lower-left pixel, at the origin.

Every problem is a :class:`~hsplan.errors.ConfigError` that names the map file, the key at
fault and the valid choices. Files are bounded before they are decoded: the YAML file by
MAX_FILE_BYTES, the image by MAX_WORLD_FILE_BYTES and by MAX_MAP_CELLS pixels (read from its
header), and the map's corners by MAX_MAGNITUDE.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from hsplan.config.loading import parse_yaml
from hsplan.errors import ConfigError, FileErrors, one_line
from hsplan.io import is_file, not_a_file
from hsplan.limits import MAX_FILE_BYTES, MAX_MAGNITUDE, MAX_MAP_CELLS, MAX_WORLD_FILE_BYTES

#: map_server's modes, default first.
MODES = ("trinary", "scale", "raw")
#: What Pillow may open (PGM is read here): formats with a signature, so that a damaged file
#: is not taken for one of the formats Pillow guesses from a few header bytes (TGA, PCX), and
#: none that runs an external program (EPS).
IMAGE_FORMATS = ("PNG", "PPM", "BMP", "GIF", "JPEG", "TIFF", "WEBP")
_REQUIRED = ("image", "resolution", "origin")
_OPTIONAL = ("negate", "occupied_thresh", "free_thresh", "mode")
_KEYS_HELP = (
    f"a map_server YAML file has the keys {', '.join(_REQUIRED)} (required) and "
    f"{', '.join(_OPTIONAL)} (optional)"
)
#: Longest PGM header (comments included) [bytes].
_PGM_HEADER_BYTES = 2**20
_WHITESPACE = b" \t\r\n\v\f"
#: Edge of the tiles the image is transposed in [pixels].
_TILE = 256
#: The text form of a number yaml-cpp reads, which YAML 1.1 may leave a string ("5e-2").
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


@dataclass(frozen=True, eq=False)
class OccupancyMap:
    """A map_server map: its cells' states and where they lie in the world.

    ``eq=False``: two maps are compared by their arrays (``np.array_equal(a.state,
    b.state)``), not by ``==`` on the dataclass, which numpy arrays cannot answer.
    """

    yaml_path: Path  #: the map's YAML file
    image_path: Path  #: the image it names
    resolution: float  #: cell edge [m]
    #: x [m], y [m], yaw [rad] of the lower-left corner of the lower-left pixel in the world
    origin: tuple[float, float, float]
    #: int8 (nx, ny), read-only: 1 occupied, 0 free, -1 unknown; ``[i, j]`` is image column
    #: ``i`` (map x) and image row ``j`` counted from the bottom (map y)
    state: np.ndarray

    def occupied(self, unknown_occupied: bool) -> np.ndarray:
        """Boolean (nx, ny): the occupied cells, and the unknown ones if ``unknown_occupied``."""
        if unknown_occupied:
            return self.state != 0
        return self.state == 1

    @property
    def size(self) -> tuple[float, float]:
        """Extent of the map along its own x and y axes [m]."""
        nx, ny = self.state.shape
        return (nx * self.resolution, ny * self.resolution)


def read_occupancy_map(path: Path, *, source: Path | None = None, where: str = "") -> OccupancyMap:
    """Read a map_server map (YAML file and image) with map_server's semantics (see the module
    docstring).

    ``source`` is the file that names the map (a scene), given to every error; ``where``
    starts every error message (``"obstacle 'floor2': "``). Raises :class:`ConfigError`.
    """
    path = Path(path)
    fail = FileErrors(f"{where}map {path}", source)
    keys = _parse_keys(_read_yaml(path, fail, where), fail)
    image_path = path.parent / keys.image
    image_fail = FileErrors(f"{where}map {path}: key 'image': image {image_path}", source)

    def check_size(width: int, height: int) -> None:
        _check_extent(width, height, keys, image_fail)

    pixels, maxval = _read_pixels(image_path, image_fail, check_size)
    sums, channels = _channel_sums(pixels, keys.mode)
    state = _cells(sums, _state_table(channels * maxval, keys))
    state.flags.writeable = False
    return OccupancyMap(path, image_path, keys.resolution, keys.origin, state)


@dataclass(frozen=True)
class _Keys:
    """A map YAML file's keys, checked, defaults filled in."""

    image: str
    resolution: float
    origin: tuple[float, float, float]
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: str


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _read_yaml(path: Path, fail: FileErrors, where: str) -> dict[str, Any]:
    if not is_file(path):
        raise fail.bare(not_a_file(path))
    try:
        with path.open("rb") as handle:
            raw = handle.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise fail(f"cannot be read ({exc.strerror or exc})") from None
    if len(raw) > MAX_FILE_BYTES:
        raise fail(
            f"larger than {MAX_FILE_BYTES // 2**20} MB, the limit for a YAML file; a map's "
            "YAML file is a few lines naming its image"
        )
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise fail(f"not UTF-8 text (byte 0x{raw[exc.start]:02x}); is it the image?") from None
    try:
        data, _ = parse_yaml(text, path)
    except ConfigError as exc:  # names the file and line: "maps/f.yaml:3: malformed YAML ..."
        raise ConfigError(f"{where}map {exc}", source=fail.source) from None
    if data is None:
        raise fail(f"the file is empty; {_KEYS_HELP}")
    if not isinstance(data, dict):
        raise fail(f"expected a mapping at the top level, got {type(data).__name__}; {_KEYS_HELP}")
    return data


def _number(value: Any, key: str, fail: FileErrors) -> float:
    """A finite number within MAX_MAGNITUDE, from a YAML number or its text."""
    if isinstance(value, str) and _NUMBER.fullmatch(value.strip()):
        number = float(value)
    elif isinstance(value, int | float) and not isinstance(value, bool):
        try:
            number = float(value)
        except OverflowError:
            number = math.inf
    else:
        raise fail(f"key '{key}': {_show(value)} is not a number")
    if not math.isfinite(number):
        raise fail(f"key '{key}': {_show(value)} is not a finite number")
    if abs(number) > MAX_MAGNITUDE:
        raise fail(f"key '{key}': {number:g} is larger in magnitude than {MAX_MAGNITUDE:g}")
    return number


def _parse_keys(doc: dict[str, Any], fail: FileErrors) -> _Keys:
    for key in _REQUIRED:
        if key not in doc:
            raise fail(f"key '{key}' is missing; {_KEYS_HELP}")
    image = doc["image"]
    if not isinstance(image, str) or not image.strip() or "\x00" in image:
        raise fail(f"key 'image': {_show(image)} is not a file name (the map's image)")
    resolution = _number(doc["resolution"], "resolution", fail)
    if resolution <= 0:
        raise fail(f"key 'resolution': {resolution:g} is not positive (the cell edge [m])")
    origin = doc["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        raise fail(f"key 'origin': {_show(origin)} is not a list of 3 numbers [x, y, yaw]")
    x, y, yaw = (_number(v, f"origin[{k}]", fail) for k, v in enumerate(origin))
    negate = doc.get("negate", 0)
    if isinstance(negate, bool) or negate in (0, 1):
        negate = bool(negate)
    else:
        raise fail(f"key 'negate': {_show(negate)} is not one of 0, 1, true, false")
    occupied = _number(doc.get("occupied_thresh", 0.65), "occupied_thresh", fail)
    free = _number(doc.get("free_thresh", 0.196), "free_thresh", fail)
    for key, value in (("occupied_thresh", occupied), ("free_thresh", free)):
        if not 0.0 <= value <= 1.0:
            raise fail(f"key '{key}': {value:g} is outside [0, 1] (a probability)")
    if free > occupied:
        raise fail(
            f"key 'free_thresh': {free:g} is above occupied_thresh {occupied:g}; "
            "free_thresh must be at most occupied_thresh"
        )
    mode = doc.get("mode", MODES[0])
    if mode not in MODES:  # map_server compares the text exactly (lower case)
        raise fail(f"key 'mode': {_show(mode)} is not a mode; valid choices: {', '.join(MODES)}")
    return _Keys(image, resolution, (x, y, yaw), negate, occupied, free, mode)


def _check_extent(width: int, height: int, keys: _Keys, fail: FileErrors) -> None:
    """Refuse an empty image, more than MAX_MAP_CELLS pixels, or corners beyond MAX_MAGNITUDE;
    called with the size from the image's header, before its pixels are decoded."""
    if width <= 0 or height <= 0:
        raise fail(f"the image is {width} x {height} pixels: it has no cells")
    if width * height > MAX_MAP_CELLS:
        raise fail(
            f"the image is {width} x {height} = {width * height:,} pixels, more than the limit "
            f"of {MAX_MAP_CELLS:,} cells; use a coarser resolution or crop the map"
        )
    x, y, yaw = keys.origin
    c, s = math.cos(yaw), math.sin(yaw)
    for columns, rows in ((width, 0), (0, height), (width, height)):
        u, v = columns * keys.resolution, rows * keys.resolution
        corner = (x + c * u - s * v, y + s * u + c * v)
        if max(abs(corner[0]), abs(corner[1])) > MAX_MAGNITUDE:
            raise fail(
                f"the map reaches ({corner[0]:g}, {corner[1]:g}) m ({width} x {height} "
                f"pixels of {keys.resolution:g} m from origin ({x:g}, {y:g})), beyond "
                f"{MAX_MAGNITUDE:g} m; check keys 'resolution' and 'origin'"
            )


def _read_pixels(
    path: Path, fail: FileErrors, check_size: Callable[[int, int], None]
) -> tuple[np.ndarray, int]:
    """The pixels of an image, (h, w) or (h, w, channels) unsigned integers, and their maxval.
    ``check_size(width, height)`` runs on the header's size, before decoding."""
    if not is_file(path):
        raise fail.bare(not_a_file(path))
    try:
        size = path.stat().st_size
        with path.open("rb") as handle:
            magic = handle.read(3)
    except OSError as exc:
        raise fail(f"cannot be read ({exc.strerror or exc})") from None
    if size > MAX_WORLD_FILE_BYTES:
        raise fail(
            f"the file has {size:,} bytes, more than the limit of "
            f"{MAX_WORLD_FILE_BYTES:,} for a map image"
        )
    if magic[:2] in (b"P2", b"P5") and magic[2:3] in (b"", *(bytes([c]) for c in _WHITESPACE)):
        return _read_pgm(path, fail, check_size)
    return _read_with_pillow(path, fail, check_size)


def _pgm_header(head: bytes, fail: FileErrors) -> tuple[int, int, int, int]:
    """Width, height, maxval and the offset of the first sample of a PGM file (Netpbm: the
    magic, then three decimal numbers separated by whitespace and '#' comments, then one
    whitespace character)."""
    numbers: list[int] = []
    pos = 2
    names = ("width", "height", "maxval")
    while len(numbers) < 3:
        while pos < len(head) and (head[pos] in _WHITESPACE or head[pos] == ord("#")):
            if head[pos] == ord("#"):
                ends = [i for i in (head.find(b"\n", pos), head.find(b"\r", pos)) if i >= 0]
                pos = min(ends) if ends else len(head)
            else:
                pos += 1
        start = pos
        while pos < len(head) and 48 <= head[pos] <= 57 and pos - start <= 10:
            pos += 1
        name = names[len(numbers)]
        if pos == start or pos - start > 10:
            found = head[start : start + 12].decode("latin-1")
            what = f"{found!r} is not a number" if found else "the header ends"
            raise fail(f"PGM header: {what} where the {name} belongs")
        numbers.append(int(head[start:pos]))
    if pos >= len(head) or head[pos] not in _WHITESPACE:
        raise fail("PGM header: the maxval is not followed by whitespace and the samples")
    width, height, maxval = numbers
    if not 1 <= maxval <= 65535:
        raise fail(f"PGM header: maxval {maxval} is outside 1..65535")
    return width, height, maxval, pos + 1


def _read_pgm(
    path: Path, fail: FileErrors, check_size: Callable[[int, int], None]
) -> tuple[np.ndarray, int]:
    try:
        with path.open("rb") as handle:
            head = handle.read(_PGM_HEADER_BYTES)
            width, height, maxval, offset = _pgm_header(head, fail)
            check_size(width, height)
            data = head + handle.read()
    except OSError as exc:
        raise fail(f"cannot be read ({exc.strerror or exc})") from None
    count = width * height
    if head[:2] == b"P5":
        dtype = np.dtype(np.uint8 if maxval < 256 else ">u2")
        if len(data) - offset < count * dtype.itemsize:
            raise fail(
                f"truncated PGM: {width} x {height} samples of {dtype.itemsize} byte(s) need "
                f"{count * dtype.itemsize:,} bytes after the header, the file has "
                f"{len(data) - offset:,}"
            )
        samples = np.frombuffer(data, dtype, count=count, offset=offset)
        if dtype.itemsize == 2:
            samples = samples.astype(np.uint16)  # native byte order, for indexing
    else:
        samples = _plain_samples(data[offset:], count, fail)
    top = int(samples.max())
    if top > maxval:
        raise fail(f"PGM sample value {top} is above the header's maxval {maxval}")
    return samples.reshape(height, width), maxval


def _plain_samples(body: bytes, count: int, fail: FileErrors) -> np.ndarray:
    """The first ``count`` decimal numbers of a P2 body, parsed in numpy (digits and
    whitespace only; '#' comments removed)."""
    if b"#" in body:
        body = re.sub(rb"#[^\r\n]*", b"", body)
    chars = np.frombuffer(body, np.uint8)
    digit = (chars >= 48) & (chars <= 57)
    other = ~digit & ~np.isin(chars, np.frombuffer(_WHITESPACE, np.uint8))
    if other.any():
        bad = int(np.argmax(other))
        raise fail(f"P2 PGM: byte {body[bad : bad + 1]!r} is not part of a decimal sample")
    edges = np.diff(np.concatenate(([False], digit, [False])).astype(np.int8))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    if len(starts) < count:
        raise fail(f"truncated PGM: {count:,} samples expected, the file has {len(starts):,}")
    starts, lengths = starts[:count], (ends - starts)[:count]
    if lengths.max() > 5:
        raise fail("P2 PGM: a sample has more than 5 digits (samples are at most 65535)")
    values = np.zeros(count, np.int64)
    for k in range(int(lengths.max())):
        more = lengths > k
        values[more] = values[more] * 10 + (chars[starts[more] + k] - 48)
    if values.max() > 65535:
        raise fail("P2 PGM: a sample is above 65535")
    return values.astype(np.uint16)


def _read_with_pillow(
    path: Path, fail: FileErrors, check_size: Callable[[int, int], None]
) -> tuple[np.ndarray, int]:
    formats = ", ".join(("PGM", *IMAGE_FORMATS))
    try:
        with warnings.catch_warnings():
            # The size is checked against MAX_MAP_CELLS before decoding; Pillow's own bomb
            # check (MAX_IMAGE_PIXELS) stays as a second guard, raising DecompressionBombError.
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(path, formats=list(IMAGE_FORMATS)) as image:
                check_size(*image.size)
                image.load()
                return _pixels_of(image, fail)
    except ConfigError:
        raise
    except Image.UnidentifiedImageError:
        raise fail(f"not an image file Pillow can read; valid formats: {formats}") from None
    except Image.DecompressionBombError as exc:
        raise fail(f"refused by Pillow's decompression bomb check: {one_line(exc)}") from None
    except OSError as exc:
        raise fail(f"cannot be read ({exc.strerror or one_line(exc)})") from None
    except Exception as exc:  # Pillow's decoders raise many types on damaged data
        raise fail(f"damaged image: {type(exc).__name__}: {one_line(exc)}") from None


def _pixels_of(image: Image.Image, fail: FileErrors) -> tuple[np.ndarray, int]:
    """An opened image's pixels as grey, grey+alpha, RGB or RGBA bytes, or 16-bit grey."""
    mode = image.mode
    if mode.startswith("I;16") or mode == "I":  # 16-bit grey (PNG, TIFF)
        values = np.asarray(image).astype(np.int64)
        return np.clip(values, 0, 65535).astype(np.uint16), 65535
    if mode in ("L", "LA", "RGB", "RGBA"):
        return np.asarray(image), 255
    if mode == "1":
        return np.asarray(image.convert("L")), 255
    if mode in ("P", "PA"):
        alpha = mode == "PA" or "transparency" in image.info
        return np.asarray(image.convert("RGBA" if alpha else "RGB")), 255
    if mode in ("La", "RGBa", "RGBX", "CMYK", "YCbCr", "LAB", "HSV"):
        return np.asarray(image.convert("RGBA" if "A" in image.getbands() else "RGB")), 255
    raise fail(
        f"colour type {mode!r} cannot be read as occupancy; valid: grey, grey+alpha, RGB, "
        "RGBA, palette, 16-bit grey"
    )


def _channel_sums(pixels: np.ndarray, mode: str) -> tuple[np.ndarray, int]:
    """Per pixel, the sum of the channels map_server averages, and how many they are (the
    alpha channel counts in trinary mode only; grey+alpha is RGBA with R = G = B)."""
    if pixels.ndim == 2:
        return pixels, 1
    alpha = pixels.shape[2] in (2, 4)
    if pixels.shape[2] == 2:
        colour = pixels[..., 0].astype(np.uint16) * 3
    else:  # faster than .sum(axis=2) over a short last axis
        colour = pixels[..., 0].astype(np.uint16) + pixels[..., 1] + pixels[..., 2]
    if alpha and mode == "trinary":
        return colour + pixels[..., -1], 4
    return colour, 3


def _cells(sums: np.ndarray, table: np.ndarray) -> np.ndarray:
    """``table[sums]`` as cells: (width, height), row 0 of the image last, C-contiguous.

    Built tile by tile: numpy's transposing copy of a whole large image is bound by cache
    misses (120 ms for 4000 x 4000 pixels, 17 ms in tiles of 256 x 256). Thin images get
    longer tiles, so that the loop stays short."""
    height, width = sums.shape
    rows = sums[::-1]
    tile_rows = max(_TILE, _TILE * _TILE // min(width, _TILE))
    tile_columns = max(_TILE, _TILE * _TILE // min(height, _TILE))
    cells = np.empty((width, height), np.int8)
    for r in range(0, height, tile_rows):
        for c in range(0, width, tile_columns):
            block = rows[r : r + tile_rows, c : c + tile_columns]
            cells[c : c + tile_columns, r : r + tile_rows] = table[block].T
    return cells


def _state_table(top: int, keys: _Keys) -> np.ndarray:
    """The state (int8) of every channel sum 0..top, computed as map_server does in double
    precision: sum s of n channels of maxval m has the value v = 255 s / (n m)."""
    sums = np.arange(top + 1, dtype=np.float64)
    value = sums * 255.0 / top
    if keys.negate:
        value = 255.0 - value
    if keys.mode == "raw":
        percent = np.floor(value)
        known = percent <= 100.0
        p = np.where(known, percent / 100.0, np.nan)
    else:
        known = np.ones(len(sums), dtype=bool)
        p = (255.0 - value) / 255.0
    state = np.full(len(sums), -1, dtype=np.int8)
    state[known & (p > keys.occupied_thresh)] = 1
    state[known & (p < keys.free_thresh)] = 0
    return state
