"""The simulated arm: true dynamics (9), friction, disturbance, torque limits, RK4 integration.

:class:`Plant` is the Pinocchio engine of :func:`~rfel_pin.simulation.simulate` (the
:class:`~rfel_pin.simulation.devices.Engine` protocol): :meth:`Plant.saturate` clips the
torque at the actuators' limits and :meth:`Plant.advance` integrates the dynamics over one
control period with the torque held, by :func:`rk4_step`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from .. import _validation as check
from .._validation import FloatArray
from ..friction import COULOMB_SMOOTHING, coulomb_widths
from ..robot import Robot
from ..trajectories.base import check_time

Disturbance = Callable[[float], FloatArray]

#: The engines :func:`~rfel_pin.simulation.simulate` and :meth:`Scenario.plant
#: <rfel_pin.simulation.Scenario.plant>` accept by name: this module's :class:`Plant`, and
#: a MuJoCo model of the same URDF (``rfel_pin.simulation.mujoco_plant``, optional extra).
ENGINES = ("pinocchio", "mujoco")

#: ``qdd(q, v, u)``: the joint acceleration [rad/s^2] at state ``(q, v)`` under the input ``u``.
Acceleration = Callable[[FloatArray, FloatArray, Any], FloatArray]


def rk4_step(
    model: pin.Model,
    qdd: Acceleration,
    q: FloatArray,
    v: FloatArray,
    h: float,
    u: Sequence[Any] | FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """One classical Runge-Kutta step of ``q' = v, v' = qdd(q, v, u(t))`` over ``h`` [s].

    ``u = (u(t), u(t + h/2), u(t + h))`` is the input at the step's start, middle and end,
    the times at which the scheme evaluates the time-dependent part of the dynamics (its two
    middle stages share ``u(t + h/2)``).  The configuration lives on the joints' manifold:
    every ``q + dt v`` of the textbook scheme is ``pin.integrate(model, q, dt v)``, which for
    revolute and prismatic joints is that sum and keeps a continuous joint's ``(cos, sin)``
    pair on its circle.  ``q`` has shape ``(nq,)``, ``v`` and the accelerations ``(nv,)``.
    """
    u_start, u_middle, u_end = u
    c = 0.5 * h
    a1 = qdd(q, v, u_start)
    v2 = v + c * a1
    a2 = qdd(pin.integrate(model, q, c * v), v2, u_middle)
    v3 = v + c * a2
    a3 = qdd(pin.integrate(model, q, c * v2), v3, u_middle)
    v4 = v + h * a3
    a4 = qdd(pin.integrate(model, q, h * v3), v4, u_end)
    w = h / 6.0
    q_next = pin.integrate(model, q, w * (v + v4 + 2.0 * (v2 + v3)))
    v_next = v + w * (a1 + a4 + 2.0 * (a2 + a3))
    return q_next, v_next


class Plant:
    """The "real" arm of a simulation, which may differ from the controller's model.

    Dynamics (9), ``M(q) qdd + C(q, qd) qd + g(q) + f(qd) = tau + d(t)``, with friction
    ``f(qd) = F_v qd + F_c tanh(qd / v_eps)`` (the sign smoothed over ``v_eps`` so the ODE
    stays Lipschitz; the smoothing of the friction columns of the Pinocchio basis, widened per
    joint when a ``period`` is given: :func:`~rfel_pin.friction.coulomb_widths`) and
    the torque clipped at ``torque_limit`` by :meth:`saturate`.  :meth:`advance` integrates
    over ``substeps`` equal sub-intervals of each control period by :func:`rk4_step`, the
    torque held constant (zero-order hold) and ``d(t)`` evaluated at the RK4 stage times.

    ``F_v`` and ``F_c`` are the whole friction the plant integrates: a
    :class:`~rfel_pin.simulation.Scenario`'s plant has the URDF's declared ``<dynamics
    damping friction>`` added to them (:attr:`Scenario.urdf_dynamics
    <rfel_pin.simulation.Scenario.urdf_dynamics>`, on by default); a plant built here has
    them only when they are passed (``friction_v=robot.urdf_damping``).

    Args:
        robot: the true arm (see :meth:`Robot.with_parameters`, :meth:`Robot.with_payload`).
        friction_v: viscous coefficients ``F_v`` [N m s/rad] (scalar or per joint, >= 0).
        friction_c: Coulomb coefficients ``F_c`` [N m] (scalar or per joint, >= 0).
        disturbance: ``d(t)`` [N m], a callable returning an ``(nv,)`` array, or ``None``.
        torque_limit: ``True`` for the URDF effort limits, ``None``/``False`` for none, or
            explicit per-joint limits [N m].
        v_eps: velocity scale of the Coulomb smoothing [rad/s]: the width on every joint,
            or the floor's minimum with ``period``.
        period: the control period [s] the plant is sampled at: each joint's width is then
            floored where its smoothed Coulomb loop's time constant is one period
            (:func:`~rfel_pin.friction.coulomb_widths`; :meth:`Scenario.plant
            <rfel_pin.simulation.Scenario.plant>` passes its ``dt``); ``None``: ``v_eps``.

    Raises:
        InvalidInput: a negative friction, a non-positive torque limit, a ``disturbance``
            that is not callable or whose ``d(0)`` is not a finite ``(nv,)`` vector (it is
            called once here to check), or ``robot`` is not a :class:`~rfel_pin.Robot`.
    """

    #: The name of this engine in :data:`ENGINES` (recorded in a result's ``meta``).
    engine = "pinocchio"

    def __init__(
        self,
        robot: Robot,
        *,
        friction_v: Any = 0.0,
        friction_c: Any = 0.0,
        disturbance: Disturbance | None = None,
        torque_limit: Any = True,
        v_eps: float = COULOMB_SMOOTHING,
        period: float | None = None,
    ) -> None:
        if not isinstance(robot, Robot):
            raise check.InvalidInput(f"robot must be an rfel_pin.Robot; got {type(robot).__name__}")
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        n = robot.nv
        if disturbance is not None:
            if not callable(disturbance):
                raise check.InvalidInput(
                    f"disturbance must be None or a callable t [s] -> torque [N m] of shape "
                    f"({n},); got {disturbance!r}"
                )
            check.vector("disturbance(0.0)", disturbance(0.0), n)
        self.friction_v = _per_joint("friction_v", friction_v, n)
        self.friction_c = _per_joint("friction_c", friction_c, n)
        #: Per-joint Coulomb smoothing widths [rad/s], ``(nv,)``: ``robot.coulomb_widths``.
        self.v_eps = coulomb_widths(robot, self.friction_c, period, v_eps)
        self.disturbance = disturbance
        if torque_limit is True:
            limit = robot.effort_limit
            self.torque_limit: FloatArray | None = np.where(limit > 0, limit, np.inf)
        elif torque_limit is None or torque_limit is False:
            self.torque_limit = None
        else:
            self.torque_limit = _per_joint("torque_limit", torque_limit, n, positive=True)

    def friction(self, v: FloatArray) -> FloatArray:
        """``f(v) = F_v v + F_c tanh(v / v_eps)`` [N m], shape ``(nv,)`` (the smoothed sign of
        :func:`~rfel_pin.friction.smooth_sign`, one width per joint)."""
        return self.friction_v * v + self.friction_c * np.tanh(v / self.v_eps)

    def saturate(self, tau: FloatArray) -> tuple[FloatArray, bool]:
        """``tau`` clipped at the torque limits [N m], and whether any joint was clipped.

        A NaN entry stays NaN and counts as clipped (the run then stops as diverged).
        """
        if self.torque_limit is None:
            return tau, False
        limit = self.torque_limit
        clipped = np.minimum(np.maximum(tau, -limit), limit)  # NaN propagates
        # the flag on Python floats: for a few joints cheaper than a numpy reduction
        beyond = any(
            not abs(x) <= bound for x, bound in zip(tau.tolist(), limit.tolist(), strict=True)
        )
        return clipped, beyond

    def acceleration(self, q: FloatArray, v: FloatArray, tau: FloatArray, t: float) -> FloatArray:
        """Forward dynamics of (9) at time ``t`` [s]: :meth:`forward` under ``tau + d(t)``."""
        u = tau if self.disturbance is None else tau + np.asarray(self.disturbance(t), float)
        return self.forward(q, v, u)

    def forward(self, q: FloatArray, v: FloatArray, u: FloatArray) -> FloatArray:
        """``qdd = M^-1 (u - f(v) - C v - g)`` [rad/s^2] under the applied torque ``u = tau +
        d(t)`` [N m], by Pinocchio's articulated-body algorithm (a fresh ``(nv,)`` array)."""
        return pin.aba(self.model, self.data, q, v, u - self.friction(v))

    def applied(
        self, tau: FloatArray, t: float, h: float, substeps: int
    ) -> FloatArray | tuple[FloatArray, ...]:
        """The applied torque ``tau + d`` [N m] at the RK4 stage times of ``substeps`` steps of
        ``h`` [s] from ``t``: row ``2 k`` at the start ``t + k h`` of step ``k``, row ``2 k + 1``
        at its middle, the last row at ``t + substeps h``; ``2 substeps + 1`` rows of ``(nv,)``
        (``tau`` itself in every row without a disturbance)."""
        rows = 2 * substeps + 1
        d = self.disturbance
        if d is None:
            return (tau,) * rows
        times = [t + k * h + j * (0.5 * h) for k in range(substeps) for j in (0, 1)]
        times.append(t + substeps * h)
        u = np.empty((rows, len(tau)))
        for row, t_j in zip(u, times, strict=True):
            row[:] = d(t_j)  # copied at once: a user's d may reuse its array
        u += tau
        return u

    def advance(
        self, q: Any, v: Any, tau: Any, t: float, dt: float, substeps: int
    ) -> tuple[FloatArray, FloatArray]:
        """The state after ``dt`` [s] with ``tau`` [N m] held, by ``substeps`` RK4 steps.

        Raises:
            ShapeError / NonFiniteInput / InvalidInput: a bad ``q``, ``v``, ``tau``, ``t``,
                ``dt`` or ``substeps`` (named in the message).
        """
        return self._advance(*checked_advance(self.robot, q, v, tau, t, dt, substeps))

    def _advance(
        self, q: FloatArray, v: FloatArray, tau: FloatArray, t: float, dt: float, substeps: int
    ) -> tuple[FloatArray, FloatArray]:
        """:meth:`advance` on checked inputs (what :func:`~rfel_pin.simulation.simulate`
        calls, having checked once)."""
        h = dt / substeps
        u = self.applied(tau, t, h, substeps)
        for k in range(substeps):
            q, v = rk4_step(self.model, self.forward, q, v, h, u[2 * k : 2 * k + 3])
        return q, v

    def stiffness(self, q: FloatArray) -> float:
        """Largest rate [1/s] of the friction dynamics at ``q``: ``lambda_max(M^-1 D)``.

        ``D = diag(F_v + F_c / v_eps)`` is the friction's slope at zero velocity: the smoothed
        Coulomb term makes the ODE stiff on a light wrist, and :meth:`auto_substeps` keeps RK4
        stable on it.  (The eigenvalues of ``M^-1 D`` are those of ``D^1/2 M^-1 D^1/2``.)
        """
        if not (self.friction_v.any() or self.friction_c.any()):
            return 0.0
        root = np.sqrt(self.friction_v + self.friction_c / self.v_eps)
        m_inv = np.linalg.inv(self.robot.mass_matrix(q))
        return float(np.linalg.eigvalsh(root[:, None] * m_inv * root[None, :]).max())

    def auto_substeps(self, q: FloatArray, dt: float, *, minimum: int = 1) -> int:
        """RK4 substeps per control period so that ``h * stiffness <= 1`` (RK4 is stable to
        about 2.8: a margin of ~3 for configurations lighter than ``q``)."""
        return max(minimum, math.ceil(dt * self.stiffness(q) / 1.0))

    def __repr__(self) -> str:
        return (
            f"Plant({self.robot.name!r}, F_v={self.friction_v.tolist()}, "
            f"F_c={self.friction_c.tolist()}, disturbance={self.disturbance!r})"
        )


def checked_advance(
    robot: Robot, q: Any, v: Any, tau: Any, t: Any, dt: Any, substeps: Any
) -> tuple[FloatArray, FloatArray, FloatArray, float, float, int]:
    """The arguments of an engine's ``advance`` checked: ``q`` ``(nq,)``, ``v`` and ``tau``
    ``(nv,)`` finite, ``t`` finite, ``dt`` > 0 [s], ``substeps`` an integer >= 1."""
    q = check.vector("q", q, robot.nq)
    v, tau = check.vector("v", v, robot.nv), check.vector("tau", tau, robot.nv)
    t = check_time(t)
    dt = check.positive("dt", dt)
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1:
        raise check.InvalidInput(f"substeps must be an integer >= 1; got {substeps!r}")
    return q, v, tau, t, dt, int(substeps)


def _per_joint(name: str, value: Any, n: int, *, positive: bool = False) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    arr = check.vector(name, arr, n)
    if (arr < 0).any() or (positive and (arr == 0).any()):
        valid = "> 0" if positive else ">= 0"
        raise check.InvalidInput(f"{name} must be {valid} on every joint; got {arr.tolist()}")
    return arr
