"""One self-contained HTML file that replays a run in Meshcat's viewer, offline.

:func:`export_html` draws the run into a :class:`~rfel_pin.viz.MeshcatScene` recorded by a
:class:`~rfel_pin.viz.RecordingWindow` (no server) and writes the recording as the page of
:func:`rfel_pin.viz.page.scene_html`, which plays from a ``file://`` path with no network.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._atomic import atomic_write
from ..exceptions import InvalidInput
from .page import scene_html
from .scene import (
    TRAIL_NODE,
    MeshcatScene,
    desired_path,
    desired_positions,
    frame_indices,
    has_cartesian_target,
)

#: The caption's line for a run without a Cartesian target (a joint-space trajectory).
JOINT_SPACE_NOTE = "joint-space trajectory: desired path = end effector under q_d"

if TYPE_CHECKING:
    from ..robot import Robot
    from ..simulation.result import SimulationResult


def _controller_name(meta: dict[str, Any]) -> str:
    ctrl = meta.get("controller")
    if isinstance(ctrl, dict):
        ctrl = ctrl.get("name") or ctrl.get("type")
    return str(ctrl) if ctrl else ""


def export_html(
    result: SimulationResult,
    robot: Robot,
    path: str | os.PathLike[str],
    fps: float = 30.0,
    *,
    title: str | None = None,
    loop: bool = True,
    controls: bool = True,
    collisions: bool = False,
    compress: bool = True,
) -> Path:
    """Write one self-contained HTML file that replays ``result`` in Meshcat's viewer.

    The page plays at once (real time, repeating when ``loop``), with meshcat's controls
    (play, pause, reset, time scrubber, speed).  It shows the arm's URDF meshes, the desired
    path, the actual trail (one polyline revealed as the run goes) and the desired point.
    A run on a joint-space trajectory (no Cartesian target: ``x_d`` is NaN) shows as desired
    path and point the end effector under ``q_d`` (forward kinematics), and its caption says so.
    The file is written to a temporary name and renamed, so it is never seen half written.

    Args:
        result: the run to replay.
        robot: the arm it ran on (for the meshes and kinematics).
        path: the ``.html`` file to write; its folder must exist.
        fps: frames per second of simulated time kept in the file [1/s]; the samples in
            between are dropped to keep the file small.
        title: page title; default robot and controller names.
        loop: repeat the animation forever (else play once).
        controls: open meshcat's control panel.
        collisions: embed the collision geometry too (hidden, larger file).
        compress: gzip the scene inside the file (see :func:`~rfel_pin.viz.page.scene_html`).

    Returns:
        The path written.

    Raises:
        InvalidInput: the result has no samples, does not match ``robot``, or the folder of
            ``path`` does not exist.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise InvalidInput(f"folder {str(path.parent)!r} of the HTML path does not exist")
    if result.n_samples == 0:
        raise InvalidInput("result has no samples to replay")
    if result.q.shape[1] != robot.nq:
        raise InvalidInput(
            f"result.q has {result.q.shape[1]} columns but robot {robot.name!r} has nq={robot.nq}"
        )
    idx = frame_indices(result.t, fps)
    times = result.t[idx] - result.t[0]
    scene = MeshcatScene(robot, collisions=collisions)
    points, closed = desired_path(result, robot=robot)
    if points.shape[0] >= 2:
        scene.set_desired_path(points, closed=closed)
    marker = desired_positions(result, robot, idx)  # (F, 3) [m]
    trail = np.asarray(result.x[idx], dtype=float)
    scene.set_trail(trail)
    scene.display(result.q[idx[0]])
    scene.set_marker(marker[0])
    scene.frame_run(result.q[idx], trail)
    scene.set_animation(scene.animation(result.q[idx], marker, times=times, fps=fps), loop=loop)
    controller = _controller_name(result.meta)
    name = " - ".join(s for s in (robot.name, controller) if s)
    caption = f"{name}\n" if name else ""
    if not has_cartesian_target(result):
        caption += f"{JOINT_SPACE_NOTE}\n"
    html = scene_html(
        scene.window,
        title=title if title is not None else f"{name} (rfel_pin replay)",
        caption=caption,
        trail_node=TRAIL_NODE,
        trail_times=times,
        t0=float(result.t[0]),
        controls=controls,
        compress=compress,
    )
    return atomic_write(path, html.encode("utf-8"))
