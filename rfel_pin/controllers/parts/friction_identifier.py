"""The friction identifier: the whole model fitted by least squares to the torque the motors
applied, and the weights' friction columns pulled towards the fit's friction."""

from __future__ import annotations

import math
from collections import deque
from typing import TYPE_CHECKING, Any

import numpy as np

from ..._validation import FloatArray
from ...exceptions import InvalidInput
from ...loop import loop_bandwidths
from .base import Part, Point

if TYPE_CHECKING:
    from ..robust import RobustFEL

#: The smallest information of a direction of the parameters, relative to the mean of all of
#: them, that the fit follows: a direction excited less keeps ``theta0``'s value (a numerical
#: guard, far below any direction the trajectory moves).
RIDGE = 1e-6
#: A filter's memory in time constants: a sample weighs ``exp(-3) = 5 %`` after it.
MEMORY = 3.0


class FrictionIdentifier(Part):
    """Fits all the basis's weights by least squares to the torque the motors applied, then
    pulls the weights' friction columns (the basis's ``"viscous"`` and ``"coulomb"`` groups,
    ``F``) towards the fit's after (20)'s step::

        a_k   = (v_k - v_k-1) / dt,  v_m = (v_k + v_k-1) / 2,  q_m = q_k (+) (-t_v v_m)
        W_k  += h (Y(q_m, v_m, a_k) - W_k),  u_k += h (tau_applied - u_k)
        h     = 1 - exp(-lam_f dt)
        theta_fit = argmin  sum_k dt ||W_k x - u_k||^2 + ||x - theta0||^2_diag(r)
        r_j  = sum_k dt 1/2 ||W_k[:, j] - W_k-1[:, j]||^2  (+ a numerical guard)
        e_F  = sqrt(diag(A^-1)_F  sum_k dt ||u_k - W_k theta_fit||^2),  A = info + diag(r)
        info = sum_k dt W_k^T W_k
        g    = theta_hat_F - theta_fit_F,   g <- sign(g) max(|g| - e_F, 0)
        theta_hat -= dt sigma Gamma[:, F] Gamma_FF^-1 g

    ``Y = basis.classic(q, v, a)`` is the full dynamics ``M a + C v + g + friction`` (nv, p).
    It is evaluated at the period's midpoint, where the mean acceleration ``a_k`` is
    second-order accurate: ``t_v = dt / 2`` plus the declared ``velocity_lag``, so that the
    position is taken as late as the velocity estimate.  The first-order filter at ``lam_f``
    acts on both sides, so the differenced velocity's noise reaches the fit through the
    filter only.

    ``tau_applied`` is the torque the motors applied over the interval ``a_k`` is the mean
    of.  On a declared loop (:class:`~rfel_pin.loop.Loop`) it is the command of ``1 +
    round(torque_delay / dt) + round((measurement_delay + velocity_lag) / dt)`` periods
    before; on an undeclared loop that of the period before, as on the exact loop.  Periods
    whose torque may have been clipped (a saturated report, then the loop's delay and the
    filter's memory) are left out of the fit.

    ``sigma`` is the budget's adaptation frequency ``kappa / 3``
    (:func:`~rfel_pin.loop.loop_bandwidths`): the model may change no faster than (20) is
    allowed to.  ``lam_f`` is the reference's own frequency ``omega_d = sqrt(sum ||a_d||^2 /
    sum ||v_d||^2)`` over the run so far (a circle's angular rate), at most ``sigma``.  Both
    sides pass through the filter, so it biases nothing; what it sets is the noise.  The
    measured velocity's noise ``n`` reaches ``W`` through ``a_k`` as ``lam_f (n - H[n]) ~
    lam_f n``, of power ``lam_f^2``; the reference's acceleration at ``omega_d`` passes whole
    above ``omega_d`` and as ``(lam_f / omega_d)^2`` of its power below.  So the signal to
    noise ratio is flat below ``omega_d`` and falls as ``lam_f^-2`` above: ``omega_d`` is the
    fastest filter at the best ratio, and noise in a regressor biases least squares (errors
    in variables) by that ratio.

    The ridge ``r`` is the noise that has entered each column of ``W``.  That noise is white
    in ``W`` (the ``lam_f n`` above), while the motion moves ``W`` by ``h (Y - W)`` per
    period, far less: half the mean square of ``W``'s change per period is the noise's power.
    A direction of the parameters that the noise has excited as much as the motion is then
    held at ``theta0`` instead of fitted to the noise.

    ``e_F`` bounds the error that a residual of the fit's size can cause in each friction
    column, whatever the residual's spectrum.  A model error ``eps_k`` (what the columns do not
    explain: noise, the loop's lag beyond the declared one, a disturbance) moves the fit by
    ``A^-1 sum_k dt W_k^T eps_k``, and by Cauchy-Schwarz, since ``info <= A``::

        |(A^-1 sum_k dt W_k^T eps_k)_j| <= sqrt((A^-1 info A^-1)_jj) ||eps||
                                        <= sqrt((A^-1)_jj) ||eps||

    with ``||eps||^2 = sum_k dt ||eps_k||^2``, for which the residual's energy stands (the part
    of ``eps`` the columns can explain cannot be told from a change of the weights).  A white
    residual moves the fit less, by about the square root of its correlation time over the
    run's length; a slow one, correlated over the run, reaches the bound.  The pull goes to
    the nearest point of the interval ``fit +- e_F``, so a column the path does not separate
    from the rest (a large ``(A^-1)_jj``) is left to (20).

    Only the friction columns are pulled.  The rigid columns start from the URDF's values and
    learn through (20); they are fitted here so that their error does not bias the
    friction's.

    Why: a plant's friction at ``v_r`` damps the loop of ``s`` (``M sdot = -(K_D + B) s + Y
    theta_tilde``), which slows (20)'s learning of it by ``(K_D + B) / K_D`` (docs/math.md
    §10.4).  The fit reaches the friction through the torque instead, at a rate set by the
    excitation, not by the plant's damping.

    Proof: the pull moves ``theta_hat_F`` towards a target ``t`` within ``e_F`` of the fit.
    With ``V``'s term ``1/2 theta_tilde^T Gamma^-1 theta_tilde`` it adds ``-sigma
    theta_tilde_F^T Gamma_FF^-1 (theta_tilde_F - (theta_F - t))`` to ``Vdot`` (22)-(27),
    ``<= -sigma/2 ||theta_tilde_F||^2 + sigma/2 ||theta_F - t||^2`` in the norm of
    ``Gamma_FF^-1`` (where the gap is inside the interval nothing is added).  So the errors
    are uniformly ultimately bounded in a set of the size of the fit's error plus ``e_F``,
    and converge with the fit as ``e_F`` falls.
    The fit is exact when the plant lies in the basis's span, the path excites the friction
    columns apart from the rest, and the loop is declared as it is.  A disturbance, or a
    friction outside the columns, biases it by its projection on them.  Off: leave it out.
    """

    def build(self, ctrl: RobustFEL) -> None:
        groups = ctrl.basis.groups
        friction = sorted(c for g in ("viscous", "coulomb") for c in groups.get(g, ()))
        if not friction:
            raise InvalidInput(
                f"FrictionIdentifier needs a basis with friction columns (groups 'viscous' "
                f"or 'coulomb'); {ctrl.basis!r} has none: use basis='pinocchio' (friction "
                f"columns) or leave the part out"
            )
        self.F = np.asarray(friction, dtype=np.intp)  # the friction columns

    def reset(self, ctrl: RobustFEL) -> None:
        p, n = ctrl.basis.p, ctrl.robot.nv
        self.W = np.zeros((n, p))  # the filtered regressor [N m per weight]
        self.u = np.zeros(n)  # the filtered applied torque [N m]
        self.info = np.zeros((p, p))  # sum dt W^T W
        self.moment = np.zeros(p)  # sum dt W^T u
        self.noise = np.zeros(p)  # sum dt of each column's noise power in W
        self.power = 0.0  # sum dt ||u||^2 [N^2 m^2 s]
        self.spread = np.full(len(self.F), np.inf)  # e_F, the fit's error bounds
        self.fit = ctrl.theta0.copy()  # theta_fit
        self.v_last: FloatArray | None = None
        self.speed = 0.0  # sum of ||v_d||^2 [rad^2/s^2]
        self.accel = 0.0  # sum of ||a_d||^2 [rad^2/s^4]
        self.torques: deque[FloatArray] = deque()
        self.skip = 0  # periods still left out of the fit

    def start(self, ctrl: RobustFEL, M_start: FloatArray) -> None:
        self.derive(ctrl)

    def derive(self, ctrl: RobustFEL) -> None:
        dt, loop = ctrl.dt, ctrl.loop
        self.sigma = loop_bandwidths(loop, dt).adaptation  # the pull's rate, kappa / 3 [1/s]
        late = 0
        if ctrl.loop_declared:
            late = round(loop.torque_delay / dt) + round(
                (loop.measurement_delay + loop.velocity_lag) / dt
            )
        self.late = 1 + late  # the applied torque's age in periods
        # how much older than the position the midpoint velocity is [s]
        self.lag = 0.5 * dt + (loop.velocity_lag if ctrl.loop_declared else 0.0)
        Gamma, F = ctrl.Gamma, self.F
        if isinstance(Gamma, float):
            self.pull = None  # Gamma[:, F] Gamma_FF^-1 selects the friction columns
        else:
            self.pull = Gamma[:, F] @ np.linalg.inv(Gamma[np.ix_(F, F)])  # (p, k)

    def torque(self, ctrl: RobustFEL, x: Point, tau: FloatArray) -> None:
        self.torques.append(tau)
        if len(self.torques) > self.late:
            applied = self.torques.popleft()  # the command of self.late periods ago [N m]
            if self.v_last is not None:
                self._sample(ctrl, x, self.v_last, applied)
        self.v_last = x.v.copy()
        self.skip = max(self.skip - 1, 0)

    def bandwidth(self) -> float:
        """``lam_f`` [1/s]: the reference's own frequency ``sqrt(sum ||a_d||^2 / sum
        ||v_d||^2)`` over the run so far, at most the pull's rate ``sigma``."""
        if self.speed <= 0.0:
            return self.sigma
        return min(math.sqrt(self.accel / self.speed), self.sigma)

    def _sample(self, ctrl: RobustFEL, x: Point, v_last: FloatArray, applied: FloatArray) -> None:
        """One period of the filtered regression and the fit."""
        dt = ctrl.dt
        self.speed += float(x.v_d @ x.v_d)
        self.accel += float(x.a_d @ x.a_d)
        h = 1.0 - math.exp(-self.bandwidth() * dt)  # the filter's step
        a = (x.v - v_last) / dt  # (nv,) [rad/s^2], the mean over the period
        v_mid = 0.5 * (x.v + v_last)  # (nv,) [rad/s], at the period's midpoint
        q_mid = ctrl.robot.integrate(x.q, -self.lag * v_mid)  # (nq,), as late as v_mid
        Y = ctrl.basis.classic(q_mid, v_mid, a)  # (nv, p): M a + C v + g + friction
        change = h * (Y - self.W)  # (nv, p)
        self.W += change
        self.u += h * (applied - self.u)
        if self.skip:
            return
        self.info += dt * (self.W.T @ self.W)
        self.moment += dt * (self.W.T @ self.u)
        self.noise += dt * 0.5 * (change * change).sum(axis=0)
        self.power += dt * float(self.u @ self.u)
        p = len(self.moment)
        mean = float(np.trace(self.info)) / p
        if mean > 0.0:
            ridge = self.noise + RIDGE * mean  # (p,), towards theta0
            # one factorization: the fit, and the friction columns of the inverse
            k = len(self.F)
            sides = np.zeros((p, 1 + k))
            sides[:, 0] = self.moment + ridge * ctrl.theta0
            sides[self.F, 1 + np.arange(k)] = 1.0
            solved = np.linalg.solve(self.info + np.diag(ridge), sides)  # (p, 1 + k)
            fit = solved[:, 0]
            variance = solved[self.F, 1 + np.arange(k)]  # diag((info + diag r)^-1)_F
            # the residual's energy, sum dt ||u - W fit||^2 [N^2 m^2 s], from the sums
            left = max(self.power - 2.0 * fit @ self.moment + fit @ self.info @ fit, 0.0)
            self.spread = np.sqrt(left * variance)  # e_F, the bound of any residual's error
            self.fit = fit

    def weights(self, ctrl: RobustFEL, theta: FloatArray, s_norm: float, band: float) -> FloatArray:
        gap = theta[self.F] - self.fit[self.F]  # (k,)
        gap = np.sign(gap) * np.maximum(np.abs(gap) - self.spread, 0.0)  # beyond e_F
        step = ctrl.dt * self.sigma
        if self.pull is None:
            out = theta.copy()
            out[self.F] -= step * gap
            return out
        return theta - step * (self.pull @ gap)

    def saturation(self, ctrl: RobustFEL, saturated: bool) -> None:
        if saturated and ctrl.started:  # the clipped torque's age, the filter's memory
            memory = math.ceil(MEMORY / (self.bandwidth() * ctrl.dt))
            self.skip = self.late + 1 + memory

    def options(self) -> dict[str, Any]:
        return {}
