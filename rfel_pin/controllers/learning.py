"""What the learning controllers share: the basis, initial weights, adaptation gain, and the
filtered error with its reference signals (docs/math.md §2)."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from .. import _validation as check
from .._validation import FloatArray
from ..bases import Basis, make_basis
from ..exceptions import InvalidInput
from ..loop import Loop
from ..robot import Robot
from .base import Controller
from .defaults import RobotScales, default_adaptation_gain, robot_scales
from .gains import Gain


class LearningController(Controller):
    """A controller with a basis ``Y`` and a learned parameter vector ``theta_hat``.

    Args:
        robot: the arm.
        dt: control period [s].
        loop: the loop's delays (:class:`~rfel_pin.loop.Loop`; default undeclared, sized for
            ``Loop.assumed(dt)``): the default gains are sized within its budget.
        basis: a :class:`~rfel_pin.bases.Basis` or a name of
            :data:`~rfel_pin.bases.BASIS_NAMES` (default ``"pinocchio"``: the Pinocchio
            regressor with friction columns).
        theta0: initial weights: ``"urdf"`` (default: the URDF's inertial parameters and
            its ``<dynamics damping friction>`` as the friction estimates, the physics the
            plant integrates by default on both engines), ``"nominal"`` (the inertial
            parameters, friction zero: for a plant without the URDF's dynamics), ``"zero"``
            (the paper's setting) or an array of length ``basis.p``.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        dt: float,
        loop: Loop | None = None,
        basis: str | Basis | None = None,
        theta0: str | Any = "urdf",
    ) -> None:
        super().__init__(robot, dt=dt, loop=loop)
        self.basis = make_basis(robot, basis, dt=self.dt)
        if self.basis.n != robot.nv:
            raise InvalidInput(
                f"basis has {self.basis.n} rows but robot {robot.name!r} has nv={robot.nv}"
            )
        self.scales: RobotScales = robot_scales(robot, self.dt, loop=self.loop)
        self.theta0 = self._initial_theta(theta0)
        #: Where ``theta0`` came from: ``"nominal"``, ``"urdf"``, ``"zero"`` or ``"array"``.
        self.theta0_name = theta0 if isinstance(theta0, str) else "array"
        self.theta_hat = self.theta0.copy()

    def _initial_theta(self, theta0: Any) -> FloatArray:
        p = self.basis.p
        if isinstance(theta0, str):
            if theta0 in ("nominal", "urdf"):
                theta = np.asarray(self.basis.nominal(), dtype=float).copy()
                if theta0 == "nominal":  # friction starts at zero
                    for group in ("viscous", "coulomb"):
                        theta[list(self.basis.groups.get(group, ()))] = 0.0
                return theta
            if theta0 == "zero":
                return np.zeros(p)
            raise InvalidInput(
                f"theta0 must be 'nominal', 'urdf', 'zero' or an array; got {theta0!r}"
            )
        return check.vector("theta0", theta0, p).copy()

    def _default_gamma(self) -> FloatArray:
        return default_adaptation_gain(self.robot, self.basis, self.scales)

    def reset(self) -> None:
        self.theta_hat = self.theta0.copy()
        super().reset()


class ReferenceSignals(NamedTuple):
    """The filtered error and the reference signals of one step, each shape ``(nv,)``."""

    e: FloatArray  # q_d (-) q [rad]
    e_dot: FloatArray  # v_d - v [rad/s]
    s: FloatArray  # edot + Lambda e [rad/s], the filtered error
    v_r: FloatArray  # v_d + Lambda e [rad/s], the reference velocity
    a_r: FloatArray  # a_d + Lambda edot [rad/s^2], the reference acceleration


class SlotineLiController(LearningController):
    """A learning controller on the filtered error ``s`` (Theorems 1 and 2).

    Adds ``Lambda`` and ``K_D`` and the reference signals (docs/math.md §2):
    ``s = edot + Lambda e``, ``v_r = v_d + Lambda e``,
    ``a_r = a_d + Lambda edot``, so that ``s = v_r - v``.

    Args:
        Lambda: [1/s], scalar, vector or SPD matrix; default ``lambda I``.
        K_D: [N m s/rad]; default ``kappa diag(m)``.
        Gamma: weight adaptation gain (scalar or ``p x p`` SPD); default from
            :func:`~rfel_pin.controllers.defaults.default_adaptation_gain`.
    """

    Lambda = Gain("matrix")
    K_D = Gain("matrix")
    Gamma = Gain("adaptation")

    def __init__(
        self,
        robot: Robot,
        *,
        dt: float,
        loop: Loop | None = None,
        basis: str | Basis | None = None,
        theta0: str | Any = "urdf",
        Lambda: Any = None,
        K_D: Any = None,
        Gamma: Any = None,
    ) -> None:
        super().__init__(robot, dt=dt, loop=loop, basis=basis, theta0=theta0)
        sc = self.scales
        self.Lambda = sc.lam if Lambda is None else Lambda
        self.K_D = sc.kappa * sc.m if K_D is None else K_D
        self.Gamma = self._default_gamma() if Gamma is None else Gamma

    def reference_signals(
        self, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray, a_d: FloatArray
    ) -> ReferenceSignals:
        """``e``, ``edot``, ``s``, ``v_r``, ``a_r`` for a state and a desired point (pure)."""
        e, e_dot = self._errors(q, v, q_d, v_d)
        lam_e = self.Lambda @ e  # (nv,) [rad/s]
        return ReferenceSignals(
            e=e,
            e_dot=e_dot,
            s=e_dot + lam_e,
            v_r=v_d + lam_e,
            a_r=a_d + self.Lambda @ e_dot,
        )

    def _filtered_error(
        self, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(e, edot, s)`` for a state, without touching the controller's signals."""
        e, e_dot = self._errors(q, v, q_d, v_d)
        return e, e_dot, e_dot + self.Lambda @ e

    def _theta_energy(self, theta_true: FloatArray) -> float:
        """``1/2 theta_tilde^T Gamma^-1 theta_tilde`` (the weight term of (22) and (32))."""
        tt = np.asarray(theta_true, dtype=float) - self.theta_hat
        if isinstance(self.Gamma, float):
            return 0.5 * float(tt @ tt) / self.Gamma
        return 0.5 * float(tt @ np.linalg.solve(self.Gamma, tt))

    def gains(self) -> dict[str, Any]:
        return {
            **super().gains(),
            "Lambda": self.Lambda,
            "K_D": self.K_D,
            "Gamma": self.Gamma,
            "basis": repr(self.basis),
        }
