"""The trajectory contract: desired joint position, velocity and acceleration at time t.

A trajectory gives the controller its references ``q_d(t)``, ``qdot_d(t)`` and ``qddot_d(t)``
(the paper's desired signals of (4)-(8) and (13)).  :class:`TrajectoryLike` is what a
simulation needs of one (any object with ``sample(t)``); :class:`Trajectory` is the base of
the library's own, which precompute what they can so that ``sample``, called once per control
step, stays cheap.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np

from .._validation import FloatArray
from ..exceptions import InvalidInput, NonFiniteInput, ShapeError
from ..robot import Robot


class TrajectorySample(NamedTuple):
    """Desired joint signals at one time (or stacked over several times).

    Attributes:
        q_d: desired configuration, shape ``(nq,)`` (or ``(m, nq)``).
        v_d: desired velocity [rad/s or m/s], shape ``(nv,)`` (or ``(m, nv)``).
        a_d: desired acceleration [rad/s^2 or m/s^2], shape ``(nv,)`` (or ``(m, nv)``).
    """

    q_d: FloatArray
    v_d: FloatArray
    a_d: FloatArray


def check_time(t: Any) -> float:
    """Return ``t`` as a finite float [s] or raise a typed error naming ``t``."""
    try:
        value = float(t)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(f"t must be a number of seconds; got {t!r}") from exc
    if not math.isfinite(value):
        raise NonFiniteInput(f"t must be finite; got {value}")
    return value


def check_times(ts: Any) -> FloatArray:
    """Return ``ts`` as a finite 1-D float array [s] or raise a typed error naming ``ts``."""
    try:
        arr = np.asarray(ts, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(f"ts must be a 1-D array of times [s]; got {ts!r}") from exc
    if arr.ndim != 1:
        raise ShapeError(f"ts must be a 1-D array of times [s]; got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise NonFiniteInput("ts must be finite; got NaN or infinity")
    return arr


@runtime_checkable
class TrajectoryLike(Protocol):
    """What :func:`~rfel_pin.simulation.simulate` needs of a trajectory: ``sample(t)``.

    Any object with this method runs: a :class:`Trajectory` of the library or a class of your
    own, which needs no base class.  These members are optional; each is used when present,
    and a :class:`Trajectory` has them all:

    * ``cartesian(t)``: the desired end-effector position ``x_d`` [m], shape ``(3,)``, or
      ``None``.  It is the target of the Cartesian errors and metrics (``x_d - x``).  Where a
      trajectory has no such method, or it returns ``None``, the run has no Cartesian target:
      ``x_d`` is NaN and so are the Cartesian metrics, for every trajectory alike (the joint
      metrics, from ``q_d``, are always there).
    * ``cartesian_many(ts)``: ``cartesian`` at each time of ``ts``, shape ``(m, 3)``, or
      ``None``.
    * ``sample_many(ts)``: ``sample`` at each time of the 1-D array ``ts`` [s], stacked:
      shapes ``(m, nq)``, ``(m, nv)``, ``(m, nv)``.  The simulation then samples by chunks
      of steps rather than once per step.
    * ``period``: the period [s] of a periodic motion, or ``None``.  It is the final window of
      the metrics (the last period) when it fits in the run; otherwise the metrics use the
      last :data:`~rfel_pin.simulation.result.DEFAULT_WINDOW` seconds, the result's
      ``meta["metrics_window"]`` says so, and the metrics warn
      (:class:`~rfel_pin.exceptions.MetricsWindowWarning`).
    * ``robot``: the :class:`~rfel_pin.Robot` it is for; a simulation of another arm refuses
      the trajectory.
    """

    def sample(self, t: float) -> tuple[Any, Any, Any]:
        """Desired ``(q_d, v_d, a_d)`` at time ``t`` [s]: shapes ``(nq,)``, ``(nv,)``, ``(nv,)``."""
        ...


class Trajectory(ABC):
    """Desired joint motion of a robot: ``(q_d, v_d, a_d) = sample(t)``.

    ``v_d`` is the time derivative of ``q_d`` in the tangent space (``robot.difference``), and
    ``a_d`` that of ``v_d``.

    Attributes:
        robot: the robot the references are for.
        period: period [s] of a periodic trajectory, else ``None``.
    """

    robot: Robot
    period: float | None

    def __init__(self, robot: Robot, period: float | None = None) -> None:
        self.robot = robot
        self.period = period

    @abstractmethod
    def sample(self, t: float) -> TrajectorySample:
        """Desired configuration, velocity and acceleration at time ``t`` [s].

        Returns:
            ``(q_d, v_d, a_d)`` of shapes ``(nq,)``, ``(nv,)``, ``(nv,)``, float64; the arrays
            are fresh (or views of a fresh array) and the caller may keep or modify them.
        """

    def sample_many(self, ts: Any) -> TrajectorySample:
        """:meth:`sample` at each time of ``ts`` [s], stacked: shapes ``(m, nq)``, ``(m, nv)``."""
        times = check_times(ts)
        rows = [self.sample(float(t)) for t in times]
        if not rows:
            empty_v = np.empty((0, self.robot.nv))
            return TrajectorySample(np.empty((0, self.robot.nq)), empty_v, empty_v.copy())
        return TrajectorySample(*(np.array(part) for part in zip(*rows, strict=True)))

    def cartesian(self, t: float) -> FloatArray | None:
        """Desired end-effector position [m] at ``t`` [s], or ``None`` if there is none."""
        return None

    def cartesian_many(self, ts: Any) -> FloatArray | None:
        """:meth:`cartesian` at each time of ``ts``, shape ``(m, 3)``, or ``None``."""
        times = check_times(ts)
        if self.cartesian(0.0) is None:
            return None
        return np.array([self.cartesian(float(t)) for t in times]).reshape(-1, 3)

    @property
    def q_start(self) -> FloatArray:
        """The desired configuration at ``t = 0``: where a simulation should start."""
        return self.sample(0.0).q_d

    def __repr__(self) -> str:
        return f"{type(self).__name__}(robot={self.robot.name!r}, period={self.period!r})"
