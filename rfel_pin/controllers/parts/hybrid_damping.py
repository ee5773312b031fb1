"""The hybrid damping: the velocity error's share of ``M a_r`` through the URDF's inertia."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ..._validation import FloatArray
from .base import Part

if TYPE_CHECKING:
    from ..robust import RobustFEL


class HybridDamping(Part):
    """Adds ``k M0(q_d) Lambda edot`` [N m] to ``K_D s`` in (10), ``M0`` the URDF's (nominal)
    inertia, ``k = max(0, 1 - band / ||edot||_P)`` (:func:`damping_share`; ``band`` the noise
    band, 0 without :class:`NoiseBand`): zero inside the noise band, towards 1 far outside.

    With :class:`DesiredRegressor` the model's ``M a_r`` is evaluated at ``a_d``; this restores
    its velocity-error share ``M Lambda edot`` where that share is signal, not noise, through
    ``M0`` (positive definite whatever ``theta_hat`` is: the learned inertia is not, and then
    the same term is a negative damping).

    Proof: ``s^T M0 Lambda edot`` is a known term of the closed loop (11); it enters (22)'s
    derivative as part of the modelling error ``eps`` (bounded by ``z ||ebar||`` on a bounded
    set), so (22)-(27) hold with ``rho`` enlarged by ``||M0 Lambda||``.  Off: leave it out.
    """

    def damping(
        self, ctrl: RobustFEL, e_dot: FloatArray, q_d: FloatArray, band: float
    ) -> tuple[FloatArray | None, float]:
        share = damping_share(math.sqrt(e_dot @ ctrl.P @ e_dot), band)  # ||edot||_P
        if share == 0.0:
            return None, 0.0
        M0 = ctrl.robot.mass_matrix(q_d)  # (nv, nv) [kg m^2]
        return share * (M0 @ (ctrl.Lambda @ e_dot)), share


def damping_share(e_dot_norm: float, band: float) -> float:
    """``max(0, 1 - band / ||edot||_P)``: 0 inside the noise band, towards 1 far outside it
    (a soft threshold, continuous in ``edot``)."""
    if e_dot_norm <= band:
        return 0.0
    return 1.0 - band / e_dot_norm
