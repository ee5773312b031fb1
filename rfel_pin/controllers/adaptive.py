"""Lyapunov-based feedback-error learning without a robust term: Theorem 2, eq. (30)."""

from __future__ import annotations

from typing import Any

from .._validation import FloatArray
from ..bases import Basis
from ..loop import Loop
from ..robot import Robot
from .base import Signals
from .gains import Gain
from .learning import SlotineLiController


class AdaptiveFEL(SlotineLiController):
    """``tau = K_D s + Y_SL theta_hat`` with ``theta_hat_dot = Gamma Y_SL^T s`` (30).

    ``Y_SL = basis.slotine_li(q, v, v_r, a_r)`` so that ``Y_SL theta = M a_r + C(q, v) v_r + g``
    (+ friction).  With the modelling error bounded by a constant, ``||eps|| <= rho_c``, the
    filtered error is uniformly ultimately bounded: ``||s|| <= rho_c / k_D`` (31) with
    ``k_D = lambda_min(K_D)``, and ``||e|| <= rho_c / (k_D lambda_min(Lambda))`` (35).
    (The paper writes the derivative of ``W_tilde`` in (30); the estimate is meant:
    docs/math.md §6.)

    Args:
        robot, dt, loop, basis, theta0, Lambda, K_D, Gamma: see
            :class:`~rfel_pin.controllers.learning.SlotineLiController`.
        sigma_theta: leak [1/s] of the weights towards ``theta0`` (the sigma-modification
            (28) applied to the weights: ``theta_hat_dot = Gamma (Y^T s - sigma_theta
            (theta_hat - theta0))``); 0 is (30) exactly.  A leak bounds the drift of the
            weights along directions the trajectory does not excite under persistent
            disturbance.
    """

    name = "adaptive_fel"

    sigma_theta = Gain("non_negative")

    def __init__(
        self,
        robot: Robot,
        *,
        dt: float,
        loop: Loop | None = None,
        basis: str | Basis | None = None,
        theta0: str | Any = "urdf",
        Lambda: Any = None,
        K_D: Any = None,
        Gamma: Any = None,
        sigma_theta: float = 0.0,
    ) -> None:
        super().__init__(
            robot,
            dt=dt,
            loop=loop,
            basis=basis,
            theta0=theta0,
            Lambda=Lambda,
            K_D=K_D,
            Gamma=Gamma,
        )
        self.sigma_theta = sigma_theta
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
        # filtered error and reference signals: s = edot + Lambda e, v_r, a_r, each (nv,)
        e, e_dot, s, v_r, a_r = self.reference_signals(q, v, q_d, v_d, a_d)
        # the learned model: Y theta = M a_r + C(q, v) v_r + g (+ friction), Y is (nv, p)
        Y = self.basis.slotine_li(q, v, v_r, a_r)
        tau_pd = self.K_D @ s  # (nv,) [N m]
        tau_nn = Y @ self.theta_hat  # (nv,) [N m]
        tau = tau_pd + tau_nn  # (10) without tau_r (Theorem 2)
        if not self.saturated:
            # (30) theta_hat_dot = Gamma (Y^T s - sigma_theta (theta_hat - theta0)), Euler
            gradient = Y.T @ s  # (p,)
            if self.sigma_theta:
                gradient = gradient - self.sigma_theta * (self.theta_hat - self.theta0)
            Gamma = self.Gamma
            rate = Gamma * gradient if isinstance(Gamma, float) else Gamma @ gradient
            self.theta_hat = self.theta_hat + self.dt * rate

        z = self._zeros
        return Signals(t, tau, tau_pd, tau_nn, z, e, e_dot, s, theta_hat=self.theta_hat)

    def gains(self) -> dict[str, Any]:
        return {**super().gains(), "sigma_theta": self.sigma_theta}

    def lyapunov(
        self,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        M: FloatArray,
        theta_true: FloatArray,
    ) -> float:
        """``V = 1/2 s^T M s + 1/2 theta_tilde^T Gamma^-1 theta_tilde`` (32) for the state
        ``(q, v)`` and the current ``theta_hat`` (call it before :meth:`step`); ``M`` is the
        true inertia at ``q`` and ``theta_true`` the true parameters in this basis."""
        e, _, s = self._filtered_error(q, v, q_d, v_d)
        return 0.5 * float(s @ M @ s) + self._theta_energy(theta_true)
