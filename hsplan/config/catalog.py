"""The catalogues ``hsplan scenes`` and ``hsplan robots`` print: what each bundled scene and
each robot config found is, read from the files (:mod:`hsplan.config.data` finds them,
:mod:`hsplan.config.loading` reads them)."""

from __future__ import annotations

from typing import Any

from hsplan.config.data import bundled_scenes, config_names
from hsplan.config.loading import load_model, load_yaml_mapping
from hsplan.config.robot import RobotConfig


def scene_catalog() -> list[dict[str, str]]:
    """Name, first sentence of the description, robot and file of every bundled scene."""
    rows = []
    for name, path in bundled_scenes().items():
        data = load_yaml_mapping(path)
        description = " ".join(str(data.get("description", "")).split())
        first = description.split(". ")[0].rstrip(".")
        rows.append(
            {
                "name": name,
                "description": first,
                "robot": str(data.get("robot", "")),
                "file": str(path),
            }
        )
    return rows


def robot_catalog() -> list[dict[str, Any]]:
    """Every robot config found: name, DoF, postures, description, file and its folder."""
    rows = []
    for name, folder in config_names("robots").items():
        path = folder.path / "robots" / f"{name}.yaml"
        config = load_model(path, RobotConfig)
        rows.append(
            {
                "name": name,
                "dof": config.dof,
                "description": config.description,
                "postures": sorted(config.postures),
                "source": folder.label,
                "file": str(path),
            }
        )
    return rows
