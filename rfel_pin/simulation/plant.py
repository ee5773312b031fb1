"""The simulated arm: true dynamics, friction, disturbance, actuator limits, RK4 integration."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from .. import _validation as check
from .._validation import FloatArray
from ..robot import COULOMB_SMOOTHING, Robot, smooth_sign

Disturbance = Callable[[float], FloatArray]


class Plant:
    """The "real" arm of a simulation, which may differ from the controller's model.

    Dynamics (9), ``M qdd + C qd + g + f(qd) = tau + d(t)``, with friction
    ``f(qd) = F_v qd + F_c tanh(qd / v_eps)`` (the sign smoothed over ``v_eps`` so the ODE
    stays Lipschitz; the same smoothing as the friction columns of the Pinocchio basis) and
    the torque clipped at ``torque_limit``.  Integration is RK4 over ``substeps`` equal
    sub-intervals of each control period, the torque held constant (zero-order hold) and
    ``d(t)`` evaluated at the RK4 stages; configurations move with Pinocchio's ``integrate``
    so continuous joints stay on their circle.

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
        self._has_friction = bool(self.friction_v.any() or self.friction_c.any())
        self._tau_total = np.zeros(n)

    def friction(self, v: FloatArray) -> FloatArray:
        """``f(v) = F_v v + F_c tanh(v / v_eps)`` [N m]."""
        return self.friction_v * v + self.friction_c * smooth_sign(v, self.v_eps)

    def saturate(self, tau: FloatArray) -> tuple[FloatArray, bool]:
        """``tau`` clipped at the torque limits, and whether any joint was clipped."""
        if self.torque_limit is None:
            return tau, False
        clipped = np.clip(tau, -self.torque_limit, self.torque_limit)
        return clipped, bool((clipped != tau).any())

    def acceleration(self, q: FloatArray, v: FloatArray, tau: FloatArray, t: float) -> FloatArray:
        """Forward dynamics ``qdd`` for the applied torque ``tau`` at time ``t``."""
        total = self._tau_total
        total[:] = tau
        if self._has_friction:
            total -= self.friction(v)
        if self.disturbance is not None:
            total += self.disturbance(t)
        return pin.aba(self.model, self.data, q, v, total)

    def advance(
        self, q: FloatArray, v: FloatArray, tau: FloatArray, t: float, dt: float, substeps: int
    ) -> tuple[FloatArray, FloatArray]:
        """State after ``dt`` [s] with ``tau`` held, by ``substeps`` RK4 steps."""
        h = dt / substeps
        model = self.model
        acc = self.acceleration
        for k in range(substeps):
            tk = t + k * h
            a1 = acc(q, v, tau, tk).copy()
            v2 = v + 0.5 * h * a1
            q2 = pin.integrate(model, q, 0.5 * h * v)
            a2 = acc(q2, v2, tau, tk + 0.5 * h).copy()
            v3 = v + 0.5 * h * a2
            q3 = pin.integrate(model, q, 0.5 * h * v2)
            a3 = acc(q3, v3, tau, tk + 0.5 * h).copy()
            v4 = v + h * a3
            q4 = pin.integrate(model, q, h * v3)
            a4 = acc(q4, v4, tau, tk + h)
            q = pin.integrate(model, q, (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4))
            v = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        return q, v

    def stiffness(self, q: FloatArray) -> float:
        """Largest rate [1/s] of the friction dynamics at ``q``: ``(F_v + F_c / v_eps) / M_ii``.

        The smoothed Coulomb term has slope ``F_c / v_eps`` at zero velocity, which on a light
        wrist makes the ODE stiff; :func:`auto_substeps` keeps RK4 stable on it.
        """
        if not self._has_friction:
            return 0.0
        m = self.robot.mass_matrix(q)
        m_min = float(np.linalg.eigvalsh(m).min())
        slope = self.friction_v + self.friction_c / self.v_eps
        return float(slope.max()) / max(m_min, 1e-9)

    def auto_substeps(self, q: FloatArray, dt: float, *, minimum: int = 1) -> int:
        """RK4 substeps per control period so that ``h * stiffness <= 1`` (RK4 is stable to
        about 2.8: a margin of ~3 for configurations lighter than ``q``)."""
        return max(minimum, math.ceil(dt * self.stiffness(q) / 1.0))

    def __repr__(self) -> str:
        return (
            f"Plant({self.robot.name!r}, F_v={self.friction_v.tolist()}, "
            f"F_c={self.friction_c.tolist()}, disturbance={self.disturbance!r})"
        )


def _per_joint(name: str, value: Any, n: int, *, positive: bool = False) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    arr = check.vector(name, arr, n)
    if (arr < 0).any() or (positive and (arr == 0).any()):
        valid = "> 0" if positive else ">= 0"
        raise check.InvalidInput(f"{name} must be {valid} on every joint; got {arr.tolist()}")
    return arr
