"""What a run records: the reference at the control times, the end effector, the samples."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from .._validation import FloatArray
from ..controllers.base import Signals
from ..exceptions import ShapeError
from ..robot import Robot
from .result import SERIES, SimulationResult


class EndEffector:
    """The end-effector position of the arm, by forward kinematics on a workspace of its own."""

    def __init__(self, robot: Robot) -> None:
        self.model, self.data, self.frame = robot.model, robot.model.createData(), robot.ee_frame_id

    def position(self, q: FloatArray) -> FloatArray:
        """``x(q)`` [m], shape ``(3,)``."""
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self.frame).translation


class Reference:
    """The trajectory's ``(q_d, v_d, a_d)`` and ``x_d`` at the control times ``k dt``.

    One rule for every trajectory, an rfel_pin one or any object with ``sample(t)``
    (:class:`~rfel_pin.trajectories.TrajectoryLike`): ``x_d`` is ``cartesian(t)`` when the
    trajectory has that method, else ``None`` (recorded as NaN: no Cartesian target), and
    ``None`` where it returns ``None``.  A trajectory with ``sample_many(ts)`` is sampled by
    chunks of :attr:`CHUNK` steps, which costs much less than as many single samples on the
    circles (given ``steps``, never beyond the run's steps ``k < steps``); its ``x_d`` then
    comes from ``cartesian_many(ts)`` when it has that method, else from ``cartesian(t)``
    per step.  Any other trajectory is sampled once per step.

    Raises:
        ShapeError: (from :meth:`at`) ``sample_many`` or ``cartesian_many`` returned arrays
            of other shapes than ``(m, nq)``, ``(m, nv)``, ``(m, nv)`` and ``(m, 3)``.
    """

    CHUNK = 256

    def __init__(self, trajectory: Any, dt: float, robot: Robot, steps: int | None = None) -> None:
        self.trajectory, self.dt, self.robot, self.steps = trajectory, dt, robot, steps
        self.sample_many = _method(trajectory, "sample_many")
        self.cartesian = _method(trajectory, "cartesian")
        self.cartesian_many = _method(trajectory, "cartesian_many") if self.cartesian else None
        self.start = self.size = 0
        self.rows: tuple[Any, ...] = ()

    def at(self, k: int) -> tuple[Any, Any, Any, Any]:
        """``(q_d, v_d, a_d, x_d)`` at step ``k`` (``x_d`` may be ``None``)."""
        if self.sample_many is None:
            t = k * self.dt
            q_d, v_d, a_d = self.trajectory.sample(t)
            return q_d, v_d, a_d, self.cartesian(t) if self.cartesian is not None else None
        if not self.start <= k < self.start + self.size:
            self._load(k)
        i = k - self.start
        q_d, v_d, a_d, x_d = self.rows
        return q_d[i], v_d[i], a_d[i], x_d[i] if x_d is not None else None

    def _load(self, k: int) -> None:
        """Sample the chunk of steps from ``k`` on."""
        end = k + self.CHUNK if self.steps is None else max(k + 1, min(k + self.CHUNK, self.steps))
        ts = np.arange(k, end) * self.dt  # the floats k * dt of the loop
        q_d, v_d, a_d = (np.asarray(rows, dtype=np.float64) for rows in self.sample_many(ts))
        x_d: Any = None
        if self.cartesian_many is not None:
            x_d = self.cartesian_many(ts)
            x_d = None if x_d is None else np.asarray(x_d, dtype=np.float64)
        elif self.cartesian is not None:
            x_d = [self.cartesian(float(t)) for t in ts]
        m, nq, nv = len(ts), self.robot.nq, self.robot.nv
        for name, rows, shape in (
            ("sample_many(ts) q_d", q_d, (m, nq)),
            ("sample_many(ts) v_d", v_d, (m, nv)),
            ("sample_many(ts) a_d", a_d, (m, nv)),
            ("cartesian_many(ts)", x_d if self.cartesian_many is not None else None, (m, 3)),
        ):
            if rows is not None and np.shape(rows) != shape:
                raise ShapeError(
                    f"trajectory.{name} must have shape {shape} for {m} times; got {np.shape(rows)}"
                )
        self.start, self.size, self.rows = k, m, (q_d, v_d, a_d, x_d)


def _method(obj: Any, name: str) -> Any:
    """``obj.name`` if it is callable, else ``None``."""
    method = getattr(obj, name, None)
    return method if callable(method) else None


class Recorder:
    """One array per series of :data:`~rfel_pin.simulation.result.SERIES`, one row per recorded
    sample: the columns of one preallocated ``block`` (capacity x all the series' widths, in
    the order of ``SERIES``), which :meth:`add` writes by series."""

    def __init__(self, robot: Robot, capacity: int) -> None:
        width = {"q": robot.nq, "q_d": robot.nq, "x": 3, "x_d": 3}
        scalars = {"t", "rho_hat", "Phi", "weight_norm", "lyapunov"}
        widths = {name: 1 if name in scalars else width.get(name, robot.nv) for name in SERIES}
        self.block = np.zeros((capacity, sum(widths.values())))
        self.arrays: dict[str, FloatArray] = {}
        start = 0
        for name, w in widths.items():  # a view of the block's columns per series
            columns = self.block[:, start : start + w]
            self.arrays[name] = columns[:, 0] if name in scalars else columns
            start += w
        self.n = 0

    def add(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        x: FloatArray,
        x_d: FloatArray | None,
        tau: FloatArray,
        signals: Signals,
        lyapunov: float,
    ) -> None:
        """Write one sample: the state, reference, applied torque and the period's signals."""
        a, n, c = self.arrays, self.n, signals
        a["t"][n] = t
        a["q"][n], a["v"][n], a["q_d"][n], a["v_d"][n] = q, v, q_d, v_d
        a["x"][n] = x
        a["x_d"][n] = math.nan if x_d is None else x_d
        a["tau"][n] = tau
        a["e"][n], a["s"][n] = c.e, c.s
        a["tau_pd"][n], a["tau_nn"][n], a["tau_r"][n] = c.tau_pd, c.tau_nn, c.tau_r
        a["rho_hat"][n] = c.rho_hat
        a["Phi"][n] = c.Phi_eff
        theta = c.theta_hat
        a["weight_norm"][n] = math.sqrt(theta @ theta) if theta.size else 0.0  # ||theta_hat||
        a["lyapunov"][n] = lyapunov
        self.n = n + 1

    def result(self, meta: dict[str, Any], status: str) -> SimulationResult:
        arrays = {name: values[: self.n].copy() for name, values in self.arrays.items()}
        return SimulationResult(**arrays, meta=meta, status=status)
