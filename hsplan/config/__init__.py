"""Validated, immutable configuration models (scenes, robots) and their YAML loading."""

from hsplan.config.loading import load_robot_config, load_scene, robot_names
from hsplan.config.robot import RobotConfig
from hsplan.config.scene import Scene

__all__ = ["RobotConfig", "Scene", "load_robot_config", "load_scene", "robot_names"]
