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


class WeightedNorm(Part):
    """(19) and (21) in the ``P``-weighted norm: ``tau_r = rho_hat P s / ||s||_P`` (outer
    case), ``rho_hat^2 P s / Phi`` (inner case), ``a_hat_dot = gamma Y_rho ||s||_P``.

    With the Euclidean norm the robust torque has the same size on every joint, so a bound
    sized for a shoulder chatters a light wrist; ``P = diag(m) / max(m)`` (``m`` the joints'
    inertia scales, :mod:`~rfel_pin.controllers.defaults`) scales each joint's robust torque
    with its inertia.

    Proof: unchanged.  State the modelling-error bound in the dual norm, ``||eps||_{P^-1} <=
    rho``; Cauchy–Schwarz gives ``s^T eps <= ||s||_P rho``, and ``s^T tau_r`` is
    ``rho_hat ||s||_P`` or ``rho_hat^2 ||s||_P^2 / Phi``: (23)-(27) hold word for word with
    ``||s||`` read as ``||s||_P`` (docs/math.md §9.8).  Off: leave it out (``P = I``, the paper).

    Args:
        P: an SPD weight (scalar, vector or ``nv x nv``); default ``diag(m) / max(m)``.
    """

    def __init__(self, P: Any = None) -> None:
        self.P = P

    def norm(self, ctrl: RobustFEL) -> FloatArray:
        if self.P is None:
            return ctrl.scales.P
        try:
            return check.gain_matrix("P", self.P, ctrl.robot.nv)
        except InvalidGain as exc:
            raise InvalidGain(f"WeightedNorm: {exc}") from None

    def options(self) -> dict[str, Any]:
        return {} if self.P is None else {"P": np.asarray(self.P).tolist()}
