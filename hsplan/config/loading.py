"""Reading YAML files into validated models, with errors that name file, line and field."""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from hsplan.config.data import config_names, find_config
from hsplan.config.robot import RobotConfig
from hsplan.config.scene import Scene
from hsplan.errors import ConfigError, UnknownNameError

M = TypeVar("M", bound=BaseModel)


def robot_names() -> list[str]:
    """Names of the robot configs found (``$HSPLAN_CONFIG_DIR``, ``./configs``, bundled)."""
    return list(config_names("robots"))


def _line_index(node: yaml.Node, prefix: tuple[Any, ...], out: dict[tuple[Any, ...], int]) -> None:
    out[prefix] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            _line_index(value, (*prefix, key.value), out)
            out.setdefault((*prefix, key.value), key.start_mark.line + 1)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _line_index(item, (*prefix, i), out)


def _read_yaml(path: Path) -> tuple[Any, dict[tuple[Any, ...], int]]:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError("file not found", source=path) from None
    except OSError as exc:
        raise ConfigError(f"cannot read file ({exc.strerror})", source=path) from None
    try:
        data = yaml.safe_load(text)
        node = yaml.compose(text)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        line = f":{mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"malformed YAML: {exc.problem or exc}", source=f"{path}{line}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"malformed YAML: {exc}", source=path) from None
    lines: dict[tuple[Any, ...], int] = {}
    if node is not None:
        _line_index(node, (), lines)
    return data, lines


_TAGS = {"box", "cylinder", "sphere", "mesh", "str"}


def _format_validation(exc: ValidationError, lines: dict[tuple[Any, ...], int]) -> str:
    parts = []
    for err in exc.errors():
        # Drop the union tags pydantic inserts (e.g. 'box', 'list[float]') to get the
        # path of the field in the file.
        loc = [p for p in err["loc"] if not (isinstance(p, str) and (p in _TAGS or "[" in p))]
        field = ".".join(str(p) for p in loc) or "(top level)"
        path = list(loc)
        while path and tuple(path) not in lines:
            path.pop()
        line = lines.get(tuple(path))
        where = f"line {line}, " if line else ""
        message = err["msg"]
        if err["type"] == "extra_forbidden":
            message = "unknown key"
        elif err["type"] == "union_tag_invalid":
            message = (
                f"unknown obstacle type {err['input'].get('type')!r}; "
                "valid choices: box, cylinder, mesh, sphere"
                if isinstance(err["input"], dict)
                else message
            )
        parts.append(f"{where}field '{field}': {message}")
    return "; ".join(parts)


def load_yaml_mapping(path: str | Path) -> dict[str, Any]:
    """Read a YAML file whose top level must be a mapping."""
    data, _ = _read_yaml(Path(path))
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(
            f"expected a mapping at the top level, got {type(data).__name__}", source=path
        )
    return data


def load_model(path: str | Path, model: type[M]) -> M:
    """Read a YAML file and validate it into ``model``; raise :class:`ConfigError` on failure."""
    path = Path(path)
    data, lines = _read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(
            f"expected a mapping of {model.__name__} fields at the top level, "
            f"got {type(data).__name__}",
            source=path,
        )
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(
            f"invalid {model.__name__.lower()}: {_format_validation(exc, lines)}", source=path
        ) from None


def load_scene(path: str | Path) -> Scene:
    """Load and validate a scene file."""
    return load_model(path, Scene)


def resolve_robot_path(
    reference: str, *, relative_to: Path | None = None, source: Path | None = None
) -> Path:
    """Turn a scene's ``robot`` field (a config name or a YAML path) into a file path."""
    looks_like_path = reference.endswith((".yaml", ".yml")) or "/" in reference
    if looks_like_path:
        path = Path(reference)
        if not path.is_absolute() and relative_to is not None:
            path = relative_to / path
        if not path.is_file():
            raise ConfigError(f"field 'robot': robot config file {path} not found", source=source)
        return path
    found = find_config("robots", reference)
    if found is None:
        raise UnknownNameError("robot", reference, robot_names(), source=source, field="robot")
    return found[0]


def load_robot_config(
    reference: str | Path, *, relative_to: Path | None = None, source: Path | None = None
) -> tuple[RobotConfig, Path]:
    """Load a robot config by name or path; returns the config and the file it came from."""
    path = resolve_robot_path(str(reference), relative_to=relative_to, source=source)
    return load_model(path, RobotConfig), path
