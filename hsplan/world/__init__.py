"""The collision world: obstacles, covering spheres and the robot's collision checker."""

from hsplan.world.collision import CollisionChecker, CollisionReport

__all__ = ["CollisionChecker", "CollisionReport"]
