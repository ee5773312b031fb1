"""Live Meshcat view of a simulation while it runs, and replay of a saved run.

:class:`LiveViewer` is an observer for :func:`rfel_pin.simulation.simulate`: it draws a frame
every ``1 / fps`` seconds of simulated time (not every control step, so the browser keeps up),
optionally paced to the wall clock.  A Meshcat server that is missing, or that dies during the
run, never stops the simulation: the viewer warns once and switches itself off.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from collections import deque
from typing import TYPE_CHECKING, Any

import numpy as np

from .._validation import FloatArray
from ..exceptions import InvalidInput
from ._meshcat import meshcat, zmq
from .scene import (
    MeshcatScene,
    desired_path,
    desired_positions,
    end_effector_positions,
    frame_indices,
)
from .windows import MeshcatUnavailable, connect

if TYPE_CHECKING:
    from ..robot import Robot
    from ..simulation.result import SimulationResult

#: Errors of the viewer connection that switch the live view off instead of stopping a run.
_CONNECTION_ERRORS = (MeshcatUnavailable, zmq.ZMQError, OSError)


class LiveViewer:
    """Shows a run in Meshcat as it is simulated (implements the ``Observer`` protocol).

    Pass it to ``simulate(..., observers=[LiveViewer()])``.  The scene shows the arm's URDF
    meshes, the desired circle (sampled from the trajectory's ``cartesian`` over one period),
    the actual end-effector trail (one polyline) and a sphere at the desired point; the camera
    looks at the circle face on and fits the arm.  A joint-space trajectory (no
    ``cartesian``, e.g. :class:`~rfel_pin.trajectories.JointTrajectory`) shows as desired path
    and point the end effector under ``q_d`` (forward kinematics), over one period or the run.

    Args:
        viewer: a ``meshcat.Visualizer`` to draw in; default: :func:`~rfel_pin.viz.connect`
            to ``zmq_url``.
        zmq_url: ZeroMQ URL of a running ``meshcat-server`` (``"tcp://127.0.0.1:6000"``);
            ``None`` starts a server subprocess.  The web URL to open is printed.
        fps: frames drawn per second of simulated time [1/s].
        realtime: pace the run to the wall clock (sleep when ahead); ``False`` runs as fast as
            the simulation goes.
        speed: playback speed when ``realtime`` (2 = twice real time).
        timeout: how long to wait for the server on each request before giving up [s].
        trail_points: most points kept in the trail (the oldest are dropped).
        collisions: also load the collision geometry (hidden).
        open_browser: open the viewer's web URL in the default browser.

    Attributes:
        enabled: ``False`` once the viewer has switched itself off (no server, server died).
        scene: the :class:`~rfel_pin.viz.MeshcatScene` (after ``on_start``).
        frames: number of frames drawn so far.
    """

    def __init__(
        self,
        viewer: meshcat.Visualizer | None = None,
        *,
        zmq_url: str | None = None,
        fps: float = 30.0,
        realtime: bool = True,
        speed: float = 1.0,
        timeout: float = 2.0,
        trail_points: int = 5000,
        collisions: bool = False,
        open_browser: bool = False,
    ) -> None:
        for name, value in (("fps", fps), ("speed", speed), ("timeout", timeout)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InvalidInput(f"{name} must be a positive number; got {value!r}")
        if not (isinstance(trail_points, int) and trail_points >= 2):
            raise InvalidInput(f"trail_points must be an integer >= 2; got {trail_points!r}")
        self.fps = float(fps)
        self.realtime = bool(realtime)
        self.speed = float(speed)
        self.timeout = float(timeout)
        self.collisions = collisions
        self.enabled = True
        self.scene: MeshcatScene | None = None
        self.frames = 0
        self.viewer = viewer
        self._trail: deque[FloatArray] = deque(maxlen=trail_points)
        self._desired: list[FloatArray] = []
        self._has_path = False
        self._joint_space: tuple[Robot, Any] | None = None  # (robot, trajectory): x_d by FK
        self._t0: float | None = None
        self._wall0 = 0.0
        self._next_t = -math.inf
        if viewer is None:
            try:
                self.viewer = connect(zmq_url, timeout=timeout)
            except MeshcatUnavailable as exc:
                self._disable(exc)
        if self.enabled and open_browser and self.viewer is not None:
            self._guard(self.viewer.open)

    @property
    def web_url(self) -> str | None:
        """Address of the viewer page (``None`` without a server)."""
        window = getattr(self.viewer, "window", None)
        url = getattr(window, "web_url", None)
        return str(url) if url else None

    # ------------------------------------------------------------------ Observer protocol
    def on_start(self, robot: Robot, trajectory: Any, duration: float, dt: float) -> None:
        """Build the scene: arm, desired circle from ``trajectory``, camera."""
        self._reset_clock()
        self._trail.clear()
        self._desired = []
        self.frames = 0
        self._joint_space = None
        if not self.enabled:
            return
        path, closed = _trajectory_path(trajectory), True
        if path is None and _joint_space(trajectory):
            self._joint_space = (robot, trajectory)
            path, closed = _forward_path(robot, trajectory, duration)
        self._guard(self._start, robot, path, closed, _postures(trajectory))

    def on_step(self, k: int, t: float, q: FloatArray, x: FloatArray, x_d: FloatArray) -> None:
        """Draw a frame when ``1 / fps`` of simulated time has passed since the last one."""
        if self.enabled and t >= self._next_t:
            self._guard(self._frame, t, q, x, x_d)

    def on_end(self, result: SimulationResult) -> None:
        """Draw the final state; without a circle from the trajectory, draw the desired path
        of the result."""
        if not self.enabled or self.scene is None or result.n_samples == 0:
            return
        self._guard(self._end, result)

    # ------------------------------------------------------------------ drawing
    def _start(
        self, robot: Robot, path: FloatArray | None, closed: bool, postures: FloatArray | None
    ) -> None:
        if self.scene is None or self.scene.robot is not robot:
            self.scene = MeshcatScene(robot, self.viewer, collisions=self.collisions)
        scene = self.scene
        scene.set_trail([])
        self._has_path = path is not None
        if path is not None:
            scene.set_desired_path(path, closed=closed)
        qs = postures if postures is not None else robot.neutral()[None, :]
        scene.display(qs[0])
        scene.frame_run(qs, path if path is not None else np.zeros((0, 3)))

    def _frame(self, t: float, q: FloatArray, x: FloatArray, x_d: FloatArray) -> None:
        scene = self.scene
        if scene is None:
            return
        if self._t0 is None:
            self._t0, self._wall0 = t, time.perf_counter()
        self.frames += 1
        self._next_t = self._t0 + math.floor((t - self._t0) * self.fps + 1 + 1e-9) / self.fps
        scene.display(q)
        if self._joint_space is not None:  # no Cartesian target: the end effector under q_d
            robot, trajectory = self._joint_space
            x_d = robot.ee_position(trajectory.sample(t)[0])
        self._trail.append(np.array(x, dtype=float))
        scene.set_trail(np.array(self._trail))
        target = np.asarray(x_d, dtype=float)
        if np.isfinite(target).all():  # else no desired point to draw at this step
            if not self._has_path:
                self._desired.append(target.copy())
                if len(self._desired) >= 2:
                    scene.set_desired_path(np.array(self._desired), closed=False)
            scene.set_marker(target)
        self._pace(t)

    def _pace(self, t: float) -> None:
        assert self._t0 is not None
        if self.realtime:
            ahead = self._wall0 + (t - self._t0) / self.speed - time.perf_counter()
            if ahead > 0:
                time.sleep(ahead)

    def _end(self, result: SimulationResult) -> None:
        scene = self.scene
        assert scene is not None
        last = result.n_samples - 1
        if not self._has_path:
            points, closed = desired_path(result, robot=scene.robot)
            if points.shape[0] >= 2:
                scene.set_desired_path(points, closed=closed)
        scene.display(result.q[last])
        if self._trail and not np.allclose(self._trail[-1], result.x[last]):
            self._trail.append(np.array(result.x[last], dtype=float))
            scene.set_trail(np.array(self._trail))
        scene.set_marker(desired_positions(result, scene.robot, [last])[0])

    # ------------------------------------------------------------------ robustness
    def _guard(self, fn: Any, *args: Any) -> None:
        try:
            fn(*args)
        except _CONNECTION_ERRORS as exc:
            self._disable(exc)

    def _disable(self, exc: BaseException) -> None:
        self.enabled = False
        warnings.warn(
            f"Meshcat live view switched off ({exc}); the simulation goes on without it",
            RuntimeWarning,
            stacklevel=4,
        )

    def _reset_clock(self) -> None:
        self._t0 = None
        self._wall0 = 0.0
        self._next_t = -math.inf

    def close(self, *, stop_server: bool = False) -> None:
        """Close the connection; with ``stop_server``, also end a server started here."""
        window = getattr(self.viewer, "window", None)
        proc = getattr(window, "server_proc", None)
        if window is not None and hasattr(window, "close"):
            window.close()
        if stop_server and proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()
        self.enabled = False

    def __repr__(self) -> str:
        return (
            f"LiveViewer(fps={self.fps:g}, realtime={self.realtime}, speed={self.speed:g}, "
            f"enabled={self.enabled}, url={self.web_url!r})"
        )


def _trajectory_path(trajectory: Any, samples: int = 240) -> FloatArray | None:
    """The trajectory's Cartesian path over one period [m], shape ``(samples, 3)``, if any."""
    period = getattr(trajectory, "period", None)
    if trajectory is None or not period or not hasattr(trajectory, "cartesian"):
        return None
    ts = np.linspace(0.0, float(period), samples, endpoint=False)
    many = getattr(trajectory, "cartesian_many", None)
    pts = many(ts) if many is not None else None
    if pts is None:
        first = trajectory.cartesian(0.0)
        if first is None:
            return None
        pts = [trajectory.cartesian(float(t)) for t in ts]
    arr = np.asarray(pts, dtype=float).reshape(-1, 3)
    return arr if np.isfinite(arr).all() else None


def _joint_space(trajectory: Any) -> bool:
    """Whether ``trajectory`` gives joint references but no Cartesian target at ``t = 0``."""
    if trajectory is None or not hasattr(trajectory, "sample"):
        return False
    cartesian = getattr(trajectory, "cartesian", None)
    return cartesian is None or cartesian(0.0) is None


def _forward_path(
    robot: Robot, trajectory: Any, duration: float, samples: int = 240
) -> tuple[FloatArray | None, bool]:
    """The end effector's path under the trajectory's ``q_d`` [m], shape ``(samples, 3)``:
    over one period (closed) when it has one, else over ``[0, duration]`` (open)."""
    period = getattr(trajectory, "period", None)
    span = float(period) if period else float(duration)
    if not (math.isfinite(span) and span > 0):
        return None, False
    ts = np.linspace(0.0, span, samples, endpoint=not period)
    many = getattr(trajectory, "sample_many", None)
    q_d = many(ts)[0] if many is not None else [trajectory.sample(float(t))[0] for t in ts]
    return end_effector_positions(robot, q_d), bool(period)


def _postures(trajectory: Any, samples: int = 12) -> FloatArray | None:
    """Desired configurations over one period (the first at t = 0), to frame the camera."""
    sample = getattr(trajectory, "sample", None)
    if sample is None:
        return None
    period = getattr(trajectory, "period", None)
    ts = np.linspace(0.0, float(period), samples, endpoint=False) if period else [0.0]
    return np.array([np.asarray(sample(float(t))[0], dtype=float) for t in ts])


def replay(
    result: SimulationResult | str | os.PathLike[str],
    robot: Robot,
    *,
    viewer: meshcat.Visualizer | None = None,
    zmq_url: str | None = None,
    fps: float = 30.0,
    realtime: bool = True,
    speed: float = 1.0,
    as_animation: bool = False,
    loop: bool = False,
    timeout: float = 2.0,
) -> LiveViewer:
    """Replay a saved run in a Meshcat viewer.

    By default the frames are streamed from Python, ``fps`` per simulated second, paced to
    the wall clock (``realtime``, at ``speed``) or as fast as possible.  With
    ``as_animation=True`` the whole run is sent once as a Meshcat animation instead: the call
    returns at once and the browser plays it, with its play / pause / time controls.

    Args:
        result: the run, or the path of its ``.npz`` file.
        robot: the arm it ran on.
        viewer: a ``meshcat.Visualizer``; default :func:`~rfel_pin.viz.connect` to ``zmq_url``.
        zmq_url: ZeroMQ URL of a running server, ``None`` to start one.
        fps: frames per second of simulated time [1/s].
        realtime: pace the streamed frames to the wall clock.
        speed: playback speed (2 = twice real time).
        as_animation: send a Meshcat animation instead of streaming frames.
        loop: repeat the animation forever (``as_animation`` only).
        timeout: how long to wait for the server on each request [s].

    Returns:
        The :class:`LiveViewer` used (its ``viewer`` and ``scene`` stay usable).
    """
    from ..simulation.result import SimulationResult

    if not isinstance(result, SimulationResult):
        result = SimulationResult.load(result)
    if result.n_samples == 0:
        raise InvalidInput("result has no samples to replay")
    if result.q.shape[1] != robot.nq:
        raise InvalidInput(
            f"result.q has {result.q.shape[1]} columns but robot {robot.name!r} has nq={robot.nq}"
        )
    live = LiveViewer(
        viewer, zmq_url=zmq_url, fps=fps, realtime=realtime, speed=speed, timeout=timeout
    )
    live.on_start(robot, None, result.duration, float(result.meta.get("dt", 0.0) or 0.0))
    if not live.enabled or live.scene is None:
        return live
    scene = live.scene
    points, closed = desired_path(result, robot=robot)
    if points.shape[0] >= 2:
        live._guard(lambda: scene.set_desired_path(points, closed=closed))
        live._has_path = True
    idx = frame_indices(result.t, fps)
    marker = desired_positions(result, robot, idx)  # (F, 3) [m]; FK of q_d on a joint run
    live._guard(scene.frame_run, result.q[idx], result.x[idx])
    if not live.enabled:
        return live
    if as_animation:
        times = (result.t[idx] - result.t[0]) / speed
        anim = scene.animation(result.q[idx], marker, times=times, fps=fps)
        live._guard(scene.set_trail, result.x[idx])
        live._guard(lambda: scene.set_animation(anim, loop=loop))
        return live
    for k, x_d in zip(idx, marker, strict=True):
        live.on_step(int(k), float(result.t[k]), result.q[k], result.x[k], x_d)
        if not live.enabled:
            break
    live.on_end(result)
    return live
