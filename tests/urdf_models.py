"""Synthetic URDFs for the stress tests of loading and control (written to ``tmp_path``).

Each builder returns the URDF text; :func:`write` saves it.  All lengths in m, masses in kg,
inertias in kg m^2 about the centre of mass.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Body:
    """A joint and the link it moves.

    Attributes:
        axis: joint axis in the parent link's frame (after ``origin``).
        origin: joint position in the parent link's frame.
        com: centre of mass in the link frame.
        inertia: ``(ixx, iyy, izz)`` or ``None`` for no ``<inertial>`` at all.
        box: a collision box ``(x, y, z)`` centred on ``com``, or ``None``.
    """

    name: str
    type: str = "revolute"
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    origin: tuple[float, float, float] = (0.0, 0.0, 0.1)
    mass: float = 1.0
    com: tuple[float, float, float] = (0.0, 0.0, 0.05)
    inertia: tuple[float, float, float] | None = (0.01, 0.01, 0.01)
    effort: float = 100.0
    velocity: float = 3.0
    lower: float = -2.8
    upper: float = 2.8
    box: tuple[float, float, float] | None = None
    mimic: str | None = None
    parent: str | None = None  # default: the previous body's link


def _v(x: tuple[float, ...]) -> str:
    return " ".join(f"{c:g}" for c in x)


def arm(name: str, bodies: list[Body], extra: str = "") -> str:
    """A fixed-base tree: ``world`` -> ``base`` (fixed) -> the bodies, each on the previous
    one's link unless it names its ``parent``."""
    out = [
        '<?xml version="1.0"?>',
        f'<robot name="{name}">',
        '  <link name="world"/>',
        '  <joint name="base_weld" type="fixed"><parent link="world"/><child link="base"/></joint>',
        '  <link name="base"><inertial><mass value="5"/>'
        '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>',
    ]
    previous = "base"
    for b in bodies:
        link = f"{b.name}_link"
        limit = (
            f'<limit lower="{b.lower:g}" upper="{b.upper:g}" effort="{b.effort:g}" '
            f'velocity="{b.velocity:g}"/>'
        )
        if b.type == "continuous":
            limit = f'<limit effort="{b.effort:g}" velocity="{b.velocity:g}"/>'
        mimic = f'<mimic joint="{b.mimic}" multiplier="1" offset="0"/>' if b.mimic else ""
        out.append(
            f'  <joint name="{b.name}" type="{b.type}"><parent link="{b.parent or previous}"/>'
            f'<child link="{link}"/><origin xyz="{_v(b.origin)}"/><axis xyz="{_v(b.axis)}"/>'
            f"{limit}{mimic}</joint>"
        )
        inertial = ""
        if b.inertia is not None:
            ixx, iyy, izz = b.inertia
            inertial = (
                f'<inertial><origin xyz="{_v(b.com)}"/><mass value="{b.mass:g}"/>'
                f'<inertia ixx="{ixx:g}" ixy="0" ixz="0" iyy="{iyy:g}" iyz="0" izz="{izz:g}"/>'
                "</inertial>"
            )
        shape = (
            f'<collision><origin xyz="{_v(b.com)}"/><geometry><box size="{_v(b.box)}"/>'
            "</geometry></collision>"
            if b.box
            else ""
        )
        out.append(f'  <link name="{link}">{inertial}{shape}</link>')
        previous = link
    out += [extra, "</robot>", ""]
    return "\n".join(out)


def write(path: Path, text: str) -> Path:
    """Save ``text`` at ``path`` and return the path."""
    path.write_text(text)
    return path


def continuous_chain(n: int, limits: bool = True) -> str:
    """``n`` continuous joints about ``x``, 0.5 m apart, link masses 1 then 2.16 kg 0.5 m out
    (the layout of a 5-joint pendulum chain that blew up RobustFEL's bound).  ``limits=False``
    leaves out the ``<limit>`` tags as that chain's URDF does (no torque clipping)."""
    bodies = [
        Body(
            f"joint{i}",
            "continuous",
            axis=(1.0, 0.0, 0.0),
            origin=(0.0, 0.5 if i else 0.0, 0.0),
            mass=2.16 if i else 1.0,
            com=(0.0, 0.5, 0.0),
            inertia=(0.0054, 0.0049, 0.0031) if i else (0.0049, 0.0049, 0.0022),
            effort=1e4 if limits else 0.0,
            velocity=10.0 if limits else 0.0,
        )
        for i in range(n)
    ]
    text = arm(f"chain{n}", bodies)
    return text if limits else text.replace('<limit effort="0" velocity="0"/>', "")


def six_dof(masses: tuple[float, ...], lengths: tuple[float, ...], name: str = "six") -> str:
    """A 6-DOF arm (yaw, pitch, pitch, pitch, yaw, pitch) with the given link masses and
    lengths; each link's inertia is that of a thin rod of its length."""
    axes = [(0, 0, 1), (0, 1, 0), (0, 1, 0), (0, 1, 0), (0, 0, 1), (0, 1, 0)]
    bodies = []
    for i, (m, length) in enumerate(zip(masses, lengths, strict=True)):
        rod = max(m * length * length / 12.0, 1e-12)
        offset = (0.0, 0.0, 0.1) if i == 0 else (0.0, 0.0, lengths[i - 1])
        bodies.append(
            Body(
                f"j{i + 1}",
                axis=tuple(float(a) for a in axes[i]),  # type: ignore[arg-type]
                origin=offset,
                mass=m,
                com=(0.0, 0.0, length / 2),
                inertia=(rod, rod, max(m * 1e-4, 1e-12)),
                effort=max(50.0, 3.0 * 9.81 * sum(masses[i:]) * sum(lengths[i:])),
                velocity=2.0,
            )
        )
    return arm(name, bodies)


def heavy_arm() -> str:
    """An industrial-size arm: 1.2 t of links, gravity torque about 1e4 N m on joint 2."""
    return six_dof((480.0, 400.0, 290.0, 96.0, 48.0, 16.0), (0.6, 1.2, 1.1, 0.3, 0.2, 0.1), "heavy")


def wide_inertia_arm() -> str:
    """A 6-DOF arm whose last link is 1e6 times lighter (``max M_ii / min M_ii`` ~ 1e6)."""
    return six_dof((20.0, 15.0, 10.0, 2.0, 0.5, 2e-5), (0.3, 0.5, 0.45, 0.12, 0.1, 0.05), "wide")


def pendulum() -> str:
    """A single revolute joint about ``y`` with a 1 kg mass 0.4 m below."""
    return arm(
        "pendulum",
        [Body("swing", axis=(0.0, 1.0, 0.0), com=(0.0, 0.0, -0.4), inertia=(0.01, 0.01, 1e-4))],
    )


def tip_pendulum() -> str:
    """A single revolute joint about world ``y`` at ``(0, 0, 0.1)`` with a 1 kg mass and a
    fixed ``tip`` frame 0.4 m below the axis, so the end effector moves:
    ``tip(q) = (-0.4 sin q, 0, 0.1 - 0.4 cos q)`` [m]."""
    tip = (
        '  <joint name="tip_weld" type="fixed"><parent link="swing_link"/>'
        '<child link="tip"/><origin xyz="0 0 -0.4"/></joint>\n  <link name="tip"/>'
    )
    body = Body("swing", axis=(0.0, 1.0, 0.0), com=(0.0, 0.0, -0.4))
    return arm("tip", [body], tip)


def mimic_gripper() -> str:
    """A 6-DOF arm with a palm and a two-finger gripper whose second finger mimics the first."""
    text = six_dof((4.0, 3.0, 2.0, 1.0, 0.6, 0.4), (0.3, 0.4, 0.35, 0.1, 0.1, 0.08), "gripper")
    fingers = "\n".join(
        [
            '  <joint name="palm_weld" type="fixed"><parent link="j6_link"/>'
            '<child link="palm"/><origin xyz="0 0 0.08"/></joint>',
            '  <link name="palm"><inertial><mass value="0.3"/><inertia ixx="1e-4" ixy="0" '
            'ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>',
            '  <joint name="tcp_weld" type="fixed"><parent link="palm"/><child link="tcp"/>'
            '<origin xyz="0 0 0.1"/></joint>',
            '  <link name="tcp"/>',
        ]
        + [
            f'  <joint name="{side}_finger_joint" type="prismatic"><parent link="palm"/>'
            f'<child link="{side}_finger"/><origin xyz="0 {y} 0.05"/><axis xyz="0 1 0"/>'
            f'<limit lower="0" upper="0.04" effort="20" velocity="0.2"/>{mimic}</joint>\n'
            f'  <link name="{side}_finger"><inertial><mass value="0.05"/><inertia ixx="1e-5" '
            f'ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>'
            for side, y, mimic in (
                ("left", "0.01", ""),
                ("right", "-0.01", '<mimic joint="left_finger_joint" multiplier="-1"/>'),
            )
        ]
    )
    return text.replace("</robot>", fingers + "\n</robot>")
