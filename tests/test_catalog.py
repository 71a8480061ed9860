"""What hsplan ships and finds (config search order, bundled scenes by name, `hsplan examples`)
and how a run can be told to stop (--first, --cost, interruption, live progress)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from hsplan.cli import app
from hsplan.cli.output import live_planning
from hsplan.config.data import (
    CONFIG_DIR_ENV,
    bundled_scenes,
    config_folders,
    copy_examples,
    find_config,
    resolve_scene,
)
from hsplan.errors import ConfigError
from hsplan.planning import Budget, PlanStatus, Progress, plan
from hsplan.problem import Problem, load_problem

from .conftest import ROOT, SCENES

runner = CliRunner()


def _robot_copy(folder: Path, description: str) -> Path:
    """A copy of the bundled robot config under ``folder/robots`` with its own description."""
    text = (ROOT / "configs" / "robots" / "pr2_right_arm.yaml").read_text()
    lines = [
        f"description: {description}" if line.startswith("description:") else line
        for line in text.splitlines()
    ]
    path = folder / "robots" / "pr2_right_arm.yaml"
    path.parent.mkdir(parents=True)
    path.write_text("\n".join(lines) + "\n")
    return path


def test_config_search_order(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    env_dir, work = tmp_path / "env", tmp_path / "work"
    monkeypatch.delenv(CONFIG_DIR_ENV, raising=False)
    work.mkdir()
    monkeypatch.chdir(work)
    bundled = find_config("robots", "pr2_right_arm")
    assert bundled is not None and bundled[1].label == "bundled"

    cwd_copy = _robot_copy(work / "configs", "from the working directory")
    found = find_config("robots", "pr2_right_arm")
    assert found is not None and found[0].resolve() == cwd_copy.resolve()
    assert found[1].label == "./configs"

    env_copy = _robot_copy(env_dir, "from the environment")
    monkeypatch.setenv(CONFIG_DIR_ENV, str(env_dir))
    found = find_config("robots", "pr2_right_arm")
    assert found is not None and found[0] == env_copy and found[1].label == f"${CONFIG_DIR_ENV}"
    assert [f.label for f in config_folders()] == [f"${CONFIG_DIR_ENV}", "./configs", "bundled"]
    # Planner configs come from the first folder holding one: none here, so the bundled one.
    planner = find_config("planners", "harmonious")
    assert planner is not None and planner[1].label == "bundled"

    listed = runner.invoke(app, ["robots", "--json"])
    assert listed.exit_code == 0, listed.output
    rows = {r["name"]: r for r in json.loads(listed.stdout)}
    row = rows["pr2_right_arm"]
    assert row["description"] == "from the environment" and row["source"] == f"${CONFIG_DIR_ENV}"
    assert rows["tiago"]["source"] == "bundled"

    # A path in the scene's robot field wins over every folder.
    scene = (
        (SCENES / "p1_table.yaml").read_text().replace("robot: pr2_right_arm", f"robot: {cwd_copy}")
    )
    (work / "own.yaml").write_text(scene)
    problem = load_problem(work / "own.yaml")
    assert problem.robot.config.description == "from the working directory"


def test_bundled_scene_by_name_is_the_scene_file(pr2) -> None:  # type: ignore[no-untyped-def]
    assert set(bundled_scenes()) >= {"p1_table", "p6_narrow_passage", "l1_flat", "l2_house"}
    assert resolve_scene("p1_table") == resolve_scene("p1_table.yaml")
    by_name = load_problem(resolve_scene("p1_table"), robot=pr2)
    by_path = load_problem(SCENES / "p1_table.yaml", robot=pr2)
    assert np.array_equal(by_name.start, by_path.start)
    assert np.array_equal(by_name.goal, by_path.goal)
    with pytest.raises(ConfigError, match=r"bundled scenes: .*p1_table"):
        resolve_scene("no_such_scene")
    with pytest.raises(ConfigError, match="not found"):
        resolve_scene("missing/p1_table.yaml")


def test_scenes_command_lists_descriptions() -> None:
    out = runner.invoke(app, ["scenes", "--json"])
    assert out.exit_code == 0, out.output
    rows = {r["name"]: r for r in json.loads(out.stdout)}
    assert rows["p6_narrow_passage"]["description"].startswith("Problem 6 of the paper")
    assert rows["l2_house"]["robot"] == "pr2_right_arm"


def test_examples_copy_and_refuse_to_overwrite(tmp_path: Path) -> None:
    target = tmp_path / "mine"
    first = runner.invoke(app, ["examples", str(target)])
    assert first.exit_code == 0, first.output
    assert (target / "scenes" / "p1_table.yaml").read_bytes() == (
        SCENES / "p1_table.yaml"
    ).read_bytes()
    assert (target / "configs" / "robots" / "pr2_right_arm.yaml").is_file()
    (target / "scenes" / "p1_table.yaml").write_text("edited")
    again = runner.invoke(app, ["examples", str(target)])
    assert again.exit_code == 2 and "--force" in again.output
    assert (target / "scenes" / "p1_table.yaml").read_text() == "edited", "nothing overwritten"
    forced = runner.invoke(app, ["examples", str(target), "--force"])
    assert forced.exit_code == 0, forced.output
    assert (target / "scenes" / "p1_table.yaml").read_bytes() == (
        SCENES / "p1_table.yaml"
    ).read_bytes()
    with pytest.raises(ConfigError, match="not a folder"):
        copy_examples(target / "scenes" / "p1_table.yaml")


@pytest.fixture(scope="module")
def p1(pr2) -> Problem:  # type: ignore[no-untyped-def]
    return load_problem(SCENES / "p1_table.yaml", robot=pr2)


@pytest.mark.parametrize("planner", ["coupled", "harmonious"])
def test_first_stops_at_the_first_solution(p1: Problem, planner: str) -> None:
    result = plan(p1, planner, Budget(max_samples=20_000, first=True), seed=2)
    assert result.status is PlanStatus.SUCCESS and result.stopped_by == "first"
    assert len(result.cost_trace) == 1
    assert result.counters.samples == result.cost_trace[0].samples < 20_000


def test_cost_target_stops_once_reached(p1: Problem) -> None:
    full = plan(p1, "harmonious", Budget(max_samples=6000), seed=3)
    assert full.stopped_by == "samples" and len(full.cost_trace) >= 2
    # Aim at the second solution's cost: the run stops exactly there.
    goal = full.cost_trace[1].cost
    aimed = plan(p1, "harmonious", Budget(max_samples=6000, cost=goal), seed=3)
    assert aimed.stopped_by == "cost"
    assert aimed.raw_cost == pytest.approx(goal)  # the planner's own cost (before simplifying)
    assert aimed.counters.samples == full.cost_trace[1].samples
    # A target below the optimum is never reached: the budget ends the run.
    unreachable = plan(p1, "coupled", Budget(max_samples=2000, cost=1e-6), seed=3)
    assert unreachable.stopped_by == "samples"


def test_observer_sees_progress_and_interrupt_keeps_the_best(p1: Problem) -> None:
    seen: list[Progress] = []

    def observe(progress: Progress) -> None:
        seen.append(progress)
        if progress.solutions and len(seen) > 40:
            raise KeyboardInterrupt

    result = plan(p1, "coupled", Budget(max_samples=50_000), seed=4, observer=observe)
    assert result.stopped_by == "interrupt"
    assert result.status is PlanStatus.INTERRUPTED and result.path is not None
    assert result.verification_resolution is not None, "the best path is re-checked"
    assert result.status.exit_code == 130
    samples = [p.samples for p in seen]
    assert samples == sorted(samples) and samples[-1] == result.counters.samples
    assert seen[-1].best_cost == pytest.approx(result.final_cost)


def test_no_live_progress_off_a_terminal(tmp_path: Path) -> None:
    with live_planning("x", 10.0, None, enabled=True) as observer:
        assert observer is None, "stderr is not a terminal under pytest"
    out = runner.invoke(
        app,
        ["plan", "p1_table", "--max-samples", "400", "--first", "--out", str(tmp_path / "r.json")],
    )
    assert out.exit_code == 0, out.output
    assert "best cost" not in out.output and "solutions)" not in out.output
    result = json.loads((tmp_path / "r.json").read_text())
    assert result["stopped_by"] in ("first", "samples")
    quiet = runner.invoke(
        app,
        ["plan", "p1_table", "--max-samples", "200", "--quiet", "--out", str(tmp_path / "q.json")],
    )
    assert quiet.exit_code in (0, 1) and quiet.stdout == ""


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--time", "0"], "--time"),
        (["--max-samples", "0"], "--max-samples"),
        (["--cost", "-1"], "--cost"),
    ],
)
def test_stop_options_declare_their_ranges(args: list[str], message: str) -> None:
    out = runner.invoke(app, ["plan", "p1_table", *args])
    assert out.exit_code == 2 and message in out.output


def test_help_offers_completion_and_ends_with_examples() -> None:
    out = runner.invoke(app, ["--help"])
    assert out.exit_code == 0
    assert "--install-completion" in out.output
    tail = out.output.strip().splitlines()[-3:]
    assert sum(line.strip().startswith("hsplan ") for line in tail) == 3, tail
