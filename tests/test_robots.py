"""`hsplan robots init` (MoveIt-style pair analysis, postures), `hsplan robots --check`, the
bundled TIAGo made with it, and robot configs that live outside the repository."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from hsplan.cli import app
from hsplan.config.loading import load_robot_config
from hsplan.robot.setup import InitOptions, analyse, config_text, urdf_source

from .conftest import ROOT

runner = CliRunner()

#: A toy mobile manipulator: a base box with two overlapping bumpers (always in contact), a
#: mast the upper arm can hit, and a 3-joint arm whose first link has no geometry.
TOY_URDF = """<?xml version="1.0"?>
<robot name="toy">
  <link name="base_link">
    <collision><origin xyz="0 0 0.1"/><geometry><box size="0.4 0.4 0.2"/></geometry></collision>
  </link>
  <link name="bumper_a">
    <collision><origin xyz="0.15 0 0.1"/><geometry><box size="0.1 0.3 0.1"/></geometry></collision>
  </link>
  <link name="bumper_b">
    <collision><origin xyz="0.15 0.1 0.1"/><geometry><box size="0.1 0.3 0.1"/></geometry></collision>
  </link>
  <link name="mast">
    <collision><origin xyz="0 0 0.3"/><geometry>MAST</geometry></collision>
  </link>
  <link name="shoulder"/>
  <link name="upper">
    <collision><origin xyz="0.2 0 0"/><geometry><box size="0.4 0.05 0.05"/></geometry></collision>
  </link>
  <link name="fore">
    <collision><origin xyz="0.15 0 0"/><geometry><box size="0.3 0.04 0.04"/></geometry></collision>
  </link>
  <link name="tool"/>
  <joint name="bumper_a_joint" type="fixed"><parent link="base_link"/><child link="bumper_a"/></joint>
  <joint name="bumper_b_joint" type="fixed"><parent link="base_link"/><child link="bumper_b"/></joint>
  <joint name="mast_joint" type="fixed">
    <parent link="base_link"/><child link="mast"/><origin xyz="-0.15 0 0.2"/>
  </joint>
  <joint name="arm_1_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 0 1"/><limit lower="-3.1" upper="3.1" effort="1" velocity="1"/>
  </joint>
  <joint name="arm_2_joint" type="revolute">
    <parent link="shoulder"/><child link="upper"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <joint name="arm_3_joint" type="revolute">
    <parent link="upper"/><child link="fore"/><origin xyz="0.4 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2.0" upper="2.0" effort="1" velocity="1"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="fore"/><child link="tool"/><origin xyz="0.3 0 0"/>
  </joint>
</robot>
"""
CYLINDER = '<cylinder radius="0.03" length="0.4"/>'
ARM = ["arm_1_joint", "arm_2_joint", "arm_3_joint"]


def _toy(folder: Path, mast: str = CYLINDER) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    urdf = folder / "toy.urdf"
    urdf.write_text(TOY_URDF.replace("MAST", mast))
    return urdf


def _options(urdf: Path, config: Path, seed: int = 0, samples: int = 600) -> InitOptions:
    return InitOptions(
        name="toy",
        urdf=urdf_source(str(urdf), None, config),
        arm_joints=ARM,
        end_effector="tool",
        samples=samples,
        tuck_samples=200,
        seed=seed,
    )


@pytest.fixture(scope="module")
def toy(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[tuple[str, str], object]]:
    folder = tmp_path_factory.mktemp("toy")
    urdf = _toy(folder)
    analysis = analyse(_options(urdf, folder / "toy.yaml"), folder / "toy.yaml")
    return folder, {p.links: p for p in analysis.pairs}


def test_adjacent_pairs_are_always_disabled(toy: tuple[Path, dict]) -> None:  # type: ignore[type-arg]
    _, pairs = toy
    for links in [
        ("base_link", "bumper_a"),
        ("base_link", "mast"),
        ("base_link", "upper"),  # through the geometry-less shoulder
        ("fore", "upper"),
    ]:
        assert pairs[links].reason == "adjacent", links  # type: ignore[attr-defined]


def test_a_pair_in_contact_everywhere_is_disabled(toy: tuple[Path, dict]) -> None:  # type: ignore[type-arg]
    _, pairs = toy
    bumpers = pairs[("bumper_a", "bumper_b")]
    assert bumpers.reason in ("default", "always")  # type: ignore[attr-defined]


def test_a_pair_that_can_collide_is_never_disabled(toy: tuple[Path, dict]) -> None:  # type: ignore[type-arg]
    _, pairs = toy
    mast = pairs[("mast", "upper")]
    assert 0 < mast.collisions < 600 and mast.reason is None  # type: ignore[attr-defined]
    for verdict in pairs.values():
        sometimes = 0 < verdict.collisions < 0.95 * 600  # type: ignore[attr-defined]
        if sometimes and verdict.reason in ("always", "never"):  # type: ignore[attr-defined]
            raise AssertionError(f"{verdict} collides sometimes but is disabled")


def test_init_writes_a_valid_config_and_is_deterministic(tmp_path: Path) -> None:
    urdf = _toy(tmp_path)
    args = ["robots", "init", "--urdf", str(urdf), "--arm-joints", ",".join(ARM)]
    args += ["--end-effector", "tool", "--samples", "300", "--tuck-samples", "100"]
    first = runner.invoke(app, [*args, "--out", str(tmp_path / "a.yaml")])
    assert first.exit_code == 0, first.stderr
    second = runner.invoke(app, [*args, "--out", str(tmp_path / "b.yaml")])
    assert (tmp_path / "a.yaml").read_text() == (tmp_path / "b.yaml").read_text()
    text = (tmp_path / "a.yaml").read_text()
    assert "[bumper_a, bumper_b]  # in collision at the default posture" in text
    assert "[base_link, upper]  # adjacent" in text
    config, _ = load_robot_config(tmp_path / "a.yaml")
    assert set(config.postures) >= {"tucked"} and config.urdf.path == "toy.urdf"
    again = runner.invoke(app, [*args, "--out", str(tmp_path / "a.yaml")])
    assert again.exit_code == 2 and "pass --force" in again.stderr, "never overwrites"
    assert second.exit_code == 0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--arm-joints", "arm_1_joint,elbow"],
            "unknown joint 'elbow'; valid choices: arm_1_joint",
        ),
        (
            ["--arm-joints", ",".join(ARM), "--end-effector", "hand"],
            "unknown end-effector frame 'hand'",
        ),
    ],
    ids=["joint", "frame"],
)
def test_init_refuses_unknown_names_with_the_choices(
    tmp_path: Path, args: list[str], message: str
) -> None:
    urdf = _toy(tmp_path)
    base = ["robots", "init", "--urdf", str(urdf), "--end-effector", "tool"]
    result = runner.invoke(app, [*base, *args, "--out", str(tmp_path / "x.yaml")])
    assert result.exit_code == 2
    assert message in result.stderr
    assert not (tmp_path / "x.yaml").exists()


def test_check_names_a_posture_in_collision(tmp_path: Path) -> None:
    urdf = _toy(tmp_path)
    text = config_text(
        analyse(_options(urdf, tmp_path / "toy.yaml", samples=200), tmp_path / "toy.yaml")
    )
    data = yaml.safe_load(text)
    data["postures"]["into_the_mast"] = [3.1, 0.0, 0.0]  # the upper arm through the mast
    (tmp_path / "toy.yaml").write_text(yaml.safe_dump(data))
    result = runner.invoke(app, ["robots", "--check", str(tmp_path / "toy.yaml")])
    assert result.exit_code == 2
    assert "posture 'into_the_mast' is in self-collision" in result.stderr
    assert "mast" in result.stderr and "upper" in result.stderr


@pytest.mark.parametrize("name", ["pr2_right_arm", "tiago"])
def test_check_passes_on_every_bundled_robot(name: str) -> None:
    result = runner.invoke(app, ["robots", "--check", name, "--json"])
    assert result.exit_code == 0, result.stderr
    assert "error" not in result.stderr


def test_the_bundled_tiago_is_what_init_makes() -> None:
    """configs/robots/tiago.yaml came from `hsplan robots init` with its header's options."""
    path = ROOT / "configs" / "robots" / "tiago.yaml"
    bundled = yaml.safe_load(path.read_text())
    options = InitOptions(
        name="tiago",
        urdf=urdf_source(None, bundled["urdf"]["path"], path),
        arm_joints=bundled["arm_joints"],
        end_effector=bundled["end_effector"],
        samples=10_000,
        seed=0,
        drive="differential",
    )
    analysis = analyse(options, path)
    made = {p.links for p in analysis.disabled}
    assert made == {tuple(p) for p in bundled["disable_collisions"]}
    assert analysis.postures == bundled["postures"]
    # The TIAGo drives differentially, as `robots init --drive differential` writes it.
    assert bundled["base"] == {"type": "planar", "drive": "differential"}
    assert "\nbase: {type: planar, drive: differential}\n" in config_text(analysis)


def test_robot_configs_outside_the_repository(tmp_path: Path) -> None:
    """A scene names its robot by a path relative to itself; the URDF's meshes are found
    relative to the URDF."""
    cube = (
        "solid c\n"
        + "".join(
            f"facet normal 0 0 0\nouter loop\nvertex {a}\nvertex {b}\nvertex {c}\nendloop\nendfacet\n"
            for a, b, c in [
                ("0 0 0", "0.06 0 0", "0 0.06 0"),
                ("0 0 0", "0 0.06 0", "0 0 0.4"),
                ("0 0 0", "0 0 0.4", "0.06 0 0"),
                ("0.06 0 0", "0 0.06 0", "0 0 0.4"),
            ]
        )
        + "endsolid c\n"
    )
    urdf = _toy(tmp_path / "description", mast='<mesh filename="meshes/mast.stl"/>')
    (urdf.parent / "meshes").mkdir()
    (urdf.parent / "meshes" / "mast.stl").write_text(cube)
    robots = tmp_path / "robots"
    robots.mkdir()
    config = robots / "toy.yaml"
    text = config_text(analyse(_options(urdf, config, samples=200), config))
    config.write_text(text)
    assert yaml.safe_load(text)["urdf"]["path"] == "../description/toy.urdf"
    from hsplan.robot.model import RobotModel

    robot = RobotModel(*load_robot_config(config))
    goal = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    pose = robot.ee_pose(np.array(goal))
    w, x, y, z = _quaternion(pose[:3, :3])
    scene = {
        "name": "outside",
        "robot": "../robots/toy.yaml",
        "workspace": {"x": [-2.0, 2.0], "y": [-2.0, 2.0]},
        "start": {"base": [-1.0, 0.0, 0.0], "arm": "tucked"},
        "goal": {
            "position": pose[:3, 3].tolist(),
            "orientation": {"quaternion": [w, x, y, z]},
            "configuration": goal,
        },
        "predefined_posture": "tucked",
    }
    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "s.yaml").write_text(yaml.safe_dump(scene))
    result = runner.invoke(app, ["validate", str(tmp_path / "scenes" / "s.yaml"), "--json"])
    assert result.exit_code == 0, result.stdout + result.stderr
    assert json.loads(result.stdout)[0]["robot"] == "toy"


def _quaternion(rotation: np.ndarray) -> tuple[float, float, float, float]:
    import pinocchio as pin

    q = pin.Quaternion(rotation)
    return float(q.w), float(q.x), float(q.y), float(q.z)


@pytest.mark.parametrize("scene", ["t1_tiago_table", "t2_tiago_door"])
@pytest.mark.parametrize("planner", ["coupled", "harmonious"])
def test_the_tiago_plans_its_scenes(scene: str, planner: str) -> None:
    from hsplan.planning import Budget, PlanStatus, plan
    from hsplan.problem import load_problem

    from .conftest import SCENES

    problem = load_problem(SCENES / f"{scene}.yaml", seed=0)
    result = plan(problem, planner, Budget(max_samples=8000, first=True), seed=1)
    assert result.status is PlanStatus.SUCCESS, result.message
    assert result.verification_resolution is not None


def test_init_into_a_folder_that_does_not_exist_yet(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _toy(tmp_path)
    monkeypatch.chdir(tmp_path)
    args = ["robots", "init", "--urdf", "toy.urdf", "--arm-joints", ",".join(ARM)]
    result = runner.invoke(app, [*args, "--end-effector", "tool", "--samples", "100"])
    assert result.exit_code == 0, result.stderr
    written = tmp_path / "configs" / "robots" / "toy.yaml"
    assert yaml.safe_load(written.read_text())["urdf"]["path"] == "../../toy.urdf"
    load_robot_config(written)


def test_names_yaml_would_read_as_other_things_are_quoted() -> None:
    from hsplan.robot.setup import _quote

    for name in ["-1", ".5", ".inf", "yes", "no", "null", "a b", "1link", "x:y", ""]:
        assert yaml.safe_load(f"k: {_quote(name)}")["k"] == name, name
    assert _quote("arm_1_link") == "arm_1_link"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--arm-joints", "arm_1_joint,arm_3_joint", "--base-link", "upper"], "--base-link upper"),
        (["--arm-joints", "arm_1_joint,arm_1_joint"], "arm_joints lists a joint twice"),
        (["--arm-joints", "arm_1_joint", "--name", "my robot"], "option '--name'"),
        (["--arm-joints", "arm_1_joint", "--srdf", "none.srdf"], "option '--srdf': none.srdf"),
        (["--arm-joints", "arm_1_joint", "--drive", "skid"], "'--drive'"),
    ],
    ids=["base-link", "twice", "name", "srdf", "drive"],
)
def test_init_messages_name_the_option(tmp_path: Path, args: list[str], message: str) -> None:
    urdf = _toy(tmp_path)
    base = ["robots", "init", "--urdf", str(urdf), "--end-effector", "tool"]
    result = runner.invoke(app, [*base, *args, "--out", str(tmp_path / "x.yaml")])
    assert result.exit_code == 2
    assert message in result.stderr
    assert "Traceback" not in result.stderr and "pydantic" not in result.stderr


def test_arm_joints_off_one_chain_are_refused(tmp_path: Path) -> None:
    args = ["robots", "init", "--erd", "tiago_description/robots/tiago_no_hand.urdf"]
    args += ["--arm-joints", "arm_1_joint,head_1_joint", "--end-effector", "arm_tool_link"]
    result = runner.invoke(app, [*args, "--out", str(tmp_path / "x.yaml")])
    assert result.exit_code == 2
    assert "along one chain" in result.stderr


def test_a_joint_of_zero_range_is_named(tmp_path: Path) -> None:
    urdf = _toy(tmp_path)
    urdf.write_text(urdf.read_text().replace('lower="-2.0" upper="2.0"', 'lower="0.2" upper="0.2"'))
    args = ["robots", "init", "--urdf", str(urdf), "--arm-joints", ",".join(ARM)]
    result = runner.invoke(
        app, [*args, "--end-effector", "tool", "--out", str(tmp_path / "x.yaml")]
    )
    assert result.exit_code == 2
    assert "arm joint 'arm_3_joint' has zero range" in result.stderr
