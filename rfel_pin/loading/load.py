"""Load robots: the repo's own URDFs, example-robot-data arms by short name, or any URDF path.

Nothing here touches the network.  Every load makes a :class:`~.audit.ModelAudit`
(``robot.audit()``): what makes control impossible raises one
:class:`~rfel_pin.exceptions.UncontrollableModel` listing every offending link or joint;
suspect physics warns once (:class:`~rfel_pin.exceptions.ModelWarning`).
"""

from __future__ import annotations

import os
import re
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import (
    FloatingBaseError,
    FrameNotFound,
    InvalidInput,
    JointNotFound,
    ModelWarning,
    RobotFileNotFound,
    RobotLoadError,
    UncontrollableModel,
    UnknownRobot,
)
from ..robot import Robot, _frame_index
from .audit import (
    Finding,
    ModelAudit,
    joint_findings,
    link_findings,
    link_reports,
    mass_matrix_findings,
)
from .inertia import fill_inertials
from .registry import _REGISTRY, list_robots, registry_urdf
from .resolve import build_model, package_dirs, resolve_uri
from .urdf_xml import UrdfDescription, read_urdf

#: Values of ``load_robot``'s ``inertia`` argument.
INERTIA_SOURCES = ("urdf", "geometry")

#: Joint names taken for a gripper or a hand (never on the arm's path by default).
GRIPPER_NAMES = re.compile(r"finger|gripper|jaw|claw|knuckle|thumb|hand_joint", re.IGNORECASE)

#: Frame names taken for a tool frame, preferred as the default end effector.
TOOL_NAMES = re.compile(r"tcp|tool|end_?effector|eef|ee_link|^ee$|flange|tip|grasp", re.IGNORECASE)


def load_robot(
    spec: str | os.PathLike[str],
    *,
    ee_frame: str | None = None,
    locked_joints: Iterable[str] | None = None,
    inertia: str = "urdf",
    density: float = 1000.0,
    package_dirs: Sequence[str | os.PathLike[str]] = (),
) -> Robot:
    """Load a fixed-base robot arm and audit it (``robot.audit()``).

    Args:
        spec: a name from :func:`list_robots` (``"twolink"``, ``"panda"``, ...) or the path of
            a URDF file.
        ee_frame: end-effector frame name; default: the tool frame of a known arm, or for a
            URDF path the tool-named (``tool0``, ``tcp``, ``ee_link``...) or else deepest frame
            at the end of the arm's single chain of joints, before any gripper (the audit says
            which and why).
        locked_joints: joints to lock at their neutral value.  Default: the registry's gripper
            joints, every mimic joint, and every joint not on the path from the base to the end
            effector (fingers, a second branch).  Pass ``[]`` to lock nothing.
        inertia: ``"urdf"`` (the file's ``<inertial>``) or ``"geometry"``: links whose
            inertial is missing, massless or not positive definite get the mass and inertia of
            their collision (else visual) shapes filled with ``density``.
        density: [kg/m^3] for ``inertia="geometry"`` (default 1000, water; aluminium 2700).
        package_dirs: folders holding ROS packages, searched first for ``package://`` meshes.

    Returns:
        The robot, named ``spec`` for a name from :func:`list_robots`, else after the URDF's
        ``<robot name="...">`` (the file's stem when that attribute is missing or empty).

    Raises:
        UnknownRobot: ``spec`` is neither a known name nor a path (lists the valid names).
        RobotFileNotFound: the URDF path does not exist.
        RobotLoadError: the URDF is malformed (with urdfdom's own reason and the known fix),
            or no single arm chain can be found.
        UncontrollableModel: the inertia matrix is singular (lists every joint and the fix).
        FloatingBaseError: the model has a floating base.
        MissingDependency: ``inertia="geometry"`` on a mesh shape without trimesh installed
            (the ``geometry`` extra).
        FrameNotFound / JointNotFound: ``ee_frame`` or a locked joint does not exist.
        InvalidInput: a bad argument type or value.
    """
    if ee_frame is not None and not isinstance(ee_frame, str):
        raise InvalidInput(f"ee_frame must be a frame name (a str); got {ee_frame!r}")
    if isinstance(locked_joints, (str, bytes)):
        raise InvalidInput(
            f"locked_joints must be a list of joint names; got the string {locked_joints!r} "
            f"(did you mean [{locked_joints!r}]?)"
        )
    if inertia not in INERTIA_SOURCES:
        raise InvalidInput(f"inertia must be one of {INERTIA_SOURCES}; got {inertia!r}")
    if not (isinstance(density, (int, float)) and np.isfinite(density) and density > 0):
        raise InvalidInput(f"density must be a positive number of kg/m^3; got {density!r}")
    if isinstance(package_dirs, (str, bytes, os.PathLike)):
        package_dirs = [package_dirs]
    registry_name, path, default_ee, registry_locked, source = _resolve(spec)
    urdf = read_urdf(path)
    name = registry_name or urdf.name
    dirs = package_dirs_for(path, package_dirs)
    audit = ModelAudit(robot=name, source=source, searched=[str(d) for d in dirs])

    def resolve(uri: str) -> Path | None:
        return resolve_uri(uri, path, dirs)

    xml, filled = (None, {}) if inertia == "urdf" else fill_inertials(urdf, density, resolve)
    for link, how in filled.items():
        audit.findings.append(Finding("note", f"link {link!r}", f"inertia {how}"))
    model = build_model(path, xml)
    _refuse_floating_base(model, path)
    _meshes(urdf, resolve, audit)
    visual = _geometry(model, path, pin.GeometryType.VISUAL, dirs)
    collision = _geometry(model, path, pin.GeometryType.COLLISION, dirs)

    if ee_frame is not None and not model.existFrame(ee_frame):
        raise FrameNotFound(ee_frame, [str(f.name) for f in model.frames])
    frame, ee_reason, off_path = _arm_path(model, urdf, ee_frame or default_ee)
    audit.ee_frame, audit.ee_reason = frame, ee_reason
    if locked_joints is not None:
        locked = {j: "locked by locked_joints=" for j in locked_joints}
    else:
        locked = {j: "gripper joint of the registry entry" for j in registry_locked}
        movable = {str(n) for n in list(model.names)[1:]}
        for joint in urdf.joints.values():
            if joint.mimic and joint.name in movable and joint.name not in locked:
                locked[joint.name] = (
                    f"mimics {joint.mimic[0]!r}: locked at neutral (else an independent "
                    f"joint); locked_joints=[] keeps it"
                )
        for off, why in off_path.items():
            locked.setdefault(off, f"{why}; locked_joints=[] keeps it")
    audit.locked = locked
    if locked:
        model, visual, collision = _lock(model, visual, collision, list(locked))
    if model.nv == 0:
        raise RobotLoadError(f"URDF {str(path)!r} has no movable joint left to control")
    audit.nq, audit.nv = int(model.nq), int(model.nv)
    _physics(model, urdf, filled, audit, geometry=inertia == "geometry")
    if audit.errors:
        raise UncontrollableModel(
            f"URDF {str(path)!r} cannot be controlled:\n"
            + "\n".join(f"  {f.subject}: {f.message}. Fix: {f.fix}" for f in audit.errors),
            audit.errors,
        )
    if audit.warnings:
        warnings.warn(
            ModelWarning(
                f"model audit of {name!r}: {audit.summary()}\n"
                + "\n".join(f"  {f}" for f in audit.warnings)
            ),
            stacklevel=2,
        )
    robot = Robot(model, visual, collision, ee_frame=frame, name=name, source=source)
    robot._audit = audit
    return robot


def package_dirs_for(urdf: Path, explicit: Sequence[str | os.PathLike[str]]) -> list[Path]:
    """The ``package://`` search folders (see :mod:`.resolve`)."""
    return package_dirs(urdf, explicit)


def _resolve(
    spec: str | os.PathLike[str],
) -> tuple[str | None, Path, str | None, tuple[str, ...], str]:
    """(registry name, or None for a path; URDF file, default ee frame, locked joints, source)."""
    if isinstance(spec, str) and spec in _REGISTRY:
        entry = _REGISTRY[spec]
        return entry.name, registry_urdf(entry), entry.ee_frame, entry.locked_joints, entry.source
    if not isinstance(spec, (str, os.PathLike)):
        raise UnknownRobot(spec, list_robots())
    text = os.fspath(spec)
    looks_like_path = text.endswith((".urdf", ".xml")) or os.sep in text or "/" in text
    if not looks_like_path:
        raise UnknownRobot(text, list_robots())
    path = Path(text).expanduser()
    if not path.is_file():
        raise RobotFileNotFound(f"URDF file {text!r} does not exist (or is not a file)")
    return None, path.resolve(), None, (), str(path.resolve())


def _refuse_floating_base(model: pin.Model, path: Path) -> None:
    for j in range(1, model.njoints):
        kind = model.joints[j].shortname()
        if kind in ("JointModelFreeFlyer", "JointModelPlanar", "JointModelSpherical") and (
            model.parents[j] == 0
        ):
            raise FloatingBaseError(
                f"URDF {str(path)!r} has a floating base (joint {model.names[j]!r} of type "
                f"{kind}); rfel_pin controls fixed-base arms: make that joint 'fixed' in the "
                f"URDF, or remove it so the root link is welded to the world"
            )


def _meshes(urdf: UrdfDescription, resolve: object, audit: ModelAudit) -> None:
    uris = sorted(
        {
            g.filename
            for link in urdf.links.values()
            for g in link.visuals + link.collisions
            if g.kind == "mesh" and g.filename
        }
    )
    for uri in uris:
        (audit.meshes_found if resolve(uri) is not None else audit.meshes_missing).append(uri)  # type: ignore[operator]
    if audit.meshes_missing:
        shown = ", ".join(audit.meshes_missing[:5]) + (
            ", ..." if len(audit.meshes_missing) > 5 else ""
        )
        audit.findings.append(
            Finding(
                "warning",
                "meshes",
                f"{len(audit.meshes_missing)} of {len(uris)} mesh files not found ({shown}); "
                f"searched {', '.join(audit.searched)}; the viewer draws nothing (dynamics "
                f"are unaffected)",
                "pass package_dirs=[folder holding the package], or set ROS_PACKAGE_PATH",
            )
        )


def _geometry(
    model: pin.Model, path: Path, kind: pin.GeometryType, dirs: Sequence[Path]
) -> pin.GeometryModel | None:
    try:
        return pin.buildGeomFromUrdf(model, str(path), kind, package_dirs=[str(d) for d in dirs])
    except Exception:  # meshes missing: reported by the audit; dynamics still work
        return None


def _arm_path(
    model: pin.Model, urdf: UrdfDescription, ee_frame: str | None
) -> tuple[str, str, dict[str, str]]:
    """The end-effector frame, why, and the joints off the path base -> end effector.

    Without ``ee_frame``: follow the tree from the base while one branch of (non-gripper)
    joints goes on; where it splits, take a branch at least two joints longer than every
    other, else stop (the split is a gripper or the arm ends there).
    """
    names = [str(n) for n in model.names]
    mimic = {
        j
        for j in range(1, model.njoints)
        if (names[j] in urdf.joints and urdf.joints[names[j]].mimic)
        or names[j] in urdf.mimic_leaders
    }
    gripper = mimic | {j for j in range(1, model.njoints) if GRIPPER_NAMES.search(names[j])}
    finger_robot = not set(range(1, model.njoints)) - gripper
    if finger_robot:  # its fingers are the arm
        gripper = mimic
    children: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        children[int(model.parents[j])].append(j)

    def depth(j: int) -> int:
        return 1 + max((depth(c) for c in children[j] if c not in gripper), default=0)

    if ee_frame is not None:
        end = int(model.frames[_frame_index(model, ee_frame)].parentJoint)
        reason = "given"
    else:
        end, reason = 0, ""
        while True:
            branches = sorted(
                ((depth(c), c) for c in children[end] if c not in gripper), reverse=True
            )
            if not branches:
                break
            if len(branches) == 1 or branches[0][0] >= branches[1][0] + 2:
                end = branches[0][1]
                continue
            if end == 0:  # several comparable chains from the base: a tree, kept whole
                split = ", ".join(names[c] for _, c in branches)
                end = max(j for j in range(1, model.njoints) if j not in gripper)
                reason = (
                    f"the tree splits at its base into {len(branches)} chains ({split}), all "
                    f"kept, the last joint's chain taken; pass ee_frame= to control one "
                    f"chain (the others are then locked)"
                )
            else:
                reason = f"the chain splits after joint {names[end]!r} (a gripper or fingers)"
            break
        if end == 0:
            raise RobotLoadError("the URDF has no movable joint outside its gripper")
    path = set()
    j = end
    while j:
        path.add(j)
        j = int(model.parents[j])
    if reason.startswith("the tree splits at its base"):
        path = set(range(1, model.njoints)) - gripper
    off = {
        names[j]: (
            "a gripper or finger joint, not on the path to the end effector"
            if j in gripper
            else "not on the path from the base to the end effector"
        )
        for j in range(1, model.njoints)
        if j not in path
    }
    if ee_frame is not None:
        return ee_frame, "given by ee_frame=", off
    frames = [i for i, f in enumerate(model.frames) if f.parentJoint == end]

    def frame_depth(i: int) -> int:
        d = 0
        while model.frames[i].parentFrame != i and d < 1000 and i != 0:
            i, d = int(model.frames[i].parentFrame), d + 1
        return d

    # frames of a fixed gripper (fingertips) are not the tool, unless nothing else is there
    own_body = [
        i
        for i in frames
        if model.frames[i].type == pin.FrameType.BODY
        and model.frames[model.frames[i].parentFrame].type == pin.FrameType.JOINT
    ]
    if not finger_robot:
        frames = [
            i
            for i in frames
            if i in own_body or not GRIPPER_NAMES.search(str(model.frames[i].name))
        ] or frames
    tools = [i for i in frames if TOOL_NAMES.search(str(model.frames[i].name))]
    pool = tools or [i for i in frames if model.frames[i].type == pin.FrameType.BODY] or frames
    best = max(pool, key=lambda i: (frame_depth(i), i))
    name = str(model.frames[best].name)
    why = "a tool-named frame" if tools else "the deepest body"
    chain = f"{len(path)} joint{'s' if len(path) != 1 else ''} from the base"
    if reason:
        chain += f"; {reason}"
    return name, f"{why} at the end of the arm's chain ({chain})", off


def _lock(
    model: pin.Model,
    visual: pin.GeometryModel | None,
    collision: pin.GeometryModel | None,
    joints: Sequence[str],
) -> tuple[pin.Model, pin.GeometryModel | None, pin.GeometryModel | None]:
    names = [str(n) for n in list(model.names)[1:]]
    ids = []
    for joint in joints:
        if joint not in names:
            raise JointNotFound(joint, names)
        ids.append(int(model.getJointId(joint)))
    q_ref = pin.neutral(model)
    geoms = [g for g in (visual, collision) if g is not None]
    # Pinocchio cannot reduce a joint whose frame shares its name with another frame (a joint
    # and a link both called "gripper"): rename such joint frames for the reduction, then back
    renamed = _rename_joint_frames(model, "~joint")
    try:
        if geoms:
            reduced, reduced_geoms = pin.buildReducedModel(model, geoms, ids, q_ref)
            it = iter(reduced_geoms)
            out = (
                reduced,
                next(it) if visual is not None else None,
                next(it) if collision is not None else None,
            )
        else:
            out = (pin.buildReducedModel(model, ids, q_ref), None, None)
    except Exception as exc:  # Pinocchio's ValueError/RuntimeError with C++ text
        raise RobotLoadError(
            f"could not lock the joints {', '.join(joints)}: Pinocchio refused ({exc}); pass "
            f"locked_joints=[] to keep them, or another list"
        ) from exc
    for model_ in (model, out[0]):  # the locked joints' frames get their names back
        for i, f in enumerate(model_.frames):
            if str(f.name) in renamed:
                f.name = renamed[str(f.name)]
                model_.frames[i] = f
        for j, name in enumerate(model_.names):
            if str(name) in renamed:
                model_.names[j] = renamed[str(name)]
    return out


def _rename_joint_frames(model: pin.Model, suffix: str) -> dict[str, str]:
    """Rename, in place, the joints (and their frames) whose name another frame also has;
    returns new name -> old name."""
    names = [str(f.name) for f in model.frames]
    renamed = {}
    for i, f in enumerate(model.frames):
        if f.type == pin.FrameType.JOINT and names.count(str(f.name)) > 1:
            renamed[f"{f.name}{suffix}"] = str(f.name)
            model.names[f.parentJoint] = f"{f.name}{suffix}"
            f.name = f"{f.name}{suffix}"
            model.frames[i] = f
    return renamed


def _physics(
    model: pin.Model,
    urdf: UrdfDescription,
    filled: dict[str, str],
    audit: ModelAudit,
    *,
    geometry: bool,
) -> None:
    """Link, joint and inertia-matrix findings of the (reduced) model (``geometry``: loaded
    with ``inertia="geometry"``)."""
    kept = {str(n) for n in list(model.names)[1:]}
    massless_bodies = {
        str(f.name)
        for f in model.frames
        if f.type == pin.FrameType.BODY
        and f.parentJoint > 0
        and model.inertias[f.parentJoint].mass <= 0
    }
    for name, link in urdf.links.items():
        if name in filled:  # reported as a note; its geometric inertia is consistent
            continue
        parent = urdf.parent_joint(name)
        moving = parent is not None and parent.name in kept and name in massless_bodies
        audit.findings += link_findings(link, moving)
    audit.links = link_reports(urdf, filled)
    audit.findings += joint_findings(urdf, kept)
    joint_links = {
        str(model.names[f.parentJoint]): [str(f.name)]
        for f in model.frames
        if f.type == pin.FrameType.BODY and f.parentJoint > 0
    }
    rng = np.random.default_rng(0)  # seeded: the same audit on every load
    qs = [pin.neutral(model)]
    qs += [pin.integrate(model, qs[0], rng.uniform(-np.pi, np.pi, model.nv)) for _ in range(3)]
    audit.findings += mass_matrix_findings(model, qs, joint_links, geometry)
    audit.findings.append(Finding("note", "end effector", f"{audit.ee_frame!r}: {audit.ee_reason}"))
    for joint, why in audit.locked.items():
        audit.findings.append(Finding("note", f"joint {joint!r}", f"locked: {why}"))
