"""Reading point clouds (PLY, PCD, NPY files) into an (N, 3) array of world points [m].

A point cloud is an obstacle made of points: the three formats a robotics user has one in,
read without PCL or Open3D, in numpy (record layouts become structured dtypes) with numba for
the two loops that cannot be vectorised (LZF decompression, and walking binary PLY records
that hold lists).

* ``.npy``: one array of shape (N, 3), of integers or floats (no pickles, records or
  complex numbers); its header is checked before the data is read.
* ``.ply``: ascii, binary_little_endian or binary_big_endian 1.0; the ``x``, ``y``, ``z``
  properties of the ``vertex`` element, of any numeric type. Other vertex properties (colour,
  normals) are skipped, elements before the vertices are skipped record by record (lists
  included), elements after them are not read. An ascii file holds one record per line.
* ``.pcd``: PCL's format, DATA ascii, binary (records, little-endian) or binary_compressed
  (a uint32 compressed size, a uint32 uncompressed size, then LZF data laid out field by
  field: all x values, then all y values, ...); fields ``x``, ``y``, ``z`` of any PCD type
  (F4, F8, I or U of 1, 2, 4 or 8 bytes), other fields (of any COUNT) skipped. VIEWPOINT is
  ignored: the points are taken as they are, in the world frame. POINTS may be left out
  (WIDTH x HEIGHT); if both are given they must agree.

Then, whatever the format: points with a NaN coordinate are dropped (organised clouds mark
missing returns with NaN), and the file is refused if a coordinate is infinite or larger in
magnitude than MAX_MAGNITUDE, if no point is left, or if it states more than MAX_POINTS
points (checked from the header, before the data is read). Files larger than
MAX_WORLD_FILE_BYTES are refused unread. Every problem is a
:class:`~hsplan.errors.ConfigError` that names the file, the header line or field at fault
and the valid choices; damaged data never reads out of bounds.
"""

from __future__ import annotations

import io
import struct
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from hsplan.errors import ConfigError, FileErrors, one_line
from hsplan.io import is_file, not_a_file
from hsplan.limits import MAX_MAGNITUDE, MAX_POINTS, MAX_WORLD_FILE_BYTES

#: The extensions read, one per format.
FORMATS = (".ply", ".pcd", ".npy")
#: Longest PLY or PCD header [bytes].
_HEADER_BYTES = 2**20
#: PLY's scalar types (names of PLY 1.0 and their sized aliases) as numpy type codes.
_PLY_TYPES = {
    "char": "i1", "uchar": "u1", "short": "i2", "ushort": "u2", "int": "i4", "uint": "u4",
    "float": "f4", "double": "f8", "int8": "i1", "uint8": "u1", "int16": "i2",
    "uint16": "u2", "int32": "i4", "uint32": "u4", "float32": "f4", "float64": "f8",
}  # fmt: skip
_PLY_FORMATS = ("ascii", "binary_little_endian", "binary_big_endian")
_PLY_KEYWORDS = "format, element, property, comment, obj_info, end_header"
_PCD_KEYS = ("VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT",
             "POINTS", "DATA")  # fmt: skip
_PCD_DATA = ("ascii", "binary", "binary_compressed")
_PCD_SIZES = {"I": (1, 2, 4, 8), "U": (1, 2, 4, 8), "F": (4, 8)}
_AXES = ("x", "y", "z")


def read_points(path: Path, *, source: Path | None = None, where: str = "") -> np.ndarray:
    """The points of a ``.ply``, ``.pcd`` or ``.npy`` file: float64, C-contiguous (N, 3), in
    the world frame [m], NaN points dropped (see the module docstring).

    ``source`` is the file that names the cloud (a scene), given to every error; ``where``
    starts every error message (``"obstacle 'shelf': "``). Raises :class:`ConfigError`.
    """
    path = Path(path)
    fail = FileErrors(f"{where}point cloud {path}", source)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise fail(
            f"unknown extension {path.suffix or '(none)'!r}; valid extensions: {', '.join(FORMATS)}"
        )
    if not is_file(path):
        raise fail.bare(not_a_file(path))
    try:
        size = path.stat().st_size
        if size > MAX_WORLD_FILE_BYTES:
            raise fail(
                f"the file has {size:,} bytes, more than the limit of "
                f"{MAX_WORLD_FILE_BYTES:,} for a point cloud"
            )
        if suffix == ".npy":
            points = _read_npy(path, fail)
        else:
            data = path.read_bytes()
            points = _read_ply(data, fail) if suffix == ".ply" else _read_pcd(data, fail)
    except OSError as exc:
        raise fail(f"cannot be read ({exc.strerror or exc})") from None
    return _finish(points, fail)


def _show(text: str) -> str:
    return repr(text if len(text) <= 60 else text[:57] + "...")


def _count(word: str) -> int | None:
    """A non-negative decimal count (ASCII digits, at most 18 of them), or None."""
    return int(word) if word.isascii() and word.isdigit() and len(word) <= 18 else None


def _check_count(count: int, fail: FileErrors, what: str) -> None:
    if count > MAX_POINTS:
        raise fail(
            f"{what} {count:,} points, more than the limit of {MAX_POINTS:,}; thin the cloud "
            "(a voxel grid filter, for instance)"
        )


def _finish(points: np.ndarray, fail: FileErrors) -> np.ndarray:
    """Drop NaN points; refuse infinite or too large coordinates and an empty cloud."""
    points = np.asarray(points, dtype=np.float64)
    valid = ~np.isnan(points).any(axis=1)
    kept = points if valid.all() else points[valid]
    if len(kept) == 0:
        nan = f" (all {len(points):,} have NaN coordinates, marking invalid points)"
        raise fail("no points" + (nan if len(points) else ""))
    _check_count(len(kept), fail, "the file has")
    large = np.abs(kept) > MAX_MAGNITUDE
    if large.any():
        row, column = divmod(int(np.argmax(large)), 3)
        value = kept[row, column]
        index = int(np.flatnonzero(valid)[row])
        what = "is infinite" if np.isinf(value) else f"is {value:g}"
        raise fail(
            f"coordinate {_AXES[column]} of point {index} (counting from 0) {what}, beyond "
            f"{MAX_MAGNITUDE:g} m"
        )
    return np.ascontiguousarray(kept)


def _header_lines(
    data: bytes, last: Callable[[str], bool], fail: FileErrors, missing: str
) -> tuple[list[str], int]:
    """The header's lines (``last`` tells the final one) and the offset of the data after it."""
    lines: list[str] = []
    pos, limit = 0, min(len(data), _HEADER_BYTES)
    while True:
        end = data.find(b"\n", pos, limit)
        if end < 0 and limit == len(data) and pos < limit:
            end = limit  # the final header line ends the file
        if end < 0:
            where = "the file" if limit == len(data) else f"the first {_HEADER_BYTES:,} bytes"
            raise fail(f"{missing} in {where} (truncated, or not a header)")
        lines.append(data[pos:end].decode("latin-1").rstrip("\r"))
        pos = end + 1
        if last(lines[-1]):
            return lines, min(pos, len(data))


# -- NPY ------------------------------------------------------------------------------------


def _read_npy(path: Path, fail: FileErrors) -> np.ndarray:
    with path.open("rb") as handle:
        try:
            version = np.lib.format.read_magic(handle)
            if version == (1, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_1_0(handle)
            elif version == (2, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_2_0(handle)
            else:
                raise fail(
                    f"npy format version {version[0]}.{version[1]}; valid versions: 1.0, 2.0 "
                    "(as numpy.save writes an array of numbers)"
                )
        except ConfigError:
            raise
        except Exception as exc:  # numpy raises ValueError, EOFError, SyntaxError, ...
            raise fail(f"not a valid .npy file ({one_line(exc)})") from None
        if dtype.kind not in "iuf":
            raise fail(
                f"the array's dtype is {dtype.str if dtype.fields is None else 'structured'} "
                f"({dtype}); valid: integers or floats (a plain (N, 3) array)"
            )
        if len(shape) != 2 or shape[1] != 3:
            raise fail(f"the array's shape is {shape}; valid: (N, 3), one x, y, z row per point")
        count = int(shape[0])
        _check_count(count, fail, "the array has")
        offset = handle.tell()
        need = count * 3 * dtype.itemsize
        have = path.stat().st_size - offset
        if have < need:
            raise fail(f"truncated: a {shape} array needs {need:,} bytes of data, found {have:,}")
        values = np.fromfile(handle, dtype=dtype, count=count * 3)
    return values.reshape((count, 3), order="F" if fortran else "C")


# -- PLY ------------------------------------------------------------------------------------


@dataclass
class _PlyProperty:
    name: str
    code: str  #: numpy type code of the value (of a list's items)
    count_code: str | None  #: numpy type code of a list's length; None for a scalar


@dataclass
class _PlyElement:
    name: str
    count: int
    line: int
    properties: list[_PlyProperty] = field(default_factory=list)

    @property
    def has_lists(self) -> bool:
        return any(p.count_code is not None for p in self.properties)


def _ply_type(word: str, line: int, text: str, fail: FileErrors) -> str:
    if word not in _PLY_TYPES:
        raise fail(
            f"PLY header line {line} {_show(text)}: unknown type {_show(word)}; valid types: "
            f"{', '.join(_PLY_TYPES)}"
        )
    return _PLY_TYPES[word]


def _ply_header(data: bytes, fail: FileErrors) -> tuple[str, list[_PlyElement], int]:
    """The format, the elements and the offset of the body of a PLY file."""
    lines, body = _header_lines(
        data, lambda line: line.strip() == "end_header", fail, "no 'end_header' line"
    )
    if lines[0].strip() != "ply":
        raise fail(f"PLY header line 1: {_show(lines[0])} is not 'ply'; is this a PLY file?")
    form: str | None = None
    elements: list[_PlyElement] = []
    for number, text in enumerate(lines[1:-1], start=2):
        words = text.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        at = f"PLY header line {number} {_show(text)}"
        if words[0] == "format":
            if len(words) != 3 or words[1] not in _PLY_FORMATS or words[2] != "1.0":
                choices = ", ".join(f"{f} 1.0" for f in _PLY_FORMATS)
                raise fail(f"{at}: unknown format; valid choices: {choices}")
            if form is not None:
                raise fail(f"{at}: a second 'format' line")
            form = words[1]
        elif words[0] == "element":
            count = _count(words[2]) if len(words) == 3 else None
            if count is None:
                raise fail(f"{at}: expected 'element NAME COUNT' (COUNT a whole number)")
            elements.append(_PlyElement(words[1], count, number))
        elif words[0] == "property":
            if not elements:
                raise fail(f"{at}: a property before any 'element' line")
            if len(words) == 5 and words[1] == "list":
                count_code = _ply_type(words[2], number, text, fail)
                if count_code[0] == "f":
                    raise fail(f"{at}: a list's length type must be an integer type")
                code = _ply_type(words[3], number, text, fail)
                elements[-1].properties.append(_PlyProperty(words[4], code, count_code))
            elif len(words) == 3 and words[1] != "list":
                code = _ply_type(words[1], number, text, fail)
                elements[-1].properties.append(_PlyProperty(words[2], code, None))
            else:
                raise fail(
                    f"{at}: expected 'property TYPE NAME' or "
                    "'property list COUNT_TYPE ITEM_TYPE NAME'"
                )
        else:
            raise fail(f"{at}: unknown keyword {_show(words[0])}; valid: {_PLY_KEYWORDS}")
    if form is None:
        raise fail(f"PLY header: no 'format' line; valid: {', '.join(_PLY_FORMATS)} (1.0)")
    return form, elements, body


def _ply_vertex(elements: list[_PlyElement], fail: FileErrors) -> tuple[int, list[int]]:
    """The index of the vertex element and of its x, y, z properties."""
    names = [e.name for e in elements]
    if "vertex" not in names:
        raise fail(f"PLY header: no 'vertex' element (elements: {', '.join(names) or 'none'})")
    vertex = elements[names.index("vertex")]
    props = [p.name for p in vertex.properties]
    slots = []
    for axis in _AXES:
        if props.count(axis) != 1:
            problem = "is missing" if axis not in props else "appears twice"
            raise fail(
                f"PLY header line {vertex.line}: property {axis!r} of element 'vertex' "
                f"{problem} (properties: {', '.join(props) or 'none'}); x, y and z are needed"
            )
        if vertex.properties[props.index(axis)].count_code is not None:
            raise fail(f"PLY header: vertex property {axis!r} is a list; it must be a number")
        slots.append(props.index(axis))
    _check_count(vertex.count, fail, f"PLY header line {vertex.line}: element 'vertex' has")
    return names.index("vertex"), slots


def _read_ply(data: bytes, fail: FileErrors) -> np.ndarray:
    form, elements, body = _ply_header(data, fail)
    index, slots = _ply_vertex(elements, fail)
    if form == "ascii":
        return _ply_ascii(data[body:], elements, index, slots, fail)
    endian = "<" if form == "binary_little_endian" else ">"
    buffer = np.frombuffer(data, np.uint8)
    pos = body
    for element in elements[:index]:
        pos = _skip_binary(buffer, pos, element, endian, fail)
    vertex = elements[index]
    if not vertex.has_lists:
        sizes = [np.dtype(p.code).itemsize for p in vertex.properties]
        offsets = np.concatenate(([0], np.cumsum(sizes)))
        record = np.dtype(
            {
                "names": list(_AXES),
                "formats": [endian + vertex.properties[s].code for s in slots],
                "offsets": [int(offsets[s]) for s in slots],
                "itemsize": int(offsets[-1]),
            }
        )
        _need(pos + vertex.count * record.itemsize, len(data), vertex, fail)
        values = np.frombuffer(data, record, count=vertex.count, offset=pos)
        return np.column_stack([values[axis].astype(np.float64) for axis in _AXES])
    starts = np.empty((vertex.count, 3), np.int64)
    _walk(buffer, pos, vertex, endian, slots, starts, fail)
    points = np.empty((vertex.count, 3))
    for column, slot in enumerate(slots):
        kind = np.dtype(endian + vertex.properties[slot].code)
        window = starts[:, column, None] + np.arange(kind.itemsize)
        points[:, column] = buffer[window].view(kind).ravel()
    return points


def _truncated(element: _PlyElement, fail: FileErrors) -> ConfigError:
    return fail(
        f"truncated: element {element.name!r} ({element.count:,} record(s), header line "
        f"{element.line}) runs past the end of the file"
    )


def _need(end: int, size: int, element: _PlyElement, fail: FileErrors) -> None:
    if end > size:
        raise _truncated(element, fail)


def _skip_binary(
    buffer: np.ndarray, pos: int, element: _PlyElement, endian: str, fail: FileErrors
) -> int:
    """The offset just after the binary records of ``element``."""
    if not element.has_lists:
        end = pos + element.count * sum(np.dtype(p.code).itemsize for p in element.properties)
        _need(end, len(buffer), element, fail)
        return end
    return _walk(buffer, pos, element, endian, [], np.empty((0, 3), np.int64), fail)


def _walk(
    buffer: np.ndarray,
    pos: int,
    element: _PlyElement,
    endian: str,
    slots: list[int],
    starts: np.ndarray,
    fail: FileErrors,
) -> int:
    """Walk binary records holding lists (numba), filling ``starts`` with where the
    properties ``slots`` of each record begin; the offset after the last record."""
    props = element.properties
    count_size = np.array([np.dtype(p.count_code).itemsize if p.count_code else 0 for p in props])
    signed = np.array([p.count_code is not None and p.count_code[0] == "i" for p in props])
    item_size = np.array([np.dtype(p.code).itemsize for p in props])
    slot = np.full(len(props), -1, np.int64)
    slot[slots] = np.arange(len(slots))
    end = _walk_records(
        buffer, pos, element.count, count_size, signed, item_size, endian == ">", slot, starts
    )
    if end == -2:
        raise fail(f"element {element.name!r}: a list has a negative length (damaged data)")
    if end < 0:
        raise _truncated(element, fail)
    return int(end)


@njit(cache=True)
def _walk_records(
    buffer: np.ndarray,
    pos: int,
    count: int,
    count_size: np.ndarray,
    signed: np.ndarray,
    item_size: np.ndarray,
    big: bool,
    slot: np.ndarray,
    starts: np.ndarray,
) -> int:
    """Offset after ``count`` records from ``pos``, recording in ``starts[r, slot[p]]`` where
    property p of record r begins; -1 if the records run past the end, -2 for a negative list
    length. Each list takes at least its length's bytes, so a damaged count ends the loop at
    the end of the buffer."""
    size = buffer.shape[0]
    store = starts.shape[0] > 0
    for r in range(count):
        for p in range(count_size.shape[0]):
            if store and slot[p] >= 0:
                starts[r, slot[p]] = pos
            width = count_size[p]
            if width == 0:
                pos += item_size[p]
            else:
                if pos + width > size:
                    return -1
                length = 0
                for k in range(width):
                    byte = buffer[pos + width - 1 - k] if big else buffer[pos + k]
                    length |= int(byte) << (8 * k)
                if signed[p] and length >= 1 << (8 * width - 1):
                    length -= 1 << (8 * width)
                if length < 0:
                    return -2
                pos += width + length * item_size[p]
            if pos > size:
                return -1
    return pos


def _ply_ascii(
    body: bytes, elements: list[_PlyElement], index: int, slots: list[int], fail: FileErrors
) -> np.ndarray:
    """The x, y, z columns of the vertex lines (one record per line, the lines of the
    elements before them skipped)."""
    vertex = elements[index]
    skip = sum(e.count for e in elements[:index])
    if skip + vertex.count > body.count(b"\n") + 1:
        raise _truncated(vertex, fail)
    text = body.decode("latin-1")
    first_list = next(
        (k for k, p in enumerate(vertex.properties) if p.count_code), len(vertex.properties)
    )
    if max(slots) < first_list:  # x, y, z at fixed columns
        points = _loadtxt(text, slots, skip, vertex.count, fail, "PLY vertex data")
    else:
        points = _ply_ascii_lists(text, vertex, skip, slots, fail)
    if len(points) < vertex.count:
        raise _truncated(vertex, fail)
    return points


def _ply_ascii_lists(
    text: str, vertex: _PlyElement, skip: int, slots: list[int], fail: FileErrors
) -> np.ndarray:
    """Vertex lines where a list comes before x, y or z: parsed line by line."""
    lines = text.split("\n")[skip : skip + vertex.count]
    rows = []
    for number, line in enumerate(lines, start=1):
        words, at, row = line.split(), 0, ["", "", ""]
        try:
            for k, prop in enumerate(vertex.properties):
                if k in slots:
                    row[slots.index(k)] = words[at]
                length = int(words[at]) if prop.count_code else 0
                if length < 0:
                    raise ValueError(f"negative list length {length}")
                at += 1 + length
            rows.append([float(v) for v in row])
        except (IndexError, ValueError) as exc:
            raise fail(
                f"PLY vertex line {number}: {_show(line)} does not match the vertex "
                f"properties ({one_line(exc)})"
            ) from None
    return np.array(rows, dtype=np.float64).reshape(-1, 3)


def _loadtxt(
    text: str, columns: list[int], skip: int, count: int, fail: FileErrors, what: str
) -> np.ndarray:
    if count == 0:
        return np.empty((0, 3))
    try:
        with warnings.catch_warnings():
            # Blank lines are skipped, and input without rows is said below; not warnings.
            warnings.simplefilter("ignore", UserWarning)
            return np.loadtxt(
                io.StringIO(text),
                dtype=np.float64,
                comments=None,
                usecols=columns,
                skiprows=skip,
                max_rows=count,
                ndmin=2,
            )
    except (ValueError, OverflowError) as exc:
        raise fail(f"{what}: {one_line(exc)} (rows counted from the first data line)") from None


# -- PCD ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _PcdField:
    name: str
    kind: str  #: "I", "U" or "F"
    size: int  #: bytes of one value
    count: int  #: values per point
    offset: int  #: bytes before it in a record

    @property
    def dtype(self) -> np.dtype:
        return np.dtype(f"<{self.kind.lower()}{self.size}")  # PCL writes little-endian


def _pcd_header(data: bytes, fail: FileErrors) -> tuple[list[_PcdField], int, str, int]:
    """The fields, the point count, the DATA kind and the data offset of a PCD file."""
    lines, body = _header_lines(
        data, lambda line: line.split()[:1] == ["DATA"], fail, "no 'DATA' line"
    )
    header: dict[str, tuple[int, list[str]]] = {}
    for number, text in enumerate(lines, start=1):
        words = text.split()
        if not words or words[0].startswith("#"):
            continue
        at = f"PCD header line {number} {_show(text)}"
        if words[0] not in _PCD_KEYS:
            raise fail(f"{at}: unknown keyword {_show(words[0])}; valid: {', '.join(_PCD_KEYS)}")
        if words[0] in header:
            raise fail(f"{at}: a second {words[0]} line")
        header[words[0]] = (number, words[1:])

    def line(key: str) -> str:
        number = header[key][0]
        return f"PCD header line {number} {_show(lines[number - 1])}"

    for key in ("FIELDS", "SIZE", "TYPE"):
        if key not in header:
            raise fail(f"PCD header: no {key} line; a PCD header has {', '.join(_PCD_KEYS)}")
    names = header["FIELDS"][1]
    if not names:
        raise fail(f"{line('FIELDS')}: no field names")
    counts_given = header.get("COUNT", (0, ["1"] * len(names)))[1]
    for key, values in (("SIZE", header["SIZE"][1]), ("TYPE", header["TYPE"][1])):
        if len(values) != len(names):
            raise fail(f"{line(key)}: {len(values)} values for {len(names)} FIELDS")
    if len(counts_given) != len(names):
        raise fail(f"{line('COUNT')}: {len(counts_given)} values for {len(names)} FIELDS")
    fields, offset = [], 0
    for name, kind, size_word, count_word in zip(
        names, header["TYPE"][1], header["SIZE"][1], counts_given, strict=True
    ):
        if kind not in _PCD_SIZES:
            raise fail(f"{line('TYPE')}: type {_show(kind)} of field {name!r}; valid: I, U, F")
        size = _count(size_word)
        if size not in _PCD_SIZES[kind]:
            valid = ", ".join(map(str, _PCD_SIZES[kind]))
            raise fail(
                f"{line('SIZE')}: size {_show(size_word)} of field {name!r} (type {kind}); "
                f"valid: {valid}"
            )
        count = _count(count_word)
        if not count:
            raise fail(
                f"{line('COUNT')}: count {_show(count_word)} of field {name!r}; valid: 1 or more"
            )
        fields.append(_PcdField(name, kind, size, count, offset))
        offset += size * count
    for axis in _AXES:
        found = [f for f in fields if f.name == axis]
        if len(found) != 1:
            problem = "is missing" if not found else "appears twice"
            raise fail(f"{line('FIELDS')}: field {axis!r} {problem}; x, y and z are needed")
        if found[0].count != 1:
            raise fail(f"{line('COUNT')}: field {axis!r} has COUNT {found[0].count}; valid: 1")
    points = _pcd_points(header, line, fail)
    data_kind = header["DATA"][1]
    if len(data_kind) != 1 or data_kind[0] not in _PCD_DATA:
        raise fail(f"{line('DATA')}: unknown DATA; valid: {', '.join(_PCD_DATA)}")
    return fields, points, data_kind[0], body


def _pcd_points(
    header: dict[str, tuple[int, list[str]]], line: Callable[[str], str], fail: FileErrors
) -> int:
    """POINTS, or WIDTH x HEIGHT (which POINTS must equal when all are given)."""
    numbers = {}
    for key in ("WIDTH", "HEIGHT", "POINTS"):
        if key in header:
            words = header[key][1]
            number = _count(words[0]) if len(words) == 1 else None
            if number is None:
                raise fail(f"{line(key)}: expected one whole number")
            numbers[key] = number
    if "POINTS" not in numbers and "WIDTH" not in numbers:
        raise fail("PCD header: no POINTS line (nor WIDTH and HEIGHT)")
    area = numbers.get("WIDTH", 0) * numbers.get("HEIGHT", 1)
    points = numbers.get("POINTS", area)
    if "WIDTH" in numbers and points != area:
        raise fail(
            f"{line('POINTS')}: POINTS {points:,} is not WIDTH x HEIGHT = "
            f"{numbers['WIDTH']:,} x {numbers.get('HEIGHT', 1):,}"
        )
    _check_count(
        points, fail, f"{line('POINTS' if 'POINTS' in numbers else 'WIDTH')}: the cloud has"
    )
    return points


def _read_pcd(data: bytes, fail: FileErrors) -> np.ndarray:
    fields, count, kind, body = _pcd_header(data, fail)
    if count == 0:
        return np.empty((0, 3))
    axes = [next(f for f in fields if f.name == axis) for axis in _AXES]
    record = sum(f.size * f.count for f in fields)
    if kind == "ascii":
        starts = np.cumsum([0] + [f.count for f in fields])
        columns = [int(starts[fields.index(f)]) for f in axes]
        points = _loadtxt(data[body:].decode("latin-1"), columns, 0, count, fail, "DATA ascii")
        if len(points) < count:
            raise fail(f"truncated: POINTS says {count:,} points, DATA ascii has {len(points):,}")
        return points
    if kind == "binary":
        if body + count * record > len(data):
            raise fail(
                f"truncated: {count:,} points of {record} bytes need {count * record:,} bytes "
                f"of DATA binary, the file has {len(data) - body:,}"
            )
        layout = np.dtype(
            {
                "names": list(_AXES),
                "formats": [f.dtype for f in axes],
                "offsets": [f.offset for f in axes],
                "itemsize": record,
            }
        )
        values = np.frombuffer(data, layout, count=count, offset=body)
        return np.column_stack([values[axis].astype(np.float64) for axis in _AXES])
    raw = _pcd_decompress(data, body, count * record, fail)
    # Column-major, field by field: a field's block starts after the blocks of those before it.
    return np.column_stack(
        [
            np.frombuffer(raw, f.dtype, count=count, offset=count * f.offset).astype(np.float64)
            for f in axes
        ]
    )


def _pcd_decompress(data: bytes, body: int, expected: int, fail: FileErrors) -> np.ndarray:
    """The uncompressed bytes of DATA binary_compressed (PCL's layout: two uint32 sizes,
    then LZF data)."""
    if body + 8 > len(data):
        raise fail("truncated: DATA binary_compressed has no size words")
    compressed, uncompressed = struct.unpack_from("<II", data, body)
    if uncompressed != expected:
        raise fail(
            f"DATA binary_compressed: the uncompressed size is {uncompressed:,} bytes, the "
            f"header's points and fields make {expected:,}"
        )
    if expected > MAX_WORLD_FILE_BYTES:
        raise fail(
            f"DATA binary_compressed: the points would take {expected:,} bytes uncompressed, "
            f"more than the limit of {MAX_WORLD_FILE_BYTES // 2**20} MB"
        )
    if body + 8 + compressed > len(data):
        raise fail(
            f"truncated: DATA binary_compressed states {compressed:,} compressed bytes, the "
            f"file has {len(data) - body - 8:,}"
        )
    source = np.frombuffer(data, np.uint8, count=compressed, offset=body + 8)
    out = np.empty(uncompressed, np.uint8)
    written = _lzf_decompress(source, out)
    if written != uncompressed:
        problem = {
            -1: "ends inside a run",
            -2: "overflows the stated size",
            -3: "refers before its start",
        }
        raise fail(
            "DATA binary_compressed: damaged LZF data ("
            + problem.get(written, f"gives {written:,} bytes, the header says {uncompressed:,}")
            + ")"
        )
    return out


@njit(cache=True)
def _lzf_decompress(source: np.ndarray, out: np.ndarray) -> int:
    """liblzf's ``lzf_decompress`` with every bound checked: the bytes written to ``out``, or
    -1 (the input ends inside a run), -2 (the output would overflow ``out``), -3 (a back
    reference before the output's start).

    A control byte c < 32 is a literal run of c + 1 bytes; otherwise a back reference copying
    (c >> 5) + 2 bytes (c >> 5 == 7: plus the next byte) from ((c & 0x1f) << 8) + next byte
    + 1 bytes back (byte by byte: a run may overlap its own output)."""
    ip, op = 0, 0
    n_in, n_out = source.shape[0], out.shape[0]
    while ip < n_in:
        ctrl = int(source[ip])
        ip += 1
        if ctrl < 32:
            length = ctrl + 1
            if ip + length > n_in:
                return -1
            if op + length > n_out:
                return -2
            for k in range(length):
                out[op + k] = source[ip + k]
            ip += length
            op += length
        else:
            length = ctrl >> 5
            if length == 7:
                if ip >= n_in:
                    return -1
                length += int(source[ip])
                ip += 1
            if ip >= n_in:
                return -1
            ref = op - ((ctrl & 0x1F) << 8) - int(source[ip]) - 1
            ip += 1
            length += 2
            if ref < 0:
                return -3
            if op + length > n_out:
                return -2
            for k in range(length):
                out[op + k] = out[ref + k]
            op += length
    return op
