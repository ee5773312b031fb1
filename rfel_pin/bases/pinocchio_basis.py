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
        # own workspaces (never clobbering robot.data), one per regressor call of slotine_li:
        # each call leaves its regressor in its data, where both are read (see _views)
        self._data = robot.model.createData()
        self._data0 = robot._model_no_gravity.createData()
        self._n_rb = 10 * robot.n_bodies
        self.names = tuple(robot.parameter_names(friction=friction))
        self.groups = {}
        for j, name in enumerate(self.names[: self._n_rb : 10]):
            self.groups[name.rsplit(".", 1)[0]] = tuple(range(10 * j, 10 * j + 10))
        if friction:
            n = self.n
            self.groups["viscous"] = tuple(range(self._n_rb, self._n_rb + n))
            self.groups["coulomb"] = tuple(range(self._n_rb + n, self._n_rb + 2 * n))
        # column-major, like Pinocchio's own regressor: the rigid-body block is contiguous
        self._out = np.zeros((self.n, self.p), order="F")
        self._v_eps = np.full(self.n, float(v_eps))
        self._u, self._d = np.zeros(self.n), np.zeros(self.n)  # (v +- v_r) / 2
        self._w_scaled = np.zeros(self.n)  # w / v_eps
        self._views()

    def _views(self) -> None:
        """Views into ``_out`` (rigid-body block, diagonals of the two friction blocks), into
        the regressors the two Pinocchio data hold, and the tuples the regressors read.

        ``data.jointTorqueRegressor`` is a view of the matrix inside the Pinocchio data, where
        each ``computeJointTorqueRegressor`` call leaves its result (column-major).  Reading
        the two results there and subtracting them into the column-major ``_out`` costs one
        contiguous operation; the arrays the calls return are copies we do not need.  The
        views do not keep the data alive: this basis does (and rebuilds them after a copy).
        """
        robot, n, n_rb = self.robot, self.n, self._n_rb
        flat = self._out.T.reshape(-1)  # a view: _out is column-major
        self._rb = self._out[:, :n_rb]
        self._fv_diag = flat[n * n_rb :: n + 1][:n]
        self._fc_diag = flat[n * (n_rb + n) :: n + 1][:n]
        self._sl_workspace = (robot._half_v, self._u, self._d, self.n <= _SCALAR_MAX_DOF)
        self._polarized_workspace = (
            robot.model,
            robot._model_no_gravity,
            robot._zero_v,
            self._data,
            self._data0,
            self._data.jointTorqueRegressor,
            self._data0.jointTorqueRegressor,
            self._rb,
            self._fv_diag,
            self._fc_diag,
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
        half, u, d, small = self._sl_workspace
        if small:
            _polarize_floats(v, v_r, u, d)
        else:
            np.add(v, v_r, u)
            np.multiply(u, half, u)
            np.subtract(u, v_r, d)
        w = v_r if self._at_reference else v
        if self.friction:
            if self._v_eps[0] != self.v_eps:  # v_eps is a public attribute
                self._v_eps[:] = self.v_eps
            np.divide(w, self._v_eps, self._w_scaled)
        return self.slotine_li_polarized(q, u, d, a_r, w, self._w_scaled)

    def slotine_li_polarized(
        self,
        q: FloatArray,
        u: FloatArray,
        d: FloatArray,
        a_r: FloatArray,
        w: FloatArray,
        w_scaled: FloatArray,
    ) -> FloatArray:
        """:meth:`slotine_li` from its polarized velocities, for a caller that has them.

        ``u = (v + v_r) / 2``, ``d = (v - v_r) / 2``; ``w`` is the friction velocity (``v_r``
        or ``v``, see :attr:`friction_velocity`) and ``w_scaled = w / v_eps``.  The
        Slotine–Li controllers get all of these from one matrix product of their stacked
        inputs (:class:`~rfel_pin.controllers.learning.SlotineLiController`), which is why
        this entry point exists: it is the two regressor calls and nothing else.  Unchecked.
        """
        model, model0, zero, data, data0, y, y0, rb, fv, fc = self._polarized_workspace
        _regressor(model, data, q, u, a_r)
        _regressor(model0, data0, q, d, zero)
        np.subtract(y, y0, rb)
        if self.friction:
            fv[:] = w
            np.tanh(w_scaled, fc)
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
