"""Compiled forms (numba) of the per-period hot spots, each behind its readable original.

Issue 12 measured where a control period spends its time: the readable code makes dozens of
numpy calls per period on vectors of a few entries, and each costs about a microsecond
whatever the size.  Each function here is the compiled twin of one readable function, which
stays the reference and the documentation; ``tests/test_compiled.py`` runs both on the same
inputs (over every option they take) and requires them equal to 1e-12:

* :func:`robust_fel_signals` and :func:`robust_fel_step`: :meth:`RobustFEL._equations
  <rfel_pin.controllers.RobustFEL._equations>` before and after the regressor: the reference
  signals and the noise level, then (10), (15), (19)-(21) and the layer's decay (the
  regressor ``Y`` itself is Pinocchio's); :func:`add_hybrid_damping`, the hybrid model's
  damping ``k M0(q_d) Lambda edot`` from ``crba``'s upper triangle;
* :func:`with_friction`: the friction columns of :func:`rfel_pin.robot.friction_columns`
  appended to a rigid-body regressor, as :class:`~rfel_pin.bases.PinocchioBasis` does;
* :func:`rk4_begin`, :func:`rk4_stage`, :func:`rk4_end`: the stages of
  :func:`~rfel_pin.simulation.plant.rk4_step` on a vector-space arm, each with the force of
  :meth:`Plant.acceleration <rfel_pin.simulation.Plant.acceleration>` for the next stage
  (``aba`` stays Pinocchio's);
* :func:`record`: :meth:`Recorder.add <rfel_pin.simulation.recording.Recorder.add>`;
* :func:`saturate`, :func:`first_beyond`, :func:`sinusoids`: :meth:`Plant.saturate
  <rfel_pin.simulation.Plant.saturate>`, :meth:`DivergenceLimits.exceeded
  <rfel_pin.simulation.divergence.DivergenceLimits.exceeded>` and
  :class:`~rfel_pin.simulation.disturbance.Sinusoids`.

What a call costs besides its arithmetic (measured for issue 12, docs/architecture.md): numba
unboxes every argument at every call (about 0.15 us an array), boxes a returned array, and a
numpy view costs about what a small numpy operation does.  So the kernels write into
preallocated buffers of rows (:class:`RowBuffer`: RobustFEL's signals, the RK4's stages),
whose row views are made once, and RobustFEL's gains come packed in two arrays
(:func:`robust_fel_gains`, re-packed when a gain changes).

numba is a dependency of the package.  Where it cannot be imported, :data:`AVAILABLE` is false
and every caller runs its readable form.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

try:
    import numba
except ImportError:  # pragma: no cover - numba ships with the package's dependencies
    numba = None  # type: ignore[assignment]

#: Whether the compiled forms can be used here (numba importable).
AVAILABLE = numba is not None


def _jit(function: Any) -> Any:
    """``numba.njit(cache=True)``: compiled at the first call, then loaded from numba's cache."""
    return numba.njit(cache=True)(function) if AVAILABLE else function


@_jit
def _mat_vec(A, x):
    """``A x`` for an ``(n, m)`` matrix and an ``(m,)`` vector."""
    out = np.zeros(A.shape[0])
    for i in range(A.shape[0]):
        acc = 0.0
        for j in range(A.shape[1]):
            acc += A[i, j] * x[j]
        out[i] = acc
    return out


@_jit
def upper_mat_vec(U, x):
    """``M x`` for the symmetric ``(n, n)`` ``M`` whose upper triangle is ``U`` (its lower
    one is not read): ``Robot.mass_matrix(q) @ x`` from Pinocchio's ``crba`` output."""
    n = x.shape[0]
    out = np.zeros(n)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += (U[i, j] if i <= j else U[j, i]) * x[j]
        out[i] = acc
    return out


@_jit
def _dot(x, y):
    """``x^T y``."""
    acc = 0.0
    for i in range(x.shape[0]):
        acc += x[i] * y[i]
    return acc


#: The rows of RobustFEL's compiled workspace ``(ROWS, nv)`` (``RobustFEL._rows``), the
#: signals of the last step: ``e, edot, s, v_r, a_r, k Lambda edot, tau_pd, tau_nn, tau_r,
#: tau``.
E, E_DOT, S, V_R, A_R, K_LAMBDA_EDOT, TAU_PD, TAU_NN, TAU_R, TAU = range(10)
ROWS = 10
#: The gain matrices of ``RobustFEL._gains`` ``(3, nv, nv)``.
GAIN_LAMBDA, GAIN_P, GAIN_K_D = range(3)
#: The constants of ``RobustFEL._constants`` (gains and values derived from them).
NOISE_KEEP, NOISE_WIDTH, SIGMA_THETA, SIGMA_NOISE, GAMMA, SIGMA, PHI_MIN, DECAY, DT = range(9)


class RowBuffer:
    """A ``(rows, n)`` :attr:`array` the kernels write in place (RobustFEL's :data:`ROWS`, the
    RK4's :data:`RK4_ROWS`) and its rows as :attr:`views`, made once (a view costs as much as a
    small numpy operation).  A copy (``copy.deepcopy``, pickle) views its own array."""

    def __init__(self, rows: int, n: int) -> None:
        self.__setstate__(np.zeros((rows, n)))

    def __getstate__(self) -> np.ndarray:
        return self.array

    def __setstate__(self, array: np.ndarray) -> None:
        self.array = array
        self.views = tuple(array)


def robust_fel_gains(controller: Any) -> tuple[np.ndarray, np.ndarray]:
    """A :class:`~rfel_pin.controllers.RobustFEL`'s gains in the kernels' layout: the matrices
    ``(3, nv, nv)`` (:data:`GAIN_LAMBDA` ...) and the constants (:data:`NOISE_KEEP` ...).
    Packed by ``RobustFEL._derive`` whenever a gain changes, as each argument of a kernel costs
    its unboxing at every call."""
    c = controller
    gains = np.stack((c.Lambda, c.P, c.K_D))
    constants = [c._noise_keep, c.noise_width, c.sigma_theta, c.sigma_noise, c.gamma, c.sigma]
    return gains, np.array([*constants, c.Phi_min, c._decay, c.dt])


@_jit
def robust_fel_signals(  # the first part of RobustFEL._equations, before the regressor
    q, v, q_d, v_d, a_d, e_manifold, gains, constants, s_last, noise_power, rows
):
    """The rows ``e, edot, s, v_r, a_r, k Lambda edot`` of ``rows`` (see :data:`ROWS`);
    returns the noise power ``nu`` and the hybrid share ``k``.

    ``e = q_d - q`` (``e_manifold``, Pinocchio's difference, when not empty), ``edot = v_d -
    v``, the reference signals ``s = edot + Lambda e``, ``v_r = v_d + Lambda e``, ``a_r = a_d
    + Lambda edot`` (:meth:`SlotineLiController.reference_signals
    <rfel_pin.controllers.learning.SlotineLiController.reference_signals>`), the noise power
    ``nu`` updated with ``s`` (:meth:`RobustFEL.measure_noise
    <rfel_pin.controllers.RobustFEL.measure_noise>`; ``s_last`` empty before the first step),
    the hybrid model's share ``k`` of ``Lambda edot`` (:func:`~rfel_pin.controllers.robust.
    damping_share` of ``||edot||_P`` and the band ``noise_width w``) and ``k Lambda edot = k
    (a_r - a_d)`` [rad/s^2]."""
    n = v.shape[0]
    Lambda, P = gains[GAIN_LAMBDA], gains[GAIN_P]
    e, e_dot, s = rows[E], rows[E_DOT], rows[S]
    for i in range(n):
        e[i] = e_manifold[i] if e_manifold.shape[0] == n else q_d[i] - q[i]
        e_dot[i] = v_d[i] - v[i]
    for i in range(n):
        lam_e, lam_e_dot = 0.0, 0.0  # (Lambda e)_i, (Lambda edot)_i
        for j in range(n):
            lam_e += Lambda[i, j] * e[j]
            lam_e_dot += Lambda[i, j] * e_dot[j]
        s[i] = e_dot[i] + lam_e
        rows[V_R, i] = v_d[i] + lam_e
        rows[A_R, i] = a_d[i] + lam_e_dot
    if s_last.shape[0] == n:
        d = s - s_last
        noise_power += constants[NOISE_KEEP] * (_dot(_mat_vec(P, d), d) - noise_power)
    band = constants[NOISE_WIDTH] * math.sqrt(0.5 * noise_power)
    e_dot_norm = math.sqrt(_dot(_mat_vec(P, e_dot), e_dot))  # ||edot||_P
    share = 0.0 if e_dot_norm <= band else 1.0 - band / e_dot_norm
    for i in range(n):
        rows[K_LAMBDA_EDOT, i] = share * (rows[A_R, i] - a_d[i])
    return noise_power, share


@_jit
def with_friction(y_rigid, w, v_eps, out):
    """``out = [y_rigid, diag(w), diag(tanh(w / v_eps))]``; ``out`` is ``(n, n_rb + 2 n)`` with
    zeros off the two diagonals (a basis's own buffer)."""
    n, n_rb = y_rigid.shape
    for i in range(n):
        for j in range(n_rb):
            out[i, j] = y_rigid[i, j]
        out[i, n_rb + i] = w[i]
        out[i, n_rb + n + i] = math.tanh(w[i] / v_eps)
    return out


@_jit
def robust_fel_step(
    rows, Y, gains, constants, theta_hat, theta0, Gamma, a_hat, Phi, noise_power, cap,
    saturated, theta_next, a_next,
):  # fmt: skip
    """The rest of RobustFEL's period once the regressor ``Y`` ``(nv, p)`` is known, in the
    order of ``RobustFEL._equations``, on the signals :func:`robust_fel_signals` wrote into
    ``rows`` (the hybrid model's damping is added by the caller).

    ``Gamma`` is ``(p, p)``, or ``(1, 1)`` for a scalar gain; ``cap`` is the sampled boundary
    cap (0 when off).  Writes the rows ``tau_pd, tau_nn, tau_r, tau`` [N m] of ``rows`` and
    the next ``theta_hat`` and ``a_hat`` into ``theta_next`` ``(p,)`` and ``a_next`` ``(3,)``;
    returns the floats ``rho_hat, s_norm, Phi_eff`` and the next ``Phi``.  (Arrays are
    written into the caller's, not returned: numba's boxing of a returned array costs more
    than the arithmetic here; and the gains come packed, as each argument costs its unboxing.)
    """
    e, e_dot, s = rows[E], rows[E_DOT], rows[S]
    K_D, P = gains[GAIN_K_D], gains[GAIN_P]
    noise_width, sigma_theta = constants[NOISE_WIDTH], constants[SIGMA_THETA]
    sigma_noise, gamma, sigma = constants[SIGMA_NOISE], constants[GAMMA], constants[SIGMA]
    Phi_min, decay, dt = constants[PHI_MIN], constants[DECAY], constants[DT]
    noise = math.sqrt(0.5 * noise_power)  # w [rad/s]
    tau_pd = _mat_vec(K_D, s)  # K_D s
    tau_nn = _mat_vec(Y, theta_hat)  # Y theta_hat
    # (15) the bound estimate, ebar = [e; edot]
    e_bar_norm = math.sqrt(_dot(e, e) + _dot(e_dot, e_dot))
    y_rho = np.array([1.0, e_bar_norm, e_bar_norm * e_bar_norm])  # Y_rho (3,)
    rho_hat = _dot(y_rho, a_hat)
    # (19) in the P-norm, in a layer no thinner than Phi_eff
    P_s = _mat_vec(P, s)
    s_norm = math.sqrt(_dot(s, P_s))
    Phi_eff = max(max(Phi, Phi_min, rho_hat * noise_width * noise), rho_hat * rho_hat * cap)
    if rho_hat * s_norm > Phi_eff:
        k_r = rho_hat / s_norm
    elif Phi_eff > 0.0:
        k_r = rho_hat * rho_hat / Phi_eff
    else:
        k_r = 0.0
    # (10) the torque, with tau_r = k_r P s
    for i in range(s.shape[0]):
        tau_r = k_r * P_s[i]
        rows[TAU_PD, i], rows[TAU_NN, i], rows[TAU_R, i] = tau_pd[i], tau_nn[i], tau_r
        rows[TAU, i] = tau_pd[i] + tau_nn[i] + tau_r
    theta_next[:] = theta_hat
    a_next[:] = a_hat
    if not saturated:
        # (20) with the optional leak: theta_hat_dot = Gamma (Y^T s - sigma_theta theta_tilde)
        gradient = _mat_vec(Y.T, s)  # (p,)
        if sigma_theta != 0.0:
            gradient = gradient - sigma_theta * (theta_hat - theta0)
        theta = theta_hat + dt * _gain(Gamma, gradient)
        # the leak inside the noise band (RobustFEL.leak_weights)
        band = noise_width * noise
        if sigma_noise != 0.0 and band > 0.0:
            rate = sigma_noise * (1.0 if s_norm <= band else band / s_norm)  # [1/s]
            theta = theta - dt * _gain(Gamma, rate * (theta - theta0))
        theta_next[:] = theta
        # (21)/(28) on ||s||_P less its noise band, kept >= 0
        s_out = max(s_norm - band, 0.0)
        a_dot = gamma * s_out * y_rho - sigma * a_hat
        a_next[:] = np.maximum(a_hat + dt * a_dot, 0.0)
    return rho_hat, s_norm, Phi_eff, Phi * decay


@_jit
def add_hybrid_damping(M0_upper, rows):
    """The hybrid model's damping (docs/math.md §9.17) ``k M0(q_d) Lambda edot`` [N m] added
    to the rows ``tau_pd`` and ``tau`` of ``rows``, with ``M0``'s upper triangle from ``crba``
    (:func:`upper_mat_vec`) and the row ``k Lambda edot`` that :func:`robust_fel_signals`
    wrote."""
    tau_h = upper_mat_vec(M0_upper, rows[K_LAMBDA_EDOT])
    for i in range(tau_h.shape[0]):
        rows[TAU_PD, i] += tau_h[i]
        rows[TAU, i] += tau_h[i]


@_jit
def _gain(Gamma, x):
    """``Gamma x`` for a ``(p, p)`` gain, or ``Gamma[0, 0] x`` for a ``(1, 1)`` (scalar) one."""
    return Gamma[0, 0] * x if Gamma.shape[0] == 1 else _mat_vec(Gamma, x)


#: The rows of the compiled RK4's workspace ``(RK4_ROWS, nv)`` (``Plant._rk4``): the state
#: ``q, v``, the torque held and the friction coefficients, the stage's state ``q_s, v_s`` and
#: force, the weighted sums of the stages' velocities and accelerations.
Q, V, TAU_HELD, F_V, F_C, Q_S, V_S, FORCE, SUM_V, SUM_A = range(10)
RK4_ROWS = 10


@_jit
def rk4_begin(x, q, v, tau, F_v, F_c, v_eps, d):
    """The first RK4 stage of a step on a vector-space arm from ``(q, v)`` (copied into ``x``'s
    rows): its force ``tau - f(v) + d`` [N m], ``f(v) = F_v v + F_c tanh(v / v_eps)``, the
    generalized force of (9) that :meth:`Plant.acceleration
    <rfel_pin.simulation.Plant.acceleration>` hands to the articulated-body algorithm."""
    for i in range(v.shape[0]):
        x[Q, i], x[V, i], x[TAU_HELD, i], x[F_V, i], x[F_C, i] = q[i], v[i], tau[i], F_v[i], F_c[i]
        x[FORCE, i] = tau[i] - (F_v[i] * v[i] + F_c[i] * math.tanh(v[i] / v_eps)) + d[i]


@_jit
def rk4_stage(x, stage, a, c, v_eps, d):
    """After stage ``stage`` (1, 2 or 3) of :func:`rfel_pin.simulation.plant.rk4_step`, whose
    acceleration is ``a``: the stage's velocity ``u`` and ``a`` added to the sums (weight 1,
    2, 2), then the next stage's state ``q_s = q + c u``, ``v_s = v + c a`` and its force
    ``tau - f(v_s) + d``."""
    w = 1.0 if stage == 1 else 2.0
    for i in range(a.shape[0]):
        u = x[V, i] if stage == 1 else x[V_S, i]
        x[SUM_V, i] = w * u if stage == 1 else x[SUM_V, i] + w * u
        x[SUM_A, i] = w * a[i] if stage == 1 else x[SUM_A, i] + w * a[i]
        x[Q_S, i] = x[Q, i] + c * u
        v_s = x[V, i] + c * a[i]
        x[V_S, i] = v_s
        friction = x[F_V, i] * v_s + x[F_C, i] * math.tanh(v_s / v_eps)
        x[FORCE, i] = x[TAU_HELD, i] - friction + d[i]


@_jit
def rk4_end(x, a, h):
    """The last stage's ``v_s`` and acceleration ``a`` added to the sums, and the step's result
    in the rows ``q, v``: ``q + h/6 (v + 2 v2 + 2 v3 + v4)``, ``v + h/6 (a1 + 2 a2 + 2 a3 +
    a4)``, as :func:`rfel_pin.simulation.plant.rk4_step` sums them."""
    w = h / 6.0
    for i in range(a.shape[0]):
        x[Q, i] = x[Q, i] + w * (x[SUM_V, i] + x[V_S, i])
        x[V, i] = x[V, i] + w * (x[SUM_A, i] + a[i])


@_jit
def _put(row, k, x):
    """``row[k : k + len(x)] = x``; the next column."""
    for i in range(x.shape[0]):
        row[k + i] = x[i]
    return k + x.shape[0]


@_jit
def record(
    block, n, t, q, v, q_d, v_d, e, x, x_d, tau, tau_pd, tau_nn, tau_r, s, rho, Phi, theta, V
):
    """Row ``n`` of a :class:`~rfel_pin.simulation.recording.Recorder`'s ``block``: the series
    in the order of :data:`~rfel_pin.simulation.result.SERIES`, ``||theta||`` for the
    weights' norm, as :meth:`Recorder.add <rfel_pin.simulation.recording.Recorder.add>`."""
    row = block[n]
    row[0] = t
    k = _put(row, _put(row, _put(row, _put(row, 1, q), v), q_d), v_d)
    k = _put(row, _put(row, _put(row, k, e), x), x_d)
    k = _put(row, _put(row, _put(row, _put(row, _put(row, k, tau), tau_pd), tau_nn), tau_r), s)
    row[k], row[k + 1], row[k + 2], row[k + 3] = rho, Phi, math.sqrt(_dot(theta, theta)), V


@_jit
def sinusoids(amplitude, omega, phase, t):
    """``A_i sin(w_i t + p_i)`` [N m], as :class:`~rfel_pin.simulation.disturbance.Sinusoids`."""
    out = np.empty(amplitude.shape[0])
    for i in range(amplitude.shape[0]):
        out[i] = amplitude[i] * math.sin(omega[i] * t + phase[i])
    return out


@_jit
def saturate(tau, limit):
    """``tau`` clipped to ``[-limit, limit]`` and whether any entry changed (a NaN stays NaN and
    counts as changed), as :meth:`Plant.saturate <rfel_pin.simulation.Plant.saturate>`."""
    out = np.empty(tau.shape[0])
    clipped = False
    for i in range(tau.shape[0]):
        x = tau[i]
        if x > limit[i]:
            x = limit[i]
        elif x < -limit[i]:
            x = -limit[i]
        out[i] = x
        clipped = clipped or x != tau[i]  # NaN != NaN
    return out, clipped


@_jit
def first_beyond(v, tau, bounds):
    """The index in ``[v; tau]`` of the first entry whose size exceeds its bound or is not a
    number, else -1, as :meth:`DivergenceLimits.exceeded
    <rfel_pin.simulation.divergence.DivergenceLimits.exceeded>` tests them."""
    n = v.shape[0]
    for i in range(n + tau.shape[0]):
        x = v[i] if i < n else tau[i - n]
        if not abs(x) <= bounds[i]:
            return i
    return -1
