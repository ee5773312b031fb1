"""Mass and inertia of a link from its shapes, for URDFs without usable ``<inertial>``.

``load_robot(path, inertia="geometry", density=...)`` calls :func:`fill_inertials`: every
link whose ``<inertial>`` is missing, massless or not positive definite gets a solid of
uniform ``density`` [kg/m^3] filling its collision shapes (its visual shapes when it has
none).  Primitives are exact (URDF cylinders and capsules lie along their local ``z``):

* box ``a x b x c``: ``m = rho a b c``, ``I = m/12 diag(b^2+c^2, a^2+c^2, a^2+b^2)``;
* cylinder ``r, L``: ``m = rho pi r^2 L``, ``I_xx = I_yy = m (3r^2 + L^2)/12``,
  ``I_zz = m r^2 / 2``;
* sphere ``r``: ``m = rho 4/3 pi r^3``, ``I = 2/5 m r^2``;
* capsule: the cylinder plus two half-spheres of mass ``m_h = rho 2/3 pi r^3``, each
  ``I_zz = 2/5 m_h r^2`` and ``I_xx = m_h (2r^2/5 + L^2/4 + 3 L r/8)`` about the centre.

Meshes go through ``trimesh`` (the ``geometry`` extra): its exact volume integrals of a closed
mesh, or of the mesh's convex hull when the mesh is not closed.  Several shapes of one link
add up by the parallel-axis theorem ``I = sum R I_k R^T + m_k (|d|^2 1 - d d^T)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import FloatArray
from ..exceptions import MissingDependency
from .urdf_xml import Geometry, Link, UrdfDescription

#: A solid: mass [kg], centre of mass [m] and inertia about it [kg m^2], in the link frame.
Solid = tuple[float, FloatArray, FloatArray]


def usable_inertial(link: Link) -> bool:
    """A positive mass and a positive-definite inertia (what ABA and CRBA need)."""
    if link.mass is None or link.mass <= 0 or link.inertia is None:
        return False
    return bool(np.linalg.eigvalsh(0.5 * (link.inertia + link.inertia.T)).min() > 0)


def primitive_solid(geom: Geometry, density: float) -> Solid | None:
    """The exact solid of a box, cylinder, sphere or capsule (``None`` for a mesh)."""
    rho = density
    if geom.kind == "box":
        a, b, c = (tuple(geom.size) + (0.0, 0.0, 0.0))[:3]
        m = rho * a * b * c
        local = m / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    elif geom.kind == "cylinder":
        r, length = geom.size
        m = rho * math.pi * r * r * length
        side = m * (3 * r * r + length * length) / 12.0
        local = np.diag([side, side, 0.5 * m * r * r])
    elif geom.kind == "sphere":
        (r,) = geom.size
        m = rho * 4.0 / 3.0 * math.pi * r**3
        local = np.eye(3) * 0.4 * m * r * r
    elif geom.kind == "capsule":
        r, length = geom.size
        mc = rho * math.pi * r * r * length
        mh = rho * 2.0 / 3.0 * math.pi * r**3
        side = mc * (3 * r * r + length * length) / 12.0 + 2 * mh * (
            0.4 * r * r + 0.25 * length * length + 0.375 * length * r
        )
        m = mc + 2 * mh
        local = np.diag([side, side, 0.5 * mc * r * r + 2 * 0.4 * mh * r * r])
    else:
        return None
    rot = geom.origin[:3, :3]
    return float(m), geom.origin[:3, 3].copy(), rot @ local @ rot.T


def mesh_solid(geom: Geometry, path: Path, density: float) -> Solid | None:
    """The solid of a mesh file through trimesh (its convex hull if it is not closed).

    Returns ``None`` when trimesh cannot read the file.

    Raises:
        MissingDependency: trimesh is not installed (the ``geometry`` extra).
    """
    try:
        import trimesh
    except ImportError as exc:
        raise MissingDependency(
            "trimesh", f"load_robot(..., inertia='geometry') on the mesh {str(path)!r}", "geometry"
        ) from exc
    try:
        mesh: Any = trimesh.load(str(path), force="mesh")
        mesh.apply_scale(np.asarray(geom.size, dtype=float))
        if not mesh.is_volume:
            mesh = mesh.convex_hull
        mesh.density = density
        m = float(mesh.mass)
        com, inertia = np.asarray(mesh.center_mass), np.asarray(mesh.moment_inertia)
    except Exception:  # trimesh raises many kinds on unreadable or empty files
        return None
    if not (m > 0 and np.isfinite(inertia).all()):
        return None
    rot = geom.origin[:3, :3]
    return m, geom.origin[:3, :3] @ com + geom.origin[:3, 3], rot @ inertia @ rot.T


def combine(solids: list[Solid]) -> Solid:
    """One solid from several (parallel-axis theorem, module docstring)."""
    mass = float(sum(s[0] for s in solids))
    com = np.sum([s[0] * s[1] for s in solids], axis=0) / mass
    inertia = np.zeros((3, 3))
    for m, c, i in solids:
        d = c - com
        inertia += i + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return mass, com, inertia


def link_solid(
    link: Link, density: float, resolve: Callable[[str], Path | None]
) -> tuple[Solid | None, str]:
    """The solid of ``link``'s collision (else visual) shapes, and how it was found."""
    for kind, shapes in (("collision", link.collisions), ("visual", link.visuals)):
        if not shapes:
            continue
        solids: list[Solid] = []
        skipped: list[str] = []
        for g in shapes:
            path = resolve(g.filename) if g.kind == "mesh" and g.filename else None
            solid = primitive_solid(g, density) if g.kind != "mesh" else None
            if g.kind == "mesh":
                solid = mesh_solid(g, path, density) if path is not None else None
            if solid is None or solid[0] <= 0:
                skipped.append(g.filename or g.kind)
            else:
                solids.append(solid)
        if solids:
            names = ", ".join(sorted({g.kind for g in shapes}))
            how = f"from its {kind} {names} at {density:g} kg/m^3"
            if skipped:
                how += f" (unreadable, left out: {', '.join(skipped)})"
            return combine(solids), how
        return None, f"its {kind} shapes could not be read ({', '.join(skipped)})"
    return None, "it has no collision or visual shape"


def fill_inertials(
    urdf: UrdfDescription, density: float, resolve: Callable[[str], Path | None]
) -> tuple[str, dict[str, str]]:
    """The URDF text with geometric inertials for the links lacking usable ones.

    Returns:
        The new URDF text and, per link considered, how its inertia was obtained (or why it
        could not be).

    Raises:
        MissingDependency: a link to fill has a mesh shape and trimesh is not installed.
    """
    notes: dict[str, str] = {}
    elements = {e.get("name", ""): e for e in urdf.root.findall("link")}
    import xml.etree.ElementTree as ET

    for name, link in urdf.links.items():
        if usable_inertial(link):
            continue
        solid, how = link_solid(link, density, resolve)
        if solid is None:
            notes[name] = f"no inertia: {how}"
            continue
        m, c, i = solid
        element = elements[name]
        for old in element.findall("inertial"):
            element.remove(old)
        inertial = ET.SubElement(element, "inertial")
        ET.SubElement(inertial, "origin", xyz=" ".join(f"{x:.12g}" for x in c), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=f"{m:.12g}")
        ET.SubElement(
            inertial,
            "inertia",
            ixx=f"{i[0, 0]:.12g}",
            ixy=f"{i[0, 1]:.12g}",
            ixz=f"{i[0, 2]:.12g}",
            iyy=f"{i[1, 1]:.12g}",
            iyz=f"{i[1, 2]:.12g}",
            izz=f"{i[2, 2]:.12g}",
        )
        notes[name] = f"{m:.4g} kg {how}"
    return ET.tostring(urdf.root, encoding="unicode"), notes
