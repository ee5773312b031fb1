"""Classic feedback-error learning (Kawato; Miyamoto et al.), eqs. (4)-(6)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validation import FloatArray
from ..bases import Basis
from ..exceptions import InvalidInput
from ..loop import Loop
from ..robot import Robot
from .base import PDTerm, Signals
from .gains import Gain
from .learning import LearningController


class FEL(PDTerm, LearningController):
    """``tau = tau_PD + tau_nn``, ``tau_PD = K_p e + K_v edot``, ``tau_nn = Y theta_hat``,
    and the learning rule ``theta_hat_dot = eta Y^T tau_PD`` (6), i.e. ``Wdot^T = eta phi
    tau_PD^T`` for the paper's ``W phi`` form.

    The basis is evaluated in its classic form ``Y(q, qdot, qddot)``; on the desired
    trajectory (Miyamoto's original, default ``phi_on="desired"``) or on the measured
    ``q, v`` with the desired acceleration (``"measured"``).  No stability guarantee.

    Args:
        robot, dt, loop, basis, theta0: see
            :class:`~rfel_pin.controllers.learning.LearningController`.
        K_p: [N m/rad], default ``(kappa/2)^2 diag(m)``.
        K_v: [N m s/rad], default ``kappa diag(m)``.
        eta: learning rate (scalar or ``p x p``); default ``Gamma / max(K_v)`` with ``Gamma``
            the Theorem-2 default, so that the learning signal ``tau_PD ~ K_v edot`` adapts
            the weights about as fast as ``Gamma s`` does in :class:`AdaptiveFEL`.
        phi_on: ``"desired"`` or ``"measured"``.
    """

    name = "fel"

    eta = Gain("adaptation")

    def __init__(
        self,
        robot: Robot,
        *,
        dt: float,
        loop: Loop | None = None,
        basis: str | Basis | None = None,
        theta0: str | Any = "urdf",
        K_p: Any = None,
        K_v: Any = None,
        eta: Any = None,
        phi_on: str = "desired",
    ) -> None:
        super().__init__(robot, dt=dt, loop=loop, basis=basis, theta0=theta0)
        sc = self.scales
        self.K_p = (sc.kappa / 2) ** 2 * sc.m if K_p is None else K_p
        self.K_v = sc.kappa * sc.m if K_v is None else K_v
        if phi_on not in ("desired", "measured"):
            raise InvalidInput(f"phi_on must be 'desired' or 'measured'; got {phi_on!r}")
        self.phi_on = phi_on
        self.eta = self._default_gamma() / float(np.diag(self.K_v).max()) if eta is None else eta
        self._finish_init()

    def update(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        a_d: FloatArray,
    ) -> Signals:
        e, e_dot = self._errors(q, v, q_d, v_d)  # (nv,) each
        tau_pd = self.pd(e, e_dot)  # (4): tau_PD = K_p e + K_v edot [N m]
        # the basis on the desired trajectory (Miyamoto) or on the measured state
        if self.phi_on == "desired":
            Y = self.basis.classic(q_d, v_d, a_d)  # (nv, p)
        else:
            Y = self.basis.classic(q, v, a_d)
        tau_nn = Y @ self.theta_hat  # (4): tau_nn = W phi [N m]
        tau = tau_pd + tau_nn  # (4)
        if not self.saturated:
            # (5)-(6): theta_hat_dot = eta Y^T tau_PD, the gradient (8) of the cost (7)
            eta, gradient = self.eta, Y.T @ tau_pd
            rate = eta * gradient if isinstance(eta, float) else eta @ gradient
            self.theta_hat = self.theta_hat + self.dt * rate

        z = self._zeros
        return Signals(t, tau, tau_pd, tau_nn, z, e, e_dot, z, theta_hat=self.theta_hat)

    def gains(self) -> dict[str, Any]:
        return {
            **super().gains(),
            "K_p": self.K_p,
            "K_v": self.K_v,
            "eta": self.eta,
            "basis": repr(self.basis),
            "phi_on": self.phi_on,
        }
