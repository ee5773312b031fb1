"""Anti-wind-up: the learning laws frozen, and the estimates relaxed, while the torque clips."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ... import _validation as check
from .base import Part

if TYPE_CHECKING:
    from ..robust import RobustFEL


class SaturationFreeze(Part):
    """While the actuators clip the torque (``ctrl.report_saturation(True)``), (20) and (21)
    are not integrated, and each saturated period moves ``theta_hat`` and ``a_hat`` towards
    ``theta0`` and ``a0`` by ``x -= min(1, dt relax) (x - x0)``.

    The error measured at a step is the response to the torque of the previous period; when
    that torque was clipped, the error reflects the actuator, not the model, and learning
    through it winds both estimates up.  The relaxation undoes a wrong model that is itself
    holding the actuators at their limits (a pure freeze would keep it); a saturation much
    longer than ``1 / relax`` forgets what was learned.

    Proof: (22)-(27) assume the commanded torque is applied, so no guarantee holds while it
    clips; between saturations the estimates are those of an earlier state of the same
    laws (or nearer ``theta0``, ``a0``), and the proof resumes from them.  Off: leave it out
    (the laws then learn through the clipping, as the paper's do).

    Args:
        relax: the relaxation rate [1/s] (>= 0; 0 is a pure freeze); default 100.
    """

    def __init__(self, relax: float = 100.0) -> None:
        self.relax = check.positive("SaturationFreeze relax", relax, allow_zero=True)

    def learns(self, saturated: bool) -> bool:
        return not saturated

    def saturation(self, ctrl: RobustFEL, saturated: bool) -> None:
        if saturated and self.relax:
            ctrl.relax_estimates(self.relax)

    def options(self) -> dict[str, Any]:
        return {"relax": self.relax}
