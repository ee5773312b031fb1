"""Pinocchio's joint-torque regressor as a basis: exact for any URDF."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._validation import FloatArray
from ..exceptions import InvalidInput
from ..friction import (
    COULOMB_SMOOTHING,
    FRICTION_VELOCITIES,
    friction_columns,
    friction_velocity_of,
)
from ..robot import Robot
from .base import Basis


class PinocchioBasis(Basis):
    """``Y(q, ...)`` from :func:`pinocchio.computeJointTorqueRegressor`, 10 columns per body.

    ``slotine_li`` is :meth:`Robot.slotine_li_regressor`'s two regressor calls (docs/math.md
    §8).  With ``friction=True``, ``2 nv`` columns
    ``[diag(w), diag(tanh(w / v_eps))]`` are appended, so viscous and Coulomb friction
    (``F_v``, ``F_c`` per joint) are learned too.  ``classic(q, v, a)`` evaluates them at its
    ``v``; ``slotine_li`` at the *reference* velocity ``w = v_r`` by default
    (``friction_velocity="reference"``), or at the measured ``v`` (``"measured"``).

    Why the reference velocity: a learned Coulomb term ``F_c tanh(v / v_eps)`` of the
    *measured* velocity is a feedback of slope ``F_c / v_eps`` on ``v``; on a light wrist
    (``M_ii ~ 1e-4 kg m^2``) that slope times ``dt / M_ii`` is far above 2, and the sampled loop
    chatters and diverges.  At ``v_r = v_d + Lambda e`` the columns carry no velocity feedback.
    The mismatch with the plant's ``f(v)`` is ``F_v (v - v_r) = -F_v s``, which only adds
    damping (``s^T eps`` gains ``-F_v ||s||^2``), plus a Coulomb part bounded by ``2 F_c``
    that the robust term of Theorem 1 covers.

    Args:
        robot: the robot whose model gives the regressor.
        friction: append the friction columns.
        v_eps: velocity scale of the smoothed Coulomb sign [rad/s], or one per joint (the
            default basis of a learning controller: the plant's widths for the URDF's
            friction, :func:`~rfel_pin.friction.coulomb_widths`).
        friction_velocity: ``"reference"`` or ``"measured"`` (see above).
    """

    def __init__(
        self,
        robot: Robot,
        *,
        friction: bool = False,
        v_eps: float | FloatArray = COULOMB_SMOOTHING,
        friction_velocity: str = "reference",
    ) -> None:
        if friction_velocity not in FRICTION_VELOCITIES:
            raise InvalidInput(
                f"friction_velocity must be 'reference' or 'measured'; got {friction_velocity!r}"
            )
        self.friction_velocity = friction_velocity
        self.robot = robot
        self.n = robot.nv
        self.friction = friction
        self.v_eps = v_eps
        self._data = robot.model.createData()  # own workspace, never clobbering robot.data
        n_rb = self._n_rb = 10 * robot.n_bodies
        self.names = tuple(robot.parameter_names(friction=friction))
        self.groups = {}
        for j, name in enumerate(self.names[:n_rb:10]):
            self.groups[name.rsplit(".", 1)[0]] = tuple(range(10 * j, 10 * j + 10))
        if friction:
            n = self.n
            self.groups["viscous"] = tuple(range(n_rb, n_rb + n))
            self.groups["coulomb"] = tuple(range(n_rb + n, n_rb + 2 * n))

    def classic(self, q: FloatArray, v: FloatArray, a: FloatArray) -> FloatArray:
        y = pin.computeJointTorqueRegressor(self.robot.model, self._data, q, v, a)
        if y.ndim == 1:  # Pinocchio's row at nv = 1: always (nv, 10 n_bodies)
            y = y.reshape(1, -1)
        return self._with_friction(y, v)

    def slotine_li(
        self, q: FloatArray, v: FloatArray, v_r: FloatArray, a_r: FloatArray
    ) -> FloatArray:
        y = self.robot.slotine_li_unchecked(self._data, q, v, v_r, a_r)  # (nv, 10 n_bodies)
        return self._with_friction(y, friction_velocity_of(self.friction_velocity, v, v_r))

    def _with_friction(self, y_rigid: FloatArray, w: FloatArray) -> FloatArray:
        """``[Y_rigid, diag(w), diag(tanh(w / v_eps))]`` (:func:`friction_columns`), a fresh
        ``(nv, p)`` array; ``Y_rigid`` alone without friction."""
        if not self.friction:
            return y_rigid
        n_rb, Y = self._n_rb, np.zeros((self.n, self.p))
        Y[:, :n_rb] = y_rigid
        friction_columns(w, self.v_eps, out=Y[:, n_rb:])
        return Y

    def nominal(self) -> FloatArray:
        return self.robot.parameters(friction=self.friction)

    def __repr__(self) -> str:
        extra = f", friction_velocity={self.friction_velocity!r}" if self.friction else ""
        return f"PinocchioBasis({self.robot.name!r}, p={self.p}, friction={self.friction}{extra})"
