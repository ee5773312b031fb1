"""Properties of :func:`rfel_pin.load_robot`: the registry, overrides, geometry and errors."""

from __future__ import annotations

import socket
import sys
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from rfel_pin import Robot, list_robots, load_robot
from rfel_pin.exceptions import (
    FloatingBaseError,
    FrameNotFound,
    JointNotFound,
    MissingDependency,
    ModelWarning,
    RfelError,
    RobotFileNotFound,
    RobotLoadError,
    UncontrollableModel,
    UnknownName,
    UnknownRobot,
)
from rfel_pin.loading import example_robot_data_dir, repo_robots_dir, robot_spec
from rfel_pin.loading.registry import registry_urdf

#: (nq, nv) of every named robot with its default locked joints.
EXPECTED_SIZES = {
    "twolink": (2, 2),
    "threelink": (3, 3),
    "ur3": (6, 6),
    "ur5": (6, 6),
    "ur10": (6, 6),
    "panda": (7, 7),
    "kinova": (9, 6),
    "xarm7": (7, 7),
    "z1": (6, 6),
    "so101": (5, 5),
}

#: Names Pinocchio gives to the geometry of URDF primitives instead of a mesh path.
PRIMITIVES = {"BOX", "CYLINDER", "SPHERE", "CAPSULE", "CONE"}

REVOLUTE = """
  <joint name="{name}" type="revolute">
    <parent link="{parent}"/><child link="{child}"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>"""
LINK = """
  <link name="{name}"><inertial><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"""


def write_urdf(path: Path, root_joint: str) -> Path:
    """A small URDF: ``world`` -> (``root_joint`` type) -> base -> revolute -> link1."""
    body = (
        '<?xml version="1.0"?>\n<robot name="test">\n  <link name="world"/>'
        + f'\n  <joint name="root" type="{root_joint}"><parent link="world"/>'
        + '<child link="base"/></joint>'
        + LINK.format(name="base")
        + REVOLUTE.format(name="joint1", parent="base", child="link1")
        + LINK.format(name="link1")
        + "\n</robot>\n"
    )
    path.write_text(body)
    return path


# ---------------------------------------------------------------------------- registry
def test_list_robots_repo_first_and_complete() -> None:
    """list_robots() starts with the repo's arms and names every expected robot once."""
    names = list_robots()
    assert names[:2] == ["twolink", "threelink"]
    assert sorted(names) == sorted(EXPECTED_SIZES)
    assert all(robot_spec(n).name == n for n in names)


@pytest.mark.parametrize("name", list(EXPECTED_SIZES))
def test_every_name_loads_with_expected_sizes(
    name: str, cached_robot: Callable[[str], Robot]
) -> None:
    """Each name loads with its nq/nv, default ee frame and default locked joints removed."""
    robot = cached_robot(name)
    spec = robot_spec(name)
    assert (robot.nq, robot.nv) == EXPECTED_SIZES[name]
    assert robot.name == name
    assert robot.ee_frame == spec.ee_frame
    assert spec.ee_frame in robot.frame_names
    assert robot.model.frames[robot.ee_frame_id].name == spec.ee_frame
    assert not set(spec.locked_joints) & set(robot.joint_names)
    assert robot.source == spec.source
    assert np.all(robot.effort_limit > 0) and np.all(robot.velocity_limit > 0)
    assert np.all(np.isfinite(robot.ee_position(robot.neutral())))


@pytest.mark.parametrize("name", list(EXPECTED_SIZES))
def test_visual_geometry_resolves_on_disk(name: str, cached_robot: Callable[[str], Robot]) -> None:
    """Visual and collision geometry exist; every mesh path is an existing local file."""
    robot = cached_robot(name)
    assert robot.visual_model is not None and robot.visual_model.ngeoms > 0
    assert robot.collision_model is not None and robot.collision_model.ngeoms > 0
    meshes = [g.meshPath for g in robot.visual_model.geometryObjects]
    files = [m for m in meshes if m.upper() not in PRIMITIVES]
    for mesh in files:
        assert "://" not in mesh, mesh
        assert Path(mesh).is_file(), mesh
    if robot_spec(name).source == "example-robot-data":
        assert files, "an example-robot-data arm should have mesh files"
        assert all(Path(m).is_relative_to(example_robot_data_dir()) for m in files)
    else:
        assert not files, "the repo's arms are drawn with URDF primitives only"


def test_loading_needs_no_network(monkeypatch: pytest.MonkeyPatch) -> None:
    """A fresh load of an example-robot-data arm works with Python sockets disabled."""

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("load_robot tried to open a network connection")

    monkeypatch.setattr(socket.socket, "connect", refuse)
    monkeypatch.setattr(socket, "create_connection", refuse)
    robot = load_robot("ur3")
    assert robot.visual_model is not None and robot.visual_model.ngeoms > 0


def test_repo_robots_dir_holds_the_urdfs() -> None:
    """The repo's robots folder holds twolink.urdf and threelink.urdf."""
    folder = repo_robots_dir()
    assert (folder / "twolink.urdf").is_file() and (folder / "threelink.urdf").is_file()


# ---------------------------------------------------------------------------- overrides
def test_panda_unlocked_has_nine_dof() -> None:
    """locked_joints=[] on panda keeps the two finger joints: nq = nv = 9."""
    robot = load_robot("panda", locked_joints=[])
    assert (robot.nq, robot.nv) == (9, 9)
    assert robot.joint_names[-2:] == ["panda_finger_joint1", "panda_finger_joint2"]
    assert robot.visual_model is not None and robot.visual_model.ngeoms > 0


def test_locked_joints_override(cached_robot: Callable[[str], Robot]) -> None:
    """Locking a UR5 wrist joint removes exactly that DOF and keeps the geometry."""
    full = cached_robot("ur5")
    robot = load_robot("ur5", locked_joints=["wrist_3_joint"])
    assert robot.nv == full.nv - 1
    assert robot.joint_names == [n for n in full.joint_names if n != "wrist_3_joint"]
    assert robot.visual_model is not None
    assert robot.visual_model.ngeoms == full.visual_model.ngeoms  # type: ignore[union-attr]


def test_ee_frame_override(cached_robot: Callable[[str], Robot]) -> None:
    """ee_frame= selects another frame; ee_position is that frame's world position."""
    import pinocchio as pin

    robot = load_robot("panda", ee_frame="panda_link7")
    assert robot.ee_frame == "panda_link7"
    assert robot.ee_frame_id == robot.frame_id("panda_link7")
    q = robot.random_configuration(np.random.default_rng(3))
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    np.testing.assert_allclose(
        robot.ee_position(q), data.oMf[robot.model.getFrameId("panda_link7")].translation
    )
    default = cached_robot("panda")
    assert not np.allclose(robot.ee_position(q), default.ee_position(q))


def test_load_by_path_matches_name(cached_robot: Callable[[str], Robot]) -> None:
    """A URDF path (str or Path) loads the same model as the name; ee defaults to the tip."""
    named = cached_robot("twolink")
    path = repo_robots_dir() / "twolink.urdf"
    for spec in (path, str(path)):
        robot = load_robot(spec)
        assert robot.name == "twolink" and robot.source == str(path.resolve())
        assert robot.ee_frame == "tip"
        np.testing.assert_array_equal(robot.parameters(), named.parameters())
        q = np.array([0.3, -0.7])
        np.testing.assert_allclose(robot.ee_position(q), named.ee_position(q), atol=1e-15)


@pytest.mark.parametrize(
    ("attribute", "expected"),
    [(' name="lab_arm"', "lab_arm"), (' name=""', "model"), (' name=" "', "model")],
)
def test_path_robot_named_by_urdf(tmp_path: Path, attribute: str, expected: str) -> None:
    """A URDF path's robot (and its audit) is named by <robot name>, else by the file's stem."""
    path = write_urdf(tmp_path / "model.urdf", "fixed")
    path.write_text(path.read_text().replace('<robot name="test">', f"<robot{attribute}>"))
    robot = load_robot(path)
    assert robot.name == expected
    assert robot.audit().robot == expected


def test_urdf_without_robot_name_refused(tmp_path: Path) -> None:
    """A <robot> without a name attribute is refused with urdfdom's reason and the fix."""
    path = write_urdf(tmp_path / "model.urdf", "fixed")
    path.write_text(path.read_text().replace('<robot name="test">', "<robot>"))
    with pytest.raises(
        RobotLoadError, match=r"No name given for the robot\. Fix: give the <robot>"
    ):
        load_robot(path)


def test_registry_robot_keeps_registry_name(cached_robot: Callable[[str], Robot]) -> None:
    """A registered arm is named by the registry even where its URDF's <robot name> differs."""
    robot = cached_robot("xarm7")
    assert robot.name == "xarm7"
    path = registry_urdf(robot_spec("xarm7"))
    assert 'robot name="UF_ROBOT"' in path.read_text()  # the same file, loaded by its path
    assert load_robot(path).name == "UF_ROBOT"


def test_path_default_ee_frame_is_last_frame(cached_robot: Callable[[str], Robot]) -> None:
    """Without ee_frame=, a URDF path uses the deepest frame of the last joint ("tool")."""
    robot = cached_robot("mixed_joints.urdf")
    assert robot.ee_frame == "tool"
    assert (robot.nq, robot.nv) == (6, 4)
    assert robot.joint_names == ["slide", "turn", "elbow", "wrist"]


# ---------------------------------------------------------------------------- errors
def test_exception_hierarchy() -> None:
    """Each rfel_pin error is an RfelError and the matching built-in exception."""
    assert issubclass(UnknownRobot, UnknownName) and issubclass(UnknownRobot, LookupError)
    assert issubclass(FrameNotFound, LookupError) and issubclass(JointNotFound, LookupError)
    assert issubclass(RobotFileNotFound, FileNotFoundError)
    assert issubclass(RobotLoadError, ValueError)
    assert issubclass(FloatingBaseError, RobotLoadError)
    for cls in (UnknownRobot, FrameNotFound, JointNotFound, RobotFileNotFound, RobotLoadError):
        assert issubclass(cls, RfelError)


@pytest.mark.parametrize("bad", ["pandas", "UR5", "", 42, None])
def test_unknown_name(bad: object) -> None:
    """An unknown name raises UnknownRobot naming it and listing the valid names."""
    with pytest.raises(UnknownRobot) as info:
        load_robot(bad)  # type: ignore[arg-type]
    message = str(info.value)
    assert message.startswith(f"unknown robot {bad!r}")
    assert "panda" in message and "twolink" in message and "so101" in message
    assert ".urdf" in message  # says a path is accepted too
    assert isinstance(info.value, LookupError)
    assert info.value.name == bad and "panda" in info.value.valid


@pytest.mark.parametrize("relative", ["missing.urdf", "no/such/dir/arm.urdf"])
def test_missing_file(tmp_path: Path, relative: str) -> None:
    """A URDF path that does not exist raises RobotFileNotFound naming the path."""
    path = tmp_path / relative
    with pytest.raises(RobotFileNotFound) as info:
        load_robot(path)
    assert str(path) in str(info.value)
    assert isinstance(info.value, FileNotFoundError)


def test_directory_is_not_a_urdf(tmp_path: Path) -> None:
    """A folder named like a URDF raises RobotFileNotFound, not a parser crash."""
    folder = tmp_path / "arm.urdf"
    folder.mkdir()
    with pytest.raises(RobotFileNotFound, match="arm.urdf"):
        load_robot(folder)


@pytest.mark.parametrize(
    "text",
    [
        '<robot name="x"><link name="a"></robot',  # bad XML
        "",  # empty file
        "this is not XML",
        # valid XML, but the joint's child link does not exist
        '<robot name="x"><link name="a"/><joint name="j" type="fixed"><parent link="a"/>'
        '<child link="ghost"/></joint></robot>',
    ],
)
def test_malformed_urdf(tmp_path: Path, text: str, capfd: pytest.CaptureFixture[str]) -> None:
    """A malformed URDF raises RobotLoadError (a ValueError) naming the file."""
    path = tmp_path / "broken.urdf"
    path.write_text(text)
    with pytest.raises(RobotLoadError) as info:
        load_robot(path)
    assert str(path) in str(info.value)
    assert isinstance(info.value, ValueError)
    assert not isinstance(info.value, FloatingBaseError)
    capfd.readouterr()  # urdfdom prints its parser error on stderr


def test_urdf_without_movable_joint(tmp_path: Path) -> None:
    """A URDF with no movable joint raises RobotLoadError saying so."""
    path = tmp_path / "statue.urdf"
    path.write_text('<robot name="statue"><link name="a"/></robot>')
    with pytest.raises(RobotLoadError, match="no movable joint"):
        load_robot(path)


@pytest.mark.parametrize("root_joint", ["floating", "planar"])
def test_floating_base(tmp_path: Path, root_joint: str) -> None:
    """A floating/planar joint from the world raises FloatingBaseError saying how to fix it."""
    path = write_urdf(tmp_path / f"{root_joint}.urdf", root_joint)
    with pytest.raises(FloatingBaseError) as info:
        load_robot(path)
    message = str(info.value)
    assert str(path) in message and "'root'" in message
    assert "floating base" in message
    assert "make that joint 'fixed'" in message  # the fix
    assert isinstance(info.value, RobotLoadError) and isinstance(info.value, ValueError)


def test_fixed_root_joint_is_accepted(tmp_path: Path) -> None:
    """The same URDF with the root joint made 'fixed' (the suggested fix) loads, nv = 1."""
    robot = load_robot(write_urdf(tmp_path / "fixed.urdf", "fixed"))
    assert (robot.nq, robot.nv) == (1, 1)
    assert robot.ee_frame == "link1"


def test_unknown_ee_frame() -> None:
    """An unknown ee_frame raises FrameNotFound naming it and listing the frames."""
    with pytest.raises(FrameNotFound) as info:
        load_robot("twolink", ee_frame="gripper")
    message = str(info.value)
    assert message.startswith("unknown frame 'gripper'")
    assert "tip" in message and "link2" in message and "base_link" in message
    assert isinstance(info.value, LookupError)
    assert "tip" in info.value.valid


def test_unknown_locked_joint() -> None:
    """An unknown locked joint raises JointNotFound naming it and listing the joints."""
    with pytest.raises(JointNotFound) as info:
        load_robot("twolink", locked_joints=["joint1", "elbow"])
    message = str(info.value)
    assert message.startswith("unknown joint 'elbow'")
    assert "joint1" in message and "joint2" in message
    assert isinstance(info.value, LookupError)


def test_locking_every_joint_is_refused() -> None:
    """Locking all the joints raises RobotLoadError: nothing would be left to control."""
    with pytest.raises(RobotLoadError, match="no movable joint"):
        load_robot("twolink", locked_joints=["joint1", "joint2"])


# ---------------------------------------------------------------------------- geometry inertia
#: One revolute joint moving a link whose only mass can come from its collision {shape}.
SHAPE_ONLY_URDF = (
    '<?xml version="1.0"?><robot name="one"><link name="base"/>'
    '<joint name="j" type="revolute"><parent link="base"/><child link="body"/>'
    '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>'
    '<link name="body">{shape}</link></robot>'
)
MESH = '<collision><geometry><mesh filename="body.stl"/></geometry></collision>'


def test_geometry_inertia_of_a_mesh_without_trimesh_names_the_extra(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """inertia='geometry' on a mesh shape without trimesh installed raises MissingDependency
    (an ImportError) naming trimesh, the mesh and the geometry extra, not "moves no mass"."""
    (tmp_path / "body.stl").write_text("solid body\nendsolid body\n")
    path = tmp_path / "mesh.urdf"
    path.write_text(SHAPE_ONLY_URDF.format(shape=MESH))
    monkeypatch.setitem(sys.modules, "trimesh", None)  # `import trimesh` raises ImportError
    with pytest.raises(MissingDependency) as info:
        load_robot(path, inertia="geometry")
    message = str(info.value)
    assert "'trimesh'" in message and str(tmp_path / "body.stl") in message
    assert "pip install 'rfel-pin[geometry]'" in message
    assert isinstance(info.value, ImportError)


@pytest.mark.parametrize(("inertia", "suggested"), [("urdf", True), ("geometry", False)])
def test_massless_joint_fix_suggests_geometry_only_when_not_tried(
    tmp_path: Path, inertia: str, suggested: bool
) -> None:
    """A joint moving a link without <inertial> or shapes is UncontrollableModel; its fix
    suggests inertia='geometry' unless that was the option used."""
    path = tmp_path / "bare.urdf"
    path.write_text(SHAPE_ONLY_URDF.format(shape=""))
    with pytest.raises(UncontrollableModel) as info, warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelWarning)
        load_robot(path, inertia=inertia)
    (finding,) = info.value.findings
    assert "moves no mass" in finding.message and "locked_joints=['j'" in finding.fix
    assert ("inertia='geometry'" in finding.fix) is suggested
