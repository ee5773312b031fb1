"""Classic feedback-error learning (Kawato; Miyamoto et al.), eqs. (4)-(6)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validation import FloatArray
from ..bases import Basis
from ..exceptions import InvalidInput
from ..robot import Robot
from .base import PDTerm
from .learning import LearningController


class FEL(PDTerm, LearningController):
    """``tau = tau_PD + tau_nn``, ``tau_PD = K_p e + K_v edot``, ``tau_nn = Y theta_hat``,
    and the learning rule ``theta_hat_dot = eta Y^T tau_PD`` (6), i.e. ``Wdot^T = eta phi
    tau_PD^T`` for the paper's ``W phi`` form.

    The basis is evaluated in its classic form ``Y(q, qdot, qddot)``; on the desired
    trajectory (Miyamoto's original, default ``phi_on="desired"``) or on the measured
    ``q, v`` with the desired acceleration (``"measured"``).  No stability guarantee.

    Args:
        robot, dt, basis, theta0: see :class:`~rfel_pin.controllers.learning.LearningController`.
        K_p: [N m/rad], default ``(kappa/2)^2 diag(m)``.
        K_v: [N m s/rad], default ``kappa diag(m)``.
        eta: learning rate (scalar or ``p x p``); default ``Gamma / max(K_v)`` with ``Gamma``
            the Theorem-2 default, so that the learning signal ``tau_PD ~ K_v edot`` adapts
            the weights about as fast as ``Gamma s`` does in :class:`AdaptiveFEL`.
        phi_on: ``"desired"`` or ``"measured"``.
    """

    name = "fel"

    def __init__(
        self,
        robot: Robot,
        *,
        dt: float,
        basis: str | Basis | None = None,
        theta0: str | Any = "nominal",
        K_p: Any = None,
        K_v: Any = None,
        eta: Any = None,
        phi_on: str = "desired",
    ) -> None:
        super().__init__(robot, dt=dt, basis=basis, theta0=theta0)
        sc, n = self.scales, robot.nv
        self._init_pd(K_p, K_v, (sc.kappa / 2) ** 2 * sc.m, sc.kappa * sc.m, n)
        if phi_on not in ("desired", "measured"):
            raise InvalidInput(f"phi_on must be 'desired' or 'measured'; got {phi_on!r}")
        self.phi_on = phi_on
        default = self._default_gamma() / float(np.diag(self.K_v).max()) if eta is None else None
        self.eta = self._gamma_matrix("eta", eta, default if default is not None else 0.0)

    def _compute(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        a_d: FloatArray,
    ) -> FloatArray:
        self._errors(q, v, q_d, v_d)
        tau_pd = self._pd_into(self.tau_pd)
        if self.phi_on == "desired":
            y = self.basis.classic(q_d, v_d, a_d)
        else:
            y = self.basis.classic(q, v, a_d)
        y.dot(self.theta_hat, self.tau_nn)
        np.add(tau_pd, self.tau_nn, self.tau)
        self.s[:] = self.e_dot
        if not self.saturated:
            self._learn(y, tau_pd, self.eta, 0.0)
        self.steps += 1
        return self.tau

    def gains(self) -> dict[str, Any]:
        return {
            "dt": self.dt,
            "K_p": self.K_p,
            "K_v": self.K_v,
            "eta": self.eta,
            "basis": repr(self.basis),
            "phi_on": self.phi_on,
        }
