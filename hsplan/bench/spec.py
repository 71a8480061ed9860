"""The bench file: scenes, entries (a label, a planner and its overrides), trials, budget, seed.

A bench is either a YAML file validated into :class:`BenchSpec` or the same thing built from
command-line options. Every run is one (scene, entry, trial); its planner seed is derived
from the base seed, the scene, the entry's label and the trial (:func:`run_seed`), so the
same bench repeats exactly and no two runs share a seed. All entries and trials of a scene plan
to the same goal configuration (resolved once per scene with the base seed). A scene may come
with arm postures (``postures``, the paper's Table III): its trials cycle through them, each
posture being the start's arm and q_pre alike.

After planning, every run's path is simplified and timed as ``hsplan plan`` does by default
(``raw``, ``simplify_time``, ``trajectory``); both happen off the planning clock, and the
record keeps the planner's own cost (the paper's tables) beside the simplified one.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from pydantic import Field, field_validator, model_validator

from hsplan import defaults
from hsplan.config.base import Coordinate, FileName, Frozen
from hsplan.config.loading import load_model
from hsplan.limits import MAX_SAMPLES, MAX_SEED, MAX_TIME, MAX_TRIALS

#: Simplification time of a run [s]: ``hsplan plan``'s default (``SimplifyOptions().time``),
#: repeated here so that reading a bench file does not load the planners.
DEFAULT_SIMPLIFY_TIME = defaults.DEFAULT_SIMPLIFY_TIME


class Entry(Frozen):
    """One column of the comparison: a planner with its parameter overrides."""

    label: str = Field(min_length=1, description="Name in tables and plots, e.g. 'Ours + Single'.")
    planner: str = Field(min_length=1, description="A registered planner (hsplan planners).")
    set: dict[str, Any] = Field(
        default_factory=dict, description="Parameter overrides, as --set KEY=VALUE."
    )


class BenchSpec(Frozen):
    """A benchmark: every entry on every scene, ``trials`` times, each within the budget."""

    name: FileName = Field(description="Name of the bench (tables, logs, the default folder).")
    description: str = Field(default="", description="What the bench compares.")
    scenes: list[str] = Field(min_length=1, description="Scene files or bundled scene names.")
    entries: list[Entry] = Field(min_length=1, description="The planners compared.")
    trials: int = Field(gt=0, le=MAX_TRIALS, description="Runs of each entry on each scene.")
    time: float = Field(gt=0, le=MAX_TIME, description="Budget of each run [s].")
    max_samples: int | None = Field(
        default=None, gt=0, le=MAX_SAMPLES, description="Sample cap of each run."
    )
    seed: int = Field(
        default=0, ge=0, le=MAX_SEED, description="Base seed (goal resolution, run seeds)."
    )
    raw: bool = Field(
        default=False,
        description="Keep the planners' paths as they are, without simplification (as "
        "hsplan plan --raw); the simplified cost and simplification time are then not reported.",
    )
    simplify_time: float = Field(
        default=DEFAULT_SIMPLIFY_TIME,
        gt=0,
        le=MAX_TIME,
        description="Wall-clock limit of each run's path simplification [s], after planning and "
        "off its clock (as hsplan plan --simplify-time).",
    )
    trajectory: bool = Field(
        default=True,
        description="Time each run's path under the robot's limits and record the trajectory's "
        "duration [s] (as hsplan plan; false: as --no-trajectory).",
    )
    postures: dict[str, list[list[Coordinate]]] = Field(
        default_factory=dict,
        description="Arm postures per scene (the paper's Table III): trial t of a scene listed "
        "here starts with the arm at its posture t mod n, which is also q_pre; the goal stays.",
    )

    @field_validator("entries")
    @classmethod
    def _distinct_labels(cls, entries: list[Entry]) -> list[Entry]:
        labels = [e.label for e in entries]
        twice = sorted({label for label in labels if labels.count(label) > 1})
        if twice:
            raise ValueError(f"entry labels must be distinct; repeated: {', '.join(twice)}")
        return entries

    @model_validator(mode="after")
    def _distinct_scenes(self) -> BenchSpec:
        if len(set(self.scenes)) != len(self.scenes):
            raise ValueError("a scene is listed twice")
        return self

    @model_validator(mode="after")
    def _postures_of_listed_scenes(self) -> BenchSpec:
        for scene, postures in self.postures.items():
            if scene not in self.scenes:
                raise ValueError(
                    f"postures: scene '{scene}' is not in scenes ({', '.join(self.scenes)})"
                )
            if not postures:
                raise ValueError(f"postures: scene '{scene}' has no posture")
            if len(postures) > MAX_TRIALS:
                raise ValueError(f"postures: scene '{scene}' has more than {MAX_TRIALS}")
        return self

    def posture(self, key: RunKey) -> int | None:
        """The index of the posture a run starts with (None: the scene's own)."""
        postures = self.postures.get(key.scene)
        return None if not postures else key.trial % len(postures)

    @model_validator(mode="after")
    def _simplify_time_needs_simplification(self) -> BenchSpec:
        if self.raw and self.simplify_time != DEFAULT_SIMPLIFY_TIME:
            raise ValueError(
                f"simplify_time {self.simplify_time:g} has no effect with raw: true (which "
                "turns simplification off); drop one of them"
            )
        return self

    def runs(self) -> list[RunKey]:
        """Every run of the bench, scene by scene, trial by trial, entry by entry."""
        return [
            RunKey(scene, entry.label, trial)
            for scene in self.scenes
            for trial in range(self.trials)
            for entry in self.entries
        ]

    def entry(self, label: str) -> Entry:
        return next(e for e in self.entries if e.label == label)


class RunKey(tuple[str, str, int]):
    """(scene, entry label, trial): what identifies a run in ``runs.jsonl``."""

    __slots__ = ()

    def __new__(cls, scene: str, label: str, trial: int) -> RunKey:
        return super().__new__(cls, (scene, label, trial))

    @property
    def scene(self) -> str:
        return self[0]

    @property
    def label(self) -> str:
        return self[1]

    @property
    def trial(self) -> int:
        return self[2]


def run_seed(base: int, key: RunKey) -> int:
    """The planner seed of a run: a hash of the base seed, scene, label and trial (63 bits)."""
    text = f"{base}\0{key.scene}\0{key.label}\0{key.trial}".encode()
    return int.from_bytes(hashlib.sha256(text).digest()[:8], "little") >> 1


def load_bench(path: str | Path) -> BenchSpec:
    """A bench file, validated; scene entries relative to the file are made absolute."""
    path = Path(path)
    spec = load_model(path, BenchSpec)
    scenes = []
    for scene in spec.scenes:
        local = path.parent / scene
        is_file = local.suffix in (".yaml", ".yml") and local.exists()
        scenes.append(str(local.resolve()) if is_file else scene)
    postures = {scenes[spec.scenes.index(k)]: v for k, v in spec.postures.items()}
    return spec.model_copy(update={"scenes": scenes, "postures": postures})
