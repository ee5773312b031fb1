"""Joint-space PD control, the feedback part of feedback-error learning (4)."""

from __future__ import annotations

from typing import Any

from .._validation import FloatArray
from ..loop import Loop
from ..robot import Robot
from .base import Controller, PDTerm, Signals
from .defaults import robot_scales


class PD(PDTerm, Controller):
    """``tau = K_p e + K_v edot`` (the ``tau_PD`` of eq. 4), no model, no learning.

    Args:
        robot: the arm.
        dt: control period [s].
        loop: the loop's delays (:class:`~rfel_pin.loop.Loop`); the default gains' bandwidth
            is its budget's ``kappa``.
        K_p: stiffness [N m/rad]; scalar, per-joint vector or SPD matrix.  Default
            ``(kappa/2)^2 diag(m)`` (critically damped at bandwidth ``kappa/2``, see
            :mod:`~rfel_pin.controllers.defaults`).
        K_v: damping [N m s/rad]; default ``kappa diag(m)``.
    """

    name = "pd"

    def __init__(
        self,
        robot: Robot,
        *,
        dt: float,
        loop: Loop | None = None,
        K_p: Any = None,
        K_v: Any = None,
    ) -> None:
        super().__init__(robot, dt=dt, loop=loop)
        sc = robot_scales(robot, self.dt, loop=self.loop)
        self.K_p = (sc.kappa / 2) ** 2 * sc.m if K_p is None else K_p
        self.K_v = sc.kappa * sc.m if K_v is None else K_v
        self._finish_init()

    def update(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        a_d: FloatArray,
    ) -> Signals:
        e, e_dot = self._errors(q, v, q_d, v_d)  # (nv,) each
        tau = self.pd(e, e_dot)  # tau_PD of (4): K_p e + K_v edot [N m]
        z = self._zeros
        return Signals(t, tau, tau, z, z, e, e_dot, z)

    def gains(self) -> dict[str, Any]:
        return {**super().gains(), "K_p": self.K_p, "K_v": self.K_v}
