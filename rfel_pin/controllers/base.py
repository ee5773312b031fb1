"""The :class:`Controller` contract shared by every controller of the paper.

One call per control period::

    tau = ctrl.step(t, q, v, q_d, v_d, a_d)

returns the joint torque to apply [N m] and advances the controller's learning state
(weights ``theta_hat``, bound estimate ``a_hat``, boundary layer ``Phi``) by ``dt``, with
explicit Euler integration of the learning laws.  The signals of the last step are kept on
the controller (``tau_pd``, ``tau_nn``, ``tau_r``, ``s``, ``rho_hat``, ``Phi``, ``a_hat``,
``theta_hat``) and as a snapshot in :attr:`Controller.signals`.

Errors follow MATH.md section 4: ``e = q_d (-) q`` (Pinocchio's ``difference``, so continuous
joints work), ``edot = v_d - v``, ``s = edot + Lambda e``, ``v_r = v_d + Lambda e``,
``a_r = a_d + Lambda edot``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from .. import _validation as check
from .._validation import FloatArray
from ..robot import Robot


class ControllerSignals(NamedTuple):
    """A copy of the signals of the last step (zeros where a controller has no such part)."""

    tau: FloatArray
    tau_pd: FloatArray
    tau_nn: FloatArray
    tau_r: FloatArray
    e: FloatArray
    s: FloatArray
    rho_hat: float
    Phi: float
    a_hat: FloatArray
    theta_hat: FloatArray


class Controller(ABC):
    """Base class: input checks, error signals, learning-state bookkeeping.

    Args:
        robot: the controller's model of the arm (its nominal model).
        dt: control period [s] (> 0); the learning laws integrate over it.

    Subclasses implement :meth:`_compute` (unchecked, called by :meth:`step` and by
    :func:`~rfel_pin.simulation.simulate`) and :meth:`reset`.
    """

    #: Short name used by the CLI and in tables.
    name: str = "controller"

    def __init__(self, robot: Robot, *, dt: float) -> None:
        if not isinstance(robot, Robot):
            raise check.InvalidInput(f"robot must be an rfel_pin.Robot; got {type(robot).__name__}")
        self.robot = robot
        self.dt = check.positive("dt", dt)
        self.model = robot.model
        self.data = robot.model.createData()  # own workspace, independent of robot.data
        nv = robot.nv
        self._nq, self._nv = robot.nq, nv
        self.tau = np.zeros(nv)
        self.tau_pd = np.zeros(nv)
        self.tau_nn = np.zeros(nv)
        self.tau_r = np.zeros(nv)
        self.e = np.zeros(nv)
        self.e_dot = np.zeros(nv)
        self.s = np.zeros(nv)
        self.rho_hat = 0.0
        self.Phi = 0.0
        self.a_hat = np.zeros(3)
        self.theta_hat = np.zeros(0)
        #: Joints whose torque was clipped at the last step (set by the simulator or by a
        #: user loop through :meth:`report_saturation`); learning freezes while saturated.
        self.saturated = False
        self.steps = 0

    # ------------------------------------------------------------------ public API
    def step(
        self,
        t: float,
        q: Any,
        v: Any,
        q_d: Any,
        v_d: Any,
        a_d: Any,
    ) -> FloatArray:
        """Torque for the measured state and the desired trajectory point; learns over ``dt``.

        Args:
            t: time [s].
            q: measured configuration, shape ``(nq,)``.
            v: measured joint velocity [rad/s], shape ``(nv,)``.
            q_d, v_d, a_d: desired configuration, velocity, acceleration.

        Returns:
            The joint torque [N m], shape ``(nv,)`` (a fresh array).

        Raises:
            ShapeError / NonFiniteInput: an input has a wrong shape or is not finite.
        """
        nq, nv = self._nq, self._nv
        check.check_vectors_fast(
            (("q", q, nq), ("v", v, nv), ("q_d", q_d, nq), ("v_d", v_d, nv), ("a_d", a_d, nv))
        )
        if not np.isfinite(t):
            raise check.NonFiniteInput(f"t must be finite; got {t}")
        return self._compute(float(t), q, v, q_d, v_d, a_d).copy()

    def report_saturation(self, saturated: bool) -> None:
        """Tell the controller whether the torque it returned last was clipped by the actuators.

        While saturated, adaptive controllers do not integrate their learning laws (the
        error then reflects the actuator, not the model: integrating it would wind the
        estimates up).  :func:`~rfel_pin.simulation.simulate` calls this every step.
        """
        self.saturated = bool(saturated)

    @property
    def signals(self) -> ControllerSignals:
        """A copy of the last step's signals."""
        return ControllerSignals(
            self.tau.copy(),
            self.tau_pd.copy(),
            self.tau_nn.copy(),
            self.tau_r.copy(),
            self.e.copy(),
            self.s.copy(),
            float(self.rho_hat),
            float(self.Phi),
            self.a_hat.copy(),
            self.theta_hat.copy(),
        )

    @property
    def weight_norm(self) -> float:
        """``||theta_hat||`` (0 for controllers that do not learn)."""
        return float(np.linalg.norm(self.theta_hat)) if self.theta_hat.size else 0.0

    def reset(self) -> None:
        """Forget the learning state and the last signals (back to the initial state)."""
        for arr in (self.tau, self.tau_pd, self.tau_nn, self.tau_r, self.e, self.e_dot, self.s):
            arr[:] = 0.0
        self.rho_hat = 0.0
        self.saturated = False
        self.steps = 0

    def gains(self) -> dict[str, Any]:
        """The controller's gains and options (for ``repr``, tables and result metadata)."""
        return {"dt": self.dt}

    def __repr__(self) -> str:
        parts = ", ".join(f"{k}={_fmt(v)}" for k, v in self.gains().items())
        return f"{type(self).__name__}({self.robot.name!r}, {parts})"

    # ------------------------------------------------------------------ for subclasses
    @abstractmethod
    def _compute(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        a_d: FloatArray,
    ) -> FloatArray:
        """Unchecked step: returns ``self.tau`` (a buffer reused by the next call)."""

    def _errors(self, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray) -> None:
        """Fill ``self.e = q_d (-) q`` and ``self.e_dot = v_d - v``."""
        if self._nq == self._nv:
            np.subtract(q_d, q, out=self.e)
        else:
            self.e[:] = pin.difference(self.model, q, q_d)
        np.subtract(v_d, v, out=self.e_dot)


def _fmt(v: Any) -> str:
    if isinstance(v, np.ndarray):
        if v.ndim == 2 and np.allclose(v, np.diag(np.diag(v))):
            d = np.diag(v)
            return (
                f"{d[0]:.4g}"
                if np.allclose(d, d[0])
                else f"diag({np.array2string(d, precision=3)})"
            )
        return np.array2string(v, precision=3)
    if isinstance(v, float):
        return f"{v:.4g}"
    return repr(v)
