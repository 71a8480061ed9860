"""Shared fixtures: the robot and scenes are expensive, so they are built once per session."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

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


# Reachability maps are cached across test sessions in the repo's pytest cache folder (a
# fresh clone, like CI's, builds them once).
os.environ.setdefault("HSPLAN_CACHE_DIR", str(ROOT / ".pytest_cache" / "hsplan"))
