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
from .disturbance import Sinusoids, is_vectorised

Disturbance = Callable[[float], FloatArray]

#: Up to this many joints, :meth:`Plant.advance` integrates on Python floats (faster there).
_SCALAR_MAX_DOF = 3

#: Compiled RK4 steps of :meth:`Plant._advance_scalar`, by (joints, friction, disturbance kind).
_SCALAR_KERNELS: dict[tuple[int, bool, str], Callable[..., tuple[FloatArray, FloatArray]]] = {}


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
        # read per step: pinocchio's model.nq / model.nv cost ~0.1 us each from Python
        self._nv, self._vector_space = n, robot.model.nq == n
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
        # d at the three distinct stage times of a scalar RK4 step (t, t + h/2, t + h), for
        # the disturbances that evaluate several times in one call (disturbance.is_vectorised)
        self._d_times = np.zeros(3)
        self._d_rows = np.zeros((3, n))
        # how the RK4 paths evaluate the disturbance (_classify_disturbance), and for which
        # object: worked out again only when plant.disturbance is reassigned
        self._d_kind = "none"
        self._d_kind_for: Disturbance | None = None
        # (disturbance, compiled scalar step) of the last _advance_scalar: advance calls the
        # step straight away while plant.disturbance is that object
        self._scalar_step: tuple[Disturbance | None, Callable[..., Any]] | None = None

    def __getstate__(self) -> dict[str, Any]:
        """Pickling and ``copy.deepcopy`` leave out the compiled scalar step (a function
        made at run time, which pickle cannot name); the next :meth:`advance` finds it."""
        state = self.__dict__.copy()
        state["_scalar_step"] = None
        return state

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
        if self.disturbance is not None:
            np.add(total, self._disturbance_at(t), total)
        return total

    def _disturbance_at(self, t: float) -> FloatArray:
        """``d(t)`` copied into a buffer, called only if ``t`` is not the last call's time."""
        if t != self._d_time:
            self._d_value[:] = self.disturbance(t)  # type: ignore[misc]
            self._d_time = t
        return self._d_value

    def advance(
        self, q: FloatArray, v: FloatArray, tau: FloatArray, t: float, dt: float, substeps: int
    ) -> tuple[FloatArray, FloatArray]:
        """State after ``dt`` [s] with ``tau`` held, by ``substeps`` RK4 steps."""
        self._d_time = math.nan  # d(t) may have changed since the last call
        if self._vector_space:
            if self._nv <= _SCALAR_MAX_DOF:
                step = self._scalar_step
                if step is not None and step[0] is self.disturbance:
                    return step[1](self, q, v, tau, t, dt, substeps)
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
        operation for operation, as the general loop.  On a 7-joint arm a numpy call costs
        far more than its arithmetic, so the calls are few:

        * each stage lives in one buffer ``[q; v; qdd]`` whose first two thirds are the state
          and last two its derivative, so only ``qdd`` is copied in;
        * the friction's two products are one, ``[tanh(v / v_eps); v]`` times ``[F_c; F_v]``;
        * a disturbance of this library's (:func:`~.disturbance.is_vectorised`) is evaluated
          at the step's three distinct stage times in one ``at_times`` call; any other
          callable is called once per distinct stage time, as in the general loop.
        """
        n = self._nv
        key = (dt, substeps, self.v_eps)
        w = self._rk4
        if w is None or key != self._rk4_key:
            w = self._rk4 = _RK4Workspace(n, dt / substeps, self.v_eps)
            self._rk4_key = key
        h, hh = w.h, 0.5 * w.h
        x, x_q, x_v, x_a, k1 = w.x, w.x_q, w.x_v, w.x_a, w.k1
        xs, s_q, s_v, s_a, ks = w.xs, w.s_q, w.s_v, w.s_a, w.ks
        k_sum, tmp = w.k_sum, w.tmp
        c_half, c_h, c_sixth, c_two = w.c_half, w.c_h, w.c_sixth, w.c_two
        model, data, aba = self.model, self.data, pin.aba
        add, subtract, multiply = np.add, np.subtract, np.multiply
        divide, tanh = np.divide, np.tanh
        dist = self.disturbance
        kind = self._d_kind if dist is self._d_kind_for else self._classify_disturbance()
        batch = kind == "batch" or kind == "sines"
        d_at = None if batch or dist is None else self._disturbance_at
        rows, times, total = w.d_rows, w.d_times, self._tau_total
        d1, d2, d4 = w.d1, w.d2, w.d4
        friction = self._has_friction
        pair, pair_t, pair_v, v_eps = w.pair, w.pair_t, w.pair_v, w.v_eps
        coef = w.coef
        if friction:  # read at each step: the coefficients are public arrays
            w.coef_c[...] = self.friction_c
            w.coef_v[...] = self.friction_v
        elif dist is None:
            total[...] = tau

        def torque(vs: FloatArray, row: FloatArray, ts: float) -> FloatArray:
            """``tau - f(vs) + d`` of a stage; ``d`` is ``row`` or, if ``d_at``, ``d(ts)``."""
            if friction:
                pair_v[...] = vs
                divide(vs, v_eps, pair_t)
                tanh(pair_t, pair_t)
                multiply(pair, coef, pair)  # [F_c tanh(v / v_eps); F_v v]
                add(pair_v, pair_t, pair_v)  # f(v) = F_v v + F_c tanh(v / v_eps)
                subtract(tau, pair_v, total)
                if dist is not None:
                    add(total, row if d_at is None else d_at(ts), total)
            elif dist is not None:
                add(tau, row if d_at is None else d_at(ts), total)
            return total

        x_q[...] = q
        x_v[...] = v
        for k in range(substeps):
            tk = t + k * h
            if batch:
                times[0], times[1], times[2] = tk, tk + hh, tk + h
                dist.at_times(times, rows)  # type: ignore[union-attr]
            # stage 1 at x: x_a completes its derivative k1 = [x_v; x_a]
            x_a[...] = aba(model, data, x_q, x_v, torque(x_v, d1, tk))
            multiply(k1, c_half, tmp)
            add(x, tmp, xs)
            # stage 2 at x + h/2 k1
            s_a[...] = aba(model, data, s_q, s_v, torque(s_v, d2, tk + hh))
            multiply(ks, c_two, tmp)
            add(k1, tmp, k_sum)
            multiply(ks, c_half, tmp)
            add(x, tmp, xs)
            # stage 3 at x + h/2 k2
            s_a[...] = aba(model, data, s_q, s_v, torque(s_v, d2, tk + hh))
            multiply(ks, c_two, tmp)
            add(k_sum, tmp, k_sum)
            multiply(ks, c_h, tmp)
            add(x, tmp, xs)
            # stage 4 at x + h k3
            s_a[...] = aba(model, data, s_q, s_v, torque(s_v, d4, tk + h))
            add(k_sum, ks, k_sum)
            multiply(k_sum, c_sixth, tmp)
            add(x, tmp, x)
        out = x.copy()
        return out[:n], out[n:]

    def _advance_scalar(
        self, q: FloatArray, v: FloatArray, tau: FloatArray, t: float, dt: float, substeps: int
    ) -> tuple[FloatArray, FloatArray]:
        """:meth:`advance` for vector-space models of a few joints, on Python floats.

        For two or three joints one numpy call costs more than the arithmetic it does, so
        the state is kept in Python floats and only the forward dynamics sees arrays; the
        operations are those of the general loop, in the same order (with ``math.tanh``, and
        ``math.sin`` for a :class:`~rfel_pin.simulation.disturbance.Sinusoids` disturbance).
        The step is compiled once per number of joints and kind of plant
        (:func:`_scalar_rk4_source`): written out joint by joint, it has no loops over the
        joints, lists or per-stage function calls, which cost as much as the rest.
        """
        dist = self.disturbance
        kind = self._d_kind if dist is self._d_kind_for else self._classify_disturbance()
        key = (self._nv, self._has_friction, kind)
        kernel = _SCALAR_KERNELS.get(key)
        if kernel is None:
            kernel = _SCALAR_KERNELS[key] = _compile_scalar_rk4(*key)
        self._scalar_step = (dist, kernel)
        return kernel(self, q, v, tau, t, dt, substeps)

    def _classify_disturbance(self) -> str:
        """How the RK4 paths evaluate ``self.disturbance``, remembered for this object.

        ``"none"``; ``"sines"``, a :class:`Sinusoids` (on floats, ``math.sin``, in the scalar
        path); ``"batch"``, a disturbance of this library's, evaluated at the stage times of
        a step in one ``at_times`` call (:func:`~.disturbance.is_vectorised`); ``"call"``, any
        other callable.  Worked out once per object assigned to ``disturbance``, as it takes
        a microsecond for a sum, as long as the friction of a step.
        """
        dist = self.disturbance
        if dist is None:
            kind = "none"
        elif type(dist) is Sinusoids and dist.amplitude.size == self._nv:
            kind = "sines"
        elif is_vectorised(dist):
            kind = "batch"
        else:
            kind = "call"
        self._d_kind, self._d_kind_for = kind, dist
        return kind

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

    ``x`` and ``xs`` (the state and a stage's state, ``[q; v]``) are the first two thirds of
    ``[q; v; qdd]`` buffers whose last two thirds, ``k1`` and ``ks``, are their derivatives
    ``[v; qdd]``.  The constants are vectors filled with the scalar, which numpy multiplies
    faster than a Python float and with the same result.
    """

    def __init__(self, n: int, h: float, v_eps: float) -> None:
        self.h = h
        z = np.zeros
        whole, stage = z(3 * n), z(3 * n)
        self.x, self.x_q, self.x_v, self.x_a = whole[: 2 * n], whole[:n], whole[n:-n], whole[-n:]
        self.k1 = whole[n:]
        self.xs, self.s_q, self.s_v, self.s_a = stage[: 2 * n], stage[:n], stage[n:-n], stage[-n:]
        self.ks = stage[n:]
        self.k_sum, self.tmp = z(2 * n), z(2 * n)
        self.c_half = np.full(2 * n, 0.5 * h)
        self.c_h = np.full(2 * n, h)
        self.c_sixth = np.full(2 * n, h / 6.0)
        self.c_two = np.full(2 * n, 2.0)
        self.v_eps = np.full(n, v_eps)
        # friction: [tanh(v / v_eps); v] times [F_c; F_v] in one product
        self.pair, self.coef = z(2 * n), z(2 * n)
        self.pair_t, self.pair_v = self.pair[:n], self.pair[n:]
        self.coef_c, self.coef_v = self.coef[:n], self.coef[n:]
        # d at the step's stage times t, t + h/2, t + h (a vectorised disturbance)
        self.d_times, self.d_rows = z(3), z((3, n))
        self.d1, self.d2, self.d4 = self.d_rows


def _compile_scalar_rk4(
    n: int, friction: bool, kind: str
) -> Callable[..., tuple[FloatArray, FloatArray]]:
    """The function ``rk4(plant, q, v, tau, t, dt, substeps)`` of :func:`_scalar_rk4_source`."""
    namespace: dict[str, Any] = {"aba": pin.aba, "tanh": math.tanh, "sin": math.sin}
    namespace.update(nan=math.nan, np=np)
    source = _scalar_rk4_source(n, friction, kind)
    name = f"<rfel_pin scalar RK4: {n} joints, friction {friction}, disturbance {kind}>"
    exec(compile(source, name, "exec"), namespace)
    return namespace["rk4"]


def _scalar_rk4_source(n: int, friction: bool, kind: str) -> str:
    """Source of :meth:`Plant._advance_scalar`'s RK4 step, written out for ``n`` joints.

    Why generated: on two joints the loops over the joints, the lists and a function call per
    stage of a generic float loop cost more than the four forward dynamics; written out, the
    step is only float arithmetic and the buffers ``aba`` needs.  The operations are those of
    the general loop in :meth:`Plant.advance`, in the same order.  To read one, print
    ``_scalar_rk4_source(2, True, "sines")``.

    In the templates ``@`` stands for a joint: ``each`` repeats a line for every joint,
    ``row`` lists a name for every joint.  ``friction`` adds ``F_v v + F_c tanh(v / v_eps)``;
    ``kind`` is the disturbance (:meth:`Plant._classify_disturbance`): ``"none"``;
    ``"sines"``, a :class:`Sinusoids` on floats with ``math.sin``; ``"batch"``, one
    ``at_times`` call for the step's three distinct stage times ``t1, t2, t4``; ``"call"``,
    any callable, called whenever the stage time differs from the last call's (once per
    distinct time in a row) and copied into a buffer, so it may return one of its own.
    """

    def each(*lines: str) -> list[str]:
        return [line.replace("@", str(i)) for line in lines for i in range(n)]

    def row(name: str) -> str:
        return ", ".join(name.replace("@", str(i)) for i in range(n))

    def stage(s: int, q: str, v: str, t: str) -> list[str]:
        """Stage ``s`` at ``(q, v)`` and time ``t``: its accelerations ``a{s}_@``."""
        lines = []
        if kind == "call":
            lines += [f"if {t} != d_time:", f"    d_buf[:] = dist({t})"]
            lines += [f"    [{row('d@')}] = d_buf.tolist()", f"    d_time = {t}"]
        elif kind == "sines" and s != 3:  # stage 3 is at stage 2's time
            lines += each(f"d@ = A@ * sin(W@ * {t} + P@)")
        lines += each(f"qb[@] = {q}", f"vb[@] = {v}")
        total = f"u@ - (fv@ * {v} + fc@ * tanh({v} / v_eps))" if friction else "u@"
        if kind == "batch":
            total += f" + d_{t}_@"
        elif kind != "none":
            total += " + d@"
        if friction or kind != "none":
            lines += each(f"tb[@] = {total}")
        return [*lines, f"[{row(f'a{s}_@')}] = aba(model, data, qb, vb, tb).tolist()"]

    head = [
        "model, data = plant.model, plant.data",
        "qb, vb, tb = plant._small_q, plant._small_v, plant._tau_total",
        f"[{row('q@')}] = q.tolist()",
        f"[{row('v@')}] = v.tolist()",
        f"[{row('u@')}] = tau.tolist()",
        "h = dt / substeps",
        "hh, h6 = 0.5 * h, h / 6.0",
    ]
    if friction:
        head += [f"[{row('fv@')}] = plant.friction_v.tolist()"]
        head += [f"[{row('fc@')}] = plant.friction_c.tolist()", "v_eps = plant.v_eps"]
    elif kind == "none":
        head += each("tb[@] = u@")  # the same total torque at every stage
    if kind != "none":
        head += ["dist = plant.disturbance"]
    if kind == "sines":
        head += [f"[{row('A@')}] = dist.amplitude.tolist()"]
        head += [f"[{row('W@')}] = dist.omega.tolist()", f"[{row('P@')}] = dist.phase.tolist()"]
    elif kind == "batch":
        head += ["times, rows = plant._d_times, plant._d_rows"]
    elif kind == "call":
        head += ["d_buf, d_time = plant._d_value, nan"]
    loop = ["t1 = t + k * h", "t2 = t1 + hh", "t4 = t1 + h"]
    if kind == "batch":
        loop += ["times[0], times[1], times[2] = t1, t2, t4"]
        loop += [f"[{row('d_t1_@')}], [{row('d_t2_@')}], [{row('d_t4_@')}] = "]
        loop[-1] += "dist.at_times(times, rows).tolist()"
    loop += stage(1, "q@", "v@", "t1")
    loop += each("q2_@ = q@ + hh * v@", "v2_@ = v@ + hh * a1_@")
    loop += stage(2, "q2_@", "v2_@", "t2")
    loop += each("q3_@ = q@ + hh * v2_@", "v3_@ = v@ + hh * a2_@")
    loop += stage(3, "q3_@", "v3_@", "t2")
    loop += each("q4_@ = q@ + h * v3_@", "v4_@ = v@ + h * a3_@")
    loop += stage(4, "q4_@", "v4_@", "t4")
    loop += each("q@ = q@ + h6 * (v@ + 2.0 * v2_@ + 2.0 * v3_@ + v4_@)")
    loop += each("v@ = v@ + h6 * (a1_@ + 2.0 * a2_@ + 2.0 * a3_@ + a4_@)")
    # into the buffers and copied: cheaper than np.array of a list
    tail = [*each("qb[@] = q@", "vb[@] = v@"), "return qb.copy(), vb.copy()"]
    body = [*head, "for k in range(substeps):", *("    " + line for line in loop), *tail]
    return "def rk4(plant, q, v, tau, t, dt, substeps):\n" + "".join(f"    {b}\n" for b in body)


def _per_joint(name: str, value: Any, n: int, *, positive: bool = False) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    arr = check.vector(name, arr, n)
    if (arr < 0).any() or (positive and (arr == 0).any()):
        valid = "> 0" if positive else ">= 0"
        raise check.InvalidInput(f"{name} must be {valid} on every joint; got {arr.tolist()}")
    return arr
