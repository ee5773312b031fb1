"""Load robots: the repo's own URDFs, example-robot-data arms by short name, or any URDF path.

Nothing here touches the network.  ``package://`` mesh URIs resolve against the installed
example-robot-data share folder and the URDF's own folder.
"""

from __future__ import annotations

import contextlib
import importlib.metadata
import os
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import pinocchio as pin

from .exceptions import (
    FloatingBaseError,
    InvalidInput,
    JointNotFound,
    RobotFileNotFound,
    RobotLoadError,
    UnknownRobot,
)
from .robot import Robot


@dataclass(frozen=True)
class RobotSpec:
    """A named robot of the registry.

    Attributes:
        name: short name accepted by :func:`load_robot`.
        urdf: path of the URDF relative to its source folder.
        source: ``"rfel_pin"`` (the repo's ``robots/``) or ``"example-robot-data"``.
        ee_frame: default end-effector (tool) frame.
        locked_joints: joints locked at their neutral value by default (grippers, fingers).
        description: one line for ``rfel-pin robots``.
    """

    name: str
    urdf: str
    source: str
    ee_frame: str
    locked_joints: tuple[str, ...] = ()
    description: str = ""


_ERD = "example-robot-data"
_REGISTRY: dict[str, RobotSpec] = {
    s.name: s
    for s in (
        RobotSpec(
            "twolink", "twolink.urdf", "rfel_pin", "tip", (), "the paper's planar two-link arm"
        ),
        RobotSpec("threelink", "threelink.urdf", "rfel_pin", "tip", (), "planar three-link arm"),
        RobotSpec(
            "ur3", "ur_description/urdf/ur3_robot.urdf", _ERD, "tool0", (), "Universal Robots UR3"
        ),
        RobotSpec(
            "ur5", "ur_description/urdf/ur5_robot.urdf", _ERD, "tool0", (), "Universal Robots UR5"
        ),
        RobotSpec(
            "ur10",
            "ur_description/urdf/ur10_robot.urdf",
            _ERD,
            "tool0",
            (),
            "Universal Robots UR10",
        ),
        RobotSpec(
            "panda",
            "panda_description/urdf/panda.urdf",
            _ERD,
            "panda_hand_tcp",
            ("panda_finger_joint1", "panda_finger_joint2"),
            "Franka Emika Panda, fingers locked",
        ),
        RobotSpec(
            "kinova",
            "kinova_description/robots/kinova.urdf",
            _ERD,
            "j2s6s200_end_effector",
            (),
            "Kinova Jaco 2 (6 DOF, three continuous joints)",
        ),
        RobotSpec(
            "xarm7", "xarm_description/urdf/xarm7.urdf", _ERD, "link_eef", (), "UFactory xArm 7"
        ),
        RobotSpec(
            "z1",
            "z1_description/urdf/z1.urdf",
            _ERD,
            "gripperStator",
            ("jointGripper",),
            "Unitree Z1, gripper locked",
        ),
        RobotSpec(
            "so101",
            "so_arm_description/urdf/so101.urdf",
            _ERD,
            "gripper_frame_link",
            ("gripper",),
            "SO-101 arm, gripper locked",
        ),
    )
}


def list_robots() -> list[str]:
    """Names accepted by :func:`load_robot`, the repo's robots first."""
    return list(_REGISTRY)


def robot_spec(name: str) -> RobotSpec:
    """The registry entry of ``name``; raises :class:`UnknownRobot` listing the valid names."""
    if name not in _REGISTRY:
        raise UnknownRobot(name, list_robots())
    return _REGISTRY[name]


def repo_robots_dir() -> Path:
    """Folder of the repo's own URDFs (``robots/`` in a checkout, bundled in a wheel)."""
    here = Path(__file__).resolve().parent
    for candidate in (here.parent / "robots", here / "_robots"):
        if (candidate / "twolink.urdf").is_file():
            return candidate
    raise RobotFileNotFound(
        f"the rfel_pin robots folder was not found next to {here}; reinstall rfel-pin"
    )


def example_robot_data_dir() -> Path:
    """The installed ``share/example-robot-data`` folder (holding ``robots/``).

    Looks in the ``example-robot-data`` distribution's files, then the ``cmeel.prefix`` of
    every ``sys.path`` entry, then ``AMENT_PREFIX_PATH`` / ``ROS_PACKAGE_PATH``.

    Raises:
        RobotFileNotFound: if example-robot-data is not installed.
    """
    candidates: list[Path] = []
    try:
        dist = importlib.metadata.distribution(_ERD)
        candidates.append(Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data"))))
    except importlib.metadata.PackageNotFoundError:
        pass
    candidates += [Path(p) / "cmeel.prefix/share/example-robot-data" for p in sys.path if p]
    for var in ("AMENT_PREFIX_PATH", "ROS_PACKAGE_PATH"):
        for p in os.environ.get(var, "").split(os.pathsep):
            if p:
                candidates += [Path(p) / "share/example-robot-data", Path(p) / _ERD]
    for c in candidates:
        if (c / "robots").is_dir():
            return c
    raise RobotFileNotFound(
        "example-robot-data is not installed (needed for its arms); "
        "install it with: pip install example-robot-data"
    )


def _package_dirs(urdf: Path) -> list[str]:
    dirs = [str(urdf.parent), str(urdf.parent.parent)]
    with contextlib.suppress(RobotFileNotFound):  # only its own arms need example-robot-data
        dirs.append(str(example_robot_data_dir().parent))
    return dirs


def load_robot(
    spec: str | os.PathLike[str],
    *,
    ee_frame: str | None = None,
    locked_joints: Iterable[str] | None = None,
) -> Robot:
    """Load a fixed-base robot arm.

    Args:
        spec: a name from :func:`list_robots` (``"twolink"``, ``"panda"``, ...) or the path of
            a URDF file.
        ee_frame: end-effector frame name; defaults to the tool frame of a known arm, or for
            a URDF path to the last frame of the kinematic tree.
        locked_joints: joints to lock at their neutral value; defaults to the gripper and
            finger joints of a known arm (none for a path).  Pass ``[]`` to lock nothing.

    Raises:
        UnknownRobot: ``spec`` is neither a known name nor a path (lists the valid names).
        RobotFileNotFound: the URDF path does not exist.
        RobotLoadError: the URDF is malformed.
        FloatingBaseError: the model has a floating base.
        FrameNotFound / JointNotFound: ``ee_frame`` or a locked joint does not exist.
        InvalidInput: ``ee_frame`` is not a string, or ``locked_joints`` is a single string.
    """
    if ee_frame is not None and not isinstance(ee_frame, str):
        raise InvalidInput(f"ee_frame must be a frame name (a str); got {ee_frame!r}")
    if isinstance(locked_joints, (str, bytes)):
        raise InvalidInput(
            f"locked_joints must be a list of joint names; got the string {locked_joints!r} "
            f"(did you mean [{locked_joints!r}]?)"
        )
    name, path, default_ee, default_locked, source = _resolve(spec)
    try:
        model = pin.buildModelFromUrdf(str(path))
    except Exception as exc:  # Pinocchio raises ValueError/RuntimeError with C++ text
        raise RobotLoadError(f"could not parse URDF {str(path)!r}: {exc}") from exc
    _refuse_floating_base(model, path)
    package_dirs = _package_dirs(path)
    visual = _geometry(model, path, pin.GeometryType.VISUAL, package_dirs)
    collision = _geometry(model, path, pin.GeometryType.COLLISION, package_dirs)

    locked = list(default_locked if locked_joints is None else locked_joints)
    if locked:
        model, visual, collision = _lock(model, visual, collision, locked)
    if model.nv == 0:
        raise RobotLoadError(f"URDF {str(path)!r} has no movable joint left to control")
    frame = ee_frame if ee_frame is not None else default_ee or _last_frame(model)
    return Robot(model, visual, collision, ee_frame=frame, name=name, source=source)


def _resolve(spec: str | os.PathLike[str]) -> tuple[str, Path, str | None, tuple[str, ...], str]:
    if isinstance(spec, str) and spec in _REGISTRY:
        entry = _REGISTRY[spec]
        folder = (
            repo_robots_dir() if entry.source == "rfel_pin" else example_robot_data_dir() / "robots"
        )
        return entry.name, folder / entry.urdf, entry.ee_frame, entry.locked_joints, entry.source
    if not isinstance(spec, (str, os.PathLike)):
        raise UnknownRobot(spec, list_robots())
    text = os.fspath(spec)
    looks_like_path = text.endswith((".urdf", ".xml")) or os.sep in text or "/" in text
    if not looks_like_path:
        raise UnknownRobot(text, list_robots())
    path = Path(text).expanduser()
    if not path.is_file():
        raise RobotFileNotFound(f"URDF file {text!r} does not exist (or is not a file)")
    return path.stem, path.resolve(), None, (), str(path.resolve())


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


def _geometry(
    model: pin.Model, path: Path, kind: pin.GeometryType, package_dirs: Sequence[str]
) -> pin.GeometryModel | None:
    try:
        return pin.buildGeomFromUrdf(model, str(path), kind, package_dirs=list(package_dirs))
    except Exception:  # meshes missing: dynamics still work, the viewer draws nothing
        return None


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
    if geoms:
        reduced, reduced_geoms = pin.buildReducedModel(model, geoms, ids, q_ref)
        it = iter(reduced_geoms)
        return (
            reduced,
            next(it) if visual is not None else None,
            next(it) if collision is not None else None,
        )
    return pin.buildReducedModel(model, ids, q_ref), None, None


def _last_frame(model: pin.Model) -> str:
    """The deepest frame attached to the last joint: a user's natural tool frame."""
    last = model.njoints - 1
    frames = [f for f in model.frames if f.parentJoint == last]
    return str(frames[-1].name) if frames else str(model.frames[-1].name)
