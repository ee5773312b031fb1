"""The pure terms of :class:`~rfel_pin.controllers.RobustFEL`: the regressor of the bound
estimate (15) and the robust term (19) in the ``P``-weighted norm; each tested alone in
``tests/test_robust_terms.py``.  The estimate itself, ``rho_hat = Y_rho^T a_hat``, is formed
in ``RobustFEL.update``, which needs ``Y_rho`` again for the bound's law (21)."""

from __future__ import annotations

import numpy as np

from .._validation import FloatArray


def bound_regressor(e_bar_norm: float) -> FloatArray:
    """``Y_rho = [1, ||ebar||, ||ebar||^2]`` of (15), shape ``(3,)``: ``rho_hat = Y_rho^T a_hat
    = a0 + a1 ||ebar|| + a2 ||ebar||^2`` [N m]."""
    return np.array([1.0, e_bar_norm, e_bar_norm * e_bar_norm])


def robust_term(rho_hat: float, P_s: FloatArray, s_norm: float, Phi: float) -> FloatArray:
    """(19) in the ``P``-weighted norm ``||s||_P = sqrt(s^T P s)``, shape ``(nv,)`` [N m]::

        tau_r = rho_hat P s / ||s||_P      if rho_hat ||s||_P > Phi
              = rho_hat^2 P s / Phi        otherwise (the boundary layer)

    Args:
        rho_hat: the bound estimate (15) [N m].
        P_s: ``P s``, shape ``(nv,)``.
        s_norm: ``||s||_P``.
        Phi: the boundary layer's width (> 0, or 0 only when ``rho_hat ||s||_P`` is 0).
    """
    if rho_hat * s_norm > Phi:
        return (rho_hat / s_norm) * P_s
    if Phi > 0.0:
        return (rho_hat * rho_hat / Phi) * P_s
    return np.zeros_like(P_s)  # rho_hat ||s||_P = 0 = Phi: the limit of both cases
