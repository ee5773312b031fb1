"""The simulated arm: true dynamics (9), friction, disturbance, torque limits, RK4 integration.

:class:`Plant` is the Pinocchio engine of :func:`~rfel_pin.simulation.simulate` (the
:class:`~rfel_pin.simulation.devices.Engine` protocol): :meth:`Plant.saturate` clips the
torque at the actuators' limits and :meth:`Plant.advance` integrates the dynamics over one
control period with the torque held, by :func:`rk4_step`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from .. import _validation as check
from .. import compiled
from .._validation import FloatArray
from ..robot import COULOMB_SMOOTHING, Robot
from ..trajectories.base import check_time

Disturbance = Callable[[float], FloatArray]

#: The engines :func:`~rfel_pin.simulation.simulate` and :meth:`Scenario.plant
#: <rfel_pin.simulation.Scenario.plant>` accept by name: this module's :class:`Plant`, and
#: a MuJoCo model of the same URDF (``rfel_pin.simulation.mujoco_plant``, optional extra).
ENGINES = ("pinocchio", "mujoco")

#: ``qdd(q, v, t)``: the joint acceleration [rad/s^2] at state ``(q, v)`` and time ``t`` [s].
Acceleration = Callable[[FloatArray, FloatArray, float], FloatArray]


def rk4_step(
    model: pin.Model, qdd: Acceleration, q: FloatArray, v: FloatArray, t: float, h: float
) -> tuple[FloatArray, FloatArray]:
    """One classical Runge-Kutta step of ``q' = v, v' = qdd(q, v, t)`` over ``h`` [s].

    The configuration lives on the joints' manifold: every ``q + dt v`` of the textbook
    scheme is ``pin.integrate(model, q, dt v)``, which for revolute and prismatic joints is
    that sum and keeps a continuous joint's ``(cos, sin)`` pair on its circle.  ``q`` has
    shape ``(nq,)``, ``v`` and the accelerations ``(nv,)``.
    """
    a1 = qdd(q, v, t)
    q2, v2 = pin.integrate(model, q, 0.5 * h * v), v + 0.5 * h * a1
    a2 = qdd(q2, v2, t + 0.5 * h)
    q3, v3 = pin.integrate(model, q, 0.5 * h * v2), v + 0.5 * h * a2
    a3 = qdd(q3, v3, t + 0.5 * h)
    q4, v4 = pin.integrate(model, q, h * v3), v + h * a3
    a4 = qdd(q4, v4, t + h)
    q_next = pin.integrate(model, q, (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4))
    v_next = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return q_next, v_next


class Plant:
    """The "real" arm of a simulation, which may differ from the controller's model.

    Dynamics (9), ``M(q) qdd + C(q, qd) qd + g(q) + f(qd) = tau + d(t)``, with friction
    ``f(qd) = F_v qd + F_c tanh(qd / v_eps)`` (the sign smoothed over ``v_eps`` so the ODE
    stays Lipschitz; the same smoothing as the friction columns of the Pinocchio basis) and
    the torque clipped at ``torque_limit`` by :meth:`saturate`.  :meth:`advance` integrates
    over ``substeps`` equal sub-intervals of each control period by :func:`rk4_step`, the
    torque held constant (zero-order hold) and ``d(t)`` evaluated at the RK4 stage times.

    Args:
        robot: the true arm (see :meth:`Robot.with_parameters`, :meth:`Robot.with_payload`).
        friction_v: viscous coefficients ``F_v`` [N m s/rad] (scalar or per joint, >= 0).
        friction_c: Coulomb coefficients ``F_c`` [N m] (scalar or per joint, >= 0).
        disturbance: ``d(t)`` [N m], a callable returning an ``(nv,)`` array, or ``None``.
        torque_limit: ``True`` for the URDF effort limits, ``None``/``False`` for none, or
            explicit per-joint limits [N m].
        v_eps: velocity scale of the Coulomb smoothing [rad/s].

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
        self.v_eps = check.positive("v_eps", v_eps)
        self.disturbance = disturbance
        if torque_limit is True:
            limit = robot.effort_limit
            self.torque_limit: FloatArray | None = np.where(limit > 0, limit, np.inf)
        elif torque_limit is None or torque_limit is False:
            self.torque_limit = None
        else:
            self.torque_limit = _per_joint("torque_limit", torque_limit, n, positive=True)
        #: Whether :meth:`advance` and :meth:`saturate` run compiled (a vector-space arm, numba
        #: importable); ``False`` runs their readable forms (:func:`rk4_step`), which the
        #: compiled ones are tested equal to.
        self.compiled = compiled.AVAILABLE and robot.nq == robot.nv
        self._rk4, self._no_disturbance = compiled.RowBuffer(compiled.RK4_ROWS, n), np.zeros(n)

    def friction(self, v: FloatArray) -> FloatArray:
        """``f(v) = F_v v + F_c tanh(v / v_eps)`` [N m], shape ``(nv,)`` (the smoothed sign of
        :func:`~rfel_pin.robot.smooth_sign`)."""
        return self.friction_v * v + self.friction_c * np.tanh(v / self.v_eps)

    def saturate(self, tau: FloatArray) -> tuple[FloatArray, bool]:
        """``tau`` clipped at the torque limits [N m], and whether any joint was clipped.

        A NaN entry stays NaN and counts as clipped (the run then stops as diverged).
        """
        if self.torque_limit is None:
            return tau, False
        limit = self.torque_limit
        if self.compiled:  # the same, compiled (rfel_pin.compiled)
            return compiled.saturate(tau, limit)
        clipped = np.minimum(np.maximum(tau, -limit), limit)  # NaN propagates
        return clipped, bool((clipped != tau).any())

    def acceleration(self, q: FloatArray, v: FloatArray, tau: FloatArray, t: float) -> FloatArray:
        """Forward dynamics of (9): ``qdd = M^-1 (tau - f(v) + d(t) - C v - g)`` [rad/s^2].

        Computed by Pinocchio's articulated-body algorithm, which returns a fresh ``(nv,)``
        array.
        """
        total = tau - self.friction(v)
        if self.disturbance is not None:
            total = total + self.disturbance(t)
        return pin.aba(self.model, self.data, q, v, total)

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
        if self.compiled:  # the same RK4 through rfel_pin.compiled, tested equal
            return self._advance_compiled(q, v, tau, t, h, substeps)

        def qdd(q: FloatArray, v: FloatArray, t: float) -> FloatArray:
            return self.acceleration(q, v, tau, t)

        for k in range(substeps):
            q, v = rk4_step(self.model, qdd, q, v, t + k * h, h)
        return q, v

    def _advance_compiled(
        self, q: FloatArray, v: FloatArray, tau: FloatArray, t: float, h: float, substeps: int
    ) -> tuple[FloatArray, FloatArray]:
        """:meth:`advance` on a vector-space arm (``q + dt v`` is ``pin.integrate``): the stages
        of :func:`rk4_step` with :meth:`acceleration`'s force and the state sums compiled
        (:mod:`rfel_pin.compiled`), on the rows of one buffer (``_rk4``) written in place."""
        model, data, aba, d = self.model, self.data, pin.aba, self._disturbance
        x = self._rk4.array  # (RK4_ROWS, nv)
        x_q, x_v, _, _, _, q_s, v_s, force, _, _ = self._rk4.views
        F_v, F_c, v_eps, c = self.friction_v, self.friction_c, self.v_eps, 0.5 * h
        for k in range(substeps):
            t0 = t + k * h  # d(t) at every stage, as rk4_step calls it
            compiled.rk4_begin(x, q, v, tau, F_v, F_c, v_eps, d(t0))
            compiled.rk4_stage(x, 1, aba(model, data, x_q, x_v, force), c, v_eps, d(t0 + c))
            compiled.rk4_stage(x, 2, aba(model, data, q_s, v_s, force), c, v_eps, d(t0 + c))
            compiled.rk4_stage(x, 3, aba(model, data, q_s, v_s, force), h, v_eps, d(t0 + h))
            compiled.rk4_end(x, aba(model, data, q_s, v_s, force), h)
            q, v = x_q, x_v
        return x_q.copy(), x_v.copy()

    def _disturbance(self, t: float) -> FloatArray:
        """``d(t)`` [N m] as a float array (a user's may return a list), zeros without one."""
        if self.disturbance is None:
            return self._no_disturbance
        return np.asarray(self.disturbance(t), dtype=float)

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
