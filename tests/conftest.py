"""Shared fixtures: the robot and scenes are expensive, so they are built once per session."""

from __future__ import annotations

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
