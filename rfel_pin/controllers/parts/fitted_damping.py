"""The fitted damping: the default ``K_D`` fitted to the arm's inertia."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..._validation import FloatArray
from ..defaults import default_adaptation_gain, start_damping
from .base import Part

if TYPE_CHECKING:
    from ..robust import RobustFEL


class FittedDamping(Part):
    """The default ``K_D = kappa diag(m)`` fitted to the arm's inertia (docs/math.md §9.9):

    * at the first step, lowered to the sampled loop's damping limit at ``M0 = M(q0)``
      (:func:`~rfel_pin.controllers.defaults.start_damping`);
    * on an arm too coupled for a diagonal gain, ``K_D = kappa0 M0(q_d)`` instead: the URDF's
      inertia at the desired pose times the budget's bandwidth ``kappa0``, so that every mode
      of ``s`` decays at ``kappa0`` all along the path (a constant ``kappa0 M(q0)`` does so
      only at ``q0``).  ``ctrl.K_D`` holds its value at ``q0``, and the default ``Gamma`` is
      taken at ``kappa0`` too.

    A ``K_D`` or ``Gamma`` given by the user, or assigned later, is kept; ``reset()`` restores
    the unfitted default.

    Proof: the diagonal case is a constant SPD ``K_D``, all that (22)-(27) ask.  The
    inertia-shaped case makes (22)'s ``e^T Lambda K_D e`` time-varying: with ``Lambda =
    lambda I`` its derivative adds ``lambda kappa0 e^T M0dot(q_d) e``, and
    ``Vdot <= -kappa0 (edot^T M0 edot + lambda e^T (lambda M0 - M0dot) e) + ...``, so
    (22)-(27) hold while the path's inertia changes slower than ``lambda``,
    ``lambda_max(M0^-1/2 M0dot M0^-1/2) < lambda`` along ``q_d``.  Off: leave it out (the
    diagonal default then stays as built).
    """

    def __init__(self) -> None:
        self.default: FloatArray | None = None
        self.fitted: FloatArray | None = None
        self.along_path = False  # K_D = kappa0 M0(q_d)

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
        self.along_path = ctrl.scales.coupled

    def damping_gain(self, ctrl: RobustFEL, q_d: FloatArray) -> FloatArray:
        if not self.along_path or ctrl.K_D is not self.fitted:  # the diagonal, or the user's
            return ctrl.K_D
        M0 = ctrl.robot.mass_matrix(q_d)  # (nv, nv) [kg m^2], the URDF's at the desired pose
        return ctrl.scales.bandwidth * M0  # [N m s/rad]

    def reset(self, ctrl: RobustFEL) -> None:
        """Put the unfitted default back if the fitted ``K_D`` is still in place."""
        if self.fitted is not None and ctrl.K_D is self.fitted and self.default is not None:
            ctrl.K_D = self.default
            self.default = ctrl.K_D  # the object the gain now holds: fitted again at start
        self.fitted = None
        self.along_path = False
