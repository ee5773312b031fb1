"""Joint-space PD control, the feedback part of feedback-error learning (4)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import _validation as check
from .._validation import FloatArray
from ..robot import Robot
from .base import Controller, GainMatrix, apply_gain
from .defaults import robot_scales


class PD(Controller):
    """``tau = K_p e + K_v edot`` (the ``tau_PD`` of eq. 4), no model, no learning.

    Args:
        robot: the arm.
        dt: control period [s].
        K_p: stiffness [N m/rad]; scalar, per-joint vector or SPD matrix.  Default
            ``(kappa/2)^2 diag(m)`` (critically damped at bandwidth ``kappa/2``, see
            :mod:`~rfel_pin.controllers.defaults`).
        K_v: damping [N m s/rad]; default ``kappa diag(m)``.
    """

    name = "pd"

    def __init__(self, robot: Robot, *, dt: float, K_p: Any = None, K_v: Any = None) -> None:
        super().__init__(robot, dt=dt)
        sc = robot_scales(robot, self.dt)
        n = robot.nv
        self.K_p = check.gain_matrix("K_p", (sc.kappa / 2) ** 2 * sc.m if K_p is None else K_p, n)
        self.K_v = check.gain_matrix("K_v", sc.kappa * sc.m if K_v is None else K_v, n)
        self._tmp = np.zeros(n)

    K_p = GainMatrix()
    K_v = GainMatrix()
    _K_p: FloatArray
    _K_v: FloatArray
    _K_p_diag: FloatArray | None
    _K_v_diag: FloatArray | None

    def _compute(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        a_d: FloatArray,
    ) -> FloatArray:
        self._errors(q, v, q_d, v_d)
        tau_pd, tmp = self.tau_pd, self._tmp
        apply_gain(self._K_p, self._K_p_diag, self.e, tau_pd)
        apply_gain(self._K_v, self._K_v_diag, self.e_dot, tmp)
        np.add(tau_pd, tmp, tau_pd)
        self.tau[:] = tau_pd
        self.s[:] = self.e_dot
        self.steps += 1
        return self.tau

    def gains(self) -> dict[str, Any]:
        return {"dt": self.dt, "K_p": self.K_p, "K_v": self.K_v}
