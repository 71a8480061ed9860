"""Draw the five random predefined postures of the paper's Table III for problems 1, 4 and 6
and write the bench file configs/benchmarks/table3.yaml that records them.

A posture is the arm's joints drawn uniformly within their limits (a wrapping joint over
[-pi, pi)), rounded to 1 mrad, and kept if the scene's start base holds it without any
collision (self or obstacle): the paper's postures are the start's arm as well as q_pre.
The draw is seeded (``--seed``, default 0; one generator for the three scenes in order), so
the file is redrawn byte for byte.

    .venv/bin/python scripts/draw_table3_postures.py [--seed 0] [--out configs/benchmarks]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from hsplan.errors import ProblemError
from hsplan.io import write_atomic
from hsplan.problem import load_problem, with_arm_posture

ROOT = Path(__file__).resolve().parent.parent
SCENES = ["p1_table", "p4_shelf_obstacles", "p6_narrow_passage"]
COUNT = 5
#: Draws per scene before giving up (a posture is kept about once in 3 draws on the PR2).
ATTEMPTS = 1000

HEADER = """\
# The paper's Table III: "five random postures as the predefined posture" on problems 1, 4
# and 6. Each posture is the arm of the start and q_pre alike; trial t of a scene uses its
# posture t mod 5, so --trials 5 plans once with each (the paper: 50 tests per problem).
# The postures were drawn by scripts/draw_table3_postures.py --seed {seed} (uniform within
# the joint limits, kept if the start is collision-free); redraw them with it, do not edit.
name: table3
description: >
  Table III of Kang, Kim and Yoon (IROS 2019): decoupled, coupled and the harmonious planner
  with one or several goals on problems 1, 4 and 6, each with five random predefined postures.
scenes:
{scenes}
entries:
  - {{label: Decoupled, planner: decoupled}}
  - {{label: Coupled, planner: coupled}}
  - {{label: Ours + Single, planner: harmonious, set: {{goals: single}}}}
  - {{label: Ours + Multi, planner: harmonious, set: {{goals: multi}}}}
trials: 50
time: 100
seed: 0
postures:
{postures}"""


def draw(seed: int) -> dict[str, list[list[float]]]:
    """Five collision-free postures per scene, in the order of SCENES."""
    rng = np.random.default_rng(seed)
    out: dict[str, list[list[float]]] = {}
    for scene in SCENES:
        problem = load_problem(ROOT / "scenes" / f"{scene}.yaml", seed=0)
        robot = problem.robot
        lower = np.where(robot.wraps[3:], -np.pi, robot.arm_lower)
        upper = np.where(robot.wraps[3:], np.pi, robot.arm_upper)
        kept: list[list[float]] = []
        for _ in range(ATTEMPTS):
            arm = np.round(rng.uniform(lower, upper), 3)
            arm = np.clip(arm, robot.arm_lower, robot.arm_upper)
            try:
                with_arm_posture(problem, arm)
            except ProblemError:
                continue
            kept.append([float(v) for v in arm])
            if len(kept) == COUNT:
                break
        if len(kept) < COUNT:
            raise SystemExit(f"{scene}: only {len(kept)} postures in {ATTEMPTS} draws")
        out[scene] = kept
    return out


def render(seed: int, postures: dict[str, list[list[float]]]) -> str:
    scenes = "\n".join(f"  - {s}" for s in postures)
    lines = []
    for scene, arms in postures.items():
        lines.append(f"  {scene}:")
        lines += ["    - [" + ", ".join(f"{v:.3f}" for v in arm) + "]" for arm in arms]
    return HEADER.format(seed=seed, scenes=scenes, postures="\n".join(lines) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=ROOT / "configs" / "benchmarks")
    args = parser.parse_args()
    path = args.out / "table3.yaml"
    write_atomic(path, render(args.seed, draw(args.seed)))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
