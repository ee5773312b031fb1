"""MuJoCo's model of a robot's URDF, with the robot's inertias: what :class:`MujocoPlant` runs.

:func:`compile_model` hands MuJoCo the robot's URDF with

* the joints ``load_robot`` locked (grippers, fingers) made ``fixed``, as Pinocchio welds them
  at ``q = 0``;
* the ``<inertial>`` of each link moved by a joint replaced by that joint's Pinocchio inertia
  (the true robot's: the links fixed to it fused in, parameter errors and payload included),
  and every other ``<inertial>`` removed; MuJoCo never derives an inertia from geometry here;
* no ``<visual>``, and ``<collision>`` only when contacts are asked for, each mesh resolved like
  Pinocchio's ``package://`` paths and skipped when missing or in a format MuJoCo cannot read;
* ``fusestatic``: the links fixed to a moving one are fused into its body, as in Pinocchio,

then checks that each joint's MuJoCo body is Pinocchio's joint frame and its axis Pinocchio's.
The joints are mapped by name (:class:`JointMap`).
"""

from __future__ import annotations

import math
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin

from .._validation import FloatArray
from ..exceptions import RobotFileNotFound, RobotLoadError
from ..robot import Robot

#: MuJoCo's integrators by the names :class:`MujocoPlant` accepts.
INTEGRATORS = {
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}

#: MuJoCo's automatic reset on bad accelerations, disabled so a diverging run shows as NaN
#: (``None`` on MuJoCo versions without the flag: :class:`MujocoPlant` then checks the
#: warning counter).
AUTORESET = getattr(mujoco.mjtDisableBit, "mjDSBL_AUTORESET", None)

#: Mesh formats MuJoCo reads (collision meshes in other formats are skipped).
MESH_FORMATS = (".stl", ".obj", ".msh")


#: Largest disagreement [m, or of a unit axis] between MuJoCo's and Pinocchio's joints.
_KINEMATICS_TOLERANCE = 1e-9

#: Name of the floor plane geometry.
FLOOR = "rfel_floor"


@dataclass(frozen=True)
class JointMap:
    """Where Pinocchio's ``q`` and ``v`` entries live in MuJoCo's ``qpos`` and ``qvel``.

    ``q_pin[k]`` (a revolute or prismatic joint's entry of ``q``) is ``qpos[q_mj[k]]``;
    ``v[k]`` is ``qvel[v_mj[k]]``; a continuous joint's ``(cos, sin)`` at ``q[iq:iq + 2]`` is
    the angle ``qpos[adr]`` for each ``(iq, adr)`` of ``continuous``.  ``identity``: the two
    layouts coincide (a chain without continuous joints), and whole vectors are copied.
    """

    q_pin: Any
    q_mj: Any
    v_mj: Any
    continuous: tuple[tuple[int, int], ...]
    identity: bool
    nq: int

    def put(self, d: Any, q: FloatArray, v: FloatArray) -> None:
        """Write Pinocchio's ``(q, v)`` into ``d.qpos``, ``d.qvel``."""
        d.qpos[self.q_mj] = q[self.q_pin]
        for iq, adr in self.continuous:
            d.qpos[adr] = math.atan2(q[iq + 1], q[iq])
        d.qvel[self.v_mj] = v

    def get(self, d: Any) -> tuple[FloatArray, FloatArray]:
        """Pinocchio's ``(q, v)`` from ``d.qpos``, ``d.qvel`` (fresh arrays)."""
        q = np.zeros(self.nq)
        q[self.q_pin] = d.qpos[self.q_mj]
        for iq, adr in self.continuous:
            angle = float(d.qpos[adr])
            q[iq], q[iq + 1] = math.cos(angle), math.sin(angle)
        return q, d.qvel[self.v_mj].copy()


def compile_model(
    robot: Robot,
    urdf: Path,
    *,
    friction_v: FloatArray,
    friction_c: FloatArray,
    integrator: str,
    joint_limits: bool,
    self_collision: bool,
    floor: float | None,
    skipped: list[str],
) -> tuple[Any, Any, JointMap]:
    """``(MjModel, MjData, JointMap)`` of ``robot`` from ``urdf`` (module docstring).

    Viscous friction is the joints' ``damping``, Coulomb friction their ``frictionloss``,
    Pinocchio's ``armature`` theirs.  What MuJoCo's parser read from the URDF's ``<dynamics
    damping friction>`` is replaced by ``friction_v`` and ``friction_c``, which hold it when
    the plant includes it (:attr:`Scenario.urdf_dynamics
    <rfel_pin.simulation.Scenario.urdf_dynamics>`): both engines then integrate the same
    coefficients.  URDF limits are not used (only with ``joint_limits``).  Missing collision
    meshes are appended to ``skipped``.

    Raises:
        RobotLoadError: MuJoCo cannot compile the URDF, or its joints or kinematics are not
            the robot's.
    """
    contacts = self_collision or floor is not None
    text = _mujoco_urdf(urdf, robot, contacts, skipped)
    try:
        m = mujoco.MjModel.from_xml_string(text)
        if floor is not None:
            m = _with_floor(m, floor)
    except Exception as exc:  # MuJoCo raises ValueError with its compiler's text
        raise RobotLoadError(f"MuJoCo could not compile {str(urdf)!r}: {exc}") from exc
    d = mujoco.MjData(m)
    joints = _map_joints(m, robot, urdf)
    _check_kinematics(m, d, robot, joints, urdf)
    dof_joint = m.dof_jntid[joints.v_mj]  # MuJoCo joint of Pinocchio's dof k
    m.dof_damping[joints.v_mj] = friction_v
    m.dof_frictionloss[joints.v_mj] = friction_c
    m.dof_armature[joints.v_mj] = robot.model.armature
    m.jnt_stiffness[:] = 0.0
    m.jnt_limited[:] = 0
    if joint_limits:
        lower, upper = robot.lower_limit, robot.upper_limit
        for k, j in enumerate(range(1, robot.model.njoints)):
            iq = robot.model.joints[j].idx_q
            if robot.model.joints[j].nq == 1 and np.isfinite([lower[iq], upper[iq]]).all():
                m.jnt_limited[dof_joint[k]] = 1
                m.jnt_range[dof_joint[k]] = (lower[iq], upper[iq])
    m.opt.gravity[:] = robot.model.gravity.linear
    m.opt.integrator = INTEGRATORS[integrator]
    if AUTORESET is not None:
        m.opt.disableflags |= int(AUTORESET)
    if contacts:
        _contact_filter(m, self_collision)
    else:
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    mujoco.mj_resetData(m, d)
    return m, d, joints


def _map_joints(m: Any, robot: Robot, urdf: Path) -> JointMap:
    """The :class:`JointMap` of ``robot``'s joints, found by name in ``m``."""
    model = robot.model
    names = [m.joint(i).name for i in range(m.njnt)]
    if m.nv != model.nv or m.njnt != model.njoints - 1:
        raise RobotLoadError(
            f"MuJoCo's model of {str(urdf)!r} has the joints {names} ({m.nv} dof), the robot "
            f"{robot.joint_names} ({model.nv} dof): is this the robot's URDF?"
        )
    q_pin, q_mj, v_mj, continuous = [], [], [], []
    for j in range(1, model.njoints):
        name, joint = str(model.names[j]), model.joints[j]
        i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        if i < 0:
            raise RobotLoadError(
                f"joint {name!r} of the robot is not in MuJoCo's model of {str(urdf)!r} "
                f"(joints {names})"
            )
        hinge = m.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE
        if not (hinge or m.jnt_type[i] == mujoco.mjtJoint.mjJNT_SLIDE) or joint.nv != 1:
            raise RobotLoadError(
                f"joint {name!r}: MujocoPlant handles revolute, continuous and prismatic "
                f"joints only (Pinocchio {joint.shortname()}, MuJoCo type {int(m.jnt_type[i])})"
            )
        if joint.nq == 2 and hinge:  # continuous: Pinocchio's (cos, sin), MuJoCo's angle
            continuous.append((int(joint.idx_q), int(m.jnt_qposadr[i])))
        else:
            q_pin.append(int(joint.idx_q))
            q_mj.append(int(m.jnt_qposadr[i]))
        v_mj.append(int(m.jnt_dofadr[i]))
    # MuJoCo numbers the dofs depth first, as Pinocchio does: for a chain the maps are
    # the identity
    identity = (
        not continuous and v_mj == list(range(model.nv)) and q_mj == q_pin == list(range(model.nq))
    )
    return JointMap(
        np.array(q_pin, dtype=int),
        np.array(q_mj, dtype=int),
        np.array(v_mj, dtype=int),
        tuple(continuous),
        identity,
        int(model.nq),
    )


def _check_kinematics(m: Any, d: Any, robot: Robot, joints: JointMap, urdf: Path) -> None:
    """Each joint's MuJoCo body is Pinocchio's joint frame (where its inertia is expressed)
    and its axis is Pinocchio's, at a seeded random configuration."""
    model, data = robot.model, robot.model.createData()
    q = robot.random_configuration(np.random.default_rng(0))
    pin.computeJointJacobians(model, data, q)  # also the placements data.oMi
    joints.put(d, q, np.zeros(model.nv))
    mujoco.mj_kinematics(m, d)
    for j in range(1, model.njoints):
        name = str(model.names[j])
        i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        b = int(m.jnt_bodyid[i])
        column = pin.getJointJacobian(model, data, j, pin.LOCAL_WORLD_ALIGNED).reshape(6, -1)
        twist = column[:, model.joints[j].idx_v]  # [linear; angular] in world axes
        axis = twist[:3] if m.jnt_type[i] == mujoco.mjtJoint.mjJNT_SLIDE else twist[3:]
        frame = data.oMi[j]
        error = max(
            np.abs(d.xpos[b] - frame.translation).max(),
            np.abs(d.xmat[b].reshape(3, 3) - frame.rotation).max(),
            np.abs(d.xaxis[i] - axis).max(),
        )
        if not error < _KINEMATICS_TOLERANCE:
            raise RobotLoadError(
                f"joint {name!r}: MuJoCo's kinematics of {str(urdf)!r} differ from the robot's "
                f"by {error:.3g} (frame origin {d.xpos[b].round(6).tolist()} against "
                f"{frame.translation.round(6).tolist()}, axis {d.xaxis[i].round(6).tolist()} "
                f"against {axis.round(6).tolist()}): is this the robot's URDF?"
            )


# ---------------------------------------------------------------------- the URDF for MuJoCo
def existing_urdf(path: str | os.PathLike[str]) -> Path:
    """``path`` resolved, or :class:`RobotFileNotFound`."""
    p = Path(path).expanduser()
    if not p.is_file():
        raise RobotFileNotFound(f"URDF file {os.fspath(path)!r} does not exist (or is not a file)")
    return p.resolve()


def urdf_path(robot: Robot) -> Path:
    """The URDF ``robot`` was loaded from: its registry name's file, or its source path."""
    from ..loading import _REGISTRY, _resolve

    spec = _REGISTRY.get(robot.name)
    if spec is not None and spec.source == robot.source:
        return _resolve(robot.name)[1]
    if robot.source and Path(robot.source).is_file():
        return Path(robot.source)
    raise RobotFileNotFound(
        f"the URDF of robot {robot.name!r} (source {robot.source!r}) was not found; pass "
        f"MujocoPlant(..., urdf='path/to/robot.urdf')"
    )


def _mujoco_urdf(path: Path, robot: Robot, contacts: bool, skipped: list[str]) -> str:
    """The URDF text MuJoCo compiles (module docstring)."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise RobotLoadError(f"could not parse URDF {str(path)!r}: {exc}") from exc
    moving = set(robot.joint_names)
    inertia_of = {}  # link -> the Pinocchio inertia of the joint moving it
    for joint in root.iter("joint"):
        movable = joint.get("type") in ("revolute", "continuous", "prismatic")
        child = joint.find("child")
        if movable and joint.get("name") not in moving:  # locked by load_robot: welded at 0
            joint.set("type", "fixed")
        elif movable and child is not None:
            j = robot.model.getJointId(joint.get("name", ""))
            inertia_of[child.get("link")] = robot.model.inertias[j]
    from ..loading import _package_dirs

    dirs = _package_dirs(path)
    for link in root.iter("link"):
        for child in list(link):
            keep = child.tag == "collision" and contacts and _resolve_mesh(child, dirs, skipped)
            if child.tag in ("visual", "inertial", "collision") and not keep:
                link.remove(child)
    for link in root.iter("link"):
        if link.get("name") in inertia_of:
            _put_inertial(link, inertia_of[link.get("name")])
    for old in root.findall("mujoco"):
        root.remove(old)
    ET.SubElement(ET.SubElement(root, "mujoco"), "compiler", _COMPILER)
    return ET.tostring(root, encoding="unicode")


def _put_inertial(link: ET.Element, inertia: pin.Inertia) -> None:
    """Give ``link`` the ``<inertial>`` of ``inertia`` (expressed in the link's frame, which is
    its joint's: mass [kg], centre of mass [m], inertia about it [kg m^2])."""
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=_numbers(inertia.lever), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=_numbers([inertia.mass]))
    c = inertia.inertia
    moments = zip(("ixx", "ixy", "ixz", "iyy", "iyz", "izz"), (0, 1, 2, 4, 5, 8), strict=True)
    ET.SubElement(inertial, "inertia", {k: _numbers([c.flat[i]]) for k, i in moments})


def _numbers(values: Any) -> str:
    """Floats written to round-trip exactly."""
    return " ".join(repr(float(x)) for x in values)


#: MuJoCo's compiler options for the URDF: radians, no inertia from geometry, fixed links
#: fused, absolute mesh paths.
_COMPILER = {
    "angle": "radian",
    "inertiafromgeom": "false",
    "fusestatic": "true",
    "discardvisual": "true",
    "strippath": "false",
}


def _resolve_mesh(collision: ET.Element, dirs: list[str], skipped: list[str]) -> bool:
    """Point a collision mesh at its file; ``False`` (and noted) if missing or unreadable."""
    mesh = collision.find("geometry/mesh")
    if mesh is None:
        return True  # a box, cylinder or sphere
    name = mesh.get("filename", "")
    rel = name.split("://", 1)[1] if "://" in name else name
    candidates = [Path(rel)] if Path(rel).is_absolute() else [Path(d) / rel for d in dirs]
    for c in candidates:
        if c.is_file() and c.suffix.lower() in MESH_FORMATS:
            mesh.set("filename", str(c.resolve()))
            return True
    skipped.append(name)
    return False


def _with_floor(m: Any, height: float) -> Any:
    """``m`` compiled again from its MJCF with a floor plane at ``height`` [m]."""
    with tempfile.TemporaryDirectory() as tmp:
        xml = Path(tmp) / "model.xml"
        mujoco.mj_saveLastXML(str(xml), m)
        root = ET.parse(xml).getroot()
    world = root.find("worldbody")
    if world is None:
        raise RobotLoadError("MuJoCo's MJCF of the URDF has no worldbody")
    ET.SubElement(world, "geom", name=FLOOR, type="plane", size="0 0 1", pos=f"0 0 {height!r}")
    return mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))


def _contact_filter(m: Any, self_collision: bool) -> None:
    """Contact bits: the arm's geometries touch the floor (if any), and each other only
    with ``self_collision`` (MuJoCo never collides a body with its parent)."""
    floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, FLOOR)
    for g in range(m.ngeom):
        if g == floor:
            m.geom_contype[g], m.geom_conaffinity[g] = 0, 1
        else:
            m.geom_contype[g], m.geom_conaffinity[g] = 1, 1 if self_collision else 0
