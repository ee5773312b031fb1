"""The fitted damping: the default ``K_D`` fitted to the start pose's inertia."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..._validation import FloatArray
from ..defaults import default_adaptation_gain, start_damping
from .base import Part

if TYPE_CHECKING:
    from ..robust import RobustFEL


class FittedDamping(Part):
    """At the first step, the default ``K_D = kappa diag(m)`` is fitted to ``M0 = M(q0)``
    (:func:`~rfel_pin.controllers.defaults.start_damping`, docs/math.md §9.9): lowered to the
    sampled loop's budget at ``q0``, or, on an arm too coupled for a diagonal gain, replaced by
    ``bandwidth M0`` (every mode of ``s`` then decays at the sampling bandwidth at ``q0``),
    with the default ``Gamma`` taken at that bandwidth too.  A ``K_D`` or ``Gamma`` given by
    the user, or assigned later, is kept; ``reset()`` restores the unfitted default.

    Proof: unchanged: ``K_D`` is a constant SPD matrix from the first step on, which is all
    (22)-(27) ask of it.  Off: leave it out (the diagonal default then stays as built).
    """

    def __init__(self) -> None:
        self.default: FloatArray | None = None
        self.fitted: FloatArray | None = None

    def build(self, ctrl: RobustFEL) -> None:
        if "K_D" not in ctrl.defaulted:
            return
        self.default = ctrl.K_D
        sc = ctrl.scales
        if sc.coupled and "Gamma" in ctrl.defaulted:
            ctrl.Gamma = default_adaptation_gain(ctrl.robot, ctrl.basis, sc, kappa=sc.bandwidth)

    def start(self, ctrl: RobustFEL, M_start: FloatArray) -> None:
        if self.default is None or ctrl.K_D is not self.default:  # the user's K_D is kept
            return
        fitted = start_damping(ctrl.scales, ctrl.K_D, M_start, ctrl.dt)
        if fitted is not ctrl.K_D:
            ctrl.K_D = fitted
            self.fitted = ctrl.K_D

    def reset(self, ctrl: RobustFEL) -> None:
        """Put the unfitted default back if the fitted ``K_D`` is still in place."""
        if self.fitted is not None and ctrl.K_D is self.fitted and self.default is not None:
            ctrl.K_D = self.default
        self.fitted = None
