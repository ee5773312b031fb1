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
from .disturbance import Sinusoids

Disturbance = Callable[[float], FloatArray]

#: Up to this many joints, :meth:`Plant.advance` integrates on Python floats (faster there).
_SCALAR_MAX_DOF = 3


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
        # Workspace of the per-step path (advance, _saturate): allocated once, reused.
        self._f = np.zeros(n)
        self._g = np.zeros(n)
        self._d_value = np.zeros(n)
        self._d_time = math.nan  # time of the disturbance held in _d_value (nan: none)
        self._clipped = np.zeros(n)
        self._low = np.zeros(n)
        self._rk4_key: tuple[float, int, float] | None = None
        self._rk4: _RK4Workspace | None = None
        self._small_q = np.zeros(n)
        self._small_v = np.zeros(n)

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Unpickling and ``copy.deepcopy``: the RK4 workspace (views of its buffers) is
        rebuilt at the next :meth:`advance`."""
        self.__dict__.update(state)
        self._rk4, self._rk4_key = None, None

    def friction(self, v: FloatArray) -> FloatArray:
        """``f(v) = F_v v + F_c tanh(v / v_eps)`` [N m]."""
        return self.friction_v * v + self.friction_c * smooth_sign(v, self.v_eps)

    def saturate(self, tau: FloatArray) -> tuple[FloatArray, bool]:
        """``tau`` clipped at the torque limits, and whether any joint was clipped."""
        if self.torque_limit is None:
            return tau, False
        clipped = np.clip(tau, -self.torque_limit, self.torque_limit)
        return clipped, bool((clipped != tau).any())

    def _saturate(self, tau: FloatArray) -> tuple[FloatArray, bool]:
        """:meth:`saturate` into a buffer reused by the next call (the simulator's path)."""
        limit = self.torque_limit
        if limit is None:
            return tau, False
        out, low = self._clipped, self._low
        np.negative(limit, low)
        np.minimum(tau, limit, out=out)
        np.maximum(out, low, out=out)  # == np.clip(tau, -limit, limit), NaN kept
        return out, out.tolist() != tau.tolist()  # NaN != NaN: a NaN counts as clipped

    def acceleration(self, q: FloatArray, v: FloatArray, tau: FloatArray, t: float) -> FloatArray:
        """Forward dynamics ``qdd`` for the applied torque ``tau`` at time ``t``."""
        self._d_time = math.nan
        return pin.aba(self.model, self.data, q, v, self._total_torque(v, tau, t, self.v_eps))

    def _total_torque(self, v: FloatArray, tau: FloatArray, t: float, v_eps: Any) -> FloatArray:
        """``tau - f(v) + d(t)`` in a buffer; ``v_eps`` is the scalar or a vector filled with it.

        ``d`` is called once per distinct time in a row (RK4's two mid-point stages share
        theirs): its value is copied, so a disturbance may return a buffer of its own.
        """
        total = self._tau_total
        if self._has_friction:
            f, g = self._f, self._g
            np.divide(v, v_eps, f)
            np.tanh(f, f)
            np.multiply(f, self.friction_c, f)
            np.multiply(self.friction_v, v, g)
            np.add(g, f, g)
            np.subtract(tau, g, total)
        else:
            total[:] = tau
        disturbance = self.disturbance
        if disturbance is not None:
            if t != self._d_time:
                self._d_value[:] = disturbance(t)
                self._d_time = t
            np.add(total, self._d_value, total)
        return total

    def advance(
        self, q: FloatArray, v: FloatArray, tau: FloatArray, t: float, dt: float, substeps: int
    ) -> tuple[FloatArray, FloatArray]:
        """State after ``dt`` [s] with ``tau`` held, by ``substeps`` RK4 steps."""
        self._d_time = math.nan  # d(t) may have changed since the last call
        if self.model.nq == self.model.nv:
            if self.model.nv <= _SCALAR_MAX_DOF:
                return self._advance_scalar(q, v, tau, t, dt, substeps)
            return self._advance_vector_space(q, v, tau, t, dt, substeps)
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

    def _advance_vector_space(
        self, q: FloatArray, v: FloatArray, tau: FloatArray, t: float, dt: float, substeps: int
    ) -> tuple[FloatArray, FloatArray]:
        """:meth:`advance` for models whose joints all have ``nq == nv`` (revolute, prismatic).

        Their ``integrate`` is plain addition, so RK4 runs on the stacked state
        ``x = [q; v]`` (derivative ``[v; qdd]``) in preallocated buffers: the same arithmetic,
        operation for operation, as the general loop, with two vector operations per stage
        instead of four and no temporary arrays.
        """
        key = (dt, substeps, self.v_eps)
        w = self._rk4
        if w is None or key != self._rk4_key:
            w = self._rk4 = _RK4Workspace(self.model.nv, dt / substeps, self.v_eps)
            self._rk4_key = key
        h, hh = w.h, 0.5 * w.h
        x, xs, k_sum, dx, tmp = w.x, w.xs, w.k_sum, w.dx, w.tmp
        x_q, x_v, xs_q, xs_v = w.x_q, w.x_v, w.xs_q, w.xs_v
        dx_v, dx_a, k_v, k_a = w.dx_v, w.dx_a, w.k_v, w.k_a
        c_half, c_h, c_sixth, c_two, v_eps = w.c_half, w.c_h, w.c_sixth, w.c_two, w.v_eps
        model, data, aba, total = self.model, self.data, pin.aba, self._total_torque
        add, multiply = np.add, np.multiply
        x_q[:] = q
        x_v[:] = v
        for k in range(substeps):
            tk = t + k * h
            # stage 1 at x, its derivative straight into the RK4 sum
            k_v[:] = x_v
            k_a[:] = aba(model, data, x_q, x_v, total(x_v, tau, tk, v_eps))
            multiply(k_sum, c_half, tmp)
            add(x, tmp, xs)
            # stage 2 at x + h/2 k1
            dx_v[:] = xs_v
            dx_a[:] = aba(model, data, xs_q, xs_v, total(xs_v, tau, tk + hh, v_eps))
            multiply(dx, c_two, tmp)
            add(k_sum, tmp, k_sum)
            multiply(dx, c_half, tmp)
            add(x, tmp, xs)
            # stage 3 at x + h/2 k2
            dx_v[:] = xs_v
            dx_a[:] = aba(model, data, xs_q, xs_v, total(xs_v, tau, tk + hh, v_eps))
            multiply(dx, c_two, tmp)
            add(k_sum, tmp, k_sum)
            multiply(dx, c_h, tmp)
            add(x, tmp, xs)
            # stage 4 at x + h k3
            dx_v[:] = xs_v
            dx_a[:] = aba(model, data, xs_q, xs_v, total(xs_v, tau, tk + h, v_eps))
            add(k_sum, dx, k_sum)
            multiply(k_sum, c_sixth, tmp)
            add(x, tmp, x)
        out = x.copy()
        n = self.model.nv
        return out[:n], out[n:]

    def _advance_scalar(
        self, q: FloatArray, v: FloatArray, tau: FloatArray, t: float, dt: float, substeps: int
    ) -> tuple[FloatArray, FloatArray]:
        """:meth:`advance` for vector-space models of a few joints, on Python floats.

        For two or three joints one numpy call costs more than the arithmetic it does, so
        the state is kept in Python floats and only the forward dynamics sees arrays; the
        operations are those of the general loop, in the same order (with ``math.tanh``, and
        ``math.sin`` for a :class:`~rfel_pin.simulation.disturbance.Sinusoids` disturbance).
        """
        n = self.model.nv
        h = dt / substeps
        hh, h6 = 0.5 * h, h / 6.0
        model, data, aba, tanh, sin = self.model, self.data, pin.aba, math.tanh, math.sin
        qb, vb, tb = self._small_q, self._small_v, self._tau_total
        tau_l = tau.tolist()
        fv, fc, v_eps = self.friction_v.tolist(), self.friction_c.tolist(), self.v_eps
        friction = self._has_friction
        disturbance = self.disturbance
        d_buf = self._d_value
        d_time, d_val = math.nan, [0.0] * n
        idx = range(n)
        sines = None
        if type(disturbance) is Sinusoids and disturbance.amplitude.size == n:
            # its A sin(w t + p), evaluated here on floats (a numpy call per term costs more)
            sines = list(
                zip(
                    disturbance.amplitude.tolist(),
                    disturbance.omega.tolist(),
                    disturbance.phase.tolist(),
                    strict=True,
                )
            )

        def acc(qs: list[float], vs: list[float], ts: float) -> list[float]:
            nonlocal d_time, d_val
            if disturbance is not None and ts != d_time:
                if sines is not None:
                    d_val = [a * sin(w * ts + p) for a, w, p in sines]
                else:
                    d_buf[:] = disturbance(ts)  # any (nv,) sequence, as in the general loop
                    d_val = d_buf.tolist()
                d_time = ts
            for i in idx:
                x = vs[i]
                qb[i] = qs[i]
                vb[i] = x
                tot = tau_l[i] - (fv[i] * x + fc[i] * tanh(x / v_eps)) if friction else tau_l[i]
                tb[i] = tot + d_val[i] if disturbance is not None else tot
            return aba(model, data, qb, vb, tb).tolist()

        ql, vl = q.tolist(), v.tolist()
        for k in range(substeps):
            tk = t + k * h
            a1 = acc(ql, vl, tk)
            q2 = [ql[i] + hh * vl[i] for i in idx]
            v2 = [vl[i] + hh * a1[i] for i in idx]
            a2 = acc(q2, v2, tk + hh)
            q3 = [ql[i] + hh * v2[i] for i in idx]
            v3 = [vl[i] + hh * a2[i] for i in idx]
            a3 = acc(q3, v3, tk + hh)
            q4 = [ql[i] + h * v3[i] for i in idx]
            v4 = [vl[i] + h * a3[i] for i in idx]
            a4 = acc(q4, v4, tk + h)
            ql = [ql[i] + h6 * (vl[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]) for i in idx]
            vl = [vl[i] + h6 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]) for i in idx]
        return np.array(ql), np.array(vl)

    def stiffness(self, q: FloatArray) -> float:
        """Largest rate [1/s] of the friction dynamics at ``q``: ``lambda_max(M^-1 D)``.

        ``D = diag(F_v + F_c / v_eps)`` is the friction's slope at zero velocity: the smoothed
        Coulomb term makes the ODE stiff on a light wrist, and :meth:`auto_substeps` keeps RK4
        stable on it.  (The eigenvalues of ``M^-1 D`` are those of ``D^1/2 M^-1 D^1/2``.)
        """
        if not self._has_friction:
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


class _RK4Workspace:
    """Buffers and constants of :meth:`Plant._advance_vector_space` for one substep ``h``.

    The constants are vectors filled with the scalar, which numpy multiplies faster than a
    Python float and with the same result.
    """

    def __init__(self, n: int, h: float, v_eps: float) -> None:
        self.h = h
        z = np.zeros
        self.x, self.xs, self.k_sum, self.dx, self.tmp = (z(2 * n) for _ in range(5))
        self.x_q, self.x_v = self.x[:n], self.x[n:]
        self.xs_q, self.xs_v = self.xs[:n], self.xs[n:]
        self.dx_v, self.dx_a = self.dx[:n], self.dx[n:]
        self.k_v, self.k_a = self.k_sum[:n], self.k_sum[n:]
        self.c_half = np.full(2 * n, 0.5 * h)
        self.c_h = np.full(2 * n, h)
        self.c_sixth = np.full(2 * n, h / 6.0)
        self.c_two = np.full(2 * n, 2.0)
        self.v_eps = np.full(n, v_eps)


def _per_joint(name: str, value: Any, n: int, *, positive: bool = False) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    arr = check.vector(name, arr, n)
    if (arr < 0).any() or (positive and (arr == 0).any()):
        valid = "> 0" if positive else ">= 0"
        raise check.InvalidInput(f"{name} must be {valid} on every joint; got {arr.tolist()}")
    return arr
