"""The planner registry: the built-in planners and those of installed plugins, by name, with
parameter files.

A plugin is an installed distribution naming a :class:`~hsplan.planning.base.Planner`
subclass in the ``hsplan.planners`` entry-point group, under the planner's own ``name``::

    [project.entry-points."hsplan.planners"]
    my_planner = "my_package.planner:MyPlanner"

Plugins load on first use of the registry. One that fails to import, is not a planner, or
takes a name already registered is skipped and recorded in :func:`plugin_problems`
(``hsplan planners`` prints them); the others plan like the built-ins, also in benches.

Parameters resolve once, at the edge: the defaults of the planner's parameter model, then
``configs/planners/NAME.yaml`` (if present), then ``--set key=value`` overrides, validated
into the immutable parameter model.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from importlib.metadata import EntryPoint, entry_points
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from hsplan import defaults
from hsplan.config.data import find_config
from hsplan.config.loading import load_yaml_mapping, parse_yaml
from hsplan.errors import ConfigError, UnknownNameError, one_line
from hsplan.planning.base import Planner, PlannerParams
from hsplan.planning.planners.coupled import CoupledPlanner
from hsplan.planning.planners.decoupled import DecoupledPlanner
from hsplan.planning.planners.harmonious import HarmoniousPlanner
from hsplan.planning.planners.ompl_peers import PEERS

#: The entry-point group plugins register planners in.
ENTRY_POINT_GROUP = "hsplan.planners"

#: What a planner may be called: letters, digits and ``_ - . :``, from a letter.
NAME_PATTERN = re.compile(r"[A-Za-z][A-Za-z0-9_.:-]{0,63}")

BUILTIN = "hsplan"

#: The planner ``hsplan plan`` and :func:`hsplan.plan` use unless told otherwise
#: (:data:`hsplan.defaults.DEFAULT_PLANNER`).
DEFAULT_PLANNER = defaults.DEFAULT_PLANNER

_BUILTINS: tuple[type[Planner], ...] = (
    CoupledPlanner,
    DecoupledPlanner,
    HarmoniousPlanner,
    *PEERS,
)


@dataclass(frozen=True)
class Registered:
    """A planner class and where it comes from: ``"hsplan"`` (built in), or the plugin's
    distribution and version (``"my-planners 1.2"``) with its entry point."""

    cls: type[Planner]
    origin: str = BUILTIN
    entry_point: str | None = None  #: ``module:attribute`` of a plugin


def _origin(point: EntryPoint) -> str:
    dist = point.dist
    return f"{dist.name} {dist.version}" if dist is not None else f"plugin {point.value}"


def _plugin(point: EntryPoint, taken: Mapping[str, Registered]) -> Registered:
    """The planner an entry point names, or a ValueError saying what is wrong with it."""
    try:
        cls = point.load()
    except Exception as exc:  # a plugin's import may raise anything: report, never crash
        raise ValueError(f"it fails to load ({one_line(exc)})") from None
    if not (isinstance(cls, type) and issubclass(cls, Planner)):
        raise ValueError(f"{point.value} is not a subclass of hsplan.planning.base.Planner")
    name = getattr(cls, "name", None)
    if name != point.name:
        raise ValueError(f"its class is named {name!r}: the entry point must be the class's name")
    if not NAME_PATTERN.fullmatch(point.name):
        raise ValueError(f"{point.name!r} is not a valid planner name ({NAME_PATTERN.pattern})")
    if point.name in taken:
        raise ValueError(f"the name is already registered by {taken[point.name].origin}")
    params = getattr(cls, "Params", None)
    if not (isinstance(params, type) and issubclass(params, BaseModel)):
        raise ValueError("its Params is not a pydantic model (subclass PlannerParams)")
    if not isinstance(getattr(cls, "summary", None), str):
        raise ValueError("it has no summary (a ClassVar[str])")
    return Registered(cls, _origin(point), point.value)


@cache
def _registry() -> tuple[dict[str, Registered], tuple[str, ...]]:
    """The planners by name (built-ins, then plugins), and the problems of skipped plugins."""
    planners = {cls.name: Registered(cls) for cls in sorted(_BUILTINS, key=lambda c: c.name)}
    problems = []
    for point in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda p: p.name):
        try:
            planners[point.name] = _plugin(point, planners)
        except ValueError as exc:
            problems.append(f"plugin planner '{point.name}' ({_origin(point)}) skipped: {exc}")
    return dict(sorted(planners.items())), tuple(problems)


def registered() -> dict[str, Registered]:
    """Every planner that can be used, by name."""
    return _registry()[0]


def plugin_problems() -> list[str]:
    """Why each skipped plugin was skipped, one sentence each."""
    return list(_registry()[1])


def reload_plugins() -> None:
    """Read the entry points again (after installing a plugin in a running process)."""
    _registry.cache_clear()


def planner_names() -> list[str]:
    return list(registered())


def planner_class(name: str) -> type[Planner]:
    """The planner registered as ``name``; an error listing the valid names otherwise (and
    naming any plugin that was skipped)."""
    planners = registered()
    if name in planners:
        return planners[name].cls
    error = UnknownNameError("planner", name, planners, field="--planner")
    skipped = plugin_problems()
    if skipped:
        error.message += f" ({'; '.join(skipped)})"
    raise error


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
    for name, entry in registered().items():
        cls = entry.cls
        params = resolve_params(name)
        path = planner_config_path(name)
        rows.append(
            {
                "name": name,
                "origin": entry.origin,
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
