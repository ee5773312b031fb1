"""Shared machinery of the learning controllers: basis, initial weights, adaptation gain."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from .. import _validation as check
from .._validation import FloatArray
from ..bases import Basis, make_basis
from ..exceptions import InvalidGain, InvalidInput
from ..robot import Robot
from .base import Controller, GainMatrix
from .defaults import RobotScales, default_adaptation_gain, robot_scales


class LearningController(Controller):
    """A controller with a basis ``Y`` and a learned parameter vector ``theta_hat``.

    Args:
        robot: the arm.
        dt: control period [s].
        basis: a :class:`~rfel_pin.bases.Basis` or a name of
            :data:`~rfel_pin.bases.BASIS_NAMES` (default ``"pinocchio"``: the Pinocchio
            regressor with friction columns).
        theta0: initial weights: ``"nominal"`` (default: the URDF's parameters, friction
            zero), ``"zero"`` (the paper's setting) or an array of length ``basis.p``.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        dt: float,
        basis: str | Basis | None = None,
        theta0: str | Any = "nominal",
    ) -> None:
        super().__init__(robot, dt=dt)
        self.basis = make_basis(robot, basis)
        if self.basis.n != robot.nv:
            raise InvalidInput(
                f"basis has {self.basis.n} rows but robot {robot.name!r} has nv={robot.nv}"
            )
        self.scales: RobotScales = robot_scales(robot, self.dt)
        self._theta0_spec = theta0
        self.theta0 = self._initial_theta(theta0)
        self.theta_hat = self.theta0.copy()
        # workspace of the learning laws: Y^T x, and dt or dt * rate filled into p entries
        # (numpy multiplies by an array faster than by a Python float)
        p = self.basis.p
        self._grad = np.zeros(p)
        self._step_p = np.zeros(p)
        self._step_of: tuple[float, float | None] | None = None

    def _initial_theta(self, theta0: Any) -> FloatArray:
        p = self.basis.p
        if isinstance(theta0, str):
            if theta0 == "nominal":
                # the URDF's inertial parameters; friction starts at zero: URDF <dynamics>
                # values are often placeholders (xarm7 declares 10 N m s/rad on every joint),
                # and compensating friction that is not there destabilises a light wrist
                theta = np.asarray(self.basis.nominal(), dtype=float).copy()
                for group in ("viscous", "coulomb"):
                    theta[list(self.basis.groups.get(group, ()))] = 0.0
                return theta
            if theta0 == "zero":
                return np.zeros(p)
            raise InvalidInput(f"theta0 must be 'nominal', 'zero' or an array; got {theta0!r}")
        return check.vector("theta0", theta0, p).copy()

    def _gamma_matrix(self, name: str, value: Any, default_scale: float) -> FloatArray | float:
        """A scalar (fast path) or a ``p x p`` SPD adaptation gain."""
        if value is None:
            return float(default_scale)
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidGain(
                f"gain {name} must be a positive number or a {self.basis.p}x{self.basis.p} "
                f"positive-definite matrix; got {value!r}"
            ) from exc
        if arr.ndim == 0:
            return check.positive_gain(name, float(arr))
        return check.gain_matrix(name, arr, self.basis.p)

    def _default_gamma(self) -> float:
        return default_adaptation_gain(self.robot, self.basis, self.scales)

    def reset(self) -> None:
        super().reset()
        self.theta_hat[:] = self.theta0

    @staticmethod
    def _apply_gain(gain: FloatArray | float, x: FloatArray) -> FloatArray:
        return gain * x if isinstance(gain, float) else gain @ x

    def _learn(self, y: FloatArray, x: FloatArray, rate: FloatArray | float, leak: float) -> None:
        """Euler step ``theta_hat += dt rate (Y^T x - leak (theta_hat - theta0))``, in place."""
        g = self._grad
        np.dot(y.T, x, g)
        if leak:
            g -= leak * (self.theta_hat - self.theta0)
        key: tuple[float, float | None]
        if isinstance(rate, float):
            key, step = (self.dt, rate), self.dt * rate
        else:
            key, step = (self.dt, None), self.dt
            g = rate @ g
        if self._step_of != key:
            self._step_p.fill(step)
            self._step_of = key
        np.multiply(g, self._step_p, g)
        np.add(self.theta_hat, g, self.theta_hat)


class SlotineLiController(LearningController):
    """A learning controller on the filtered error ``s`` (Theorems 1 and 2).

    Adds ``Lambda`` and ``K_D`` and the reference signals of MATH.md section 4:
    ``s = edot + Lambda e``, ``v_r = v_d + Lambda e``, ``a_r = a_d + Lambda edot``.

    Args:
        Lambda: [1/s], scalar, vector or SPD matrix; default ``lambda I``.
        K_D: [N m s/rad]; default ``kappa diag(m)``.
        Gamma: weight adaptation gain (scalar or ``p x p`` SPD); default from
            :func:`~rfel_pin.controllers.defaults.default_adaptation_gain`.
        sigma_theta: leak [1/s] of the weights towards ``theta0`` (the sigma-modification
            (28) applied to the weights: ``theta_hat_dot = Gamma (Y^T s - sigma_theta
            (theta_hat - theta0))``); 0 is (20)/(30) exactly.  A leak bounds the drift of the
            weights along directions the trajectory does not excite under persistent
            disturbance.  With ``theta0`` equal to the true parameters it only adds
            ``-sigma_theta ||theta_tilde||^2`` to ``Vdot``.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        dt: float,
        basis: str | Basis | None = None,
        theta0: str | Any = "nominal",
        Lambda: Any = None,
        K_D: Any = None,
        Gamma: Any = None,
        sigma_theta: float = 0.0,
    ) -> None:
        super().__init__(robot, dt=dt, basis=basis, theta0=theta0)
        sc, n = self.scales, robot.nv
        self.sigma_theta = check.positive_gain("sigma_theta", sigma_theta, allow_zero=True)
        self.Lambda = check.gain_matrix("Lambda", sc.lam if Lambda is None else Lambda, n)
        self.K_D = check.gain_matrix("K_D", sc.kappa * sc.m if K_D is None else K_D, n)
        self.Gamma = self._gamma_matrix(
            "Gamma", Gamma, self._default_gamma() if Gamma is None else 0.0
        )
        self.v_r = np.zeros(n)
        self.a_r = np.zeros(n)
        # e and edot side by side, and Lambda e and Lambda edot: one product for both
        self._ee = np.zeros(2 * n)
        self.e, self.e_dot = self._ee[:n], self._ee[n:]
        self._le2 = np.zeros(2 * n)
        self._le, self._led = self._le2[:n], self._le2[n:]
        self._lam2 = np.zeros(2 * n)
        self._lam2_of: FloatArray | None = None

    Lambda = GainMatrix()
    K_D = GainMatrix()
    _Lambda: FloatArray
    _K_D: FloatArray
    _Lambda_diag: FloatArray | None
    _K_D_diag: FloatArray | None

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Unpickling and ``copy.deepcopy``: make ``e``, ``edot``, ``Lambda e`` and
        ``Lambda edot`` views of their stacked buffers again (a copy detaches views)."""
        self.__dict__.update(state)
        n = self._nv
        self.e, self.e_dot = self._ee[:n], self._ee[n:]
        self._le, self._led = self._le2[:n], self._le2[n:]

    def _reference(
        self, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray, a_d: FloatArray
    ) -> None:
        e, e_dot, le = self.e, self.e_dot, self._le
        if self._nq == self._nv:
            np.subtract(q_d, q, e)
        else:
            e[:] = pin.difference(self.model, q, q_d)
        np.subtract(v_d, v, e_dot)
        lam = self._Lambda_diag
        if lam is None:
            np.matmul(self._Lambda, e, le)
            np.matmul(self._Lambda, e_dot, self._led)
        else:
            if self._lam2_of is not lam:
                self._lam2, self._lam2_of = np.concatenate((lam, lam)), lam
            np.multiply(self._lam2, self._ee, self._le2)
        np.add(e_dot, le, self.s)
        np.add(v_d, le, self.v_r)
        np.add(self._led, a_d, self.a_r)

    def _filtered_error(
        self, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(e, edot, s)`` for a state, without touching the controller's signals."""
        e = q_d - q if self._nq == self._nv else np.array(pin.difference(self.model, q, q_d))
        e_dot = v_d - v
        return e, e_dot, e_dot + self.Lambda @ e

    def _adapt_theta(self, y: FloatArray) -> None:
        """Euler step of ``theta_hat_dot = Gamma (Y^T s - sigma_theta (theta_hat - theta0))``
        ((20), (30); the leak is off by default)."""
        self._learn(y, self.s, self.Gamma, self.sigma_theta)

    def _theta_energy(self, theta_true: FloatArray) -> float:
        """``1/2 theta_tilde^T Gamma^-1 theta_tilde`` (the weight term of (22) and (32))."""
        tt = np.asarray(theta_true, dtype=float) - self.theta_hat
        if isinstance(self.Gamma, float):
            return 0.5 * float(tt @ tt) / self.Gamma
        return 0.5 * float(tt @ np.linalg.solve(self.Gamma, tt))

    def gains(self) -> dict[str, Any]:
        return {
            "dt": self.dt,
            "Lambda": self.Lambda,
            "K_D": self.K_D,
            "Gamma": self.Gamma,
            "sigma_theta": self.sigma_theta,
            "basis": repr(self.basis),
        }
