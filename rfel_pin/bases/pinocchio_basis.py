"""Pinocchio's joint-torque regressor as a basis: exact for any URDF."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from .._validation import FloatArray
from ..exceptions import InvalidInput
from ..robot import _SCALAR_MAX_DOF, COULOMB_SMOOTHING, Robot, _polarize_floats
from .base import Basis

_regressor = pin.computeJointTorqueRegressor


class PinocchioBasis(Basis):
    """``Y(q, ...)`` from :func:`pinocchio.computeJointTorqueRegressor`, 10 columns per body.

    ``slotine_li`` costs two regressor calls (MATH.md section 2).  With ``friction=True``,
    ``2 nv`` columns ``[diag(w), diag(tanh(w / v_eps))]`` are appended, so viscous and Coulomb
    friction (``F_v``, ``F_c`` per joint) are learned too.  ``classic(q, v, a)`` evaluates
    them at its ``v``; ``slotine_li`` at the *reference* velocity ``w = v_r`` by default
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
        v_eps: velocity scale of the smoothed Coulomb sign [rad/s].
        friction_velocity: ``"reference"`` or ``"measured"`` (see above).
    """

    def __init__(
        self,
        robot: Robot,
        *,
        friction: bool = False,
        v_eps: float = COULOMB_SMOOTHING,
        friction_velocity: str = "reference",
    ) -> None:
        if friction_velocity not in ("reference", "measured"):
            raise InvalidInput(
                f"friction_velocity must be 'reference' or 'measured'; got {friction_velocity!r}"
            )
        self.friction_velocity = friction_velocity
        self._at_reference = friction_velocity == "reference"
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
        self._diag = np.arange(self.n)
        self._v_eps = np.full(self.n, float(v_eps))
        self._u, self._d = np.zeros(self.n), np.zeros(self.n)  # (v +- v_r) / 2
        self._views()

    def _views(self) -> None:
        """Views into ``_out`` (rigid-body block, diagonals of the two friction blocks) and
        the tuple ``slotine_li`` reads on every call."""
        robot, flat, stride = self.robot, self._out.reshape(-1), self.p + 1
        self._rb = self._out[:, : self._n_rb]
        self._fv_diag = flat[self._n_rb :: stride][: self.n]
        self._fc_diag = flat[self._n_rb + self.n :: stride][: self.n]
        self._sl_workspace = (
            robot.model,
            robot._model_no_gravity,
            robot._zero_v,
            robot._half_v,
            self._data,
            self._u,
            self._d,
            self._rb,
            self.n <= _SCALAR_MAX_DOF,
        )

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Unpickling and ``copy.deepcopy``: rebuild the views (a copy detaches them)."""
        self.__dict__.update(state)
        self._views()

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
        # Robot._slotine_li_into inlined (the call costs more than the arithmetic around it);
        # without friction ``rb`` is the whole of ``_out``, with it a column block of it
        model, model0, zero, half, data, u, d, rb, small = self._sl_workspace
        if small:
            _polarize_floats(v, v_r, u, d)
        else:
            np.add(v, v_r, u)
            np.multiply(u, half, u)
            np.subtract(u, v_r, d)
        y = _regressor(model, data, q, u, a_r)  # a fresh array: ours to modify
        if self.friction:  # rb is strided: a copy into it costs less than a ufunc writing it
            np.subtract(y, _regressor(model0, data, q, d, zero), y)
            np.copyto(rb, y)
            self._fill_friction(v_r if self._at_reference else v)
        else:
            np.subtract(y, _regressor(model0, data, q, d, zero), rb)
        return self._out

    def _fill_friction(self, v: FloatArray) -> None:
        # diag(v) and diag(smooth_sign(v, v_eps)) written through views of the diagonals
        self._fv_diag[:] = v
        fc = self._fc_diag
        if self._v_eps[0] != self.v_eps:  # v_eps is a public attribute
            self._v_eps[:] = self.v_eps
        np.divide(v, self._v_eps, fc)
        np.tanh(fc, fc)

    def nominal(self) -> FloatArray:
        return self.robot.parameters(friction=self.friction)

    def __repr__(self) -> str:
        extra = f", friction_velocity={self.friction_velocity!r}" if self.friction else ""
        return f"PinocchioBasis({self.robot.name!r}, p={self.p}, friction={self.friction}{extra})"
