"""The :class:`Robot`: a fixed-base Pinocchio model with its dynamics, regressors and kinematics.

Conventions (docs/math.md §2): the equation of motion is (9)

.. math:: M(q)\\ddot q + C(q,\\dot q)\\dot q + g(q) + f(\\dot q) = \\tau + d(t)

with the Christoffel ``C`` of Pinocchio, so that ``C(q, v) w == C(q, w) v`` and
``Mdot - 2C`` is skew-symmetric.  Configurations ``q`` have ``nq`` entries, velocities,
accelerations and torques ``nv``; they differ when the model has continuous joints, whose
configuration is ``(cos, sin)``.  Joint errors therefore use :meth:`Robot.difference`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from . import _validation as check
from ._validation import FloatArray
from .exceptions import FrameNotFound, InvalidInput
from .friction import COULOMB_SMOOTHING, friction_columns, friction_velocity_of

#: Names of Pinocchio's ten dynamic parameters of one body, in Pinocchio's order.
INERTIA_PARAMETER_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")

_regressor = pin.computeJointTorqueRegressor


def _frame_index(model: pin.Model, name: str) -> int:
    """Index of frame ``name``; a body frame wins when a joint frame has the same name."""
    matches = [i for i, f in enumerate(model.frames) if f.name == name]
    bodies = [i for i in matches if model.frames[i].type == pin.FrameType.BODY]
    return (bodies or matches)[0]


class Robot:
    """A fixed-base manipulator: Pinocchio model and data, geometry, limits and dynamics.

    Build one with :func:`rfel_pin.load_robot`; the constructor is for wrapping a Pinocchio
    model you already have.  Every public method checks the shapes and finiteness of its
    inputs and returns fresh arrays; the ``_``-prefixed methods used by the controllers on
    their hot path do not.

    Treat ``model``'s kinematic tree as fixed once wrapped (the Slotine–Li regressor keeps a
    gravity-free copy of it); changed inertias, payloads or gravity are fine, and
    :meth:`with_parameters` / :meth:`with_payload` derive new robots.

    Args:
        model: fixed-base Pinocchio model (no free-flyer or planar root joint).
        visual_model: visual geometry (for Meshcat), or ``None``.
        collision_model: collision geometry, or ``None``.
        ee_frame: name of the end-effector frame.
        name: short name for messages and files.
        source: where the model came from (a path or ``"example-robot-data"``).
    """

    def __init__(
        self,
        model: pin.Model,
        visual_model: pin.GeometryModel | None = None,
        collision_model: pin.GeometryModel | None = None,
        *,
        ee_frame: str,
        name: str = "robot",
        source: str = "",
    ) -> None:
        self.model = model
        self.data = model.createData()
        self.visual_model = visual_model
        self.collision_model = collision_model
        self.name = name
        self.source = source
        if not isinstance(ee_frame, str) or not model.existFrame(ee_frame):
            raise FrameNotFound(ee_frame, [f.name for f in model.frames])
        self.ee_frame = ee_frame
        self.ee_frame_id = _frame_index(model, ee_frame)
        self._nq, self._nv = int(model.nq), int(model.nv)
        self._q_shape, self._v_shape = (self._nq,), (self._nv,)
        self._lower = np.tril_indices(self._nv, -1)  # below the diagonal, for mass_matrix
        self._zero_v = np.zeros(model.nv)
        # The Slotine-Li regressor's second call needs the same kinematics without gravity.
        # The regressor does not depend on the inertias, so only in-place edits of the
        # kinematics of ``model`` (placements, joints) would need a new Robot.
        self._model_no_gravity = model.copy()
        self._model_no_gravity.gravity = pin.Motion.Zero()
        # the ModelAudit of load_robot (set by it), carried to the robots derived by _like
        self._audit: Any = None

    # ------------------------------------------------------------------ sizes and limits
    @property
    def nq(self) -> int:
        """Size of a configuration vector ``q``."""
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        """Number of degrees of freedom: size of ``v``, ``a`` and ``tau``."""
        return int(self.model.nv)

    @property
    def n_bodies(self) -> int:
        """Number of moving bodies (joints), each with 10 inertial parameters."""
        return int(self.model.njoints - 1)

    @property
    def effort_limit(self) -> FloatArray:
        """Joint torque (force) limits from the URDF [N m or N], shape ``(nv,)``."""
        return np.array(self.model.effortLimit, dtype=float)

    @property
    def velocity_limit(self) -> FloatArray:
        """Joint velocity limits from the URDF [rad/s or m/s], shape ``(nv,)``."""
        return np.array(self.model.velocityLimit, dtype=float)

    @property
    def lower_limit(self) -> FloatArray:
        """Lower configuration limits, shape ``(nq,)``."""
        return np.array(self.model.lowerPositionLimit, dtype=float)

    @property
    def upper_limit(self) -> FloatArray:
        """Upper configuration limits, shape ``(nq,)``."""
        return np.array(self.model.upperPositionLimit, dtype=float)

    @property
    def joint_names(self) -> list[str]:
        """Names of the moving joints in model order."""
        return [str(n) for n in list(self.model.names)[1:]]

    @property
    def frame_names(self) -> list[str]:
        """Names of all frames of the model."""
        return [str(f.name) for f in self.model.frames]

    def neutral(self) -> FloatArray:
        """The neutral configuration (zeros, ``(1, 0)`` for continuous joints)."""
        return np.array(pin.neutral(self.model))

    def random_configuration(self, rng: np.random.Generator) -> FloatArray:
        """A configuration drawn uniformly within the (finite) limits, seeded by ``rng``."""
        lo = np.where(np.isfinite(self.lower_limit), self.lower_limit, -np.pi)
        hi = np.where(np.isfinite(self.upper_limit), self.upper_limit, np.pi)
        lo, hi = np.maximum(lo, -np.pi), np.minimum(hi, np.pi)
        u = rng.uniform(size=self.nv)
        # draw in the tangent space around neutral so continuous joints stay normalised
        v = np.zeros(self.nv)
        for j in range(1, self.model.njoints):
            joint = self.model.joints[j]
            iq, iv = joint.idx_q, joint.idx_v
            if joint.nq == joint.nv:
                v[iv : iv + joint.nv] = lo[iq : iq + joint.nq] + u[iv : iv + joint.nv] * (
                    hi[iq : iq + joint.nq] - lo[iq : iq + joint.nq]
                )
            else:
                v[iv : iv + joint.nv] = -np.pi + 2 * np.pi * u[iv : iv + joint.nv]
        return np.array(pin.integrate(self.model, pin.neutral(self.model), v))

    # ------------------------------------------------------------------ configuration space
    def difference(self, q0: Any, q1: Any) -> FloatArray:
        """Tangent vector ``q1 (-) q0``, shape ``(nv,)``: the joint error from ``q0`` to ``q1``."""
        q0 = check.vector("q0", q0, self.nq)
        q1 = check.vector("q1", q1, self.nq)
        return np.array(pin.difference(self.model, q0, q1))

    def integrate(self, q: Any, dq: Any) -> FloatArray:
        """Configuration ``q (+) dq``: move by the tangent vector ``dq`` (shape ``(nv,)``)."""
        q = check.vector("q", q, self.nq)
        dq = check.vector("dq", dq, self.nv)
        return np.array(pin.integrate(self.model, q, dq))

    # ------------------------------------------------------------------ inertial parameters
    def parameters(self, *, friction: bool = False) -> FloatArray:
        """The inertial parameter vector pi (10 per body, Pinocchio's order).

        With ``friction=True`` the URDF's viscous (``<dynamics damping>``) then Coulomb
        (``<dynamics friction>``) coefficients are appended, ``nv`` each, matching the columns
        of :meth:`friction_regressor`.
        """
        pi = np.concatenate(
            [self.model.inertias[i].toDynamicParameters() for i in range(1, self.model.njoints)]
        )
        if friction:
            pi = np.concatenate([pi, self.model.damping, self.model.friction])
        return pi

    def parameter_names(self, *, friction: bool = False) -> list[str]:
        """Names of the entries of :meth:`parameters`, e.g. ``"link2.m"``, ``"joint1.Fv"``."""
        bodies = [self.model.frames[self._body_frame(j)].name for j in range(1, self.model.njoints)]
        names = [f"{b}.{p}" for b in bodies for p in INERTIA_PARAMETER_NAMES]
        if friction:
            dof_names = self.dof_names
            names += [f"{d}.Fv" for d in dof_names] + [f"{d}.Fc" for d in dof_names]
        return names

    @property
    def dof_names(self) -> list[str]:
        """One name per velocity coordinate: the joint's, with ``[k]`` for multi-DOF joints."""
        out = []
        for j in range(1, self.model.njoints):
            nv = self.model.joints[j].nv
            name = self.model.names[j]
            out += [name] if nv == 1 else [f"{name}[{k}]" for k in range(nv)]
        return out

    def _body_frame(self, joint_id: int) -> int:
        for i, f in enumerate(self.model.frames):
            if f.parentJoint == joint_id and f.type == pin.FrameType.BODY:
                return i
        return int(self.model.getFrameId(self.model.names[joint_id]))

    def with_parameters(self, pi: Any, *, name: str | None = None) -> Robot:
        """A copy of this robot whose bodies have the inertial parameters ``pi``.

        Raises:
            InvalidInput: if a body's parameters are not physically consistent (mass <= 0).
        """
        pi = check.vector("pi", pi, 10 * self.n_bodies)
        model = self.model.copy()
        for j in range(1, model.njoints):
            p = pi[10 * (j - 1) : 10 * j]
            if p[0] <= 0:
                raise InvalidInput(f"pi: body {j} must have a positive mass; got {p[0]}")
            model.inertias[j] = pin.Inertia.FromDynamicParameters(p)
        change = (
            "inertial parameters replaced by with_parameters (the link table above shows the "
            "URDF's masses and inertias, not this robot's)"
        )
        return self._like(model, name or self.name, change)

    def with_payload(self, mass: float, offset: Any = (0.0, 0.0, 0.0)) -> Robot:
        """A copy with a point mass [kg] at ``offset`` [m] in the end-effector frame."""
        mass = check.positive("payload mass", mass, allow_zero=True)
        offset = check.vector("payload offset", offset, 3)
        model = self.model.copy()
        if mass > 0:
            frame = model.frames[self.ee_frame_id]
            placement = frame.placement * pin.SE3(np.eye(3), offset)
            point = pin.Inertia(mass, np.zeros(3), np.zeros((3, 3)))
            model.inertias[frame.parentJoint] += placement.act(point)
        change = (
            f"payload of {mass:g} kg added by with_payload at {offset.tolist()} m in the "
            f"end-effector frame {self.ee_frame!r}"
        )
        return self._like(model, self.name, change if mass > 0 else None)

    def _like(self, model: pin.Model, name: str, change: str | None) -> Robot:
        """A robot on ``model`` (a changed copy of this one's) with this one's geometry, end
        effector and source, and its audit plus a note of ``change`` (when not ``None``)."""
        robot = Robot(
            model,
            self.visual_model,
            self.collision_model,
            ee_frame=self.ee_frame,
            name=name,
            source=self.source,
        )
        if self._audit is not None:
            robot._audit = self._audit.derived(name, change)
        return robot

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q: Any) -> FloatArray:
        """Joint-space inertia matrix M(q), full and symmetric, shape ``(nv, nv)``."""
        q = check.vector("q", q, self.nq)
        M = pin.crba(self.model, self.data, q).copy()  # crba sets the upper triangle only
        lower = self._lower
        M[lower] = M.T[lower]
        return M

    def coriolis_matrix(self, q: Any, v: Any) -> FloatArray:
        """Christoffel Coriolis/centrifugal matrix C(q, v), shape ``(nv, nv)``."""
        q = check.vector("q", q, self.nq)
        v = check.vector("v", v, self.nv)
        return np.array(pin.computeCoriolisMatrix(self.model, self.data, q, v))

    def gravity(self, q: Any) -> FloatArray:
        """Generalized gravity g(q) [N m], shape ``(nv,)``."""
        q = check.vector("q", q, self.nq)
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, q))

    def rnea(self, q: Any, v: Any, a: Any) -> FloatArray:
        """Inverse dynamics ``M a + C(q, v) v + g`` [N m]."""
        q, v, a = self._qva(q, v, a)
        return np.array(pin.rnea(self.model, self.data, q, v, a))

    def aba(self, q: Any, v: Any, tau: Any) -> FloatArray:
        """Forward dynamics: the acceleration produced by ``tau`` (no friction)."""
        q = check.vector("q", q, self.nq)
        v = check.vector("v", v, self.nv)
        tau = check.vector("tau", tau, self.nv)
        return np.array(pin.aba(self.model, self.data, q, v, tau))

    def regressor(self, q: Any, v: Any, a: Any, *, friction: bool = False) -> FloatArray:
        """Joint-torque regressor Y(q, v, a) with ``Y @ parameters() == rnea(q, v, a)``, shape
        ``(nv, 10 n_bodies)`` (``(nv, 10 n_bodies + 2 nv)`` with friction).

        With ``friction=True`` the columns ``[diag(v), diag(sgn v)]`` of
        :meth:`friction_regressor` are appended.
        """
        q, v, a = self._qva(q, v, a)
        y = np.reshape(_regressor(self.model, self.data, q, v, a), (self._nv, -1))  # 1-D at nv = 1
        return np.hstack([y, friction_columns(v, COULOMB_SMOOTHING)]) if friction else y

    def slotine_li_regressor(
        self,
        q: Any,
        v: Any,
        v_r: Any,
        a_r: Any,
        *,
        friction: bool = False,
        friction_velocity: str = "reference",
    ) -> FloatArray:
        """Slotine–Li regressor: ``Y_SL @ pi == M(q) a_r + C(q, v) v_r + g(q)`` exactly, shape
        ``(nv, 10 n_bodies)`` (``(nv, 10 n_bodies + 2 nv)`` with friction).

        Two Pinocchio regressor calls, by polarization of the symmetric bilinear form
        ``c(v, w) = C(q, v) w`` (docs/math.md §8), the second one
        without gravity:

        .. math:: Y_{SL} = Y\\big(q, \\tfrac{v + v_r}{2}, a_r\\big)
                  - Y_{g=0}\\big(q, \\tfrac{v - v_r}{2}, 0\\big)

        With ``friction=True`` the friction columns ``[diag(w), diag(tanh(w / v_eps))]`` are
        appended, evaluated at ``w = v_r`` (``friction_velocity="reference"``, the default,
        as :class:`~rfel_pin.bases.PinocchioBasis`) or at the measured ``w = v``
        (``"measured"``), so that ``Y_SL @ parameters(friction=True)`` adds ``f(w)``.

        Raises:
            ShapeError / NonFiniteInput / InvalidInput: naming ``q``, ``v``, ``v_r``, ``a_r``
                or ``friction_velocity``.
        """
        q = check.vector("q", q, self._nq)
        v = check.vector("v", v, self._nv)
        v_r = check.vector("v_r", v_r, self._nv)
        a_r = check.vector("a_r", a_r, self._nv)
        y = self.slotine_li_unchecked(self.data, q, v, v_r, a_r).reshape(self._nv, -1)
        if not friction:
            return y
        w = friction_velocity_of(friction_velocity, v, v_r)
        return np.hstack([y, friction_columns(w, COULOMB_SMOOTHING)])

    def slotine_li_unchecked(
        self, data: pin.Data, q: FloatArray, v: FloatArray, v_r: FloatArray, a_r: FloatArray
    ) -> FloatArray:
        """:meth:`slotine_li_regressor` without input checks or friction columns, computed in
        ``data`` (a workspace of this robot's model, e.g. a basis's own): the one
        implementation of the polarization, for per-step code whose inputs were checked.

        With ``v_r`` the very array ``v`` (a regressor on the desired trajectory, ``Y_SL(q_d,
        v_d, v_d, a_d)``), ``c(v, v)`` is the plain regressor's: one call instead of two."""
        if v_r is v:
            y = _regressor(self.model, data, q, v, a_r)  # (nv, 10 n_bodies), fresh
        else:
            u = (v + v_r) * 0.5  # (nv,) [rad/s]
            d = u - v_r  # (nv,) = (v - v_r) / 2
            # Y(q, u, a_r) - Y_{g=0}(q, d, 0): c(u, u) - c(d, d) = c(v, v_r); g and a_r once
            y = _regressor(self.model, data, q, u, a_r)  # (nv, 10 n_bodies), a fresh array
            y -= _regressor(self._model_no_gravity, data, q, d, self._zero_v)
        # Pinocchio gives a 1-D (10 n_bodies,) row at nv = 1: always (nv, 10 n_bodies)
        return y if y.ndim == 2 else y.reshape(1, -1)

    def friction_regressor(self, v: Any, v_eps: float = COULOMB_SMOOTHING) -> FloatArray:
        """Friction columns ``[diag(v), diag(tanh(v / v_eps))]``, shape ``(nv, 2 nv)``.

        ``friction_regressor(v) @ [F_v; F_c] == F_v v + F_c sgn(v)`` with the smoothed sign of
        :func:`~rfel_pin.friction.smooth_sign`.
        """
        v = check.vector("v", v, self._nv)
        v_eps = check.positive("v_eps", v_eps)
        return friction_columns(v, v_eps)

    def _qva(self, q: Any, v: Any, a: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
        return (
            check.vector("q", q, self._nq),
            check.vector("v", v, self._nv),
            check.vector("a", a, self._nv),
        )

    # ------------------------------------------------------------------ kinematics
    def frame_id(self, name: str) -> int:
        """Index of the frame ``name``; raises :class:`FrameNotFound` listing the valid ones."""
        if not isinstance(name, str) or not self.model.existFrame(name):
            raise FrameNotFound(name, self.frame_names)
        return _frame_index(self.model, name)

    def ee_pose(self, q: Any) -> pin.SE3:
        """Pose of the end-effector frame in the world."""
        q = check.vector("q", q, self.nq)
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.ee_frame_id].copy()

    def ee_position(self, q: Any) -> FloatArray:
        """Position of the end-effector frame in the world [m], shape ``(3,)``."""
        return np.array(self.ee_pose(q).translation)

    def ee_jacobian(self, q: Any) -> FloatArray:
        """End-effector Jacobian, shape ``(6, nv)``, linear rows first, in the world-aligned
        frame (also ``(6, 1)`` on a one-joint arm, where Pinocchio returns a ``(6,)`` vector)."""
        q = check.vector("q", q, self.nq)
        jac = pin.computeFrameJacobian(
            self.model, self.data, q, self.ee_frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        return np.array(jac, dtype=float).reshape(6, self._nv)

    def ee_jdot_qdot(self, q: Any, v: Any) -> FloatArray:
        """``Jdot(q, v) v``: the end-effector classical acceleration at zero joint acceleration.

        Shape ``(6,)`` (linear first) in the world-aligned frame, so that
        ``xddot = J a + Jdot v`` for the linear part.
        """
        q = check.vector("q", q, self.nq)
        v = check.vector("v", v, self.nv)
        pin.forwardKinematics(self.model, self.data, q, v, self._zero_v)
        acc = pin.getFrameClassicalAcceleration(
            self.model, self.data, self.ee_frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        return np.array(acc.vector)

    def __repr__(self) -> str:
        return (
            f"Robot({self.name!r}, nq={self.nq}, nv={self.nv}, ee_frame={self.ee_frame!r}, "
            f"source={self.source!r})"
        )

    # ------------------------------------------------------------------ the URDF's physics
    def audit(self) -> Any:
        """The :class:`~rfel_pin.loading.ModelAudit` made by :func:`~rfel_pin.load_robot`
        (``print(robot.audit())`` shows it as one block), or ``None`` for a robot wrapped
        from a Pinocchio model.  Robots derived by :meth:`with_parameters` and
        :meth:`with_payload` (e.g. a scenario's plant) carry their original's audit, with a
        note of what they changed."""
        return self._audit

    @property
    def urdf_damping(self) -> FloatArray:
        """The URDF's viscous joint friction ``<dynamics damping>`` [N m s/rad], ``(nv,)``."""
        return np.array(self.model.damping, dtype=float)

    @property
    def urdf_friction(self) -> FloatArray:
        """The URDF's Coulomb joint friction ``<dynamics friction>`` [N m], ``(nv,)``."""
        return np.array(self.model.friction, dtype=float)
