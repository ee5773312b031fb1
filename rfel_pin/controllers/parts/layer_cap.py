"""The sampled layer cap: the boundary layer of (19) no thinner than the sampled loop holds."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ... import _validation as check
from ..._validation import FloatArray
from ...loop import loop_bandwidths
from ..defaults import sampled_gain
from .base import Part

if TYPE_CHECKING:
    from ..robust import RobustFEL


class LayerCap(Part):
    """The layer (19) is evaluated in is at least ``rho_hat^2 cap`` wide, so the inner case's
    gain ``k = rho_hat^2 / Phi_eff`` keeps its bandwidth ``k lambda_max(P^1/2 M0^-1 P^1/2)``
    within the loop's budget (:meth:`~rfel_pin.loop.LoopBandwidths.layer`, docs/math.md
    §10)::

        cap = lambda_max(P^1/2 M0^-1 P^1/2) / layer(lambda_max(M0^-1 K_D))   [1/(N m s)]
        layer(k_D) = min(layer_limit, max(budget - k_D, min(layer_limit, budget) / 10))

    with ``M0 = M(q0)``: the layer gets what ``K_D`` leaves of the budget of the whole
    feedback on ``s``, at most the loop's ``layer_limit``.  Once ``rho_hat^2 cap`` exceeds
    ``Phi`` and ``rho_hat ||s||_P`` stays inside the layer, the robust term is the fixed linear
    gain ``tau_r = P s / cap``, whatever ``rho_hat`` is.

    Why it is there: sampled at ``dt``, Theorem 1 as stated is unstable.  ``Phi`` decays as
    ``exp(-alpha t)`` while ``rho_hat`` grows, so the layer's gain ``rho_hat^2 / Phi`` grows
    without bound; once its bandwidth passes what the sampled loop holds, ``s`` flips sign
    every period and the estimates run away (``tests/test_theorem_parts.py`` shows it on the
    three-link arm and the Panda).  This part is what makes the sampled theorem stable.

    Proof: the inner case of (26) becomes ``Vdot <= -ebar^T Q ebar + Phi_eff / 4 - Phi``
    with ``Phi_eff >= Phi``: the error is uniformly ultimately bounded, in the set where
    ``ebar^T Q ebar <= rho_hat^2 cap / 4``, instead of converging to zero; the set shrinks
    with ``dt`` and the loop's delay.  Off: leave it out (then keep ``dt`` small and the run
    short).

    Args:
        share: the layer's largest share ``dt layer`` of the sampled loop, given instead of
            the budget's (> 0); default ``None``: the loop's.
    """

    def __init__(self, share: float | None = None) -> None:
        self.share = None if share is None else check.positive("LayerCap share", share)
        self.M_start: FloatArray | None = None
        self.cap = math.nan

    def start(self, ctrl: RobustFEL, M_start: FloatArray) -> None:
        self.M_start = M_start
        self.derive(ctrl)

    def derive(self, ctrl: RobustFEL) -> None:
        if self.M_start is None:  # not started yet
            return
        dt = ctrl.dt
        k_D = sampled_gain(self.M_start, ctrl.K_D, dt) / dt  # K_D's fastest mode at q0 [1/s]
        layer = loop_bandwidths(ctrl.loop, dt).layer(k_D) if self.share is None else self.share / dt
        self.cap = inverse_inertia(ctrl.P, self.M_start) / layer  # [1/(N m s)]

    def reset(self, ctrl: RobustFEL) -> None:
        self.M_start, self.cap = None, math.nan

    def layer(self, Phi: float, rho_hat: float, band: float) -> float:
        return max(Phi, rho_hat * rho_hat * self.cap)

    def options(self) -> dict[str, Any]:
        return {} if self.share is None else {"share": self.share}


def inverse_inertia(P: FloatArray, M: FloatArray) -> float:
    """``lambda_max(P^1/2 M^-1 P^1/2)`` [1/(kg m^2)] for SPD ``P`` and ``M`` (nv, nv): the
    largest rate at which a gain ``k P`` on ``s`` moves ``s``, per unit ``k``."""
    w, V = np.linalg.eigh(P)
    root = (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T  # P^1/2, symmetric
    A = root @ np.linalg.solve(M, root)
    return float(np.linalg.eigvalsh(0.5 * (A + A.T)).max())
