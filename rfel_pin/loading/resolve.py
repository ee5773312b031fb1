"""Where a URDF's ``package://`` meshes are, and why a URDF does not parse.

``package://PKG/REL`` resolves as in ROS: ``DIR/PKG/REL`` for the first folder ``DIR`` (a
folder *holding* packages) of, in order,

1. the ``package_dirs`` given to :func:`~rfel_pin.load_robot`;
2. each ``ROS_PACKAGE_PATH`` entry (ROS 1: a package, or a folder of packages);
3. ``PREFIX/share`` for each ``AMENT_PREFIX_PATH`` entry (ROS 2 install spaces);
4. the folders around the URDF: the folder above the package that holds it (the first
   ancestor with a ``package.xml``, or ``share/PKG/urdf/x.urdf``'s ``share``), the URDF's own
   folder and its parent;
5. example-robot-data's share folder (its arms).
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

import pinocchio as pin

from ..exceptions import RobotFileNotFound, RobotLoadError
from .registry import example_robot_data_dir


def package_dirs(urdf: Path, explicit: Sequence[str | os.PathLike[str]] = ()) -> list[Path]:
    """The folders searched for ``package://`` URIs, in the order of the module docstring."""
    dirs: list[Path] = [Path(d).expanduser() for d in explicit]
    for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if entry:
            dirs += [Path(entry), Path(entry).parent]  # a package itself, or a folder of them
    for entry in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if entry:
            dirs.append(Path(entry) / "share")
    for ancestor in urdf.parents:
        if (ancestor / "package.xml").is_file():
            dirs.append(ancestor.parent)
            break
    if urdf.parent.parent.parent.name == "share":  # share/PKG/urdf/x.urdf
        dirs.append(urdf.parent.parent.parent)
    dirs += [urdf.parent, urdf.parent.parent]
    with contextlib.suppress(RobotFileNotFound):  # only its own arms need example-robot-data
        dirs.append(example_robot_data_dir().parent)
    unique: list[Path] = []
    for d in dirs:
        if d not in unique:
            unique.append(d)
    return unique


def resolve_uri(uri: str, urdf: Path, dirs: Sequence[Path]) -> Path | None:
    """The local file of a mesh URI (``package://``, ``file://``, relative or absolute)."""
    if uri.startswith("package://"):
        rel = uri[len("package://") :]
        for d in dirs:
            candidate = d / rel
            if candidate.is_file():
                return candidate
        return None
    if uri.startswith("file://"):
        uri = uri[len("file://") :]
    path = Path(uri)
    if not path.is_absolute():
        path = urdf.parent / path
    return path if path.is_file() else None


@contextlib.contextmanager
def _captured_stderr() -> Iterator[list[str]]:
    """Collect what C++ code (urdfdom's console_bridge) writes to file descriptor 2."""
    out: list[str] = []
    sys.stderr.flush()
    with tempfile.TemporaryFile() as tmp:
        saved = os.dup(2)
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode(errors="replace"))


#: (pattern of urdfdom's or Pinocchio's message, the fix to suggest)
KNOWN_FIXES: tuple[tuple[str, str], ...] = (
    (
        r"parent link \[(?P<link>[^\]]+)\] of joint \[[^\]]+\] not found",
        'add <link name="{link}"/> to the URDF (the parent link must be declared)',
    ),
    (
        r"child link \[(?P<link>[^\]]+)\] of joint \[[^\]]+\] not found",
        'declare the link "{link}" or remove the joint that refers to it',
    ),
    (
        r"[Tt]wo root links found|multiple root",
        "join the separate trees with a fixed joint, or delete the stray links",
    ),
    (r"[Nn]o link elements found", "a URDF needs at least one <link>"),
    (r"[Nn]o name given for the robot", 'give the <robot> element a name="..." attribute'),
    (r"xacro", "expand the xacro macros first: xacro arm.urdf.xacro > arm.urdf"),
)


def parse_reason(text: str) -> tuple[str, str]:
    """(urdfdom's own reason, the known fix or ``""``) from the text it printed."""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    lines = [ln.removeprefix("Error:").strip() for ln in lines if not ln.startswith("at line")]
    reason = " ".join(lines).rstrip(".")
    for pattern, fix in KNOWN_FIXES:
        match = re.search(pattern, reason)
        if match:
            return reason, fix.format(**match.groupdict())
    return reason, ""


def build_model(urdf: Path, xml: str | None = None) -> pin.Model:
    """``pin.buildModelFromUrdf`` (or ``FromXML`` for ``xml``), failing with urdfdom's reason.

    Raises:
        RobotLoadError: naming urdfdom's own reason and the known fix, if any.
    """
    with _captured_stderr() as printed:
        try:
            model = (
                pin.buildModelFromXML(xml) if xml is not None else pin.buildModelFromUrdf(str(urdf))
            )
            error: Exception | None = None
        except Exception as exc:  # Pinocchio raises ValueError/RuntimeError with C++ text
            error = exc
    if error is None:
        return model
    reason, fix = parse_reason(printed[0] if printed else "")
    if not fix and "xacro" in urdf.read_text(errors="replace")[:100000]:
        _, fix = parse_reason("xacro")
    message = f"could not parse URDF {str(urdf)!r}: {reason or error}"
    if fix:
        message += f". Fix: {fix}"
    raise RobotLoadError(message) from error
