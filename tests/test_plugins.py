"""Planner plugins: a distribution's ``hsplan.planners`` entry points are listed, plan and bench
like built-ins; broken ones are reported and skipped.

The distribution is a real one to :mod:`importlib.metadata`: a ``.dist-info`` folder with
``METADATA`` and ``entry_points.txt`` beside the example plugin's package
(``examples/plugin``) on the path, as ``pip install`` would leave them.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from hsplan.planning import Budget, PlanStatus, plan
from hsplan.planning.registry import (
    planner_catalog,
    planner_class,
    plugin_problems,
    registered,
    reload_plugins,
)
from tests.scene_checks import scene_problem

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = ROOT / "examples" / "plugin" / "hsplan_goal_bias"
HSPLAN = Path(sys.executable).parent / "hsplan"


def install(site: Path, entry_points: str, *, name: str = "hsplan-goal-bias") -> Path:
    """A distribution ``name`` 0.1.0 with the example plugin's package and ``entry_points``."""
    site.mkdir(parents=True, exist_ok=True)
    if not (site / PLUGIN.name).exists():
        shutil.copytree(PLUGIN, site / PLUGIN.name)
    info = site / f"{name.replace('-', '_')}-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1.0\n")
    (info / "entry_points.txt").write_text("[hsplan.planners]\n" + entry_points)
    return site


GOOD = "goal-bias = hsplan_goal_bias:GoalBiasPlanner\n"
BROKEN = (
    "missing = no_such_module:Planner\n"
    "not-a-planner = hsplan_goal_bias:GoalBiasSampler\n"
    "renamed = hsplan_goal_bias:GoalBiasPlanner\n"
    "coupled = hsplan.planning.planners.coupled:CoupledPlanner\n"
)


@pytest.fixture
def site(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """A folder on sys.path holding the plugin distribution (and a broken one)."""
    folder = install(tmp_path / "site", GOOD)
    install(folder, BROKEN, name="hsplan-broken")
    monkeypatch.syspath_prepend(str(folder))
    reload_plugins()
    yield folder
    sys.modules.pop(PLUGIN.name, None)
    monkeypatch.undo()
    reload_plugins()


def test_a_plugin_is_listed_with_its_origin_and_parameters(site: Path) -> None:
    entry = registered()["goal-bias"]
    assert entry.origin == "hsplan-goal-bias 0.1.0"
    assert entry.entry_point == "hsplan_goal_bias:GoalBiasPlanner"
    assert registered()["coupled"].origin == "hsplan"  # the clash did not replace it
    row = next(r for r in planner_catalog() if r["name"] == "goal-bias")
    assert row["origin"] == "hsplan-goal-bias 0.1.0"
    assert row["parameters"]["goal_bias"]["value"] == 0.2


def test_broken_plugins_are_reported_and_skipped(site: Path) -> None:
    problems = plugin_problems()
    assert len(problems) == 4, problems
    text = "\n".join(problems)
    assert "'missing' (hsplan-broken 0.1.0) skipped: it fails to load (No module named" in text
    assert "'not-a-planner'" in text and "is not a subclass of" in text
    assert "'renamed'" in text and "its class is named 'goal-bias'" in text
    assert "'coupled'" in text and "already registered by hsplan" in text
    for name in ("missing", "not-a-planner", "renamed"):
        assert name not in registered()
    with pytest.raises(Exception, match=r"unknown planner 'missing'.*fails to load"):
        planner_class("missing")


def test_a_plugin_plans_like_a_builtin(site: Path) -> None:
    p1 = scene_problem("p1_table")
    budget = Budget(max_samples=300)
    result = plan(p1, "goal-bias", budget, seed=0, overrides={"goal_bias": 0.5})
    assert result.status is PlanStatus.SUCCESS
    assert result.planner == "goal-bias" and result.parameters["goal_bias"] == 0.5
    again = plan(p1, "goal-bias", budget, seed=0, overrides={"goal_bias": 0.5})
    assert again.path == result.path  # seeded: the same run
    with pytest.raises(Exception, match="goal_bias: Input should be less than or equal to 1"):
        plan(p1, "goal-bias", budget, overrides={"goal_bias": 2})


def _env(site: Path) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(site), "NUMBA_NUM_THREADS": "1"}


def test_the_cli_lists_plans_and_benches_with_a_plugin(site: Path, tmp_path: Path) -> None:
    listed = subprocess.run(
        [str(HSPLAN), "planners", "--json"], env=_env(site), capture_output=True, text=True
    )
    assert listed.returncode == 0, listed.stderr
    origins = {row["name"]: row["origin"] for row in json.loads(listed.stdout)}
    assert origins["goal-bias"] == "hsplan-goal-bias 0.1.0" and origins["coupled"] == "hsplan"
    assert listed.stderr.count("warning: plugin planner") == 4

    out = tmp_path / "gb.json"
    planned = subprocess.run(
        [
            *(str(HSPLAN), "plan", "p1_table", "--planner", "goal-bias", "--max-samples", "300"),
            *("--set", "sigma=0.5", "--no-trajectory", "--quiet", "--out", str(out)),
        ],
        env=_env(site),
        capture_output=True,
        text=True,
    )
    assert planned.returncode == 0, planned.stderr
    result = json.loads(out.read_text())
    assert result["status"] == "SUCCESS" and result["parameters"]["sigma"] == 0.5

    folder = tmp_path / "bench"
    benched = subprocess.run(
        [
            *(str(HSPLAN), "bench", "p1_table", "--planners", "goal-bias", "--trials"),
            *("1", "--max-samples", "200", "--workers", "1", "--no-trajectory"),
            *("--out", str(folder)),
        ],
        env=_env(site),
        capture_output=True,
        text=True,
    )
    assert benched.returncode == 0, benched.stderr
    records = [json.loads(line) for line in (folder / "runs.jsonl").read_text().splitlines()]
    statuses = {r["planner"]: r["status"] for r in records}
    assert statuses == {"goal-bias": "SUCCESS"}


def test_without_the_plugin_its_name_is_unknown(tmp_path: Path) -> None:
    done = subprocess.run(
        [str(HSPLAN), "plan", "p1_table", "--planner", "goal-bias", "--quiet"],
        env={**os.environ, "PYTHONPATH": ""},
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert done.returncode == 2
    assert "unknown planner 'goal-bias'; valid choices: coupled," in done.stderr
    assert "Traceback" not in done.stderr
