"""The URDF as written: links, joints and geometry read from the XML, before Pinocchio.

Pinocchio merges the links of fixed joints into their parent body and forgets what the file
left out (a missing ``<inertial>``, a missing ``<limit>``, a ``<mimic>`` tag), which is what
the audit (:mod:`.audit`) and the geometry inertia (:mod:`.inertia`) need, so they read it
here.  Lengths in metres, masses in kilograms, inertias in kg m^2 about the centre of mass,
expressed in the link frame.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._validation import FloatArray
from ..exceptions import RobotLoadError


@dataclass(frozen=True)
class Geometry:
    """One ``<collision>`` or ``<visual>`` shape.

    Attributes:
        kind: ``"box"``, ``"cylinder"``, ``"sphere"``, ``"capsule"`` or ``"mesh"``.
        size: box ``(x, y, z)``; cylinder and capsule ``(radius, length)``; sphere
            ``(radius,)``; mesh ``scale`` ``(sx, sy, sz)`` [m].
        filename: the mesh URI as written (``package://...``, relative or absolute).
        origin: pose of the shape in the link frame, 4x4 homogeneous.
    """

    kind: str
    size: tuple[float, ...]
    filename: str | None
    origin: FloatArray


@dataclass(frozen=True)
class Link:
    """A ``<link>``: its ``<inertial>`` (``None`` when absent) and its shapes."""

    name: str
    mass: float | None
    com: FloatArray
    inertia: FloatArray | None  # 3x3 about the centre of mass, link axes
    collisions: tuple[Geometry, ...]
    visuals: tuple[Geometry, ...]


@dataclass(frozen=True)
class Joint:
    """A ``<joint>``.

    Attributes:
        mimic: ``(leader, multiplier, offset)`` of a ``<mimic>`` tag, else ``None``.
        has_limit: the joint has a ``<limit>`` tag with a positive effort and velocity.
        damping, friction: ``<dynamics>`` values [N m s/rad, N m] (0 when absent).
    """

    name: str
    type: str
    parent: str
    child: str
    mimic: tuple[str, float, float] | None
    has_limit: bool
    damping: float
    friction: float


@dataclass(frozen=True)
class UrdfDescription:
    """What a URDF file declares; ``name`` is ``<robot name>``, else the file's stem."""

    name: str
    links: dict[str, Link]
    joints: dict[str, Joint]
    root: ET.Element = field(repr=False)

    def child_joints(self, link: str) -> list[Joint]:
        """Joints whose parent is ``link``."""
        return [j for j in self.joints.values() if j.parent == link]

    def parent_joint(self, link: str) -> Joint | None:
        """The joint whose child is ``link`` (``None`` for the root)."""
        return next((j for j in self.joints.values() if j.child == link), None)

    @property
    def mimic_leaders(self) -> set[str]:
        """Joints that another joint mimics."""
        return {j.mimic[0] for j in self.joints.values() if j.mimic}


def _floats(text: str | None, default: tuple[float, ...]) -> tuple[float, ...]:
    if text is None:
        return default
    try:
        return tuple(float(x) for x in text.split())
    except ValueError:
        return default


def _rpy_matrix(rpy: tuple[float, ...]) -> FloatArray:
    """URDF fixed-axis roll-pitch-yaw: ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = (rpy + (0.0, 0.0, 0.0))[:3]
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def _origin(element: ET.Element | None) -> FloatArray:
    pose = np.eye(4)
    if element is not None:
        pose[:3, :3] = _rpy_matrix(_floats(element.get("rpy"), (0.0, 0.0, 0.0)))
        pose[:3, 3] = (_floats(element.get("xyz"), (0.0, 0.0, 0.0)) + (0.0,) * 3)[:3]
    return pose


def _geometry(element: ET.Element) -> Geometry | None:
    geom = element.find("geometry")
    if geom is None or len(geom) == 0:
        return None
    shape = geom[0]
    origin = _origin(element.find("origin"))
    tag = shape.tag
    if tag == "box":
        return Geometry("box", _floats(shape.get("size"), (0.0, 0.0, 0.0)), None, origin)
    if tag in ("cylinder", "capsule"):
        size = (float(shape.get("radius", 0.0)), float(shape.get("length", 0.0)))
        return Geometry(tag, size, None, origin)
    if tag == "sphere":
        return Geometry("sphere", (float(shape.get("radius", 0.0)),), None, origin)
    if tag == "mesh":
        scale = _floats(shape.get("scale"), (1.0, 1.0, 1.0))
        scale = scale * 3 if len(scale) == 1 else scale
        return Geometry("mesh", scale, shape.get("filename"), origin)
    return None


def _link(element: ET.Element) -> Link:
    inertial = element.find("inertial")
    mass: float | None = None
    com = np.zeros(3)
    inertia: FloatArray | None = None
    if inertial is not None:
        m = inertial.find("mass")
        mass = float(m.get("value", 0.0)) if m is not None else 0.0
        pose = _origin(inertial.find("origin"))
        com = pose[:3, 3]
        i = inertial.find("inertia")
        if i is not None:
            v = {k: float(i.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
            local = np.array(
                [
                    [v["ixx"], v["ixy"], v["ixz"]],
                    [v["ixy"], v["iyy"], v["iyz"]],
                    [v["ixz"], v["iyz"], v["izz"]],
                ]
            )
            inertia = pose[:3, :3] @ local @ pose[:3, :3].T
        else:
            inertia = np.zeros((3, 3))
    shapes = {
        kind: tuple(g for g in map(_geometry, element.findall(kind)) if g is not None)
        for kind in ("collision", "visual")
    }
    return Link(element.get("name", ""), mass, com, inertia, shapes["collision"], shapes["visual"])


def _joint(element: ET.Element) -> Joint:
    mimic_el = element.find("mimic")
    mimic = None
    if mimic_el is not None:
        mimic = (
            mimic_el.get("joint", ""),
            float(mimic_el.get("multiplier", 1.0)),
            float(mimic_el.get("offset", 0.0)),
        )
    limit = element.find("limit")
    has_limit = (
        limit is not None
        and float(limit.get("effort", 0.0)) > 0
        and float(limit.get("velocity", 0.0)) > 0
    )
    dyn = element.find("dynamics")
    parent, child = element.find("parent"), element.find("child")
    return Joint(
        name=element.get("name", ""),
        type=element.get("type", ""),
        parent=parent.get("link", "") if parent is not None else "",
        child=child.get("link", "") if child is not None else "",
        mimic=mimic,
        has_limit=has_limit,
        damping=float(dyn.get("damping", 0.0)) if dyn is not None else 0.0,
        friction=float(dyn.get("friction", 0.0)) if dyn is not None else 0.0,
    )


def read_urdf(path: Path) -> UrdfDescription:
    """Parse the URDF file at ``path``.

    Raises:
        RobotLoadError: the file is not well-formed XML or its root is not ``<robot>``
            (the message gives the XML parser's line and column).
    """
    try:
        tree = ET.parse(path)
    except ET.ParseError as exc:
        raise RobotLoadError(
            f"could not parse URDF {str(path)!r}: not a valid URDF, its XML is not well-formed "
            f"({exc}); "
            f"fix the file at that line (a .xacro file must first be expanded with xacro)"
        ) from exc
    root = tree.getroot()
    if root.tag != "robot":
        raise RobotLoadError(
            f"could not parse URDF {str(path)!r}: its root element is <{root.tag}>, not "
            f"<robot> (an SDF or MJCF file is not a URDF)"
        )
    try:
        links = {e.get("name", ""): _link(e) for e in root.findall("link")}
        joints = {e.get("name", ""): _joint(e) for e in root.findall("joint")}
    except ValueError as exc:
        raise RobotLoadError(
            f"could not parse URDF {str(path)!r}: a number in it is malformed ({exc})"
        ) from exc
    name = (root.get("name") or "").strip() or path.stem
    return UrdfDescription(name, links, joints, root)
