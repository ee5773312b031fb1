"""What a run records: the reference at the control times, the end effector, the samples."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from .._validation import FloatArray
from ..controllers.base import Signals
from ..robot import Robot
from ..trajectories.base import Trajectory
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

    ``x_d`` is ``cartesian(t)`` when the trajectory has that method (``None``, recorded as
    NaN, where it returns ``None``), else the forward kinematics of ``q_d``.  An rfel_pin
    :class:`~rfel_pin.trajectories.Trajectory` is sampled by chunks of :attr:`CHUNK` steps
    with ``sample_many`` and ``cartesian_many`` (its contract: :meth:`sample` and
    :meth:`cartesian` stacked): on the circles, one chunk costs what about 15 single samples
    do.  Any other object with a ``sample(t)`` method is called once per step.
    """

    CHUNK = 256

    def __init__(self, trajectory: Any, dt: float, robot: Robot) -> None:
        self.trajectory, self.dt = trajectory, dt
        self.chunked = isinstance(trajectory, Trajectory)
        self.cartesian = getattr(trajectory, "cartesian", None)
        self.ee = EndEffector(robot)
        self.start = self.size = 0
        self.rows: tuple[Any, ...] = ()

    def at(self, k: int) -> tuple[Any, Any, Any, Any]:
        """``(q_d, v_d, a_d, x_d)`` at step ``k`` (``x_d`` may be ``None``)."""
        if not self.chunked:
            t = k * self.dt
            q_d, v_d, a_d = self.trajectory.sample(t)
            x_d = self.cartesian(t) if self.cartesian is not None else self._fk(q_d)
            return q_d, v_d, a_d, x_d
        if not self.start <= k < self.start + self.size:
            ts = np.arange(k, k + self.CHUNK) * self.dt  # the floats k * dt of the loop
            q_d, v_d, a_d = self.trajectory.sample_many(ts)
            x_d = self.trajectory.cartesian_many(ts)
            self.start, self.size, self.rows = k, self.CHUNK, (q_d, v_d, a_d, x_d)
        i = k - self.start
        q_d, v_d, a_d, x_d = self.rows
        return q_d[i], v_d[i], a_d[i], x_d[i] if x_d is not None else None

    def _fk(self, q_d: FloatArray) -> FloatArray:
        return self.ee.position(q_d).copy()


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
