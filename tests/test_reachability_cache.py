"""The reachability-map cache: damaged files are rebuilt with a warning, stale ones silently,
interrupted builds leave nothing behind, and processes building one file at once build it once."""

from __future__ import annotations

import fcntl
import io
import json
import logging
import os
import struct
import subprocess
import sys
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hsplan.regions import reachability
from hsplan.regions.reachability import (
    CacheWarning,
    ReachabilityMap,
    ReachabilityParams,
    array_digest,
    cache_path,
    load_or_build,
    lock_path,
    read_map,
    robot_fingerprint,
)
from hsplan.robot.model import RobotModel

from .conftest import ROOT

#: A map that builds in a fraction of a second.
TINY = ReachabilityParams(samples=2000, position_resolution=0.1)
OTHER = ReachabilityParams(samples=2000, position_resolution=0.1, seed=1)

#: Run by each process of the concurrent build: loads the robot, waits for the go line on
#: stdin, then builds (or loads) the map into the folder ``argv[1]``.
CHILD = """
import json, sys
from pathlib import Path
from hsplan.config.loading import load_robot_config
from hsplan.regions.reachability import ReachabilityParams, load_or_build
from hsplan.robot.model import RobotModel

config, config_path = load_robot_config("pr2_right_arm")
robot = RobotModel(config, config_path)
params = ReachabilityParams.model_validate_json(sys.argv[2])
print("ready", flush=True)
sys.stdin.readline()
reach, file, built = load_or_build(robot, params, Path(sys.argv[1]))
print(json.dumps({"built": built, "voxels": len(reach.keys), "file": str(file)}), flush=True)
"""


@pytest.fixture(scope="module")
def reference(
    pr2: RobotModel, tmp_path_factory: pytest.TempPathFactory
) -> tuple[ReachabilityMap, bytes]:
    """The TINY map, built into an empty folder (silently), and its cache file's bytes."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", CacheWarning)
        reach, path, built = load_or_build(pr2, TINY, tmp_path_factory.mktemp("cache"))
    assert built
    return reach, path.read_bytes()


def _place(pr2: RobotModel, folder: Path, data: bytes, params: ReachabilityParams = TINY) -> Path:
    """Write ``data`` as the cache file of ``params`` in ``folder``."""
    path = cache_path(pr2, params, folder)
    path.write_bytes(data)
    return path


def _payload(data: bytes, member: str) -> slice:
    """Where the compressed bytes of ``member`` lie in the .npz ``data``."""
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        info = archive.getinfo(member)
    name_length, extra_length = struct.unpack(
        "<HH", data[info.header_offset + 26 : info.header_offset + 30]
    )
    start = info.header_offset + 30 + name_length + extra_length
    return slice(start, start + info.compress_size)


def _rezip(data: bytes, **arrays: np.ndarray) -> bytes:
    """The .npz ``data`` with some arrays replaced, written as a valid archive (good CRCs)."""
    out = io.BytesIO()
    with (
        zipfile.ZipFile(io.BytesIO(data)) as source,
        zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as target,
    ):
        for info in source.infolist():
            name = info.filename.removesuffix(".npy")
            if name in arrays:
                member = io.BytesIO()
                np.lib.format.write_array(member, np.asarray(arrays[name]), allow_pickle=False)
                target.writestr(info.filename, member.getvalue())
            else:
                target.writestr(info.filename, source.read(info.filename))
    return out.getvalue()


def _meta(data: bytes) -> dict[str, object]:
    with np.load(io.BytesIO(data), allow_pickle=False) as npz:
        meta: dict[str, object] = json.loads(str(npz["meta"]))
    return meta


def _assert_same(reach: ReachabilityMap, expected: ReachabilityMap) -> None:
    assert np.array_equal(reach.keys, expected.keys)
    assert np.array_equal(reach.counts, expected.counts)
    assert np.array_equal(reach.seeds, expected.seeds)


def _assert_rebuilt_intact(pr2: RobotModel, folder: Path, expected: ReachabilityMap) -> None:
    """Loading ``folder`` again reads the rebuilt file, which is intact, without a warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", CacheWarning)
        path = cache_path(pr2, TINY, folder)
        again = read_map(path, robot_fingerprint(pr2, TINY))
        assert again is not None, "the rebuilt file must be intact"
        _assert_same(again, expected)
        _, _, built = load_or_build(pr2, TINY, folder)
    assert not built


def _names(folder: Path) -> set[str]:
    return {entry.name for entry in folder.iterdir()}


def test_truncated_file_is_rebuilt_with_a_warning(
    pr2: RobotModel, reference: tuple[ReachabilityMap, bytes], tmp_path: Path
) -> None:
    expected, data = reference
    path = _place(pr2, tmp_path, data[: len(data) // 2])
    with pytest.warns(CacheWarning, match=rf"{path.name} is damaged: not a readable \.npz archive"):
        reach, file, built = load_or_build(pr2, TINY, tmp_path)
    assert built and file == path
    _assert_same(reach, expected)
    _assert_rebuilt_intact(pr2, tmp_path, expected)


@pytest.mark.parametrize("member", ["meta", "keys", "seeds", "cover_centers"])
def test_flipped_bytes_in_an_array_are_detected(
    pr2: RobotModel, reference: tuple[ReachabilityMap, bytes], tmp_path: Path, member: str
) -> None:
    expected, data = reference
    span = _payload(data, f"{member}.npy")
    damaged = bytearray(data)
    middle = (span.start + span.stop) // 2
    damaged[middle : middle + 4] = bytes(byte ^ 0xFF for byte in damaged[middle : middle + 4])
    path = _place(pr2, tmp_path, bytes(damaged))
    with pytest.warns(
        CacheWarning, match=rf"{path.name} is damaged: array '{member}' is unreadable"
    ):
        assert read_map(path, robot_fingerprint(pr2, TINY)) is None
    with pytest.warns(CacheWarning, match="rebuilding it"):
        _, _, built = load_or_build(pr2, TINY, tmp_path)
    assert built
    _assert_rebuilt_intact(pr2, tmp_path, expected)


def test_altered_array_in_a_valid_archive_fails_the_checksum(
    pr2: RobotModel, reference: tuple[ReachabilityMap, bytes], tmp_path: Path
) -> None:
    expected, data = reference
    counts = expected.counts.copy()
    counts[len(counts) // 2] += 1
    _place(pr2, tmp_path, _rezip(data, counts=counts))
    with pytest.warns(CacheWarning, match="sha256 checksum mismatch"):
        reach, _, built = load_or_build(pr2, TINY, tmp_path)
    assert built
    _assert_same(reach, expected)


def test_inconsistent_arrays_are_damaged(
    pr2: RobotModel, reference: tuple[ReachabilityMap, bytes], tmp_path: Path
) -> None:
    expected, data = reference
    arrays = {name: np.asarray(getattr(expected, name)) for name in reachability._ARRAYS}
    arrays["seeds"] = arrays["seeds"][:-1]
    meta = {**_meta(data), "sha256": array_digest(arrays)}
    _place(pr2, tmp_path, _rezip(data, seeds=arrays["seeds"], meta=np.array(json.dumps(meta))))
    with pytest.warns(CacheWarning, match="keys, counts and seeds differ in length"):
        _, _, built = load_or_build(pr2, TINY, tmp_path)
    assert built
    _assert_rebuilt_intact(pr2, tmp_path, expected)


@pytest.mark.parametrize("kind", ["fingerprint", "format_version"])
def test_stale_file_is_rebuilt_without_a_warning(
    pr2: RobotModel,
    reference: tuple[ReachabilityMap, bytes],
    tmp_path: Path,
    caplog: pytest.LogCaptureFixture,
    kind: str,
) -> None:
    expected, data = reference
    if kind == "fingerprint":  # the TINY map under the name of the OTHER one
        path, params = _place(pr2, tmp_path, data, OTHER), OTHER
    else:  # the TINY map as an older format wrote it
        meta = {**_meta(data), "format_version": reachability.FORMAT_VERSION - 1}
        path, params = _place(pr2, tmp_path, _rezip(data, meta=np.array(json.dumps(meta)))), TINY
    with warnings.catch_warnings(), caplog.at_level(logging.INFO, logger=reachability.__name__):
        warnings.simplefilter("error", CacheWarning)
        assert read_map(path, robot_fingerprint(pr2, params)) is None
        reach, file, built = load_or_build(pr2, params, tmp_path)
    assert built and file == path
    assert any("is stale" in record.getMessage() for record in caplog.records)
    assert reach.fingerprint == robot_fingerprint(pr2, params)
    if params == TINY:
        _assert_same(reach, expected)
    assert read_map(path, robot_fingerprint(pr2, params)) is not None


@pytest.mark.parametrize("changed", ["hsplan.world.spheres", "numpy"])
def test_a_map_built_by_other_code_is_stale(
    pr2: RobotModel, monkeypatch: pytest.MonkeyPatch, tmp_path: Path, changed: str
) -> None:
    """The fingerprint covers the code that builds a map: another source of a builder module
    or another version of a library that computes it is another map (a cache must not
    outlive the code that filled it)."""
    reachability.builder_digest.cache_clear()
    before = robot_fingerprint(pr2, TINY)
    if changed == "numpy":
        monkeypatch.setattr(np, "__version__", "0.0.0")
    else:
        source = tmp_path / "spheres.py"
        source.write_text("# other code\n")
        real = reachability.importlib.util.find_spec
        spec = real(changed)
        assert spec is not None
        other = type(spec)(spec.name, spec.loader, origin=str(source))

        def find_spec(module: str, *args: Any) -> Any:
            return other if module == changed else real(module, *args)

        monkeypatch.setattr(reachability.importlib.util, "find_spec", find_spec)
    reachability.builder_digest.cache_clear()
    assert robot_fingerprint(pr2, TINY) != before
    monkeypatch.undo()
    reachability.builder_digest.cache_clear()
    assert robot_fingerprint(pr2, TINY) == before


def test_building_a_map_runs_only_the_builder_modules(pr2: RobotModel) -> None:
    """Every hsplan module whose code runs while a map is built is one of BUILDER_MODULES
    (whose source the fingerprint hashes), compiled kernels included (seen by their Python
    function)."""
    package = Path(reachability.__file__).resolve().parents[1]
    seen: set[str] = set()

    def note(frame: object, event: str, arg: object) -> None:
        code = getattr(frame, "f_code", None)
        if event == "c_call":
            code = getattr(getattr(arg, "py_func", None), "__code__", None)
        filename = getattr(code, "co_filename", "")
        if filename.startswith(str(package)):
            seen.add(filename)

    sys.setprofile(note)
    try:
        reachability.build_map(pr2, TINY)
    finally:
        sys.setprofile(None)
    modules = {
        ".".join(Path(f).resolve().relative_to(package.parent).with_suffix("").parts) for f in seen
    }
    assert "hsplan.world.collision" in modules  # the trace saw the self-collision check
    assert modules <= set(reachability.BUILDER_MODULES), sorted(
        modules - set(reachability.BUILDER_MODULES)
    )


def test_intact_file_is_read_without_the_lock(
    pr2: RobotModel,
    reference: tuple[ReachabilityMap, bytes],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    expected, data = reference
    _place(pr2, tmp_path, data)

    def no_lock(path: Path) -> None:
        raise AssertionError(f"reading an intact {path} took the build lock")

    monkeypatch.setattr(reachability, "build_lock", no_lock)
    reach, _, built = load_or_build(pr2, TINY, tmp_path)
    assert not built
    _assert_same(reach, expected)


def _interrupt(*_: object) -> None:
    raise KeyboardInterrupt


def _assert_lock_released(path: Path) -> None:
    fd = os.open(lock_path(path), os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # BlockingIOError if still held
    finally:
        os.close(fd)


def test_interrupted_build_leaves_nothing(
    pr2: RobotModel, reference: tuple[ReachabilityMap, bytes], tmp_path: Path
) -> None:
    expected, _ = reference
    folder = tmp_path / "cache"
    with pytest.raises(KeyboardInterrupt):
        load_or_build(pr2, TINY, folder, progress=_interrupt)
    path = cache_path(pr2, TINY, folder)
    assert _names(folder) == {lock_path(path).name}, "only the (released) lock file may stay"
    _assert_lock_released(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error", CacheWarning)
        reach, _, built = load_or_build(pr2, TINY, folder)
    assert built
    _assert_same(reach, expected)


def test_interrupted_write_keeps_the_old_file_and_no_temporary(
    pr2: RobotModel,
    reference: tuple[ReachabilityMap, bytes],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    _, data = reference
    old = data[: len(data) // 2]
    path = _place(pr2, tmp_path, old)
    with monkeypatch.context() as patch:
        patch.setattr(os, "fsync", _interrupt)  # in write_atomic, after the temporary is written
        with pytest.warns(CacheWarning), pytest.raises(KeyboardInterrupt):
            load_or_build(pr2, TINY, tmp_path)
    assert _names(tmp_path) == {path.name, lock_path(path).name}, "no temporary file may stay"
    assert path.read_bytes() == old, "readers see the old file or the new one, never half"
    _assert_lock_released(path)


@pytest.mark.parametrize("obstacle", ["no fcntl", "lock file cannot be opened"])
def test_builds_without_a_lock_when_locking_is_impossible(
    pr2: RobotModel,
    reference: tuple[ReachabilityMap, bytes],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    obstacle: str,
) -> None:
    expected, _ = reference
    path = cache_path(pr2, TINY, tmp_path)
    if obstacle == "no fcntl":
        monkeypatch.setattr(reachability, "fcntl", None)
    else:  # a dangling link: the lock file can be neither created nor opened
        lock_path(path).symlink_to(tmp_path / "missing" / "lock")
    reach, file, built = load_or_build(pr2, TINY, tmp_path)
    assert built and file == path
    _assert_same(reach, expected)
    expected_names = {path.name} if obstacle == "no fcntl" else {path.name, lock_path(path).name}
    assert _names(tmp_path) == expected_names
    _assert_rebuilt_intact(pr2, tmp_path, expected)


def test_concurrent_builds_build_once(
    reference: tuple[ReachabilityMap, bytes], pr2: RobotModel, tmp_path: Path
) -> None:
    expected, _ = reference
    folder = tmp_path / "cache"
    children = [
        subprocess.Popen(
            [sys.executable, "-c", CHILD, str(folder), TINY.model_dump_json()],
            cwd=ROOT,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    try:
        # Both have loaded the robot before either looks at the cache.
        for child in children:
            assert child.stdout is not None and child.stdout.readline() == "ready\n"
        for child in children:
            assert child.stdin is not None
            child.stdin.write("go\n")
            child.stdin.flush()
        outputs = [child.communicate(timeout=120) for child in children]
    finally:
        for child in children:
            child.kill()
            child.wait()
    for child, (_, stderr) in zip(children, outputs, strict=True):
        assert child.returncode == 0, stderr
    results = [json.loads(stdout) for stdout, _ in outputs]
    assert sorted(result["built"] for result in results) == [False, True], "exactly one builds"
    assert {result["voxels"] for result in results} == {len(expected.keys)}
    path = cache_path(pr2, TINY, folder)
    assert {result["file"] for result in results} == {str(path)}
    assert _names(folder) == {path.name, lock_path(path).name}
    with warnings.catch_warnings():
        warnings.simplefilter("error", CacheWarning)
        reach = read_map(path, robot_fingerprint(pr2, TINY))
    assert reach is not None
    _assert_same(reach, expected)
