"""Pinocchio's joint-torque regressor as a basis: exact for any URDF."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._validation import FloatArray
from ..robot import COULOMB_SMOOTHING, Robot, smooth_sign
from .base import Basis


class PinocchioBasis(Basis):
    """``Y(q, ...)`` from :func:`pinocchio.computeJointTorqueRegressor`, 10 columns per body.

    ``slotine_li`` costs two regressor calls (MATH.md section 2).  With ``friction=True``,
    ``2 nv`` columns ``[diag(v), diag(tanh(v / v_eps))]`` at the measured velocity are appended,
    so viscous and Coulomb friction (``F_v``, ``F_c`` per joint) are learned too.

    Args:
        robot: the robot whose model gives the regressor.
        friction: append the friction columns.
        v_eps: velocity scale of the smoothed Coulomb sign [rad/s].
    """

    def __init__(
        self, robot: Robot, *, friction: bool = False, v_eps: float = COULOMB_SMOOTHING
    ) -> None:
        self.robot = robot
        self.n = robot.nv
        self.friction = friction
        self.v_eps = v_eps
        self._data = robot.model.createData()  # own workspace: never clobbers robot.data
        self._n_rb = 10 * robot.n_bodies
        self.names = tuple(robot.parameter_names(friction=friction))
        self.groups = {}
        for j, name in enumerate(self.names[: self._n_rb : 10]):
            self.groups[name.rsplit(".", 1)[0]] = tuple(range(10 * j, 10 * j + 10))
        if friction:
            n = self.n
            self.groups["viscous"] = tuple(range(self._n_rb, self._n_rb + n))
            self.groups["coulomb"] = tuple(range(self._n_rb + n, self._n_rb + 2 * n))
        self._out = np.zeros((self.n, self.p))
        self._rb = self._out[:, : self._n_rb]
        self._diag = np.arange(self.n)

    def classic(self, q: FloatArray, v: FloatArray, a: FloatArray) -> FloatArray:
        y = pin.computeJointTorqueRegressor(self.robot.model, self._data, q, v, a)
        if not self.friction:
            return y
        self._rb[:] = y
        self._fill_friction(v)
        return self._out

    def slotine_li(
        self, q: FloatArray, v: FloatArray, v_r: FloatArray, a_r: FloatArray
    ) -> FloatArray:
        # without friction ``_rb`` is the whole of ``_out``; with it, a column block of it
        self.robot._slotine_li_into(self._data, self._rb, q, v, v_r, a_r)
        if self.friction:
            self._fill_friction(v)
        return self._out

    def _fill_friction(self, v: FloatArray) -> None:
        n, base, d = self.n, self._n_rb, self._diag
        self._out[d, base + d] = v
        self._out[d, base + n + d] = smooth_sign(v, self.v_eps)

    def nominal(self) -> FloatArray:
        return self.robot.parameters(friction=self.friction)

    def __repr__(self) -> str:
        return f"PinocchioBasis({self.robot.name!r}, p={self.p}, friction={self.friction})"
