"""The weighted norm: (19) and (21) in ``||s||_P = sqrt(s^T P s)`` instead of the Euclidean norm."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ... import _validation as check
from ..._validation import FloatArray
from ...exceptions import InvalidGain
from .base import Part

if TYPE_CHECKING:
    from ..robust import RobustFEL

#: ``WeightedNorm(P=INERTIA)``: the weight of the start pose's inertia.
INERTIA = "inertia"


class WeightedNorm(Part):
    """(19) and (21) in the ``P``-weighted norm: ``tau_r = rho_hat P s / ||s||_P`` (outer
    case), ``rho_hat^2 P s / Phi`` (inner case), ``a_hat_dot = gamma Y_rho ||s||_P``.

    With the Euclidean norm the robust torque has the same size on every joint, so a bound
    sized for a shoulder chatters a light wrist; ``P = diag(m) / max(m)`` (``m`` the joints'
    inertia scales, :mod:`~rfel_pin.controllers.defaults`) scales each joint's robust torque
    with its inertia.  ``P = "inertia"`` takes the start pose's inertia itself,
    ``P = M(q0) / max_i M_ii(q0)``, fixed at the first step: the inner case's gain ``k P`` then
    moves every mode of ``s`` at the same rate ``k / max_i M_ii(q0)`` at ``q0``, so a layer
    whose fastest mode is capped (:class:`~rfel_pin.controllers.parts.LayerCap`) gives that
    rate to the heavy, coupled modes too instead of ``1 / spread`` of it, ``spread`` the ratio
    of the extreme eigenvalues of ``P^1/2 M(q0)^-1 P^1/2`` (docs/math.md §9.8).

    Proof: unchanged.  State the modelling-error bound in the dual norm, ``||eps||_{P^-1} <=
    rho``; Cauchy–Schwarz gives ``s^T eps <= ||s||_P rho``, and ``s^T tau_r`` is
    ``rho_hat ||s||_P`` or ``rho_hat^2 ||s||_P^2 / Phi``: (23)-(27) hold word for word with
    ``||s||`` read as ``||s||_P``, for any constant SPD ``P`` (docs/math.md §9.8).  Off: leave
    it out (``P = I``, the paper).

    Args:
        P: an SPD weight (scalar, vector or ``nv x nv``), or ``"inertia"``; default
            ``diag(m) / max(m)``.
    """

    def __init__(self, P: Any = None) -> None:
        if isinstance(P, str) and P != INERTIA:
            raise InvalidGain(f"WeightedNorm: P must be an SPD weight or {INERTIA!r}; got {P!r}")
        self.P = P
        self.built: FloatArray | None = None  # "inertia": ctrl.P as built, until the first step
        self.fitted: FloatArray | None = None  # "inertia": ctrl.P from M(q0)

    def _inertia(self) -> bool:
        return isinstance(self.P, str)

    def norm(self, ctrl: RobustFEL) -> FloatArray:
        if self.P is None or self._inertia():
            return ctrl.scales.P  # "inertia": until the first step gives M(q0)
        try:
            return check.gain_matrix("P", self.P, ctrl.robot.nv)
        except InvalidGain as exc:
            raise InvalidGain(f"WeightedNorm: {exc}") from None

    def build(self, ctrl: RobustFEL) -> None:
        self.built = ctrl.P if self._inertia() else None

    def start(self, ctrl: RobustFEL, M_start: FloatArray) -> None:
        if self.built is None or ctrl.P is not self.built:  # a P the user assigned is kept
            return
        ctrl.P = M_start / float(np.diag(M_start).max())
        self.fitted = ctrl.P

    def reset(self, ctrl: RobustFEL) -> None:
        """Put the weight as built back if the one from ``M(q0)`` is still in place."""
        if self.fitted is not None and ctrl.P is self.fitted and self.built is not None:
            ctrl.P = self.built
            self.built = ctrl.P
        self.fitted = None

    def options(self) -> dict[str, Any]:
        if self.P is None:
            return {}
        return {"P": self.P if self._inertia() else np.asarray(self.P).tolist()}
