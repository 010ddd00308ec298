"""A robot as ROS packages ship it, built here in tmp_path: a package.xml, a xacro file with args that
includes another through $(find), meshes named by package://, wheel joints without <limit>, a
base_footprint without <inertial>. It lints, runs and travels with its results from any working
directory; what escapes its package, or is no file, is refused."""

import json
import os
import shutil
import struct
import sys
from pathlib import Path

import pytest

from runner.cli import main
from runner.core.geometry import Pose
from runner.errors import ScenarioError
from runner.scenario.load import load_scenarios
from runner.scenario.urdf_check import RobotProblem, robot_model
from runner.sim.world import World

PACKAGE = "my_bot_description"
MAIN = f"""<?xml version="1.0"?>
<robot name="my_bot" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="prefix" default=""/>
  <xacro:arg name="wheel_radius" default="0.05"/>
  <xacro:property name="prefix" value="$(arg prefix)"/>
  <xacro:include filename="$(find {PACKAGE})/urdf/wheel.xacro"/>
  <link name="${{prefix}}base_footprint"/>
  <joint name="${{prefix}}base_joint" type="fixed">
    <parent link="${{prefix}}base_footprint"/>
    <child link="${{prefix}}base_link"/>
    <origin xyz="0 0 $(arg wheel_radius)"/>
  </joint>
  <link name="${{prefix}}base_link">
    <inertial>
      <origin xyz="-0.025 0 0.03"/>
      <mass value="3.0"/>
      <inertia ixx="0.0137" ixy="0" ixz="0" iyy="0.0212" iyz="0" izz="0.0317"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03"/>
      <geometry><mesh filename="package://{PACKAGE}/meshes/body.stl"/></geometry>
    </visual>
    <visual>
      <origin xyz="0.12 0 0.075"/>
      <geometry><mesh filename="package://{PACKAGE}/meshes/nose.obj" scale="0.04 0.1 0.01"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.03"/>
      <geometry><box size="0.28 0.22 0.08"/></geometry>
    </collision>
  </link>
  <xacro:wheel side="left" y="0.14" radius="$(arg wheel_radius)"/>
  <xacro:wheel side="right" y="-0.14" radius="$(arg wheel_radius)"/>
  <link name="${{prefix}}caster">
    <inertial>
      <mass value="0.05"/><inertia ixx="8e-6" ixy="0" ixz="0" iyy="8e-6" iyz="0" izz="8e-6"/>
    </inertial>
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
    <contact><lateral_friction value="0.02"/></contact>
  </link>
  <joint name="${{prefix}}caster_joint" type="fixed">
    <parent link="${{prefix}}base_link"/>
    <child link="${{prefix}}caster"/>
    <origin xyz="-0.11 0 -0.03"/>
  </joint>
</robot>
"""
WHEEL = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="wheel" params="side y radius">
    <link name="${prefix}${side}_wheel">
      <inertial>
        <mass value="0.2"/>
        <inertia ixx="0.000135" ixy="0" ixz="0" iyy="0.00025" iyz="0" izz="0.000135"/>
      </inertial>
      <visual>
        <origin rpy="1.5708 0 0"/>
        <geometry><cylinder radius="${radius}" length="0.025"/></geometry>
      </visual>
      <collision><geometry><sphere radius="${radius}"/></geometry></collision>
      <contact><lateral_friction value="1.0"/></contact>
    </link>
    <joint name="${prefix}${side}_wheel_joint" type="continuous">
      <parent link="${prefix}base_link"/>
      <child link="${prefix}${side}_wheel"/>
      <origin xyz="0 ${y} 0"/>
      <axis xyz="0 1 0"/>
    </joint>
  </xacro:macro>
</robot>
"""
SCENARIO = """name: mine
duration: 2
robot:
  urdf: {urdf}
  xacro_args: {{prefix: bot_}}
  left_wheel_joint: bot_left_wheel_joint
  right_wheel_joint: bot_right_wheel_joint
  motors: {{max_speed: 20.0, max_torque: 0.3}}
  initial_pose: {{x: 1.0, y: 0.0, theta: 1.5707963}}
{extra}path: {{type: circle, radius: 1.0, period: 20}}
video: {{enabled: false}}
figures: false
"""
WHEELS = ("bot_left_wheel_joint", "bot_right_wheel_joint")
MOTORS = {"max_speed": 20.0, "max_torque": 0.3}


def _binary_stl(sx: float, sy: float, sz: float) -> bytes:
    corners = [(x * sx / 2, y * sy / 2, z * sz / 2) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    triangles = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    data = b"box".ljust(80, b" ") + struct.pack("<I", len(triangles))
    for t in triangles:
        data += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *corners[i]) for i in t) + b"\0\0"
    return data


def make_package(root: Path, name: str = PACKAGE) -> Path:
    """root/NAME: package.xml, urdf/my_bot.urdf.xacro (+ urdf/wheel.xacro), meshes/body.stl and
    meshes/nose.obj. Returns the package folder."""
    package = root / name
    (package / "urdf").mkdir(parents=True)
    (package / "meshes").mkdir()
    (package / "package.xml").write_text(
        f'<?xml version="1.0"?>\n<package format="3"><name>{name}</name></package>\n'
    )
    (package / "urdf" / "my_bot.urdf.xacro").write_text(MAIN)
    (package / "urdf" / "wheel.xacro").write_text(WHEEL)
    (package / "meshes" / "body.stl").write_bytes(_binary_stl(0.28, 0.22, 0.08))
    corners = [(x, y, z) for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)]
    faces = [(1, 2, 4, 3), (5, 7, 8, 6), (1, 5, 6, 2), (3, 4, 8, 7), (1, 3, 7, 5), (2, 6, 8, 4)]
    obj = "".join(f"v {x} {y} {z}\n" for x, y, z in corners) + "".join(
        f"f {' '.join(map(str, f))}\n" for f in faces
    )
    (package / "meshes" / "nose.obj").write_text(obj)
    return package


@pytest.fixture
def package(tmp_path):
    return make_package(tmp_path / "ws" / "src")


def _scenario(tmp_path: Path, urdf: Path, extra: str = "") -> Path:
    path = tmp_path / "scenarios" / "mine.yaml"
    path.parent.mkdir(exist_ok=True)
    path.write_text(SCENARIO.format(urdf=os.path.relpath(urdf, path.parent), extra=extra))
    return path


def _problems(path: Path) -> list[str]:
    with pytest.raises(ScenarioError) as info:
        load_scenarios(path)
    return info.value.problems


def _cli(monkeypatch, *args) -> int:
    argv = [str(Path(sys.executable).parent / "runner"), *map(str, args)]
    monkeypatch.setattr(sys, "argv", argv)
    return main(argv[1:])


def test_a_ros_package_lints_runs_and_travels_with_its_results(tmp_path, package, monkeypatch, capsys):
    scenario = _scenario(tmp_path, package / "urdf" / "my_bot.urdf.xacro")
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")  # nothing depends on the working directory
    assert _cli(monkeypatch, "lint", scenario) == 0
    lint = capsys.readouterr()
    assert "warning: 1 link(s) without <inertial> (bot_base_footprint)" in lint.out + lint.err
    assert _cli(monkeypatch, scenario, "--out", tmp_path / "out") == 0
    folder = tmp_path / "out" / "mine"
    tree = folder / "robots" / "my_bot"
    stored = (tree / "my_bot.urdf").read_text()
    assert "package://" not in stored and "xacro" not in stored and str(tmp_path) not in stored
    assert 'filename="meshes/body.stl"' in stored and 'velocity="20.0"' in stored
    assert (tree / "meshes" / "body.stl").read_bytes() == (package / "meshes" / "body.stl").read_bytes()
    assert (tree / "meshes" / "nose.obj").is_file()
    recorded = json.loads((folder / "run.json").read_text())["robots"]["robot"]
    assert recorded["motors"] == {"max_speed": 20.0, "max_torque": 0.3, "source": "scenario"}
    assert json.loads((folder / "metrics.json").read_text())["robots"]["robot"]["rms_position_error"] < 0.02

    moved = tmp_path / "moved" / "mine"
    shutil.copytree(folder, moved)
    shutil.rmtree(tmp_path / "ws")
    shutil.rmtree(tmp_path / "out")
    assert _cli(monkeypatch, "render", moved, "--video-size", "64x48", "--fps", "2") == 0
    assert (moved / "mine.overview.64x48.mp4").stat().st_size > 0


def test_xacro_args_reach_the_expansion(package):
    model = robot_model(
        str(package / "urdf" / "my_bot.urdf.xacro"),
        WHEELS,
        xacro_args={"prefix": "bot_", "wheel_radius": "0.07"},
        motors=MOTORS,
    )
    assert model.radius == pytest.approx(0.07) and model.joints == WHEELS
    with pytest.raises(RobotProblem, match="no joint named 'bot_left_wheel_joint'"):
        robot_model(
            str(package / "urdf" / "my_bot.urdf.xacro"), WHEELS, motors=MOTORS
        )  # prefix "" by default


def test_package_names_resolve_through_the_map_then_ros_package_path_then_package_xml(
    tmp_path, package, monkeypatch
):
    other = make_package(tmp_path / "other")
    ros = make_package(tmp_path / "ros")
    urdf = str(package / "urdf" / "my_bot.urdf.xacro")
    args = {"prefix": "bot_"}

    def folder_of_meshes(**kw):
        return {
            a.parent.parent for a in robot_model(urdf, WHEELS, xacro_args=args, motors=MOTORS, **kw).assets
        }

    assert folder_of_meshes() == {package}  # the package.xml above the URDF
    monkeypatch.setenv("ROS_PACKAGE_PATH", f"{tmp_path / 'nowhere'}{os.pathsep}{ros.parent}")
    assert folder_of_meshes() == {ros}
    assert folder_of_meshes(packages={PACKAGE: str(other)}) == {other}


def test_an_unresolved_package_is_a_lint_error_naming_where_it_was_looked_for(tmp_path, package, monkeypatch):
    loose = tmp_path / "loose" / "my_bot.urdf.xacro"  # no package.xml above it
    loose.parent.mkdir()
    shutil.copy(package / "urdf" / "my_bot.urdf.xacro", loose)
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    (problem,) = _problems(_scenario(tmp_path, loose))
    assert problem.endswith(
        f"robot.urdf: {loose}:6: xacro: $(find {PACKAGE}): no package '{PACKAGE}' in packages: (no entry), "
        "ROS_PACKAGE_PATH (unset), and a package.xml above my_bot.urdf.xacro"
    ), problem
    given = f"packages: {{{PACKAGE}: ../ws/src/{PACKAGE}}}\n"  # relative to the scenario file
    assert load_scenarios(_scenario(tmp_path, loose, given))[0].robots[0].urdf == str(loose)


def test_a_urdf_without_limits_and_no_motors_is_refused_naming_motors(tmp_path, package):
    path = _scenario(tmp_path, package / "urdf" / "my_bot.urdf.xacro")
    path.write_text(path.read_text().replace("  motors: {max_speed: 20.0, max_torque: 0.3}\n", ""))
    (problem,) = _problems(path)
    assert (
        "mine.yaml:4:3: robot.urdf: the wheel joints 'bot_left_wheel_joint' and 'bot_right_wheel_joint' have "
        "no <limit velocity=...> above 0: give the robot motors: {max_speed: RAD_PER_S, max_torque: N_M}"
        in problem
    )


def test_motors_override_the_urdfs_limits_and_say_so(tmp_path):
    from runner.assets import BUNDLED_URDF

    model = robot_model(
        str(BUNDLED_URDF), ("left_wheel_joint", "right_wheel_joint"), motors={"max_speed": 10.0}
    )
    assert (model.motors.max_speed, model.motors.max_torque) == (10.0, 0.3)
    assert model.record()["motors"]["source"] == "scenario (over the URDF's)"
    with World(240) as world:
        robot = world.add_robot(model, Pose(0.0, 0.0, 0.0))
        assert robot.geometry.max_wheel_speed == 10.0 and robot.max_torque == pytest.approx((0.3, 0.3))


@pytest.mark.parametrize(
    "name",
    ["package://my_bot_description/meshes/link.stl", "package://my_bot_description/../../../secret.stl"],
)
def test_an_asset_outside_its_package_or_the_scenarios_tree_is_refused(tmp_path, package, name):
    (tmp_path / "secret.stl").write_bytes(_binary_stl(1, 1, 1))
    (package / "meshes" / "link.stl").symlink_to(tmp_path / "secret.stl")
    xacro = package / "urdf" / "my_bot.urdf.xacro"
    xacro.write_text(xacro.read_text().replace(f"package://{PACKAGE}/meshes/body.stl", name))
    (problem,) = _problems(_scenario(tmp_path / "ws", xacro))  # the scenario's tree: ws/scenarios
    assert problem.endswith(
        f"robot.urdf: the URDF names {name!r}, which resolves outside its package's folder and the "
        "scenario's folder: it is refused (copy it in, or name its package in packages:)"
    )


def test_a_mesh_that_is_a_device_is_refused(tmp_path, package):
    xacro = package / "urdf" / "my_bot.urdf.xacro"
    xacro.write_text(xacro.read_text().replace(f"package://{PACKAGE}/meshes/body.stl", "file:///dev/zero"))
    (problem,) = _problems(_scenario(tmp_path, xacro))
    assert problem.endswith("robot.urdf: the URDF names 'file:///dev/zero': is a device, not a regular file")


def test_a_mesh_that_is_a_fifo_is_refused_at_once(tmp_path, package):
    os.mkfifo(package / "meshes" / "pipe.stl")
    xacro = package / "urdf" / "my_bot.urdf.xacro"
    xacro.write_text(xacro.read_text().replace("meshes/body.stl", "meshes/pipe.stl"))
    (problem,) = _problems(_scenario(tmp_path, xacro))
    assert problem.endswith(
        f"robot.urdf: the URDF names 'package://{PACKAGE}/meshes/pipe.stl': is a FIFO, not a regular file"
    )


def test_pybullet_says_nothing_while_a_robot_loads_unless_verbose(tmp_path, package, capfd, monkeypatch):
    """An ASCII STL makes PyBullet warn (it reads binary STL only): the check says so in one line;
    loading prints nothing, unless --verbose (RUNNER_VERBOSE) asks for PyBullet's own words."""
    (package / "meshes" / "body.stl").write_text("solid box\nendsolid box\n")
    model = robot_model(
        str(package / "urdf" / "my_bot.urdf.xacro"),
        WHEELS,
        xacro_args={"prefix": "bot_"},
        motors={"max_speed": 20, "max_torque": 0.3},
    )
    assert any("'body.stl' is not a binary STL" in w for w in model.warnings)
    capfd.readouterr()
    with World(240) as world:
        world.add_robot(model, Pose(0.0, 0.0, 0.0))
    assert capfd.readouterr() == ("", "")
    monkeypatch.setenv("RUNNER_VERBOSE", "1")
    with World(240) as world:
        world.add_robot(model, Pose(0.0, 0.0, 0.0))
    said = capfd.readouterr()
    assert "body.stl" in said.out + said.err


def test_xacro_expansions_in_threads_each_resolve_their_own_packages(tmp_path, package):
    """xacro keeps its state in module globals, and `$(find)` is patched in per expansion: threads that
    expand at once must not see each other's package maps."""
    from concurrent.futures import ThreadPoolExecutor

    others = [make_package(tmp_path / f"other{i}") for i in range(8)]
    urdf = package / "urdf" / "my_bot.urdf.xacro"

    def package_of_meshes(i: int) -> set[Path]:
        copy = tmp_path / f"copy{i}" / "my_bot.urdf.xacro"  # a file of its own: no cached model
        copy.parent.mkdir()
        copy.write_text(urdf.read_text())
        model = robot_model(str(copy), WHEELS, xacro_args={"prefix": "bot_"}, motors=MOTORS,
                            packages={PACKAGE: str(others[i % 8])})  # fmt: skip
        return {a.parent.parent for a in model.assets}

    with ThreadPoolExecutor(8) as pool:
        found = list(pool.map(package_of_meshes, range(48)))
    assert found == [{others[i % 8]} for i in range(48)]
