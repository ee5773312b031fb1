"""The noise band: the noise of ``s`` measured, kept inside the layer and out of the bound law."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from ... import _validation as check
from ..._validation import FloatArray
from .base import Part

if TYPE_CHECKING:
    from ..robust import RobustFEL


class NoiseBand(Part):
    """Measures the noise of ``s`` and keeps it out of (19) and (21).

    The noise level is ``w = sqrt(nu / 2)`` [rad/s], ``nu`` the exponential mean over
    ``window`` seconds of ``||s_k - s_k-1||_P^2`` (white noise of size ``w`` in each sample
    gives ``nu = 2 w^2``; smooth tracking adds only ``||sdot|| dt``, small but not zero).  The
    band is ``width w``, and it changes the law in two places:

    * (19) is evaluated in a layer at least ``rho_hat width w`` wide, so noise inside the band
      moves the robust torque by about ``rho_hat / width`` at most;
    * (21) adapts on ``max(||s||_P - width w, 0)`` instead of ``||s||_P`` (a dead zone): the
      noise's share of ``||s||``, never negative, no longer feeds ``rho_hat``.

    Other parts read the band through the law (:class:`HybridDamping`, :class:`WeightLeak`).

    Proof: like any floor of the layer, the error is uniformly ultimately bounded instead of
    converging: (26)'s inner case gains ``+rho_hat width w / 4``, and the dead zone stops
    (24)'s cancellation inside the band, so ``Vdot <= 0`` only outside ``||s||_P <= width w``
    — a set that grows with the noise and is ``||sdot|| dt``-small with exact sensors.
    Off: leave it out.

    Args:
        width: the band in noise levels ``w`` (> 0); default 16.
        window: the averaging time of the noise level [s] (> 0); default 0.05.
    """

    def __init__(self, width: float = 16.0, window: float = 0.05) -> None:
        self.width = check.positive("NoiseBand width", width)
        self.window = check.positive("NoiseBand window", window)
        self.power = 0.0  # nu [rad^2/s^2]
        self.s_last: FloatArray | None = None

    def reset(self, ctrl: RobustFEL) -> None:
        self.power, self.s_last = 0.0, None

    def start(self, ctrl: RobustFEL, M_start: FloatArray) -> None:
        self.derive(ctrl)

    def derive(self, ctrl: RobustFEL) -> None:
        self.keep = 1.0 - math.exp(-ctrl.dt / self.window)  # the mean's step

    def band(self, ctrl: RobustFEL, s: FloatArray) -> float:
        if self.s_last is not None:
            d = s - self.s_last  # (nv,) [rad/s]
            self.power += self.keep * (float(d @ ctrl.P @ d) - self.power)
        self.s_last = s
        return self.width * math.sqrt(0.5 * self.power)  # width w [rad/s]

    def layer(self, Phi: float, rho_hat: float, band: float) -> float:
        return max(Phi, rho_hat * band)

    def bound_error(self, s_norm: float, band: float) -> float:
        return max(s_norm - band, 0.0)

    def options(self) -> dict[str, Any]:
        return {"width": self.width, "window": self.window}
