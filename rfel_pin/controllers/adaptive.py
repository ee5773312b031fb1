"""Lyapunov-based feedback-error learning without a robust term: Theorem 2, eq. (30)."""

from __future__ import annotations

import numpy as np

from .._validation import FloatArray
from .learning import SlotineLiController


class AdaptiveFEL(SlotineLiController):
    """``tau = K_D s + Y_SL theta_hat`` with ``theta_hat_dot = Gamma Y_SL^T s`` (30).

    ``Y_SL = basis.slotine_li(q, v, v_r, a_r)`` so that ``Y_SL theta = M a_r + C(q, v) v_r + g``
    (+ friction).  With the modelling error bounded by a constant, ``||eps|| <= rho_c``, the
    filtered error is uniformly ultimately bounded: ``||s|| <= rho_c / k_D`` (31) with
    ``k_D = lambda_min(K_D)``, and ``||e|| <= rho_c / (k_D lambda_min(Lambda))`` (35).
    (The seed writes the derivative of ``W_tilde`` in (30); the estimate is meant.)

    See :class:`~rfel_pin.controllers.learning.SlotineLiController` for the arguments.
    """

    name = "adaptive_fel"

    def _compute_loaded(self, t: float) -> FloatArray:
        q = self._q_in
        y = self._regress(q)  # fills e, s, v_r, a_r, tau_pd = K_D s
        y.dot(self.theta_hat, self.tau_nn)
        np.add(self.tau_pd, self.tau_nn, self.tau)
        if not self.saturated:
            self._adapt_theta(y)
        self.steps += 1
        return self.tau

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
