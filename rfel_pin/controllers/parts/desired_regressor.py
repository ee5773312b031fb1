"""The desired regressor: (20)'s ``Y`` on the desired trajectory instead of the measured state."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..._validation import FloatArray
from .base import Part, Point

if TYPE_CHECKING:
    from ..robust import RobustFEL


class DesiredRegressor(Part):
    """``Y = Y_SL(q_d, v_d, v_d, a_d)`` in (20) and in ``tau_nn = Y theta_hat``, instead of
    ``Y_SL(q, v, v_r, a_r)``: the model is fed the desired trajectory, as classic FEL feeds its
    inverse model and as Sadegh and Horowitz's desired compensation law does.  No measurement
    noise enters ``Y``, so none reaches the torque through ``M Lambda dv``, Coriolis and
    friction.

    Proof: the difference ``(Y_SL(q, v, v_r, a_r) - Y_d) theta`` is, on a bounded set, at most
    ``z1 ||ebar|| + z2 ||ebar||^2``: the form of the bound (14)-(15), so ``rho_hat`` covers it as
    part of the modelling error and (22)-(27) hold with that error enlarged (the bound must
    then exist on the set the state stays in: a semi-global result).  Off: leave it out.
    """

    def regressor(self, ctrl: RobustFEL, x: Point) -> FloatArray:
        return ctrl.basis.slotine_li(x.q_d, x.v_d, x.v_d, x.a_d)
