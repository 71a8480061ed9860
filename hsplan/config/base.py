"""Shared pieces of the configuration models."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from hsplan.limits import MAX_MAGNITUDE

#: A finite number within +-MAX_MAGNITUDE (a coordinate [m], an angle [rad], a joint value).
Coordinate = Annotated[float, Field(ge=-MAX_MAGNITUDE, le=MAX_MAGNITUDE)]
Vec3 = tuple[Coordinate, Coordinate, Coordinate]
Quaternion = tuple[Coordinate, Coordinate, Coordinate, Coordinate]
PositiveFloat = Annotated[float, Field(gt=0.0, le=MAX_MAGNITUDE)]
#: A name that is also part of file names (results, caches): letters, digits, '_', '-', '.',
#: not starting with '.'.
FileName = Annotated[str, Field(min_length=1, max_length=100, pattern=r"^[\w-][\w.-]*$")]


def content_digest(
    model: BaseModel, files: Iterable[Path] = (), exclude: dict[str, Any] | None = None
) -> str:
    """sha256 of a validated model's content (its canonical JSON, without ``exclude``) and of
    the files it names (``files``: their bytes, not their paths; a missing file counts as
    missing): the same for YAML files that differ only in comments, layout or key order,
    different for any change of a value or of a named file."""
    import hashlib

    digest = hashlib.sha256(model.model_dump_json(exclude=exclude).encode())
    for file in files:
        try:
            digest.update(hashlib.sha256(Path(file).read_bytes()).digest())
        except OSError:
            digest.update(b"missing")
    return digest.hexdigest()


class Frozen(BaseModel):
    """Immutable model that refuses unknown keys and non-finite numbers (nan, inf)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class Orientation(Frozen):
    """An orientation given by a unit quaternion (w, x, y, z) or by roll, pitch, yaw [rad]."""

    quaternion: Quaternion | None = Field(
        default=None, description="Unit quaternion (w, x, y, z); normalised on load."
    )
    rpy: Vec3 | None = Field(
        default=None,
        description="Roll, pitch, yaw [rad], applied as R = Rz(yaw) Ry(pitch) Rx(roll).",
    )

    @model_validator(mode="after")
    def _exactly_one(self) -> Orientation:
        if (self.quaternion is None) == (self.rpy is None):
            raise ValueError("give exactly one of 'quaternion' (w, x, y, z) or 'rpy'")
        if self.quaternion is not None and np.linalg.norm(self.quaternion) < 1e-9:
            raise ValueError("quaternion has zero norm")
        return self

    def matrix(self) -> np.ndarray:
        """The 3x3 rotation matrix."""
        if self.quaternion is not None:
            return quaternion_matrix(self.quaternion)
        assert self.rpy is not None
        return rpy_matrix(self.rpy)


def quaternion_matrix(q: Quaternion) -> np.ndarray:
    """Rotation matrix of a quaternion (w, x, y, z); the quaternion is normalised first."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def rpy_matrix(rpy: Vec3) -> np.ndarray:
    """Rotation matrix Rz(yaw) Ry(pitch) Rx(roll) (the URDF convention) [rad]."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )
