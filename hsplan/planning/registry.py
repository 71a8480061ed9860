"""The planner registry: a plain name -> planner class dict, with parameter files.

Parameters resolve once, at the edge: the defaults of the planner's parameter model, then
``configs/planners/NAME.yaml`` (if present), then ``--set key=value`` overrides, validated
into the immutable parameter model.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from hsplan.config.data import find_config
from hsplan.config.loading import load_yaml_mapping, parse_yaml
from hsplan.errors import ConfigError, UnknownNameError
from hsplan.planning.base import Planner, PlannerParams
from hsplan.planning.coupled import CoupledPlanner
from hsplan.planning.decoupled import DecoupledPlanner
from hsplan.planning.harmonious import HarmoniousPlanner
from hsplan.planning.ompl_peers import PEERS

_REGISTERED: tuple[type[Planner], ...] = (
    CoupledPlanner,
    DecoupledPlanner,
    HarmoniousPlanner,
    *PEERS,
)
PLANNERS: dict[str, type[Planner]] = {
    planner.name: planner for planner in sorted(_REGISTERED, key=lambda p: p.name)
}


def planner_names() -> list[str]:
    return sorted(PLANNERS)


def planner_class(name: str) -> type[Planner]:
    """The planner registered as ``name``; an error listing the valid names otherwise."""
    try:
        return PLANNERS[name]
    except KeyError:
        raise UnknownNameError("planner", name, PLANNERS, field="--planner") from None


def planner_config_path(name: str) -> Path | None:
    """The planner's parameter file (``$HSPLAN_CONFIG_DIR``, ``./configs``, bundled), if any."""
    found = find_config("planners", name)
    return found[0] if found is not None else None


def parse_overrides(items: list[str]) -> dict[str, object]:
    """``["k=v", ...]`` -> dict, values parsed as YAML scalars (numbers, booleans, null)."""
    out: dict[str, object] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set expects KEY=VALUE, got '{item}'")
        out[key.strip()], _ = parse_yaml(value, f"--set {key.strip()}", lines=False)
    return out


def resolve_params(name: str, overrides: Mapping[str, object] | None = None) -> PlannerParams:
    """Defaults < configs/planners/NAME.yaml < overrides, validated."""
    cls = planner_class(name)
    data: dict[str, object] = {}
    path = planner_config_path(name)
    if path is not None:
        data.update(load_yaml_mapping(path))
    valid = sorted(cls.Params.model_fields)
    for key in overrides or {}:
        if key not in cls.Params.model_fields:
            raise UnknownNameError(f"{name} planner parameter", key, valid, field="--set")
    data.update(overrides or {})
    try:
        return cls.Params.model_validate(data)
    except ValidationError as exc:
        problems = "; ".join(
            (f"{'.'.join(str(p) for p in e['loc'])}: " if e["loc"] else "")
            + e["msg"].removeprefix("Value error, ")
            for e in exc.errors()
        )
        origin = f"defaults < {path} < --set" if path is not None else "defaults < --set"
        raise ConfigError(
            f"invalid parameters of planner '{name}' ({origin}): {problems} "
            f"(valid parameters: {', '.join(valid)})"
        ) from None


def make_planner(name: str, overrides: Mapping[str, object] | None = None) -> Planner:
    return planner_class(name)(resolve_params(name, overrides))


def planner_catalog() -> list[dict[str, Any]]:
    """Every registered planner: name, summary, parameter file, why it is unavailable (None:
    it runs here) and each parameter's resolved value and description."""
    rows: list[dict[str, Any]] = []
    for name, cls in PLANNERS.items():
        params = resolve_params(name)
        path = planner_config_path(name)
        rows.append(
            {
                "name": name,
                "summary": cls.summary,
                "config": str(path) if path is not None else None,
                "unavailable": cls.unavailable(),
                "parameters": {
                    key: {"value": getattr(params, key), "description": field.description or ""}
                    for key, field in cls.Params.model_fields.items()
                },
            }
        )
    return rows
