"""The model audit made at load: what the URDF declares, what rfel_pin made of it, and why.

:func:`~rfel_pin.load_robot` builds a :class:`ModelAudit` for every robot (``robot.audit()``
returns it; ``print(robot.audit())`` shows it as one block).  Findings have a severity:

* ``"error"``: control is impossible (the joint-space inertia ``M(q)`` is singular: a joint
  moves no mass, or a link has a negative mass).  The loader raises one
  :class:`~rfel_pin.exceptions.UncontrollableModel` listing every such joint or link with the
  fix;
* ``"warning"``: physics that is suspect (an inertia that is not positive definite or breaks
  the triangle inequality, a massless link with a non-zero inertia, a joint without limits,
  missing meshes).  The loader warns once, with all of them;
* ``"note"``: what was decided (joints locked and why, the end effector and why, inertias
  estimated from geometry, continuous and prismatic joints).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from .urdf_xml import Link, UrdfDescription

SEVERITIES = ("error", "warning", "note")


@dataclass(frozen=True)
class Finding:
    """One line of the audit: ``severity`` (see the module docstring), the link, joint or
    part it is about (``subject``), what was found and, for errors and warnings, the fix."""

    severity: str
    subject: str
    message: str
    fix: str = ""

    def __str__(self) -> str:
        fix = f" Fix: {self.fix}" if self.fix else ""
        return f"[{self.severity}] {self.subject}: {self.message}.{fix}"


@dataclass(frozen=True)
class LinkReport:
    """Per link: mass [kg], principal inertias [kg m^2] (``None`` when not declared), and
    where they came from (``"urdf"``, ``"geometry: ..."`` or ``"none"``)."""

    name: str
    mass: float | None
    principal_inertia: tuple[float, float, float] | None
    source: str


@dataclass
class ModelAudit:
    """The audit of one loaded robot (see the module docstring).

    Attributes:
        robot: the robot's name.  source: its URDF path or registry source.
        nq, nv: sizes after locking.  ee_frame: the end effector; ee_reason: why.
        links: one :class:`LinkReport` per URDF link.
        locked: locked joint -> reason.
        meshes_found / meshes_missing: mesh URIs; searched: the folders searched.
        findings: every :class:`Finding`.
    """

    robot: str
    source: str
    nq: int = 0
    nv: int = 0
    ee_frame: str = ""
    ee_reason: str = ""
    links: list[LinkReport] = field(default_factory=list)
    locked: dict[str, str] = field(default_factory=dict)
    meshes_found: list[str] = field(default_factory=list)
    meshes_missing: list[str] = field(default_factory=list)
    searched: list[str] = field(default_factory=list)
    findings: list[Finding] = field(default_factory=list)

    def of(self, severity: str) -> list[Finding]:
        """The findings of one severity."""
        return [f for f in self.findings if f.severity == severity]

    @property
    def errors(self) -> list[Finding]:
        """Findings that make control impossible."""
        return self.of("error")

    @property
    def warnings(self) -> list[Finding]:
        """Suspect physics or missing files."""
        return self.of("warning")

    def as_dict(self) -> dict[str, Any]:
        """The audit as plain data (JSON-serialisable)."""
        return {
            "robot": self.robot,
            "source": self.source,
            "nq": self.nq,
            "nv": self.nv,
            "ee_frame": self.ee_frame,
            "ee_reason": self.ee_reason,
            "links": [vars(r) for r in self.links],
            "locked": dict(self.locked),
            "meshes_found": list(self.meshes_found),
            "meshes_missing": list(self.meshes_missing),
            "searched": list(self.searched),
            "findings": [vars(f) for f in self.findings],
        }

    def derived(self, robot: str, change: str | None) -> ModelAudit:
        """The audit of a robot derived from this one (:meth:`~rfel_pin.Robot.with_parameters`,
        :meth:`~rfel_pin.Robot.with_payload`): a copy named ``robot`` with the same findings,
        and a note of ``change`` when it is not ``None``."""
        out = copy.deepcopy(self)
        out.robot = robot
        if change is not None:
            out.findings.append(Finding("note", "derived robot", change))
        return out

    def summary(self) -> str:
        """One line: counts of errors and warnings, or "clean"."""
        e, w = len(self.errors), len(self.warnings)
        return "clean" if not (e or w) else f"{e} error(s), {w} warning(s)"

    def __str__(self) -> str:
        out = [
            f"model audit of {self.robot!r} ({self.source})",
            f"  nq = {self.nq}, nv = {self.nv}; end effector {self.ee_frame!r}: {self.ee_reason}",
            "  links (mass [kg], principal inertia [kg m^2], source):",
        ]
        for r in self.links:
            mass = "-" if r.mass is None else f"{r.mass:.4g}"
            inertia = (
                "-"
                if r.principal_inertia is None
                else " ".join(f"{x:.3g}" for x in r.principal_inertia)
            )
            out.append(f"    {r.name:28s} {mass:>10s}  {inertia:28s} {r.source}")
        if self.locked:
            out.append("  locked joints:")
            out += [f"    {j}: {why}" for j, why in self.locked.items()]
        out.append(
            f"  meshes: {len(self.meshes_found)} found, {len(self.meshes_missing)} missing"
            + (f" (searched {', '.join(self.searched)})" if self.meshes_missing else "")
        )
        for severity in SEVERITIES:
            items = self.of(severity)
            if items:
                out.append(f"  {severity}s:")
                out += [f"    {str(f)[len(severity) + 3 :]}" for f in items]
        return "\n".join(out)


def _principal(inertia: np.ndarray) -> tuple[float, float, float]:
    w = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    return float(w[0]), float(w[1]), float(w[2])


def link_findings(link: Link, moving: bool) -> list[Finding]:
    """Mass and inertia checks of one link (``moving``: the child of a movable joint)."""
    subject = f"link {link.name!r}"
    if link.mass is None:
        if moving:
            return [
                Finding(
                    "warning",
                    subject,
                    "has no <inertial> (Pinocchio makes it massless)",
                    "add an <inertial>, or load with inertia='geometry'",
                )
            ]
        return []
    found: list[Finding] = []
    inertia = link.inertia if link.inertia is not None else np.zeros((3, 3))
    nonzero = bool(np.abs(inertia).max() > 0)
    if link.mass < 0:
        found.append(
            Finding(
                "error",
                subject,
                f"has a negative mass {link.mass:g} kg",
                "give it a positive <mass value>, or load with inertia='geometry'",
            )
        )
    elif link.mass == 0 and nonzero:
        found.append(
            Finding(
                "warning",
                subject,
                "is massless but has a non-zero inertia (an inconsistent body; other engines "
                "replace it by 1 kg)",
                "give it its mass, or zero its <inertia>",
            )
        )
    elif link.mass == 0 and moving:
        found.append(
            Finding(
                "warning",
                subject,
                "has zero mass and zero inertia",
                "give it an <inertial>, or load with inertia='geometry'",
            )
        )
    if nonzero:
        p = _principal(inertia)
        if p[0] < 0:
            found.append(
                Finding(
                    "warning",
                    subject,
                    f"inertia is not positive definite (principal moments {p[0]:.3g}, "
                    f"{p[1]:.3g}, {p[2]:.3g} kg m^2)",
                    "correct its <inertia>, or load with inertia='geometry'",
                )
            )
        elif p[0] + p[1] < p[2] * (1 - 1e-6):
            found.append(
                Finding(
                    "warning",
                    subject,
                    f"inertia breaks the triangle inequality ({p[0]:.3g} + {p[1]:.3g} < "
                    f"{p[2]:.3g} kg m^2): no rigid body has it",
                    "correct its <inertia>, or load with inertia='geometry'",
                )
            )
    return found


def link_reports(urdf: UrdfDescription, filled: dict[str, str]) -> list[LinkReport]:
    """One :class:`LinkReport` per link; ``filled``: links whose inertia came from geometry."""
    out = []
    for name, link in urdf.links.items():
        principal = None if link.inertia is None else _principal(link.inertia)
        source = "urdf" if link.mass is not None else "none"
        if name in filled:
            source = f"geometry: {filled[name]}"
        out.append(LinkReport(name, link.mass, principal, source))
    return out


def joint_findings(urdf: UrdfDescription, kept: set[str]) -> list[Finding]:
    """Notes and warnings about the joints that stay movable (``kept``)."""
    found = []
    for joint in urdf.joints.values():
        if joint.name not in kept:
            continue
        subject = f"joint {joint.name!r}"
        if joint.type == "continuous":
            found.append(Finding("note", subject, "is continuous: its configuration is (cos, sin)"))
        elif joint.type == "prismatic":
            found.append(Finding("note", subject, "is prismatic: its units are m, N, m/s"))
        if joint.type in ("revolute", "prismatic", "continuous") and not joint.has_limit:
            found.append(
                Finding(
                    "warning",
                    subject,
                    "has no <limit> with a positive effort and velocity: its torque is not "
                    "clipped and the trajectory's speed is not bounded on it",
                    'add <limit effort="..." velocity="..."/>',
                )
            )
    return found


def mass_matrix_findings(
    model: pin.Model,
    configurations: list[np.ndarray],
    joint_links: dict[str, list[str]],
    geometry: bool = False,
) -> list[Finding]:
    """Errors for the joints that move no mass: ``M(q)`` singular at some ``q``.

    ``joint_links``: joint name -> the links it moves (for the message); ``geometry``: the
    model was loaded with ``inertia="geometry"`` (so the fix does not suggest it).  A joint ``i``
    moves no mass when ``M_ii(q) <= 1e-12 max_j M_jj(q)``; an ``M`` that is singular with
    every ``M_ii`` positive (two joints that make the same motion) names the joints of the
    null vector.
    """
    names = [str(n) for n in list(model.names)[1:]]
    data = model.createData()
    dof_joint = []
    for j in range(1, model.njoints):
        dof_joint += [names[j - 1]] * model.joints[j].nv
    bad: dict[str, str] = {}
    for q in configurations:
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        diag = np.diag(m)
        scale = max(float(diag.max()), 1e-300)
        for i in np.flatnonzero(diag <= 1e-12 * scale):
            bad.setdefault(dof_joint[i], "moves no mass")
        if not bad:
            w, vecs = np.linalg.eigh(m)
            if not w[0] > 1e-12 * w[-1]:
                null = vecs[:, 0]
                for i in np.flatnonzero(np.abs(null) > 0.1):
                    bad.setdefault(dof_joint[i], "makes the same motion as another joint")
    found = []
    for joint, why in bad.items():
        links = joint_links.get(joint, [])
        moved = f" (it moves {', '.join(repr(x) for x in links)})" if links else ""
        estimate = (
            "give them collision or visual shapes that can be read (see the notes on those links)"
            if geometry
            else "load with inertia='geometry' (optionally density=... in kg/m^3) to estimate "
            "them from their shapes"
        )
        found.append(
            Finding(
                "error",
                f"joint {joint!r}",
                f"{why}{moved}: the inertia matrix M(q) is singular, so no controller gain "
                f"and no simulated plant can be computed",
                f"give those links <inertial> elements, or {estimate}, or lock the joint with "
                f"locked_joints=[{joint!r}, ...]",
            )
        )
    return found
