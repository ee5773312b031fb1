"""The model audit at load, inertia from geometry, parse errors, ``package://`` search, the
URDF's joint friction in the plant, and ``rfel-pin inspect`` (issue 13 items 1, 2, 5, 6)."""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import coal
import numpy as np
import pytest
import urdf_models as um

from rfel_pin import Scenario, load_robot
from rfel_pin.exceptions import ModelWarning, RobotLoadError, UncontrollableModel
from rfel_pin.loading.inspect import inspect_main


def _quiet_load(path: Path, **kwargs: object):  # noqa: ANN202
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelWarning)
        return load_robot(path, **kwargs)  # type: ignore[arg-type]


# ---------------------------------------------------------------------------- the audit
def test_audit_lists_suspect_links_and_joints_and_warns_once(tmp_path: Path) -> None:
    """A massless link with inertia, an inertia breaking the triangle inequality, one not
    positive definite and a joint without limits each get a warning finding; loading warns
    exactly once (one ModelWarning naming all four); the audit prints as one block and is
    JSON-serialisable data."""
    bodies = [
        um.Body("j1", mass=0.0, inertia=(0.01, 0.01, 0.01)),  # massless with inertia
        um.Body("j2", inertia=(0.01, 0.01, 0.05)),  # 0.01 + 0.01 < 0.05
        um.Body("j3", inertia=(0.01, -0.002, 0.01)),  # not positive definite
        um.Body("j4", "continuous"),  # without a <limit> (urdfdom requires one on revolute)
    ]
    text = um.arm("suspect", bodies).replace('<limit effort="100" velocity="3"/>', "")
    with pytest.warns(ModelWarning) as record:
        robot = load_robot(um.write(tmp_path / "suspect.urdf", text))
    assert len(record) == 1
    audit = robot.audit()
    found = {(f.subject, f.severity) for f in audit.warnings}
    assert found == {
        ("link 'j1_link'", "warning"),
        ("link 'j2_link'", "warning"),
        ("link 'j3_link'", "warning"),
        ("joint 'j4'", "warning"),
    }
    message = str(record[0].message)
    for subject in ("j1_link", "j2_link", "j3_link", "'j4'"):
        assert subject in message
    assert "massless" in message and "triangle" in message and "positive definite" in message
    block = str(audit)
    assert block.startswith("model audit of 'suspect'") and "end effector" in block
    assert json.loads(json.dumps(audit.as_dict()))["nv"] == 4


def test_singular_inertia_raises_one_error_listing_every_joint(tmp_path: Path) -> None:
    """Two joints that move no mass (their links have no <inertial>) give one
    UncontrollableModel (a RobotLoadError and ValueError) naming both and the fix
    inertia='geometry'; with that option (their boxes at 1000 kg/m^3) the arm loads."""
    bodies = [
        um.Body("j1"),
        um.Body("j2", axis=(0.0, 1.0, 0.0), inertia=None, box=(0.05, 0.05, 0.1)),
        um.Body("j3", axis=(0.0, 1.0, 0.0), inertia=None, box=(0.04, 0.04, 0.1)),
    ]
    path = um.write(tmp_path / "hollow.urdf", um.arm("hollow", bodies))
    with pytest.raises(UncontrollableModel) as info:
        _quiet_load(path)
    assert isinstance(info.value, RobotLoadError) and isinstance(info.value, ValueError)
    text = str(info.value)
    assert "'j2'" in text and "'j3'" in text and "singular" in text
    assert "inertia='geometry'" in text
    assert {f.subject for f in info.value.findings} == {"joint 'j2'", "joint 'j3'"}
    robot = _quiet_load(path, inertia="geometry")
    assert robot.nv == 3 and np.linalg.eigvalsh(robot.mass_matrix(robot.neutral())).min() > 0
    notes = [f for f in robot.audit().of("note") if f.subject == "link 'j2_link'"]
    assert notes and "from its collision box at 1000 kg/m^3" in notes[0].message


# ---------------------------------------------------------------------------- inertia
ASCII_CUBE = """solid cube
{facets}
endsolid cube
"""


def _stl_box(path: Path, a: float, b: float, c: float) -> Path:
    """A closed box mesh ``a x b x c`` centred on the origin, as ASCII STL."""
    v = np.array(
        [[x, y, z] for x in (-a / 2, a / 2) for y in (-b / 2, b / 2) for z in (-c / 2, c / 2)]
    )
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    facets = []
    for i, j, k, m in quads:
        for tri in ((i, j, k), (i, k, m)):
            p = v[list(tri)]
            n = np.cross(p[1] - p[0], p[2] - p[0])
            n /= np.linalg.norm(n)
            rows = "\n".join(f"      vertex {x:.9g} {y:.9g} {z:.9g}" for x, y, z in p)
            facets.append(
                f"  facet normal {n[0]:g} {n[1]:g} {n[2]:g}\n    outer loop\n{rows}\n"
                "    endloop\n  endfacet"
            )
    path.write_text(ASCII_CUBE.format(facets="\n".join(facets)))
    return path


@pytest.mark.parametrize(
    ("shape", "solid"),
    [
        ('<box size="0.1 0.2 0.3"/>', coal.Box(0.1, 0.2, 0.3)),
        ('<cylinder radius="0.05" length="0.4"/>', coal.Cylinder(0.05, 0.4)),
        ('<sphere radius="0.07"/>', coal.Sphere(0.07)),
        ('<capsule radius="0.04" length="0.3"/>', coal.Capsule(0.04, 0.3)),
        ('<mesh filename="box.stl" scale="0.1 0.2 0.3"/>', coal.Box(0.1, 0.2, 0.3)),
    ],
)
def test_geometry_inertia_matches_coal(tmp_path: Path, shape: str, solid: object) -> None:
    """inertia='geometry' gives a link without <inertial> the mass (volume x density) and the
    inertia about its centre of mass of its collision shape, as coal computes them for the
    primitive (the mesh: a unit box scaled to 0.1 x 0.2 x 0.3 m)."""
    _stl_box(tmp_path / "box.stl", 1.0, 1.0, 1.0)
    density = 2700.0
    urdf = (
        '<?xml version="1.0"?><robot name="one"><link name="base"/>'
        '<joint name="j" type="revolute"><parent link="base"/><child link="body"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>'
        f'<link name="body"><collision><origin xyz="0.3 0 0"/><geometry>{shape}</geometry>'
        "</collision></link></robot>"
    )
    robot = load_robot(um.write(tmp_path / "one.urdf", urdf), inertia="geometry", density=density)
    body = robot.model.inertias[1]
    assert body.mass == pytest.approx(density * solid.computeVolume(), rel=1e-9)  # type: ignore[attr-defined]
    assert np.allclose(body.lever, [0.3, 0.0, 0.0])
    expected = density * np.asarray(solid.computeMomentofInertia())  # type: ignore[attr-defined]
    assert np.allclose(body.inertia, expected, rtol=1e-6, atol=1e-12)


# ---------------------------------------------------------------------------- parse errors
def test_parse_error_carries_urdfdoms_reason_and_fix(tmp_path: Path) -> None:
    """A URDF relying on an implicit ``world`` link fails with urdfdom's own reason (the
    parent link it could not find) and the fix, not Pinocchio's bare 'not a valid URDF'."""
    text = um.arm("implicit", [um.Body("j1")]).replace('  <link name="world"/>\n', "")
    with pytest.raises(RobotLoadError) as info:
        load_robot(um.write(tmp_path / "implicit.urdf", text))
    message = str(info.value)
    assert "parent link [world] of joint [base_weld] not found" in message
    assert 'Fix: add <link name="world"/>' in message


def test_malformed_xml_names_the_line(tmp_path: Path) -> None:
    """Malformed XML is a RobotLoadError naming the parser's line and column."""
    path = um.write(tmp_path / "broken.urdf", '<robot name="b">\n  <link name="a">\n</robot>\n')
    with pytest.raises(RobotLoadError, match=r"XML is not well-formed .*line 3"):
        load_robot(path)


def test_multi_arm_tree_is_kept_whole_unless_an_end_effector_is_given(tmp_path: Path) -> None:
    """A tree splitting at the base into two equal arms keeps all its joints (the audit says
    so and how to choose); with ee_frame= on one arm, the other arm is locked."""
    bodies = [
        um.Body("l1"),
        um.Body("l2"),
        um.Body("r1", parent="base"),
        um.Body("r2"),
    ]
    path = um.write(tmp_path / "two.urdf", um.arm("two", bodies))
    whole = load_robot(path)
    assert whole.joint_names == ["l1", "l2", "r1", "r2"] and not whole.audit().locked
    assert whole.ee_frame == "r2_link" and "pass ee_frame=" in whole.audit().ee_reason
    robot = load_robot(path, ee_frame="l2_link")
    assert robot.joint_names == ["l1", "l2"]
    assert set(robot.audit().locked) == {"r1", "r2"}


# ---------------------------------------------------------------------------- package://
def _mesh_arm(folder: Path, uri: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    text = um.arm("meshy", [um.Body("j1")]).replace(
        '<link name="j1_link">',
        f'<link name="j1_link"><visual><geometry><mesh filename="{uri}"/></geometry></visual>',
    )
    return um.write(folder / "meshy.urdf", text)


def test_package_uris_follow_ros_conventions(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``package://`` meshes resolve in the standard layout ``share/PKG/urdf/x.urdf``, and for
    another package through package_dirs=, ROS_PACKAGE_PATH or AMENT_PREFIX_PATH; a mesh not
    found is a warning naming the URI and the folders searched."""
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    (tmp_path / "share/mine/meshes").mkdir(parents=True)
    _stl_box(tmp_path / "share/mine/meshes/b.stl", 0.1, 0.1, 0.1)
    own = _mesh_arm(tmp_path / "share/mine/urdf", "package://mine/meshes/b.stl")
    robot = load_robot(own)
    assert robot.audit().meshes_found == ["package://mine/meshes/b.stl"]
    assert robot.visual_model is not None and robot.visual_model.ngeoms == 1

    (tmp_path / "ws/other/meshes").mkdir(parents=True)
    _stl_box(tmp_path / "ws/other/meshes/b.stl", 0.1, 0.1, 0.1)
    foreign = _mesh_arm(tmp_path / "elsewhere", "package://other/meshes/b.stl")
    with pytest.warns(ModelWarning, match=r"package://other/meshes/b.stl.*searched .*elsewhere"):
        missing = load_robot(foreign)
    assert missing.audit().meshes_missing == ["package://other/meshes/b.stl"]
    assert load_robot(foreign, package_dirs=[tmp_path / "ws"]).audit().meshes_missing == []
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "ws/other"))
    assert load_robot(foreign).audit().meshes_missing == []
    monkeypatch.delenv("ROS_PACKAGE_PATH")
    (tmp_path / "prefix/share").mkdir(parents=True)
    (tmp_path / "prefix/share/other").symlink_to(tmp_path / "ws/other")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "prefix"))
    assert load_robot(foreign).audit().meshes_missing == []


# ---------------------------------------------------------------------------- physics
def test_urdf_dynamics_reaches_the_plant(data_dir: Path) -> None:
    """Scenario (urdf_dynamics=True, the default) adds the URDF's <dynamics damping friction>
    (read here from the file's text) to the plant's friction, and the plant's acceleration is
    then ABA(tau - F_v v - F_c tanh(v / v_eps)); urdf_dynamics=False leaves them out."""
    path = data_dir / "friction_joints.urdf"
    text = path.read_text()
    damping = [float(x) for x in re.findall(r'damping="([^"]+)"', text)]
    friction = [float(x) for x in re.findall(r'friction="([^"]+)"', text)]
    robot = load_robot(path)
    assert np.allclose(robot.urdf_damping, damping) and np.allclose(robot.urdf_friction, friction)
    plant = Scenario(friction_v=0.1).plant(robot)
    assert np.allclose(plant.friction_v, np.add(damping, 0.1))
    assert np.allclose(plant.friction_c, friction)
    assert not Scenario(urdf_dynamics=False).plant(robot).friction_v.any()
    q, v, tau = robot.neutral(), np.array([0.3, -0.2, 1.0]), np.array([1.0, 2.0, 0.5])
    f = plant.friction_v * v + plant.friction_c * np.tanh(v / plant.v_eps)
    assert np.allclose(plant.acceleration(q, v, tau, 0.0), robot.aba(q, v, tau - f))


# ---------------------------------------------------------------------------- inspect
def test_inspect_prints_the_audit_or_the_refusal(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``inspect_main([PATH])`` prints the audit block and returns 0; on a model that cannot
    be controlled it prints the typed error on stderr and returns 2."""
    good = um.write(tmp_path / "g.urdf", um.mimic_gripper())
    assert inspect_main([str(good)]) == 0
    out = capsys.readouterr().out
    assert "model audit of 'gripper'" in out and "right_finger_joint: mimics" in out
    bad = um.write(tmp_path / "b.urdf", um.arm("b", [um.Body("j1", inertia=None)]))
    assert inspect_main([str(bad)]) == 2
    assert "UncontrollableModel" in capsys.readouterr().err


def test_joint_named_like_a_link_can_be_locked(tmp_path: Path) -> None:
    """A gripper joint named like a link ("gripper", as in example-robot-data's SO-100) is
    locked by default without Pinocchio's "several frames match" error; names are kept."""
    bodies = [um.Body("j1"), um.Body("j2"), um.Body("gripper")]
    text = um.arm("clash", bodies).replace('"j2_link"', '"gripper"')
    robot = _quiet_load(um.write(tmp_path / "clash.urdf", text))
    assert robot.joint_names == ["j1", "j2"] and robot.ee_frame == "gripper"
    assert "gripper" in robot.audit().locked
    assert "gripper" in robot.frame_names and not any("~" in f for f in robot.frame_names)


# ---------------------------------------------------------------------------- derived robots
def test_derived_robots_carry_the_audit_with_a_note_of_the_change(tmp_path: Path) -> None:
    """Every Robot built from another (with_parameters, with_payload, a scenario's perturbed
    plant, pickling, deepcopy) gives the original's findings, plus one note naming what it
    changed; the original's audit is left as it was."""
    import copy
    import pickle

    bodies = [um.Body("j1"), um.Body("j2", inertia=(0.01, 0.01, 0.05))]  # 0.01 + 0.01 < 0.05
    robot = _quiet_load(um.write(tmp_path / "suspect.urdf", um.arm("suspect", bodies)))
    original = robot.audit()
    before = list(original.findings)
    assert [f.subject for f in original.warnings] == ["link 'j2_link'"]

    def added(derived: object) -> list[str]:
        audit = derived.audit()  # type: ignore[attr-defined]
        assert audit is not None and audit.findings[: len(before)] == before
        assert audit.warnings == original.warnings and audit.locked == original.locked
        return [f.message for f in audit.findings[len(before) :]]

    heavy = robot.with_parameters(2 * robot.parameters(), name="heavy")
    (note,) = added(heavy)
    assert "with_parameters" in note and heavy.audit().robot == "heavy"
    (note,) = added(robot.with_payload(1.5))
    assert "1.5 kg" in note and "with_payload" in note
    assert added(robot.with_payload(0.0)) == []  # nothing changed, nothing noted
    true = Scenario(parameter_error=0.2, payload=0.5).true_robot(robot, seed=3)
    assert [n.split(" ")[0] for n in added(true)] == ["inertial", "payload"]
    assert added(pickle.loads(pickle.dumps(robot))) == []
    assert added(copy.deepcopy(robot)) == []
    assert original.findings == before and original.robot == "suspect"
