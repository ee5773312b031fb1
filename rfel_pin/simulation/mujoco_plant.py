"""The simulated arm in MuJoCo: the same URDF and the same true parameters as :class:`Plant`.

An independent engine for the plant of (9), ``M qdd + C qd + g + f(qd) = tau + d(t)``:
MuJoCo parses the URDF itself (its kinematics are checked against Pinocchio's once), and the
inertias of its moving bodies are then the *true* robot's Pinocchio inertias, so the
parameter errors and the payload of a :class:`~rfel_pin.simulation.Scenario` are edited into
the MuJoCo model (:mod:`._mujoco_model`).  The plant's terms map onto MuJoCo's as follows
(``docs/mujoco.md`` measures the differences):

================================  ==========================================================
Plant (Pinocchio, RK4)            MujocoPlant
================================  ==========================================================
``tau`` (clipped)                 ``qfrc_applied`` (generalized forces, joints by name)
``d(t)`` at the RK4 stages        ``qfrc_applied``, its Simpson mean over each MuJoCo step
``F_v qd``                        joint ``damping``
``F_c tanh(qd / v_eps)``          joint ``frictionloss``: a constraint, no ``v_eps``
``torque_limit``                  the same clipping (:meth:`MujocoPlant.saturate`)
(none)                            optional joint limits, self and floor contacts
================================  ==========================================================
"""

from __future__ import annotations

import math
import os
import warnings
from typing import Any

import numpy as np

from .. import _validation as check
from .._validation import FloatArray
from ..exceptions import InvalidInput, MissingDependency
from ..friction import COULOMB_SMOOTHING
from ..robot import Robot
from .plant import Disturbance, Plant, checked_advance

try:
    import mujoco
except ImportError as _exc:
    raise MissingDependency("mujoco", "The MuJoCo plant (engine='mujoco')", "mujoco") from _exc

from ._mujoco_model import AUTORESET, INTEGRATORS, MESH_FORMATS, compile_model
from ._mujoco_model import existing_urdf as _existing_urdf
from ._mujoco_model import urdf_path as _urdf_path

#: Integrators that treat the joint damping ``F_v`` explicitly (their step is bounded by it).
_EXPLICIT_DAMPING = ("RK4",)


class MujocoPlant:
    """The "real" arm of a simulation, integrated by MuJoCo.

    Built like :class:`~rfel_pin.simulation.Plant` (same arguments, same meaning, checked by
    the same code) and usable wherever the simulator takes an engine
    (:class:`~rfel_pin.simulation.devices.Engine`).  Each :meth:`advance` runs ``substeps``
    MuJoCo steps of ``h = dt / substeps`` with the torque held.  With the default ``"RK4"``
    integrator and no Coulomb friction it is the Pinocchio plant's scheme, and both engines
    give the same trajectory to rounding (``docs/mujoco.md``).  The friction coefficients are
    compiled into the model: change them by building a new plant.

    Args:
        robot: the true arm (see :meth:`Robot.with_parameters`, :meth:`Robot.with_payload`);
            its URDF is the one it was loaded from (or give ``urdf``).
        friction_v: viscous coefficients ``F_v`` [N m s/rad] -> joint ``damping``.
        friction_c: Coulomb coefficients ``F_c`` [N m] -> joint ``frictionloss``.
        disturbance: ``d(t)`` [N m], a callable returning an ``(nv,)`` array, or ``None``;
            applied as ``qfrc_applied``, its Simpson mean over each MuJoCo step.
        torque_limit: ``True`` for the URDF effort limits, ``None``/``False`` for none, or
            explicit per-joint limits [N m].
        v_eps: the Pinocchio plant's Coulomb smoothing [rad/s], kept for :meth:`friction`;
            MuJoCo's frictionloss is a constraint and has no such scale.
        period: the control period [s] of the Pinocchio plant's per-joint smoothing widths
            (:func:`~rfel_pin.friction.coulomb_widths`), for :meth:`friction` only.
        integrator: ``"RK4"`` (default), ``"implicitfast"``, ``"implicit"`` or ``"Euler"``.
        timestep: largest MuJoCo step [s]: :meth:`auto_substeps` takes at least
            ``dt / timestep`` steps per control period; ``None``: the stability bound only.
        joint_limits: enforce the URDF position limits (MuJoCo limit constraints).
        self_collision: contacts between the arm's own collision geometries.
        floor: height [m] of a floor plane the arm's collision geometries touch, or ``None``.
        urdf: the URDF path, for a robot not loaded by :func:`~rfel_pin.load_robot`.

    Raises:
        InvalidInput: what :class:`Plant` refuses, an unknown integrator, a non-positive
            timestep or a non-finite floor height.
        RobotFileNotFound: the robot's URDF cannot be found (pass ``urdf``).
        RobotLoadError: MuJoCo cannot compile the URDF, or its joints or kinematics are not
            the robot's.
    """

    #: The name of this engine in :data:`~rfel_pin.simulation.plant.ENGINES` (in a result's
    #: ``meta``).
    engine = "mujoco"

    def __init__(
        self,
        robot: Robot,
        *,
        friction_v: Any = 0.0,
        friction_c: Any = 0.0,
        disturbance: Disturbance | None = None,
        torque_limit: Any = True,
        v_eps: float = COULOMB_SMOOTHING,
        period: float | None = None,
        integrator: str = "RK4",
        timestep: float | None = None,
        joint_limits: bool = False,
        self_collision: bool = False,
        floor: float | None = None,
        urdf: str | os.PathLike[str] | None = None,
    ) -> None:
        # The shared arguments are checked and stored by the Pinocchio plant's own code.
        terms = Plant(
            robot,
            friction_v=friction_v,
            friction_c=friction_c,
            disturbance=disturbance,
            torque_limit=torque_limit,
            v_eps=v_eps,
            period=period,
        )
        self._terms = terms
        self.robot = robot
        self.model, self.data = terms.model, terms.data  # Pinocchio's (Lyapunov function)
        self.disturbance = disturbance
        if not isinstance(integrator, str) or integrator not in INTEGRATORS:
            raise InvalidInput(
                f"integrator must be one of {', '.join(map(repr, INTEGRATORS))}; got {integrator!r}"
            )
        self.integrator = integrator
        self.timestep = None if timestep is None else check.positive("timestep", timestep)
        self.joint_limits, self.self_collision = bool(joint_limits), bool(self_collision)
        self.floor = None if floor is None else _height("floor", floor)
        self.urdf = _urdf_path(robot) if urdf is None else _existing_urdf(urdf)
        self.skipped_meshes: list[str] = []
        self.mj_model, self.mj_data, self._joints = compile_model(
            robot,
            self.urdf,
            friction_v=terms.friction_v,
            friction_c=terms.friction_c,
            integrator=integrator,
            joint_limits=self.joint_limits,
            self_collision=self.self_collision,
            floor=self.floor,
            skipped=self.skipped_meshes,
        )
        if self.skipped_meshes:
            warnings.warn(
                f"MujocoPlant: {len(self.skipped_meshes)} collision mesh(es) of {self.urdf} "
                f"missing or not in a format MuJoCo reads ({', '.join(MESH_FORMATS)}); those "
                f"geometries make no contact: {self.skipped_meshes[:3]}",
                RuntimeWarning,
                stacklevel=2,
            )
        self._h = math.nan  # the MuJoCo timestep last set [s]
        self._bind()
        self._bad_count = 0  # MuJoCo's bad-acceleration warnings seen (old versions)

    def _bind(self) -> None:
        """Keep ``mj_data``'s ``qpos``, ``qvel``, ``qfrc_applied`` (each attribute read makes a
        new array view, ~1 us): :meth:`advance` writes and reads these views."""
        d = self.mj_data
        self._views = (d.qpos, d.qvel, d.qfrc_applied)

    def __getstate__(self) -> dict[str, Any]:
        """Pickling and ``copy.deepcopy`` leave out the views (they would be copies, not
        views of the new ``mj_data``)."""
        state = self.__dict__.copy()
        del state["_views"]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind()

    @property
    def torque_limit(self) -> FloatArray | None:
        """Per-joint torque limits [N m] of :meth:`saturate`, or ``None`` (as ``Plant``'s)."""
        return self._terms.torque_limit

    @torque_limit.setter
    def torque_limit(self, value: FloatArray | None) -> None:
        self._terms.torque_limit = value

    @property
    def v_eps(self) -> FloatArray:
        """The Pinocchio plant's per-joint Coulomb smoothing [rad/s] (:meth:`friction` only)."""
        return self._terms.v_eps

    @property
    def friction_v(self) -> FloatArray:
        """Viscous coefficients ``F_v`` [N m s/rad] (the joints' ``damping``; a copy)."""
        return self._terms.friction_v.copy()

    @property
    def friction_c(self) -> FloatArray:
        """Coulomb coefficients ``F_c`` [N m] (the joints' ``frictionloss``; a copy)."""
        return self._terms.friction_c.copy()

    def friction(self, v: FloatArray) -> FloatArray:
        """The Pinocchio plant's smooth law ``F_v v + F_c tanh(v / v_eps)`` [N m], for
        comparison: MuJoCo's Coulomb friction is a constraint force, ``F_c`` in size while
        the joint slides and whatever holds it (up to ``F_c``) while it sticks."""
        return self._terms.friction(v)

    def saturate(self, tau: FloatArray) -> tuple[FloatArray, bool]:
        """``tau`` clipped at the torque limits, and whether any joint was clipped."""
        return self._terms.saturate(tau)

    def advance(
        self, q: Any, v: Any, tau: Any, t: float, dt: float, substeps: int
    ) -> tuple[FloatArray, FloatArray]:
        """State after ``dt`` [s] with ``tau`` held, by ``substeps`` MuJoCo steps (inputs
        checked as :meth:`Plant.advance <rfel_pin.simulation.Plant.advance>` checks them; see
        :meth:`_advance`)."""
        return self._advance(*checked_advance(self.robot, q, v, tau, t, dt, substeps))

    def _advance(
        self, q: FloatArray, v: FloatArray, tau: FloatArray, t: float, dt: float, substeps: int
    ) -> tuple[FloatArray, FloatArray]:
        """:meth:`advance` on checked inputs.

        The disturbance is held over each step ``[t_k, t_k + h]`` at its Simpson mean
        ``(d(t_k) + 4 d(t_k + h/2) + d(t_k + h)) / 6``: RK4's velocity update then weighs it as
        the Pinocchio plant's stage evaluations do (the positions differ by
        ``O(h^3 |dd/dt| / M)`` per step).
        """
        m, d, joints = self.mj_model, self.mj_data, self._joints
        h = dt / substeps
        if h != self._h:
            m.opt.timestep = self._h = h
        d.time = t
        qpos, qvel, applied = self._views
        identity = joints.identity
        if identity:
            qpos[:] = q
            qvel[:] = v
        else:
            joints.put(d, q, v)
        if self.disturbance is None:
            applied[joints.v_mj] = tau
            mujoco.mj_step(m, d, substeps)
        else:
            # tau + d at t_k, t_k + h/2, ..., t + dt: the Pinocchio plant's stage times
            rows = np.asarray(self._terms.applied(tau, t, h, substeps))
            means = (rows[:-1:2] + 4.0 * rows[1::2] + rows[2::2]) * (1.0 / 6.0)
            for k in range(substeps):
                applied[joints.v_mj] = means[k]
                mujoco.mj_step(m, d)
        if AUTORESET is None:  # an older MuJoCo resets a diverged state: report NaN instead
            count = d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number
            if count != self._bad_count:
                self._bad_count = count
                return np.full(self.model.nq, np.nan), np.full(self.model.nv, np.nan)
        if identity:
            return qpos.copy(), qvel.copy()
        return joints.get(d)

    def stiffness(self, q: FloatArray) -> float:
        """Largest rate [1/s] of the explicitly integrated damping: ``lambda_max(M^-1 F_v)``.

        Only RK4 integrates the damping explicitly; the implicit integrators (and Euler's
        implicit damping) take it implicitly, and the Coulomb friction is a constraint, not a
        stiff ODE, so they have no such bound (0).
        """
        f_v = self._terms.friction_v
        if self.integrator not in _EXPLICIT_DAMPING or not f_v.any():
            return 0.0
        root = np.sqrt(f_v)
        m_inv = np.linalg.inv(self.robot.mass_matrix(q))
        return float(np.linalg.eigvalsh(root[:, None] * m_inv * root[None, :]).max())

    def auto_substeps(self, q: FloatArray, dt: float, *, minimum: int = 1) -> int:
        """MuJoCo steps per control period: ``h * stiffness <= 1`` (as :class:`Plant`), and
        ``h <= timestep`` when one was given."""
        steps = max(minimum, math.ceil(dt * self.stiffness(q) / 1.0))
        if self.timestep is not None:
            steps = max(steps, math.ceil(dt / self.timestep * (1.0 - 1e-12)))
        return steps

    def __repr__(self) -> str:
        return (
            f"MujocoPlant({self.robot.name!r}, F_v={self.friction_v.tolist()}, "
            f"F_c={self.friction_c.tolist()}, disturbance={self.disturbance!r}, "
            f"integrator={self.integrator!r})"
        )


def _height(name: str, value: Any) -> float:
    """``value`` as a finite float [m] (any sign)."""
    if isinstance(value, bool):
        raise InvalidInput(f"{name} must be a height [m]; got {value!r}")
    return float(check.vector(name, [value], 1)[0])
