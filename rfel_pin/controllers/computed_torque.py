"""Computed-torque control on the nominal rigid-body model: the classic model-based baseline."""

from __future__ import annotations

from typing import Any

import pinocchio as pin

from .. import _validation as check
from .._validation import FloatArray
from ..loop import Loop, loop_bandwidths
from ..robot import Robot
from .base import Controller, PDTerm, Signals
from .defaults import robot_scales


class ComputedTorque(PDTerm, Controller):
    """``tau = M(q) (a_d + K_v edot + K_p e) + C(q, v) v + g(q)`` with the nominal model.

    This is what a Drake or Robotics Toolbox user writes first: exact feedback linearisation
    when the model is right, no learning, nothing for friction or disturbances.  The model is
    the controller's ``robot`` (or ``model_robot`` if given).  ``tau_nn`` reports the
    feed-forward ``rnea(q, v, a_d)`` and ``tau_pd`` the rest.

    Args:
        robot: the arm (nominal model).
        dt: control period [s].
        loop: the loop's delays (:class:`~rfel_pin.loop.Loop`; default undeclared, sized for
            ``Loop.assumed(dt)``).
        K_p: acceleration stiffness [1/s^2]; default ``(kappa/2)^2``.
        K_v: acceleration damping [1/s]; default ``kappa``, the loop budget's
            (:func:`~rfel_pin.loop.loop_bandwidths`; ``min(60, 0.15 / dt)`` on the exact
            loop): not lowered for a coupled ``M``, as the torque-level gains of the other
            controllers are, since this feedback acts through the model's ``M``.
        model_robot: a different nominal model to use (e.g. with wrong parameters).
    """

    name = "computed_torque"

    def __init__(
        self,
        robot: Robot,
        *,
        dt: float,
        loop: Loop | None = None,
        K_p: Any = None,
        K_v: Any = None,
        model_robot: Robot | None = None,
    ) -> None:
        super().__init__(robot, dt=dt, loop=loop)
        robot_scales(robot, self.dt)  # refuses a singular M(q) with the fix
        # the feedback acts through M(q): the budget's kappa, not the coupled cut
        kappa = loop_bandwidths(self.loop, self.dt).kappa  # [1/s]
        self.K_p = (kappa / 2) ** 2 if K_p is None else K_p
        self.K_v = kappa if K_v is None else K_v
        if model_robot is not None and (
            not isinstance(model_robot, Robot)
            or (model_robot.nq, model_robot.nv) != (robot.nq, robot.nv)
        ):
            raise check.InvalidInput(
                f"model_robot must be an rfel_pin.Robot with the same nq={robot.nq} and "
                f"nv={robot.nv} as robot {robot.name!r}; got {model_robot!r}"
            )
        self.model_robot = model_robot or robot
        self._nominal = self.model_robot.model
        self._ndata = self._nominal.createData()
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
        a = a_d + self.pd(e, e_dot)  # commanded acceleration [rad/s^2]
        tau = pin.rnea(self._nominal, self._ndata, q, v, a)  # M a + C v + g, nominal [N m]
        tau_nn = pin.rnea(self._nominal, self._ndata, q, v, a_d)  # the feed-forward part
        z = self._zeros
        return Signals(t, tau, tau - tau_nn, tau_nn, z, e, e_dot, z)

    def gains(self) -> dict[str, Any]:
        return {**super().gains(), "K_p": self.K_p, "K_v": self.K_v}
