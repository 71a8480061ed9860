"""Shared fixtures: the robot and scenes are expensive, so they are built once per session."""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import typer.testing
from hypothesis import HealthCheck, settings

from hsplan.config.loading import load_robot_config
from hsplan.robot.model import RobotModel

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"


@pytest.fixture(scope="session")
def pr2() -> RobotModel:
    config, path = load_robot_config("pr2_right_arm")
    return RobotModel(config, path)


@pytest.fixture(scope="session")
def p1_path() -> Path:
    return SCENES / "p1_table.yaml"


@pytest.fixture(scope="session")
def p3_replay(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """Problem 3 planned (harmonious, seed 0) to its first solution: the result file and the
    replay page `plan --html` wrote."""
    from hsplan.cli import app

    folder = tmp_path_factory.mktemp("p3")
    out, page = folder / "p3.json", folder / "p3.html"
    args = ["plan", "p3_shelf", "--planner", "harmonious", "--first", "--max-samples", "20000"]
    result = typer.testing.CliRunner().invoke(
        app, [*args, "--out", str(out), "--html", str(page), "--quiet"]
    )
    assert result.exit_code == 0, result.output
    return out, page


# Reachability maps are cached across test sessions in the repo's pytest cache folder (a
# fresh clone, like CI's, builds them once).
os.environ.setdefault("HSPLAN_CACHE_DIR", str(ROOT / ".pytest_cache" / "hsplan"))


# typer builds the click command from the functions' signatures at every CliRunner.invoke
# (about 35 ms, evaluating every annotation); the app does not change, so build it once.
_COMMANDS: dict[int, Any] = {}
_build_command = typer.testing._get_command


def _command_once(app: typer.Typer) -> Any:
    if id(app) not in _COMMANDS:
        _COMMANDS[id(app)] = _build_command(app)
    return _COMMANDS[id(app)]


typer.testing._get_command = _command_once  # type: ignore[assignment]


# Fuzz tests (hypothesis) repeat exactly in CI: derandomised, no example database on disk.
# `HYPOTHESIS_PROFILE=explore pytest tests/test_fuzz.py` draws fresh random inputs instead.
settings.register_profile(
    "ci",
    derandomize=True,
    database=None,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.register_profile(
    "explore", deadline=None, suppress_health_check=[HealthCheck.too_slow], print_blob=True
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def _result_files(folders: list[Path], since: float) -> list[Path]:
    """JSON files written since ``since`` under ``folders`` that are result files."""
    found = []
    for folder in folders:
        for path in folder.rglob("*.json") if folder.is_dir() else []:
            if path.stat().st_mtime < since:
                continue
            try:
                data = json.loads(path.read_text())
            except (OSError, ValueError):
                continue
            if isinstance(data, dict) and {"planner", "status", "counters"} <= data.keys():
                found.append(path)
    return found


@pytest.fixture(scope="session", autouse=True)
def results_match_their_schema(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """Every result file the suite writes (in its temporary folders, or under results/)
    validates against `hsplan schema result`; checked once all tests have run."""
    import time

    since = time.time() - 1.0
    yield
    from jsonschema import Draft202012Validator

    from hsplan.cli.schema import SchemaKind, schema_of

    validator = Draft202012Validator(schema_of(SchemaKind.result))
    files = _result_files([tmp_path_factory.getbasetemp(), ROOT / "results"], since)
    bad = []
    for path in files:
        errors = sorted(validator.iter_errors(json.loads(path.read_text())), key=str)
        if errors:
            first = errors[0]
            where = "/".join(str(p) for p in first.absolute_path)
            bad.append(f"{path}: {where}: {first.message}")
    assert not bad, f"{len(bad)} of {len(files)} result files fail the schema: " + "; ".join(
        bad[:5]
    )
