"""The leaks: the bound's sigma-modification (28) and the weights' leak inside the noise band."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ... import _validation as check
from ..._validation import FloatArray
from .base import Part

if TYPE_CHECKING:
    from ..robust import RobustFEL


class BoundLeak(Part):
    """The paper's sigma-modification (28): ``a_hat_dot = gamma Y_rho ||s|| - sigma a_hat``
    instead of (21).

    Without it ``a_hat`` never decreases (its rate is never negative), so measurement noise
    or a transient ratchets the bound up for good.

    Proof (the paper's own): (24) gains ``sigma a_tilde^T a_hat / gamma <= -sigma/(2 gamma)
    ||a_tilde||^2 + sigma/(2 gamma) ||a||^2``, so ``Vdot`` is negative outside a set of size
    ``sigma ||a||^2 / gamma``: the
    errors and ``a_tilde`` are uniformly ultimately bounded, not convergent.  Off: leave it
    out.

    Args:
        sigma: the leak rate [1/s] (> 0); default 0.01.
    """

    def __init__(self, sigma: float = 0.01) -> None:
        self.sigma = check.positive("BoundLeak sigma", sigma)

    def bound_rate(self, a_dot: FloatArray, a_hat: FloatArray) -> FloatArray:
        return a_dot - self.sigma * a_hat

    def options(self) -> dict[str, Any]:
        return {"sigma": self.sigma}


class WeightLeak(Part):
    """After (20)'s step, inside the noise band the weights leak towards ``theta0``::

        theta_hat_dot = Gamma Y^T s - Gamma sigma_b (theta_hat - theta0),
        sigma_b = sigma min(1, band / ||s||_P)

    the full leak while ``s`` is inside the band (its change is then mostly noise, whose bias
    over a period the weights would integrate), fading as ``s`` leaves it; nothing without a
    band (:class:`NoiseBand`).

    Proof: (20)'s cancellation in (24) gains ``+sigma_b theta_tilde^T (theta_hat - theta0)``;
    as for (28), ``Vdot`` is negative outside a set of size ``sigma ||theta - theta0||^2``,
    so the weights stay bounded near ``theta0`` along what the trajectory does not excite.
    Off: leave it out.

    Args:
        sigma: the leak rate [1/s] (> 0); default 0.01.
    """

    def __init__(self, sigma: float = 0.01) -> None:
        self.sigma = check.positive("WeightLeak sigma", sigma)

    def weights(self, ctrl: RobustFEL, theta: FloatArray, s_norm: float, band: float) -> FloatArray:
        if band <= 0.0:
            return theta
        rate = self.sigma * (1.0 if s_norm <= band else band / s_norm)  # [1/s]
        pull = rate * (theta - ctrl.theta0)  # (p,)
        Gamma = ctrl.Gamma
        return theta - ctrl.dt * (Gamma * pull if isinstance(Gamma, float) else Gamma @ pull)

    def options(self) -> dict[str, Any]:
        return {"sigma": self.sigma}
