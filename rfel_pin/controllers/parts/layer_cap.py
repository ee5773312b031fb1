"""The sampled layer cap: the boundary layer of (19) no thinner than the sampled loop holds."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ... import _validation as check
from ..._validation import FloatArray
from ..defaults import sampled_gain
from .base import Part

if TYPE_CHECKING:
    from ..robust import RobustFEL

#: The sampled loop of ``s`` under ``K_D`` and the layer's gain together: their shares
#: ``dt lambda_max(M^-1 K)`` add up to at most this (of the stability limit 2).
LOOP_BUDGET = 1.5


class LayerCap(Part):
    """The layer (19) is evaluated in is at least ``rho_hat^2 cap`` wide, so the inner case's
    gain ``rho_hat^2 / Phi_eff`` is at most ``1 / cap`` [N m s/rad]::

        cap   = dt lambda_max(P^1/2 M0^-1 P^1/2) / c_eff     [1/(N m s)], M0 = M(q0)
        c_eff = min(c, max(LOOP_BUDGET - dt lambda_max(M0^-1 K_D), c / 10))

    Once ``rho_hat^2 cap`` exceeds ``Phi`` and ``rho_hat ||s||_P`` stays inside the layer, the
    robust term is the fixed linear gain ``tau_r = P s / cap``, whatever ``rho_hat`` is: its
    share of the sampled loop ``s+ = (I - dt M^-1 (K_D + k P)) s`` is then ``c_eff``, and
    ``K_D``'s and the layer's shares together stay within ``LOOP_BUDGET`` of the limit 2.

    Why it is there: sampled at ``dt``, Theorem 1 as stated is unstable.  ``Phi`` decays as
    ``exp(-alpha t)`` while ``rho_hat`` grows, so the layer's gain ``rho_hat^2 / Phi`` grows
    without bound; once its share of the sampled loop passes 2, ``s`` flips sign every
    period and the estimates run away (``tests/test_theorem_parts.py`` shows it on the
    three-link arm and the Panda).  This part is what makes the sampled theorem stable.

    Proof: the inner case of (26) becomes ``Vdot <= -ebar^T Q ebar + Phi_eff / 4 - Phi``
    with ``Phi_eff >= Phi``: the error is uniformly ultimately bounded, in the set where
    ``ebar^T Q ebar <= rho_hat^2 cap / 4``, instead of converging to zero; the set shrinks
    with ``dt``.  Off: leave it out (then keep ``dt`` small and the run short).

    Args:
        gain: ``c``, the layer's largest share of the sampled loop (> 0); default 0.5.
    """

    def __init__(self, gain: float = 0.5) -> None:
        self.gain = check.positive("LayerCap gain", gain)
        self.M_start: FloatArray | None = None
        self.cap = math.nan

    def start(self, ctrl: RobustFEL, M_start: FloatArray) -> None:
        self.M_start = M_start
        self.derive(ctrl)

    def derive(self, ctrl: RobustFEL) -> None:
        if self.M_start is None:  # not started yet
            return
        share = sampled_gain(self.M_start, ctrl.K_D, ctrl.dt)  # K_D's share at q0
        c_eff = min(self.gain, max(LOOP_BUDGET - share, 0.1 * self.gain))
        self.cap = ctrl.dt * inverse_inertia(ctrl.P, self.M_start) / c_eff

    def reset(self, ctrl: RobustFEL) -> None:
        self.M_start, self.cap = None, math.nan

    def layer(self, Phi: float, rho_hat: float, band: float) -> float:
        return max(Phi, rho_hat * rho_hat * self.cap)

    def options(self) -> dict[str, Any]:
        return {"gain": self.gain}


def inverse_inertia(P: FloatArray, M: FloatArray) -> float:
    """``lambda_max(P^1/2 M^-1 P^1/2)`` [1/(kg m^2)] for SPD ``P`` and ``M`` (nv, nv): the
    largest rate at which a gain ``k P`` on ``s`` moves ``s``, per unit ``k``."""
    w, V = np.linalg.eigh(P)
    root = (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T  # P^1/2, symmetric
    A = root @ np.linalg.solve(M, root)
    return float(np.linalg.eigvalsh(0.5 * (A + A.T)).max())
