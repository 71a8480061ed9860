"""Commands about what hsplan ships and finds: robots, scenes, examples."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from hsplan.cli.base import Table, app
from hsplan.cli.output import console, print_json, user_errors
from hsplan.config.data import copy_examples, robot_catalog, scene_catalog
from hsplan.config.loading import load_robot_config
from hsplan.robot.model import RobotModel


def robot_details(robot: RobotModel) -> dict[str, Any]:
    """What ``hsplan robots --show`` reports (JSON-ready)."""
    config = robot.config
    joints = [
        {
            "name": "base_x",
            "kind": "base",
            "lower": None,
            "upper": None,
            "weight": robot.weights[0],
        },
        {
            "name": "base_y",
            "kind": "base",
            "lower": None,
            "upper": None,
            "weight": robot.weights[1],
        },
        {
            "name": "base_theta",
            "kind": "continuous",
            "lower": -np.pi,
            "upper": np.pi,
            "weight": robot.weights[2],
        },
    ]
    for joint, weight in zip(robot.arm_joints, robot.weights[3:], strict=True):
        joints.append(
            {
                "name": joint.name,
                "kind": joint.kind,
                "lower": joint.lower,
                "upper": joint.upper,
                "weight": weight,
            }
        )
    return {
        "name": robot.name,
        "description": config.description,
        "file": str(robot.config_path) if robot.config_path else None,
        "urdf": str(robot.urdf_path),
        "srdf": str(robot.srdf_path) if robot.srdf_path else None,
        "dof": robot.dof,
        "end_effector": config.end_effector,
        "joints": [
            {k: (float(v) if isinstance(v, np.floating) else v) for k, v in j.items()}
            for j in joints
        ],
        "postures": config.postures,
        "locked_joints": robot.locked_values,
        "self_collision_pairs": len(robot.geom_model.collisionPairs),
        "bodies": robot.geom_model.ngeoms,
    }


@app.command()
def robots(
    show: Annotated[str | None, typer.Option(help="Show one robot in detail.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")] = False,
) -> None:
    """List the robot configs found ($HSPLAN_CONFIG_DIR, ./configs, bundled), or show one."""
    with user_errors():
        if show is not None:
            config, path = load_robot_config(show)
            details = robot_details(RobotModel(config, path))
            if as_json:
                print_json(details)
            else:
                _print_robot(details)
            return
        rows = robot_catalog()
    if as_json:
        print_json(rows)
        return
    table = Table(title="robots (search order: $HSPLAN_CONFIG_DIR, ./configs, bundled)")
    for column in ("name", "DoF", "postures", "from", "description"):
        table.add_column(column)
    for row in rows:
        table.add_row(
            row["name"],
            str(row["dof"]),
            ", ".join(row["postures"]),
            f"{row['source']} ({row['file']})",
            row["description"],
        )
    console().print(table)


def _print_robot(details: dict[str, Any]) -> None:
    out = console()
    out.print(f"{details['name']}: {details['description']}")
    out.print(f"  config: {details['file']}")
    out.print(f"  URDF: {details['urdf']}")
    out.print(f"  SRDF: {details['srdf']}")
    out.print(
        f"  end effector: {details['end_effector']}; {details['bodies']} collision bodies, "
        f"{details['self_collision_pairs']} self-collision pairs after the SRDF"
    )
    table = Table(title="planned degrees of freedom (Eq. 3 weights)")
    for column in ("#", "joint", "kind", "lower", "upper", "weight"):
        table.add_column(column)
    for i, j in enumerate(details["joints"]):
        lower = "workspace" if j["lower"] is None else f"{j['lower']:.4f}"
        upper = "workspace" if j["upper"] is None else f"{j['upper']:.4f}"
        table.add_row(str(i), j["name"], j["kind"], lower, upper, f"{j['weight']:.3f}")
    out.print(table)
    postures = Table(title="postures [rad]")
    postures.add_column("name")
    postures.add_column("values")
    for name, values in details["postures"].items():
        postures.add_row(name, ", ".join(f"{v:.4f}" for v in values))
    out.print(postures)
    out.print(
        "  locked joints: " + ", ".join(f"{k}={v:.4g}" for k, v in details["locked_joints"].items())
    )


@app.command()
def scenes(
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")] = False,
) -> None:
    """List the bundled scenes: `hsplan plan NAME` plans one from any folder."""
    with user_errors():
        rows = scene_catalog()
    if as_json:
        print_json(rows)
        return
    table = Table(title="bundled scenes (use the name in place of a path)")
    for column in ("name", "robot", "description"):
        table.add_column(column)
    for row in rows:
        table.add_row(row["name"], row["robot"], row["description"])
    console().print(table)


@app.command()
def examples(
    directory: Annotated[Path, typer.Argument(metavar="DIR", help="Folder to copy into.")],
    force: Annotated[bool, typer.Option("--force", help="Overwrite existing files.")] = False,
) -> None:
    """Copy the bundled scenes and configs into DIR for editing (DIR/configs is then found
    when hsplan runs in DIR)."""
    with user_errors():
        written = copy_examples(directory, force=force)
    console().print(
        f"wrote {len(written)} files under {directory}/ (scenes/, configs/robots/, "
        f"configs/planners/); run hsplan in {directory} to use its configs"
    )
