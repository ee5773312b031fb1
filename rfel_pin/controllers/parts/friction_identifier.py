"""The friction identifier: the friction columns fitted to the torque the rest of the model
leaves unexplained, and the weights' friction columns pulled towards that fit."""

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

#: The smallest information of a friction direction, relative to the mean of all of them,
#: that the fit follows: a direction excited less keeps ``theta0``'s value (a numerical guard,
#: far below any direction the trajectory moves).
RIDGE = 1e-6
#: A filter's memory in time constants: a sample weighs ``exp(-3) = 5 %`` after it.
MEMORY = 3.0


class FrictionIdentifier(Part):
    """Fits the basis's friction columns (its ``"viscous"`` and ``"coulomb"`` groups, ``F``)
    by least squares to the torque the rigid columns ``R`` leave unexplained, then pulls the
    weights' friction columns towards the fit after (20)'s step::

        a_k   = (v_k - v_k-1) / dt                                 [rad/s^2] (nv,)
        z_k   = tau_applied - Y_R(q, v, a) theta0_R                [N m]     (nv,)
        W_k  += h (Y_F(q, v, a) - W_k),  z_f += h (z_k - z_f)      h = 1 - exp(-lam_f dt)
        theta_F_fit = argmin  sum_k dt ||W_k x - z_f,k||^2  (+ a ridge towards theta0_F)
        theta_hat  -= dt sigma Gamma[:, F] Gamma_FF^-1 (theta_hat_F - theta_F_fit)

    ``Y = basis.classic(q, v, a)``, the full dynamics ``M a + C v + g + friction``; the
    first-order filter at ``lam_f`` is applied to both sides, so the differenced velocity's
    noise reaches the fit through the filter only.  ``tau_applied`` is the torque the motors
    applied over the interval the acceleration ``a_k`` is the mean of: on a declared loop
    (:class:`~rfel_pin.loop.Loop`) the command of ``1 + round(torque_delay / dt) +
    round((measurement_delay + velocity_lag) / dt)`` periods before; on an undeclared loop
    that of the period before, as on the exact loop.  Periods whose torque may have been
    clipped (a saturated report, the loop's delay and the filter's memory after it) are left
    out of the fit.  ``lam_f`` and ``sigma`` are both the budget's adaptation frequency
    ``kappa / 3`` (:func:`~rfel_pin.loop.loop_bandwidths`): the model may change no faster
    than (20) is allowed to.

    Why: a plant's friction at ``v_r`` damps the loop of ``s`` (``M sdot = -(K_D + B) s + Y
    theta_tilde``), which slows (20)'s learning of it by ``(K_D + B) / K_D`` (docs/math.md
    §10.4); the fit reaches the friction through the torque instead, at a rate set by the
    excitation, not by the plant's damping.

    Proof: with ``V``'s term ``1/2 theta_tilde^T Gamma^-1 theta_tilde``, the pull adds
    ``-sigma theta_tilde_F^T Gamma_FF^-1 (theta_tilde_F - (theta_F - theta_F_fit))`` to
    ``Vdot`` (22)-(27), ``<= -sigma/2 ||theta_tilde_F||^2 + sigma/2 ||theta_F -
    theta_F_fit||^2`` in the norm of ``Gamma_FF^-1``: the errors are uniformly ultimately
    bounded in a set of the size of the fit's error, and converge with the fit.  The fit is
    exact (its error is zero) when the rigid columns' weights are exact, the plant's friction
    lies in the basis's columns and the loop is declared as it is; otherwise it is biased by
    the rigid model's error projected on the friction columns.  Off: leave it out.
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
        self.R = np.setdiff1d(np.arange(ctrl.basis.p), self.F)  # the rigid columns

    def reset(self, ctrl: RobustFEL) -> None:
        k, n = len(self.F), ctrl.robot.nv
        self.W = np.zeros((n, k))  # the filtered friction columns [N m per weight]
        self.z = np.zeros(n)  # the filtered unexplained torque [N m]
        self.info = np.zeros((k, k))  # sum dt W^T W
        self.moment = np.zeros(k)  # sum dt W^T z
        self.fit = ctrl.theta0[self.F].copy()  # theta_F_fit
        self.v_last: FloatArray | None = None
        self.torques: deque[FloatArray] = deque()
        self.skip = 0  # periods still left out of the fit

    def start(self, ctrl: RobustFEL, M_start: FloatArray) -> None:
        self.derive(ctrl)

    def derive(self, ctrl: RobustFEL) -> None:
        dt, loop = ctrl.dt, ctrl.loop
        rate = loop_bandwidths(loop, dt).adaptation  # kappa / 3 [1/s]
        self.sigma = rate  # the pull's rate [1/s]
        self.h = 1.0 - math.exp(-rate * dt)  # the filter's step
        late = 0
        if ctrl.loop_declared:
            late = round(loop.torque_delay / dt) + round(
                (loop.measurement_delay + loop.velocity_lag) / dt
            )
        self.late = 1 + late  # the applied torque's age in periods
        self.memory = self.late + 1 + math.ceil(MEMORY / (rate * dt))  # periods [-]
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

    def _sample(self, ctrl: RobustFEL, x: Point, v_last: FloatArray, applied: FloatArray) -> None:
        """One period of the filtered regression and the fit."""
        a = (x.v - v_last) / ctrl.dt  # (nv,) [rad/s^2], the mean over the period
        Y = ctrl.basis.classic(x.q, x.v, a)  # (nv, p): M a + C v + g + friction
        z = applied - Y[:, self.R] @ ctrl.theta0[self.R]  # (nv,) [N m]
        self.W += self.h * (Y[:, self.F] - self.W)
        self.z += self.h * (z - self.z)
        if self.skip:
            return
        self.info += ctrl.dt * (self.W.T @ self.W)
        self.moment += ctrl.dt * (self.W.T @ self.z)
        mean = float(np.trace(self.info)) / len(self.F)
        if mean > 0.0:
            ridge = RIDGE * mean  # towards theta0's friction
            prior = ctrl.theta0[self.F]
            lhs = self.info + ridge * np.eye(len(self.F))
            self.fit = np.linalg.solve(lhs, self.moment + ridge * prior)

    def weights(self, ctrl: RobustFEL, theta: FloatArray, s_norm: float, band: float) -> FloatArray:
        gap = theta[self.F] - self.fit  # (k,)
        step = ctrl.dt * self.sigma
        if self.pull is None:
            out = theta.copy()
            out[self.F] -= step * gap
            return out
        return theta - step * (self.pull @ gap)

    def saturation(self, ctrl: RobustFEL, saturated: bool) -> None:
        if saturated:
            self.skip = self.memory

    def options(self) -> dict[str, Any]:
        return {}
