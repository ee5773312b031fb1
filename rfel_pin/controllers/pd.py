"""Joint-space PD control, the feedback part of feedback-error learning (4)."""

from __future__ import annotations

from typing import Any

from .._validation import FloatArray
from ..loop import Loop
from ..robot import Robot
from .base import Controller, PDTerm, Signals
from .defaults import robot_scales, start_pd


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

    When both gains are the defaults and the arm is too coupled for diagonal gains in this
    loop, they take the inertia's shape ``M(q0)`` at the first step and keep it
    (:func:`~rfel_pin.controllers.defaults.start_pd`; RobustFEL's ``K_D`` follows the desired
    pose instead); ``reset()`` restores the unfitted defaults.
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
        self.scales = sc = robot_scales(robot, self.dt, loop=self.loop)
        self.K_p = (sc.kappa / 2) ** 2 * sc.m if K_p is None else K_p
        self.K_v = sc.kappa * sc.m if K_v is None else K_v
        #: The unfitted default ``(K_p, K_v)`` (None: the user gave a gain).
        self.defaults = (self.K_p, self.K_v) if K_p is None and K_v is None else None
        self.fitted: tuple[FloatArray, FloatArray] | None = None  # the gains the fit set
        self.started = False  # the first step's fit has run
        self._finish_init()

    def reset(self) -> None:
        f, d = self.fitted, self.defaults
        if f is not None and d is not None and self.K_p is f[0] and self.K_v is f[1]:
            self.K_p, self.K_v = d  # the fitted gains still in place: the unfitted defaults
            self.defaults = (self.K_p, self.K_v)  # the stored arrays, whose identity _start checks
        self.fitted = None
        self.started = False
        super().reset()

    def _start(self, q: FloatArray) -> None:
        """The first step: the default gains fitted to ``M(q0)`` (class docstring)."""
        d = self.defaults
        if d is not None and self.K_p is d[0] and self.K_v is d[1]:  # assigned gains are kept
            M_start = self.robot.mass_matrix(q)  # (nv, nv) [kg m^2]
            self.K_p, self.K_v = start_pd(self.scales, self.K_p, self.K_v, M_start)
            self.fitted = (self.K_p, self.K_v)
        self.started = True

    def update(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        a_d: FloatArray,
    ) -> Signals:
        if not self.started:
            self._start(q)
        e, e_dot = self._errors(q, v, q_d, v_d)  # (nv,) each
        tau = self.pd(e, e_dot)  # tau_PD of (4): K_p e + K_v edot [N m]
        z = self._zeros
        return Signals(t, tau, tau, z, z, e, e_dot, z)

    def gains(self) -> dict[str, Any]:
        return {**super().gains(), "K_p": self.K_p, "K_v": self.K_v}
