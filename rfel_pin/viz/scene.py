"""The Meshcat scene of a run: the arm's URDF meshes, the desired circle, the trail, a marker.

The scene lives under meshcat's root ``/meshcat``:

=====================  ==================================================================
``robot/visuals/...``  the arm, placed by Pinocchio's ``MeshcatVisualizer``
``task/desired``       the desired path: one closed polyline (``meshcat.geometry.Line``)
``task/trail``         the actual end-effector path: one polyline whose geometry is replaced
``task/marker``        a sphere at the desired point
=====================  ==================================================================

A :class:`MeshcatScene` draws into any ``meshcat.Visualizer``: one connected to a
meshcat-server (:func:`~rfel_pin.viz.connect`) for the live view, or one whose window is a
:class:`~rfel_pin.viz.RecordingWindow`, which keeps the scene in memory (exactly as a server
would) so that :func:`rfel_pin.viz.export_html` can write it to a file without any server.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .._validation import FloatArray
from ..exceptions import InvalidInput
from ._meshcat import MeshcatVisualizer, meshcat, mg, mtf
from .camera import camera_pose, plane_normal
from .windows import RecordingWindow

if TYPE_CHECKING:
    from ..robot import Robot
    from ..simulation.result import SimulationResult

#: Node of the arm, under meshcat's root.
ROBOT_NODE = "robot"
#: Nodes of the task drawings, under meshcat's root.
DESIRED_NODE = "task/desired"
TRAIL_NODE = "task/trail"
MARKER_NODE = "task/marker"

#: Background gradient, top and bottom (RGB in 0-1, as the viewer's ``/Background`` takes).
BACKGROUND_TOP = (0.99, 0.99, 0.99)
BACKGROUND_BOTTOM = (0.78, 0.81, 0.86)
DESIRED_COLOR = 0x1F9D55
TRAIL_COLOR = 0xD62728
MARKER_COLOR = 0x1F9D55


# ---------------------------------------------------------------------- sampling helpers
def frame_indices(t: FloatArray, fps: float) -> np.ndarray:
    """Indices of the samples to show at ``fps`` frames per simulated second.

    Picks the first sample at or after each frame time ``t[0] + i / fps``, so a 1 kHz record
    of 10 s gives 301 frames at 30 fps; the last sample is always included.

    Args:
        t: sample times [s], non-decreasing.
        fps: frames per second of simulated time [1/s].
    """
    t = np.asarray(t, dtype=float)
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and fps > 0):
        raise InvalidInput(f"fps must be a positive number of frames per second; got {fps!r}")
    n = t.shape[0]
    if n == 0:
        return np.zeros(0, dtype=int)
    count = int(math.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
    times = t[0] + np.arange(count) / fps
    idx = np.clip(np.searchsorted(t, times - 1e-9), 0, n - 1)
    idx = np.unique(idx)
    if (t[-1] - t[idx[-1]]) * fps > 0.5:
        idx = np.append(idx, n - 1)
    return idx


def end_effector_positions(robot: Robot, q: Any) -> FloatArray:
    """The end effector's position [m] at each configuration of ``q`` (shape ``(F, nq)``):
    forward kinematics, shape ``(F, 3)``."""
    q = np.asarray(q, dtype=float).reshape(-1, robot.nq)
    return np.array([robot.ee_position(row) for row in q], dtype=float).reshape(-1, 3)


def has_cartesian_target(result: SimulationResult) -> bool:
    """Whether the run's trajectory gave a Cartesian target: ``x_d`` finite at every sample
    (a joint-space trajectory, e.g. :class:`~rfel_pin.trajectories.JointTrajectory`, records
    NaN)."""
    return bool(np.isfinite(np.asarray(result.x_d, dtype=float)).all())


def desired_positions(
    result: SimulationResult, robot: Robot | None = None, index: Any = None
) -> FloatArray:
    """The desired end-effector positions [m] of the samples ``index`` (default all),
    shape ``(F, 3)``.

    These are the recorded ``x_d``.  Where the trajectory gave no Cartesian target (``x_d``
    NaN: a joint-space trajectory) they are the end effector's positions under the desired
    configurations ``q_d`` (forward kinematics) when ``robot`` is given; without ``robot``
    such rows are left out.
    """
    rows = np.arange(result.n_samples) if index is None else np.asarray(index, dtype=int)
    x_d = np.array(result.x_d, dtype=float)[rows].reshape(-1, 3)
    missing = ~np.isfinite(x_d).all(axis=1)
    if not missing.any():
        return x_d
    if robot is None:
        return x_d[~missing]
    x_d[missing] = end_effector_positions(robot, np.asarray(result.q_d)[rows[missing]])
    return x_d


def desired_path(
    result: SimulationResult, max_points: int = 400, robot: Robot | None = None
) -> tuple[FloatArray, bool]:
    """The desired end-effector path of a run, as points [m] and whether it is closed.

    With a known trajectory period (``result.meta["period"]``) covered by the run, this is
    the path over the last period (the circle, closed); otherwise over the whole run
    (open).  The points are :func:`desired_positions`: on a joint-space trajectory, the end
    effector's path under ``q_d`` when ``robot`` is given, else none (shape ``(0, 3)``).
    """
    period = result.period
    closed = bool(period and result.duration >= period - 1e-9)
    rows = np.arange(result.n_samples)
    if closed and period:
        rows = rows[result.window(period)]
    if rows.shape[0] > max_points:
        rows = rows[np.linspace(0, rows.shape[0] - 1, max_points).round().astype(int)]
    return desired_positions(result, robot, rows), closed


# ---------------------------------------------------------------------- the scene
class MeshcatScene:
    """The arm, the desired path, the actual trail and a target marker in one viewer.

    Args:
        robot: the arm; its ``visual_model`` meshes are drawn through Pinocchio's
            ``MeshcatVisualizer`` (from ``robot.model``, ``robot.visual_model`` and, with
            ``collisions=True``, ``robot.collision_model``).  Without visual geometry, a
            sphere marks each joint.
        viewer: a ``meshcat.Visualizer`` (see :func:`connect`); ``None`` records the scene
            offline in a :class:`RecordingWindow` (for HTML export).
        collisions: also load the collision geometry (hidden; toggle it in the viewer).
        marker_radius: radius of the desired-point sphere [m]; ``None`` scales it to the
            desired path (10 % of its radius, within 5-40 mm).
    """

    def __init__(
        self,
        robot: Robot,
        viewer: meshcat.Visualizer | None = None,
        *,
        collisions: bool = False,
        marker_radius: float | None = None,
    ) -> None:
        self.robot = robot
        self.viewer = viewer if viewer is not None else meshcat.Visualizer(window=RecordingWindow())
        self.marker_radius = marker_radius
        self._has_visuals = robot.visual_model is not None and robot.visual_model.ngeoms > 0
        # an empty model rather than None: Pinocchio's visualizer updates visuals it lacks
        self._viz = MeshcatVisualizer(
            robot.model,
            robot.collision_model if collisions else None,
            robot.visual_model if self._has_visuals else pin.GeometryModel(),
        )
        self._viz.initViewer(viewer=self.viewer)
        self._viz.loadViewerModel(rootNodeName=ROBOT_NODE)
        # a light background: the 1-pixel lines of the paths stand out against it
        self.viewer["/Background"].set_property("top_color", list(BACKGROUND_TOP))
        self.viewer["/Background"].set_property("bottom_color", list(BACKGROUND_BOTTOM))
        if not self._has_visuals:
            self._load_joint_spheres()
        self._desired: FloatArray | None = None
        self._marker_loaded = False
        #: World point the camera looks at [m] (see :meth:`set_camera`).
        self.camera_target = np.zeros(3)

    @property
    def window(self) -> Any:
        """The viewer's window (a server connection or a :class:`RecordingWindow`)."""
        return self.viewer.window

    # ------------------------------------------------------------------ robot
    def _load_joint_spheres(self) -> None:
        material = mg.MeshPhongMaterial(color=0x4C72B0)
        for j in range(1, self.robot.model.njoints):
            self.viewer[f"{ROBOT_NODE}/joints/{j}"].set_object(mg.Sphere(0.03), material)
        self.viewer[f"{ROBOT_NODE}/joints/ee"].set_object(mg.Sphere(0.02), material)

    def _joint_transforms(self, viewer: Any) -> None:
        data = self._viz.data
        pin.updateFramePlacements(self.robot.model, data)
        for j in range(1, self.robot.model.njoints):
            viewer[f"{ROBOT_NODE}/joints/{j}"].set_transform(data.oMi[j].homogeneous)
        ee = data.oMf[self.robot.ee_frame_id].homogeneous
        viewer[f"{ROBOT_NODE}/joints/ee"].set_transform(ee)

    def display(self, q: Any) -> None:
        """Place the arm at configuration ``q`` (shape ``(nq,)``)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.robot.nq,):
            raise InvalidInput(f"q must have shape ({self.robot.nq},); got shape {q.shape}")
        self._viz.display(q)
        if not self._has_visuals:
            self._joint_transforms(self.viewer)

    def robot_points(self, q: Any) -> FloatArray:
        """Joint origins, end-effector and visual geometry origins at ``q`` [m], ``(K, 3)``."""
        model, data = self.robot.model, self._viz.data
        pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
        pin.updateFramePlacements(model, data)
        pts = [data.oMi[j].translation for j in range(model.njoints)]
        pts.append(data.oMf[self.robot.ee_frame_id].translation)
        if self._has_visuals:
            pin.updateGeometryPlacements(model, data, self._viz.visual_model, self._viz.visual_data)
            pts += [m.translation for m in self._viz.visual_data.oMg]
        return np.array(pts, dtype=float)

    def set_robot_visible(self, visible: bool) -> None:
        """Show or hide the whole arm."""
        self.viewer[ROBOT_NODE].set_property("visible", bool(visible))

    # ------------------------------------------------------------------ task
    def set_desired_path(self, points: Any, *, closed: bool = True) -> None:
        """Draw the desired path as one polyline (closed: back to its first point).

        Args:
            points: path points in the world [m], shape ``(M, 3)``, ``M >= 2``.
            closed: join the last point to the first (a circle).
        """
        pts = _points("desired path", points)
        self._desired = pts
        if closed and np.linalg.norm(pts[-1] - pts[0]) > 1e-12:
            pts = np.vstack([pts, pts[:1]])
        self.viewer[DESIRED_NODE].set_object(_line(pts, DESIRED_COLOR))

    def set_trail(self, points: Any) -> None:
        """Replace the actual end-effector trail by one polyline through ``points`` [m].

        The whole geometry is sent again (one message), so the trail is a single line, not
        a pile of segments.  Fewer than two points clear it.
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        if pts.shape[0] < 2:
            self.viewer[TRAIL_NODE].delete()
            return
        self.viewer[TRAIL_NODE].set_object(_line(pts, TRAIL_COLOR))

    def set_marker(self, position: Any) -> None:
        """Move the desired-point sphere to ``position`` [m] (shape ``(3,)``)."""
        if not self._marker_loaded:
            self._load_marker()
        self.viewer[MARKER_NODE].set_transform(mtf.translation_matrix(np.asarray(position, float)))

    def _load_marker(self) -> None:
        radius = self.marker_radius
        if radius is None:
            size = 0.2
            if self._desired is not None and self._desired.shape[0] >= 2:
                centred = self._desired - self._desired.mean(axis=0)
                size = float(np.linalg.norm(centred, axis=1).max())
            radius = float(np.clip(0.1 * size, 0.005, 0.04))
        self.viewer[MARKER_NODE].set_object(mg.Sphere(radius), _OnTopMaterial(color=MARKER_COLOR))
        self._marker_loaded = True

    # ------------------------------------------------------------------ camera
    def set_camera(self, target: Any, position: Any) -> None:
        """Point the camera from ``position`` at ``target`` (world coordinates [m]).

        Meshcat 0.3's orbit controls always look at the world origin (moving
        ``/Cameras/default`` moves the camera but not where it looks), so instead the drawn
        world is shifted by ``-target``: the scene root ``/meshcat`` and the grid and axes
        move together, and the camera orbits the target.  Positions sent to the scene stay
        in world coordinates.
        """
        c = np.asarray(target, dtype=float).reshape(3)
        p = np.asarray(position, dtype=float).reshape(3) - c
        shift = mtf.translation_matrix(-c)
        for node in ("/meshcat", "/Grid", "/Axes"):
            self.viewer[node].set_transform(shift)
        # the camera's parent is rotated +90 deg about x: y-up (three.js) from z-up (world)
        self.viewer["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(p[0]), float(p[2]), float(-p[1])]
        )
        self.camera_target = c

    def frame(
        self, q: Any = None, *, extra: Any = None, normal: Any = None, aspect: float = 16 / 9
    ) -> tuple[FloatArray, FloatArray]:
        """Frame the task: look at the desired path's centre, fit the path and the arm.

        The view axis is the desired path's plane normal (face on) unless ``normal`` is
        given.  When the arm does not stay in that plane (a 3-D arm reaching to a circle in
        front of it), the view is turned by 35 deg and raised by 20 deg to show its depth.

        Args:
            q: arm configuration to keep in view (default: neutral).
            extra: more points to keep in view [m], shape ``(K, 3)``.
            normal: view axis override, shape ``(3,)``.
            aspect: width / height of the browser view.

        Returns:
            The camera target and position [m].
        """
        q = self.robot.neutral() if q is None else q
        arm = self.robot_points(q)
        pts = [arm]
        if extra is not None:
            pts.append(np.asarray(extra, dtype=float).reshape(-1, 3))
        if self._desired is not None:
            pts.append(self._desired)
            target = (self._desired.min(axis=0) + self._desired.max(axis=0)) / 2
            if normal is None:
                normal = plane_normal(self._desired)
        allpts = np.vstack(pts)
        size = float(np.ptp(allpts, axis=0).max()) if allpts.shape[0] > 1 else 1.0
        if self._desired is None:
            target = (allpts.min(axis=0) + allpts.max(axis=0)) / 2
        tilt = (0.0, 0.0)
        if normal is not None:
            n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
            if float(np.ptp(allpts @ n)) > 0.05 * size:
                tilt = (35.0, 20.0)
        position = camera_pose(
            allpts, target, normal=normal, tilt=tilt, aspect=aspect, pad=0.05 * size
        )
        self.set_camera(target, position)
        return target, position

    def frame_run(self, q: Any, x: Any, *, poses: int = 24) -> tuple[FloatArray, FloatArray]:
        """Frame a whole run: the desired path, the trail ``x`` and the arm over time.

        Args:
            q: configurations of the run, shape ``(F, nq)``.
            x: end-effector positions of the run [m], shape ``(F, 3)``.
            poses: how many configurations, evenly spread, to keep in view.
        """
        q = np.asarray(q, dtype=float).reshape(-1, self.robot.nq)
        some = np.linspace(0, q.shape[0] - 1, min(q.shape[0], poses)).round().astype(int)
        arm = np.vstack([self.robot_points(q[k]) for k in some])
        return self.frame(q[0], extra=np.vstack([np.asarray(x, dtype=float).reshape(-1, 3), arm]))

    # ------------------------------------------------------------------ animation
    def animation(
        self, q: Any, marker: Any = None, *, times: Any = None, fps: float = 30.0
    ) -> meshcat.animation.Animation:
        """A Meshcat animation of the arm (and the marker) through frames.

        Args:
            q: configurations, shape ``(F, nq)``, one per frame.
            marker: desired points [m], shape ``(F, 3)``, or ``None``.
            times: frame times from the start [s], shape ``(F,)``; default ``i / fps``.
            fps: the clip's frame rate [1/s]; frame ``i`` plays at ``times[i]``.
        """
        q = np.asarray(q, dtype=float).reshape(-1, self.robot.nq)
        n = q.shape[0]
        times = np.arange(n) / fps if times is None else np.asarray(times, dtype=float)
        if times.shape != (n,):
            raise InvalidInput(f"times must have shape ({n},); got shape {times.shape}")
        anim = meshcat.animation.Animation(default_framerate=fps)
        live_viewer = self._viz.viewer
        if marker is not None and not self._marker_loaded:
            self._load_marker()
        try:
            for i in range(n):
                frame = anim.at_frame(self.viewer, float(times[i] * fps))
                self._viz.viewer = frame
                self._viz.display(q[i])
                if not self._has_visuals:
                    self._joint_transforms(frame)
                if marker is not None:
                    p = np.asarray(marker[i], dtype=float)
                    frame[MARKER_NODE].set_transform(mtf.translation_matrix(p))
        finally:
            self._viz.viewer = live_viewer
        return anim

    def set_animation(
        self, animation: meshcat.animation.Animation, *, play: bool = True, loop: bool = True
    ) -> None:
        """Send ``animation`` to the viewer; it plays at once (``play``) and repeats (``loop``)."""
        self.viewer.set_animation(animation, play=play, repetitions=math.inf if loop else 1)


class _OnTopMaterial(mg.MeshPhongMaterial):
    """Phong material drawn over everything (no depth test): the desired point stays visible
    inside the end-effector's own geometry."""

    def lower(self, object_data: Any) -> dict[str, Any]:
        data: dict[str, Any] = super().lower(object_data)
        data.update(depthTest=False, transparent=True, opacity=0.85)
        return data


def _points(name: str, points: Any) -> FloatArray:
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 2:
        raise InvalidInput(f"{name} must have shape (M, 3) with M >= 2; got shape {pts.shape}")
    if not np.isfinite(pts).all():
        raise InvalidInput(f"{name} must be finite")
    return pts


def _line(points: FloatArray, color: int) -> mg.Line:
    geometry = mg.PointsGeometry(np.ascontiguousarray(points.T, dtype=np.float32))
    return mg.Line(geometry, mg.LineBasicMaterial(color=color, linewidth=2))


__all__ = [
    "MeshcatScene",
    "desired_path",
    "desired_positions",
    "end_effector_positions",
    "frame_indices",
    "has_cartesian_target",
]
