"""Fuzzing the inputs (hypothesis): mutated scene and robot documents, scenes with an
occupancy map and a point cloud (their fields, the map's YAML, swapped files), damaged MoveIt
``.scene`` texts, damaged YAML text,
mutated and damaged result files (as `export` reads them), bench files with arm postures
(checked as ``hsplan bench`` checks them before any run) and command lines, run in-process
through the CLI's own entry point.

Every input must end with exit code 0, 1 or 2, never a traceback, and an error must name the
file or the option at fault. The runs are derandomised (the ``ci`` profile in conftest.py), so
CI sees the same inputs every time; ``HYPOTHESIS_PROFILE=explore`` draws new ones. The number of
inputs tried is counted and checked (and printed with ``-s``) by the last test.
"""

from __future__ import annotations

import copy
import json
import os
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner, Result

from hsplan.cli import app
from hsplan.trajectory.export import SUFFIXES

from .conftest import ROOT, SCENES
from .test_export import planned

runner = CliRunner()
TRIED: Counter[str] = Counter()
#: Inputs per run (the bar: at least 1,000 scene and robot documents in all), times
#: ``$HSPLAN_FUZZ_SCALE`` (default 1) for longer hunts.
SCALE = float(os.environ.get("HSPLAN_FUZZ_SCALE", "1"))
SCENE_DOCS = round(560 * SCALE)
ROBOT_DOCS = round(440 * SCALE)
TEXT_DOCS = round(220 * SCALE)
COMMAND_LINES = round(120 * SCALE)
RESULT_DOCS = round(200 * SCALE)
WORLD_DOCS = round(120 * SCALE)
BENCH_DOCS = round(60 * SCALE)
TASK_DOCS = round(60 * SCALE)
CARRY_DOCS = round(50 * SCALE)
ROADMAP_FILES = round(40 * SCALE)
MOVEIT_FILES = round(60 * SCALE)
#: Base scenes: small rooms (the house takes longer to load when a mutant stays valid).
BASES = ["p1_table", "p3_shelf", "p5_bad_posture", "p6_narrow_passage"]
ROBOT = ROOT / "configs" / "robots" / "pr2_right_arm.yaml"


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """A scratch folder, also the working directory (default outputs land in it)."""
    folder = tmp_path_factory.mktemp("fuzz")
    before = Path.cwd()
    os.chdir(folder)
    try:
        yield folder
    finally:
        os.chdir(before)


@pytest.fixture(scope="module")
def scenes(workdir: Path) -> list[dict[str, Any]]:
    """The base scenes with their goal configuration written out (so that a mutant that stays
    valid is checked in a fraction of a second instead of solving IK again)."""
    shown = runner.invoke(app, ["validate", "--json", *BASES])
    assert shown.exit_code == 0, shown.stderr
    docs = []
    for name, record in zip(BASES, json.loads(shown.stdout), strict=True):
        doc = yaml.safe_load((SCENES / f"{name}.yaml").read_text())
        doc["goal"]["configuration"] = record["goal"]
        docs.append(doc)
    return docs


@pytest.fixture(scope="module")
def robot_doc() -> dict[str, Any]:
    return yaml.safe_load(ROBOT.read_text())


# -- mutations ------------------------------------------------------------------------------

ODD_TEXT = st.sampled_from(
    ["", " ", "pr3", "nope", "box ", "BOX", "\u202eevil", "💥", "名前", "../../x", "a/b", "\x00",
     "\t", "~", "null", "1e400", "nan", "-inf", "0x10", "ompl:", "-" * 300]
)  # fmt: skip
NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -0.0, 1e-320, 1e308, -1e308, 1e4, 1e4 + 1, -1, 2**63, 10**30]),
    st.integers(-(10**20), 10**20),
)
VALUES = st.one_of(
    st.none(),
    st.booleans(),
    NUMBERS,
    ODD_TEXT,
    st.text(max_size=12),
    st.lists(NUMBERS, max_size=4),
    st.lists(st.text(max_size=4), max_size=3),
    st.dictionaries(st.text(max_size=6), NUMBERS, max_size=2),
)


#: Unquoted values YAML reads as something else than text, or cannot read at all.
PLAIN_VALUES = ["2001-02-30", "2024-01-15", "!!int abc", "!!float x", "!!timestamp 2001-13-45",
                "!!bool maybe", "9" * 5000, "no", "1.10", "~", "0x1F", "0o17", ".inf", "-.nan",
                "*x", "!!python/name:os.system", "[*a]", "{a: 1, a: 2}", "!!binary x",
                "'unclosed", "\"\\ud800\""]  # fmt: skip
#: Text YAML gives meaning to, spliced into a document.
YAML_TOKENS = ["&a ", "*a", "*b", "!!python/object:os.system ", "!!binary ", "[", "{", "]", "}",
               ": ", "- ", "\t", "---\n", "<<: *a\n", "? ", "|", "%YAML 9.9\n"]  # fmt: skip


def _paths(doc: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key path in a document (to dictionaries' values and lists' items)."""
    out = [prefix] if prefix else []
    if isinstance(doc, dict):
        for key, value in doc.items():
            out += _paths(value, (*prefix, key))
    elif isinstance(doc, list):
        for i, value in enumerate(doc):
            out += _paths(value, (*prefix, i))
    return out


def _parent(doc: Any, path: tuple[Any, ...]) -> Any:
    for key in path[:-1]:
        doc = doc[key]
    return doc


@st.composite
def mutants(draw: st.DrawFn, bases: list[dict[str, Any]]) -> dict[str, Any]:
    """A base document with one to three mutations: a key deleted, a value replaced (wrong
    type, non-finite or huge number, odd unicode, unknown name), a number scaled, a list item
    duplicated (duplicate names), an unknown key added."""
    doc = copy.deepcopy(draw(st.sampled_from(bases)))
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(doc)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _parent(doc, path), path[-1]
        op = draw(st.sampled_from(["delete", "replace", "scale", "duplicate", "add"]))
        if op == "delete":
            del parent[key]
        elif op == "replace":
            parent[key] = draw(VALUES)
        elif op == "scale" and isinstance(parent[key], int | float):
            parent[key] = parent[key] * draw(st.sampled_from([-1, 0, 1e-9, 1e6, 1e20]))
        elif op == "duplicate" and isinstance(parent, list):
            parent.append(copy.deepcopy(parent[key]))
        elif isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = draw(VALUES)
    return doc


def _dump(doc: Any) -> str:
    return yaml.safe_dump(doc, allow_unicode=True, sort_keys=False)


def _check(result: Result, *names: str) -> None:
    """Exit 0, 1 or 2; no traceback; an error names one of ``names``."""
    shown = f"exit {result.exit_code}; stderr {result.stderr[-600:]!r}"
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise AssertionError(f"{type(result.exception).__name__} escaped: {shown}") from (
            result.exception
        )
    assert result.exit_code in (0, 1, 2), shown
    assert "Traceback" not in result.stdout + result.stderr, shown
    if result.exit_code == 2:  # the message is on stderr, or in the records of --json
        said = result.stderr + result.stdout
        assert any(name in said for name in names), f"names none of {names}: {shown}"


# -- documents -----------------------------------------------------------------------------


@settings(max_examples=SCENE_DOCS)
@given(data=st.data())
def test_mutated_scene_documents(
    data: st.DataObject, workdir: Path, scenes: list[dict[str, Any]]
) -> None:
    doc = data.draw(mutants(scenes))
    path = workdir / "scene.yaml"
    path.write_text(_dump(doc), encoding="utf-8")
    TRIED["scene documents"] += 1
    _check(runner.invoke(app, ["validate", str(path)]), str(path))


@settings(max_examples=ROBOT_DOCS)
@given(data=st.data())
def test_mutated_robot_documents(
    data: st.DataObject, workdir: Path, scenes: list[dict[str, Any]], robot_doc: dict[str, Any]
) -> None:
    robot = data.draw(mutants([robot_doc]))
    robot_path = workdir / "robot.yaml"
    robot_path.write_text(_dump(robot), encoding="utf-8")
    scene = copy.deepcopy(scenes[0])  # problem 1, the fewest obstacles: quick to check
    scene["robot"] = "robot.yaml"
    scene_path = workdir / "robot_scene.yaml"
    scene_path.write_text(_dump(scene), encoding="utf-8")
    TRIED["robot documents"] += 1
    _check(runner.invoke(app, ["validate", str(scene_path)]), str(scene_path), str(robot_path))


@settings(max_examples=TEXT_DOCS)
@given(data=st.data())
def test_damaged_yaml_text(
    data: st.DataObject, workdir: Path, scenes: list[dict[str, Any]]
) -> None:
    """The text itself broken: cut short, bytes spliced in (also invalid UTF-8), characters
    YAML gives meaning to (anchors, aliases, tags, flow brackets) inserted."""
    raw = _dump(data.draw(st.sampled_from(scenes))).encode()
    for _ in range(data.draw(st.integers(1, 4))):
        at = data.draw(st.integers(0, len(raw)))
        op = data.draw(st.sampled_from(["cut", "bytes", "syntax", "value"]))
        values = [i + 2 for i in range(len(raw)) if raw.startswith(b": ", i)]
        if op == "value" and values:
            # an unquoted value in place of one (to the end of its line)
            start = data.draw(st.sampled_from(values))
            end = raw.find(b"\n", start)
            end = len(raw) if end < 0 else end
            raw = raw[:start] + data.draw(st.sampled_from(PLAIN_VALUES)).encode() + raw[end:]
        elif op == "cut":
            raw = raw[:at]
        elif op == "bytes":
            raw = raw[:at] + data.draw(st.binary(min_size=1, max_size=8)) + raw[at:]
        else:
            token = data.draw(st.sampled_from(YAML_TOKENS))
            raw = raw[:at] + token.encode() + raw[at:]
    path = workdir / "damaged.yaml"
    path.write_bytes(raw)
    TRIED["damaged texts"] += 1
    _check(runner.invoke(app, ["validate", str(path)]), str(path))


@pytest.fixture(scope="module")
def world(workdir: Path, scenes: list[dict[str, Any]]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Problem 1 with an occupancy map (a wall strip behind the table) and a point cloud (a
    post) beside its obstacles, and the map's YAML document: the base of world mutants."""
    image = np.full((20, 16), 254, dtype=np.uint8)
    image[:, 14:] = 0
    image[2:4, 2:4] = 205
    rows = np.ascontiguousarray(image.T[::-1])
    (workdir / "fuzz_map.pgm").write_bytes(b"P5\n20 16\n255\n" + rows.tobytes())
    post = np.array([[x, y, z] for x in (-2.2, -2.15) for y in (1.6, 1.65) for z in (0.1, 0.5)])
    np.save(workdir / "fuzz_post.npy", post)
    map_doc = {"image": "fuzz_map.pgm", "resolution": 0.1, "origin": [-1.0, 1.0, 0.0],
               "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196, "mode": "trinary"}  # fmt: skip
    scene = copy.deepcopy(scenes[0])
    scene["obstacles"] += [
        {"name": "floor", "type": "occupancy_map", "file": "fuzz_map.yaml", "height": 2.0,
         "unknown": "occupied"},
        {"name": "post", "type": "point_cloud", "file": "fuzz_post.npy", "resolution": 0.05},
    ]  # fmt: skip
    (workdir / "fuzz_map.yaml").write_text(_dump(map_doc))
    path = workdir / "world.yaml"
    path.write_text(_dump(scene))
    valid = runner.invoke(app, ["validate", str(path)])
    assert valid.exit_code == 0, valid.stderr
    return scene, map_doc


@settings(max_examples=WORLD_DOCS)
@given(data=st.data())
def test_mutated_world_documents(
    data: st.DataObject, workdir: Path, world: tuple[dict[str, Any], dict[str, Any]]
) -> None:
    """A scene with a map and a point cloud: the scene mutated, or the map's YAML, or the
    map's image and point file swapped for one another or for missing files."""
    scene, map_doc = copy.deepcopy(world[0]), copy.deepcopy(world[1])
    target = data.draw(st.sampled_from(["scene", "map", "files"]))
    if target == "scene":
        scene = data.draw(mutants([scene]))
    elif target == "map":
        map_doc = data.draw(mutants([map_doc]))
    else:
        files = ["fuzz_map.pgm", "fuzz_post.npy", "fuzz_map.yaml", "missing.png", "world.yaml"]
        map_doc["image"] = data.draw(st.sampled_from(files))
        scene["obstacles"][-1]["file"] = data.draw(st.sampled_from(files))
    (workdir / "fuzz_map_mutant.yaml").write_text(_dump(map_doc), encoding="utf-8")
    for obstacle in scene.get("obstacles", []) if isinstance(scene, dict) else []:
        if isinstance(obstacle, dict) and obstacle.get("file") == "fuzz_map.yaml":
            obstacle["file"] = "fuzz_map_mutant.yaml"
    path = workdir / "world_mutant.yaml"
    path.write_text(_dump(scene), encoding="utf-8")
    TRIED["world documents"] += 1
    _check(runner.invoke(app, ["validate", str(path)]), str(path), "fuzz_map", "fuzz_post")


@pytest.fixture(scope="module")
def result_doc() -> dict[str, Any]:
    """A result with a trajectory of a few samples (few enough that a mutation often hits the
    path, the status or the trajectory's structure, not only one of its numbers)."""
    return dict(json.loads(planned(samples=6).model_dump_json()))


@settings(max_examples=RESULT_DOCS)
@given(data=st.data())
def test_mutated_result_files(
    data: st.DataObject, workdir: Path, result_doc: dict[str, Any]
) -> None:
    """`export` reading a result mutated as the documents above are, its JSON text then cut
    short or spliced with bytes half of the time, in every format."""
    raw = json.dumps(data.draw(mutants([result_doc])), ensure_ascii=False).encode()
    if data.draw(st.booleans()):
        at = data.draw(st.integers(0, len(raw)))
        kept = raw[at:] if data.draw(st.booleans()) else b""  # bytes spliced in, or cut short
        raw = raw[:at] + data.draw(st.binary(max_size=8)) + kept
    # Not *.json: the session's check validates every result JSON the suite writes against the
    # schema, and a mutant need not pass it.
    path = workdir / "result.mutant"
    path.write_bytes(raw)
    TRIED["result files"] += 1
    name = data.draw(st.sampled_from(sorted(SUFFIXES)))
    out = workdir / "export.out"
    _check(
        runner.invoke(app, ["export", str(path), "--format", name, "--out", str(out)]), str(path)
    )


# -- command lines ---------------------------------------------------------------------------

OPTION_VALUES = st.one_of(NUMBERS.map(str), ODD_TEXT, st.text(max_size=10))


@st.composite
def command_lines(draw: st.DrawFn, workdir: Path) -> list[str]:
    """``plan``, ``validate``, ``regions``, ``schema``, ``report`` and ``planners`` with odd
    arguments. A plan always has a small sample cap first (the fuzzed options come after it and
    take precedence only with small or invalid values), so a valid command line stays quick."""
    out_choices = [str(workdir / "r.json"), "/", str(workdir), str(workdir / "no" / "r.json"), ""]
    command = draw(st.sampled_from(["plan", "validate", "regions", "schema", "report", "planners"]))
    scene = draw(st.one_of(st.sampled_from(["p1_table", "nope", str(workdir)]), ODD_TEXT))
    if command == "schema":
        return ["schema", draw(st.one_of(st.sampled_from(["scene", "result", "x"]), ODD_TEXT))]
    if command == "report":
        return ["report", draw(st.sampled_from([str(workdir), str(workdir / "none"), "/"]))]
    if command == "planners":
        return [
            "planners",
            *draw(st.lists(st.sampled_from(["--json", "--bogus", "x"]), max_size=2)),
        ]
    options: dict[str, st.SearchStrategy[str]] = {
        "--seed": st.one_of(OPTION_VALUES, st.integers(-5, 2**64).map(str)),
        "--out": st.sampled_from(out_choices),
        "--json": st.just(""),
    }
    if command == "plan":
        options |= {
            "--time": st.one_of(OPTION_VALUES, st.sampled_from(["0.05", "0.001", "0"])),
            "--max-samples": st.one_of(
                ODD_TEXT, st.integers(-3, 200).map(str), st.just(str(2**40))
            ),
            "--cost": OPTION_VALUES,
            "--planner": st.one_of(
                st.sampled_from(["coupled", "harmonious", "decoupled", "ompl:RRTConnect", "x"]),
                ODD_TEXT,
            ),
            "--set": st.one_of(
                st.sampled_from(["resolution", "batch", "goals", "rho_goal", "k_rrg", "bogus"]),
                ODD_TEXT,
            ).flatmap(lambda key: OPTION_VALUES.map(lambda value: f"{key}={value}")),
            "--plot": st.sampled_from(out_choices),
            "--first": st.just(""),
        }
    args = [command, scene]
    if command == "plan":
        args += ["--max-samples", "30", "--quiet"]
    for option in draw(st.lists(st.sampled_from(sorted(options)), max_size=4)):
        value = draw(options[option])
        args += [option] if option in ("--json", "--first") else [option, value]
    return args


@settings(max_examples=COMMAND_LINES)
@given(data=st.data())
def test_command_lines(data: st.DataObject, workdir: Path) -> None:
    args = data.draw(command_lines(workdir))
    TRIED["command lines"] += 1
    result = runner.invoke(app, args)
    options = [a for a in args if a.startswith("-")]
    arguments = ("SCENE", "SCENES", "TARGET", "DIR", "KIND", "Usage:", "No such command")
    _check(result, *options, *args[1:], *arguments)


#: A bench with postures (Table III's form) on the quickest scene.
BENCH_DOC: dict[str, Any] = {
    "name": "fuzz",
    "scenes": ["p1_table"],
    "entries": [{"label": "C", "planner": "coupled", "set": {"goals": "single"}}],
    "trials": 2,
    "time": 1.0,
    "postures": {"p1_table": [[-0.375, -0.006, -3.707, -2.283, 1.968, -0.183, 0.670]]},
}


@settings(max_examples=BENCH_DOCS)
@given(data=st.data())
def test_mutated_bench_documents(data: st.DataObject, workdir: Path) -> None:
    """Reading a bench file and checking it (every scene, entry and posture) before any run:
    a bad one is an HsplanError naming the file or the field, nothing else escapes."""
    from hsplan.bench.bench import check_spec, spec_from_options
    from hsplan.errors import HsplanError

    doc = data.draw(mutants([BENCH_DOC]))
    path = workdir / "bench.yaml"
    path.write_text(_dump(doc), encoding="utf-8")
    TRIED["bench documents"] += 1
    try:
        check_spec(spec_from_options([str(path)], None, None, None, None))
    except HsplanError as exc:
        said = str(exc)
        assert any(n in said for n in ("bench.yaml", "postures", "entry", "scene")), said


#: Problem 1 as a task: the pick with its goal configuration written out, then a place
#: region (a box, a rotation tolerance, a free axis, an alternative).
PLACE_REGION: dict[str, Any] = {
    "position": [1.67, -0.4, 0.8],
    "orientation": {"rpy": [0.0, 0.0, 0.0]},
    "tolerance": {"position": [0.05, 0.05, 0.0], "rotation": 0.1},
    "free_axis": {"direction": [0, 0, 1], "point": [1.75, -0.4, 0.8]},
    "alternatives": [{"position": [1.67, 0.4, 0.8], "orientation": {"rpy": [0.0, 0.0, 0.0]}}],
}


@settings(max_examples=TASK_DOCS)
@given(data=st.data())
def test_mutated_task_documents(
    data: st.DataObject, workdir: Path, scenes: list[dict[str, Any]]
) -> None:
    """Scenes with a task and goal regions, mutated: validated (every step's goal resolved)
    or refused naming the file."""
    base = copy.deepcopy(scenes[0])
    pick = base.pop("goal")
    base["task"] = [
        {"name": "pick", "goal": pick},
        {"name": "place", "hold": "tucked", "goal": copy.deepcopy(PLACE_REGION)},
    ]
    doc = data.draw(mutants([base]))
    path = workdir / "task.yaml"
    path.write_text(_dump(doc), encoding="utf-8")
    TRIED["task documents"] += 1
    _check(runner.invoke(app, ["validate", str(path)]), str(path))


#: What the carrying fields may be given instead of what they should be.
CARRY_VALUES = st.one_of(
    VALUES,
    st.sampled_from(
        [
            "teapot",
            "wall_north",
            "side_table",
            True,
            -0.1,
            0.7,
            ["no_such_link"],
            ["r_gripper_palm_link"],
            {"axis": [0, 0, 0], "tolerance": 0.1},
            {"axis": [0, 0, 1], "tolerance": 3.0},
            {"axis": [1, 0, 0], "tolerance": 0.05},
            {"tolerance": 0.15},
            {"axis": [0, 0, 1]},
        ]
    ),
)


@st.composite
def carry_mutants(draw: st.DrawFn) -> dict[str, Any]:
    """The tray scene with one to three of its steps' carrying fields (pick, place,
    keep_level, touch_links, lift, hold) set, moved to the other step or deleted."""
    doc = yaml.safe_load((SCENES / "k3_tray_doorway.yaml").read_text())
    fields = ["pick", "place", "keep_level", "touch_links", "lift", "hold"]
    for _ in range(draw(st.integers(1, 3))):
        step = doc["task"][draw(st.integers(0, 1))]
        key = draw(st.sampled_from(fields))
        if draw(st.booleans()) and key in step:
            del step[key]
        else:
            step[key] = draw(CARRY_VALUES)
    return doc


@settings(max_examples=CARRY_DOCS)
@given(data=st.data())
def test_mutated_carry_documents(data: st.DataObject, workdir: Path) -> None:
    """A carry task's pick, place, keep_level, touch_links, lift and hold, mutated: validated
    (every step's world, lift and hold checked) or refused naming the file, never a traceback."""
    doc = data.draw(st.one_of(carry_mutants(), mutants([_tray()])))
    path = workdir / "carry.yaml"
    path.write_text(_dump(doc), encoding="utf-8")
    TRIED["carry documents"] += 1
    _check(runner.invoke(app, ["validate", str(path)]), str(path))


def _tray() -> dict[str, Any]:
    return yaml.safe_load((SCENES / "k3_tray_doorway.yaml").read_text())


@pytest.fixture(scope="module")
def roadmap_file(workdir: Path) -> Path:
    """A small roadmap of problem 1 (``plan --roadmap``)."""
    path = workdir / "p1-roadmap.npz"
    done = runner.invoke(
        app,
        [
            "plan",
            "p1_table",
            "--max-samples",
            "60",
            "--quiet",
            "--no-trajectory",
            "--raw",
            "--roadmap",
            str(path),
            "--out",
            str(workdir / "roadmap-run.json"),
        ],
    )
    assert done.exit_code in (0, 1), done.stderr
    return path


ODD_ARRAYS = st.sampled_from(
    [
        np.zeros((0,)),
        np.arange(6, dtype=np.int64).reshape(3, 2),
        np.array([[5, 1]], dtype=np.int64),
        np.array([[-1, 2]], dtype=np.int64),
        np.array([[0, 10**9]], dtype=np.int64),
        np.array([[5, 1]], dtype=np.int32),
        np.array([[-1, 2]], dtype=np.int32),
        np.array([[0, 2**31 - 1]], dtype=np.int32),
        np.full((2, 10), np.nan),
        np.ones((2, 9)),
        np.array([True, False]),
        np.array([-1.0]),
        np.array("not json"),
        np.array(json.dumps({"format": "hsplan-roadmap", "version": 3})),
        np.array(json.dumps({"format": "hsplan-roadmap", "version": 1, "guard": {}})),
        np.array(json.dumps({"format": "hsplan-roadmap", "version": 2, "guard": {}})),
        np.array(
            json.dumps(
                {
                    "format": "hsplan-roadmap",
                    "version": 2,
                    "joint_names": ["a"],
                    "guard": {"world": {"obstacles": {"x": 1}}},
                }
            )
        ),
    ]
)


@settings(max_examples=ROADMAP_FILES)
@given(data=st.data())
def test_damaged_roadmap_files(data: st.DataObject, workdir: Path, roadmap_file: Path) -> None:
    """``plan --roadmap`` with a roadmap file cut short, spliced with bytes, or with one of
    its arrays (or its header) replaced: planned from, or refused naming the file."""
    raw = roadmap_file.read_bytes()
    path = workdir / "damaged.npz"
    if data.draw(st.booleans()):
        at = data.draw(st.integers(0, len(raw)))
        kept = raw[at:] if data.draw(st.booleans()) else b""
        path.write_bytes(raw[:at] + data.draw(st.binary(max_size=16)) + kept)
    else:
        with np.load(roadmap_file) as archive:
            arrays = {k: archive[k] for k in archive.files}
        name = data.draw(st.sampled_from([*sorted(arrays), "extra"]))
        if data.draw(st.booleans()):
            arrays.pop(name, None)
        else:
            arrays[name] = data.draw(ODD_ARRAYS)
        _write_arrays(path, arrays)
    TRIED["roadmap files"] += 1
    _plan_from_roadmap(path, workdir)


#: Changes to a roadmap file's guard: (path of keys into the header, new value); a value
#: of None deletes the key.
GUARD_EDITS = st.sampled_from(
    [
        (("guard",), None),
        (("guard", "world"), None),
        (("guard", "world"), []),
        (("guard", "world", "workspace"), "0" * 64),
        (("guard", "world", "obstacles"), None),
        (("guard", "world", "obstacles"), {}),
        (("guard", "world", "obstacles"), ["table_top"]),
        (("guard", "world", "obstacles", "table_top"), None),
        (("guard", "world", "obstacles", "table_top"), "x"),
        (("guard", "world", "obstacles", "table_top", "digest"), "0" * 64),
        (("guard", "world", "obstacles", "table_top", "digest"), 7),
        (("guard", "world", "obstacles", "parcel"), {"digest": "1" * 64}),
        (("guard", "robot"), "0" * 64),
        (("guard", "engine"), None),
        (("joint_names",), None),
        (("joint_names",), ["a", "b"]),
        (("joint_names",), "x"),
        (("version",), 2.5),
    ]
)


@settings(max_examples=ROADMAP_FILES)
@given(edits=st.lists(GUARD_EDITS, min_size=1, max_size=3))
def test_mutated_roadmap_guards(
    edits: list[tuple[tuple[str, ...], Any]], workdir: Path, roadmap_file: Path
) -> None:
    """``plan --roadmap`` with a roadmap file whose guard (per-obstacle digests, workspace,
    robot, engine, joints) was edited: planned from (an obstacle's digest differs: the
    roadmap is refreshed near it), or refused naming the file."""
    with np.load(roadmap_file) as archive:
        arrays = {k: archive[k] for k in archive.files}
    header = json.loads(str(arrays["header"]))
    for keys, value in edits:
        node = header
        for key in keys[:-1]:
            node = node.get(key) if isinstance(node, dict) else None
        if not isinstance(node, dict):
            continue
        if value is None:
            node.pop(keys[-1], None)
        else:
            node[keys[-1]] = value
    arrays["header"] = np.array(json.dumps(header))
    path = workdir / "guarded.npz"
    _write_arrays(path, arrays)
    TRIED["roadmap guards"] += 1
    _plan_from_roadmap(path, workdir)


def _write_arrays(path: Path, arrays: dict[str, np.ndarray]) -> None:
    with path.open("wb") as out:
        np.savez(out, **arrays)


def _plan_from_roadmap(path: Path, workdir: Path) -> None:
    """``plan p1_table --roadmap path``: planned from, or refused naming the file."""
    args = ["plan", "p1_table", "--max-samples", "30", "--quiet", "--no-trajectory", "--raw"]
    result = runner.invoke(app, [*args, "--roadmap", str(path), "--out", str(workdir / "rm.json")])
    _check(result, str(path))


#: The MoveIt scene files of others (tests/data/moveit/SOURCES.md), each with a placement
#: in problem 1's room away from its start and goal: the old format's table behind the start,
#: the new format's box and cylinder west of it.
MOVEIT_BASES = {
    "table_green_iros.scene": [-2.4, 0.9, 0.0],
    "foobar_new_format.scene": [-3.2, -0.3, 0.0],
}
#: Words put in place of one of a .scene file's words.
MOVEIT_WORDS = ["abc", "-1", "0", "-0", "1e400", "nan", "inf", "1e308", "99999999999", "0x10",
                "*", ".", "box", "mesh", "cone", "plane", "1.5.2", "\u00e9", "4294967297", "2",
                "3 4", "* x", "\u00a0"]  # fmt: skip


@pytest.fixture(scope="module")
def moveit_scenes(workdir: Path, scenes: list[dict[str, Any]]) -> dict[str, Path]:
    """Problem 1 with each MoveIt base file beside its obstacles: base file -> scene YAML
    (reading ``fuzz_moveit.scene``, which each example rewrites)."""
    out = {}
    for name, position in MOVEIT_BASES.items():
        scene = copy.deepcopy(scenes[0])
        scene["obstacles"].append(
            {"name": "kitchen", "type": "moveit_scene", "file": "fuzz_moveit.scene",
             "position": position}
        )  # fmt: skip
        path = workdir / f"moveit_{Path(name).stem}.yaml"
        path.write_text(_dump(scene))
        (workdir / "fuzz_moveit.scene").write_bytes(
            (ROOT / "tests/data/moveit" / name).read_bytes()
        )
        valid = runner.invoke(app, ["validate", str(path)])
        assert valid.exit_code == 0, valid.stderr
        out[name] = path
    return out


@settings(max_examples=MOVEIT_FILES)
@given(data=st.data())
def test_damaged_moveit_scene_files(
    data: st.DataObject, workdir: Path, moveit_scenes: dict[str, Path]
) -> None:
    """A MoveIt ``.scene`` file of others with lines deleted, swapped or inserted, a word
    replaced (numbers by text, huge or negative numbers, counts changed), cut short or spliced
    with bytes: read into obstacles, or refused naming the file (and the scene)."""
    name = data.draw(st.sampled_from(sorted(MOVEIT_BASES)))
    lines = (ROOT / "tests/data/moveit" / name).read_text().split("\n")
    for _ in range(data.draw(st.integers(1, 3))):
        op = data.draw(st.sampled_from(["delete", "word", "count", "insert", "swap", "cut"]))
        at = data.draw(st.integers(0, len(lines) - 1)) if lines else 0
        if op == "delete" and lines:
            del lines[at]
        elif op == "word" and lines and lines[at].split():
            words = lines[at].split()
            k = data.draw(st.integers(0, len(words) - 1))
            words[k] = data.draw(st.one_of(st.sampled_from(MOVEIT_WORDS), st.floats().map(repr)))
            lines[at] = " ".join(words)
        elif op == "count":
            counts = [i for i, line in enumerate(lines) if line.strip().isdigit()]
            if counts:
                value = data.draw(st.one_of(st.integers(-3, 12), st.integers(-(10**12), 10**12)))
                lines[data.draw(st.sampled_from(counts))] = str(value)
        elif op == "insert":
            lines.insert(at, data.draw(st.sampled_from([*MOVEIT_WORDS, "", "0 0 0", "1 1"])))
        elif op == "swap" and len(lines) > 1:
            other = data.draw(st.integers(0, len(lines) - 1))
            lines[at], lines[other] = lines[other], lines[at]
    raw = "\n".join(lines).encode()
    if data.draw(st.booleans()):  # cut short, or bytes spliced in
        cut = data.draw(st.integers(0, len(raw)))
        raw = raw[:cut] + data.draw(st.sampled_from([b"", b"\x00", b"\xff\xfe", b"\n.\n"]))
    (workdir / "fuzz_moveit.scene").write_bytes(raw)
    path = moveit_scenes[name]
    TRIED["moveit scene files"] += 1
    _check(runner.invoke(app, ["validate", str(path)]), str(path), "fuzz_moveit.scene")


def test_enough_inputs_were_tried() -> None:
    """The bar: at least 1,000 mutated scene and robot documents per run (the damaged texts,
    result files and command lines come on top; run with the tests above)."""
    if not TRIED:
        pytest.skip("run with the fuzz tests above")
    documents = TRIED["scene documents"] + TRIED["robot documents"]
    print(f"fuzz: {dict(TRIED)}; {documents} mutated documents")
    assert documents >= 1000 * min(SCALE, 1.0), dict(TRIED)
