"""The :class:`Controller` contract shared by every controller of the paper.

One call per control period::

    tau = ctrl.step(t, q, v, q_d, v_d, a_d)

returns the joint torque to apply [N m] and advances the controller's learning state
(weights ``theta_hat``, bound estimate ``a_hat``, boundary layer ``Phi``) by ``dt``, with
explicit Euler integration of the learning laws.  The signals of the last step are kept on
the controller (``tau_pd``, ``tau_nn``, ``tau_r``, ``s``, ``rho_hat``, ``Phi``, ``a_hat``,
``theta_hat``) and as a snapshot in :attr:`Controller.signals`.

Errors follow docs/math.md §2: ``e = q_d (-) q``
(Pinocchio's ``difference``, so continuous joints work), ``edot = v_d - v``,
``s = edot + Lambda e``, ``v_r = v_d + Lambda e``, ``a_r = a_d + Lambda edot``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from .. import _validation as check
from .._validation import FloatArray
from ..exceptions import ControllerDiverged
from ..robot import Robot
from .gains import Gain


class PDTerm:
    """The feedback ``K_p e + K_v edot`` shared by :class:`PD`, :class:`ComputedTorque` (at the
    acceleration level) and classic :class:`FEL` (its ``tau_PD``, eq. 4).

    A mixin for :class:`Controller` subclasses: ``K_p`` and ``K_v`` are validated gains.
    """

    K_p = Gain("matrix")
    K_v = Gain("matrix")

    def pd(self, e: FloatArray, e_dot: FloatArray) -> FloatArray:
        """``K_p e + K_v edot``, shape ``(nv,)``."""
        return self.K_p @ e + self.K_v @ e_dot


class ControllerSignals(NamedTuple):
    """A copy of the signals of the last step (zeros where a controller has no such part)."""

    tau: FloatArray
    tau_pd: FloatArray
    tau_nn: FloatArray
    tau_r: FloatArray
    e: FloatArray
    s: FloatArray
    rho_hat: float
    Phi: float
    a_hat: FloatArray
    theta_hat: FloatArray


class Controller(ABC):
    """Base class: input checks, error signals, learning-state bookkeeping.

    Args:
        robot: the controller's model of the arm (its nominal model).
        dt: control period [s] (> 0); the learning laws integrate over it.

    Subclasses implement :meth:`_compute` (unchecked, called by :meth:`step` and by
    :func:`~rfel_pin.simulation.simulate`) and :meth:`reset`.

    Actuator saturation: after each step, tell the controller whether its torque was
    clipped with :meth:`report_saturation`; learning controllers then stop integrating their
    learning laws and relax their estimates towards ``theta0`` and ``a0`` (anti-wind-up; see
    that method for why this beats learning through, leaking, or a pure freeze).  A
    non-finite torque from :meth:`step` raises :class:`~rfel_pin.exceptions.ControllerDiverged`
    instead of reaching the actuators.
    """

    #: Short name used by the CLI and in tables.
    name: str = "controller"

    dt = Gain("period")

    #: Rate [1/s] at which learning controllers relax ``theta_hat`` and ``a_hat`` back to
    #: ``theta0`` and ``a0`` while the actuators saturate (see :meth:`report_saturation`);
    #: set it on an instance, 0 for a pure freeze.
    saturation_relax: float = 100.0

    def __init__(self, robot: Robot, *, dt: float) -> None:
        if not isinstance(robot, Robot):
            raise check.InvalidInput(f"robot must be an rfel_pin.Robot; got {type(robot).__name__}")
        self.robot = robot
        self.dt = dt
        self.model = robot.model
        self.data = robot.model.createData()  # own workspace, independent of robot.data
        nv = robot.nv
        # the signals of the last step (see ControllerSignals), zeros until the first one
        self.tau = np.zeros(nv)
        self.tau_pd = np.zeros(nv)
        self.tau_nn = np.zeros(nv)
        self.tau_r = np.zeros(nv)
        self.e = np.zeros(nv)
        self.e_dot = np.zeros(nv)
        self.s = np.zeros(nv)
        self.rho_hat = 0.0
        self.Phi = 0.0
        self.a_hat = np.zeros(3)
        self.theta_hat = np.zeros(0)
        #: Whether the last torque was clipped (set by the simulator or by a user loop
        #: through :meth:`report_saturation`); learning freezes and relaxes while saturated.
        self.saturated = False
        self.steps = 0

    def _finish_init(self) -> None:
        """Called at the end of the most derived ``__init__``: from now on a changed gain
        calls :meth:`_derive` (see :mod:`~rfel_pin.controllers.gains`)."""
        self._built = True
        self._derive()

    def _derive(self) -> None:  # noqa: B027 (a hook: most controllers derive nothing)
        """Compute the values derived from the gains (none here; see RobustFEL)."""

    # ------------------------------------------------------------------ public API
    def step(
        self,
        t: float,
        q: Any,
        v: Any,
        q_d: Any,
        v_d: Any,
        a_d: Any,
    ) -> FloatArray:
        """Torque for the measured state and the desired trajectory point; learns over ``dt``.

        Args:
            t: time [s].
            q: measured configuration, shape ``(nq,)``.
            v: measured joint velocity [rad/s], shape ``(nv,)``.
            q_d, v_d, a_d: desired configuration, velocity, acceleration.

        Returns:
            The joint torque [N m], shape ``(nv,)`` (a fresh array).

        Raises:
            ShapeError / NonFiniteInput / InvalidInput: an input has a wrong shape, is not
                finite or is not numeric (the message names it).
            ControllerDiverged: the torque came out non-finite (or beyond ~1e154): the
                learned estimates or the signals overflowed.  Call :meth:`reset` before
                using the controller again.
        """
        nq, nv = self.robot.nq, self.robot.nv
        q, q_d = check.vector("q", q, nq), check.vector("q_d", q_d, nq)
        v, v_d = check.vector("v", v, nv), check.vector("v_d", v_d, nv)
        a_d = check.vector("a_d", a_d, nv)
        t = _time(t)
        tau = self._compute(t, q, v, q_d, v_d, a_d)
        if not math.isfinite(tau.dot(tau)):  # NaN, infinity or overflow anywhere in tau
            raise self._divergence(t, tau)
        return tau.copy()

    def _divergence(self, t: float, tau: FloatArray) -> ControllerDiverged:
        """The error :meth:`step` raises when it computed the non-finite torque ``tau``."""
        finite = np.isfinite(tau)
        joint = int(np.flatnonzero(~finite)[0]) if not finite.all() else int(np.abs(tau).argmax())
        with np.errstate(over="ignore", invalid="ignore"):
            estimates = [
                name
                for name, value in (("theta_hat", self.theta_hat), ("a_hat", self.a_hat))
                if not math.isfinite(float(value @ value))  # non-finite, or beyond ~1e154
            ]
        if estimates:
            quantity, cause = "estimate", f"its learned estimate {' and '.join(estimates)} is"
        else:
            quantity, cause = "tau", "its torque is"
        step = max(self.steps - 1, 0)  # _compute has counted the failing step already
        return ControllerDiverged(
            f"{type(self).__name__} diverged at step {step} (t = {t:.6g} s): {cause} "
            f"non-finite or beyond 1e154 (tau on joint {joint} "
            f"{self.robot.dof_names[joint]!r} = {tau[joint]:.4g}); call reset() before "
            f"using it again, and lower the adaptation gains (Gamma, gamma) or check the inputs",
            step=step,
            time=t,
            joint=joint,
            quantity=quantity,
        )

    def report_saturation(self, saturated: bool) -> None:
        """Tell the controller whether the torque it returned last was clipped by the actuators.

        :func:`~rfel_pin.simulation.simulate` calls this after every step; a user loop with
        torque limits should too.  While saturated the learning controllers **freeze and
        relax**: the next :meth:`step` computes its torque as usual but does not integrate
        the learning laws (no error-driven change of ``theta_hat`` or ``a_hat``; the boundary
        layer ``Phi`` keeps decaying), and each saturated report moves both estimates back
        towards their initial values, ``theta0`` and ``a0``, at the rate
        :attr:`saturation_relax` [1/s] (``x -= dt r (x - x0)``).  The error measured at a step
        is the response to the torque applied over the previous period, so when that torque
        was clipped the error reflects the actuator, not the model.

        **Why not learn through the clipping (or leak while learning).**  The stability
        proofs (Theorem 1's (22)-(27), Theorem 2's (32)) assume the commanded torque is
        applied; while it is clipped the closed loop (12) has an extra term
        ``tau_applied - tau_cmd`` that no parameter can explain, and the laws (20), (21)
        integrate it as model error: the weights and the bound estimate grow, the robust term
        grows with them and the command saturates harder (wind-up).  On the two-link arm
        started 0.5 rad off with 35 N m limits (``benchmarks/saturation.py``, the table in
        docs/robustness.md section 3), learning through ends with ``||theta_hat|| = 48.5``
        and a last-period error of 2.99 mm (before RobustFEL's defaults of issues 13-14, at
        commit ``aea44a4``, it stayed saturated for the whole 6 s at 0.13 m);
        freezing with the relaxation below leaves saturation after 0.60 s, keeps
        ``||theta_hat|| <= 2.99`` (``theta0``: 2.83) and tracks to 0.27 mm.

        **Why relax rather than only freeze.**  A fast transient can teach the weights a
        wrong, non-physical model (an inertia estimate that is not positive definite) in a
        few milliseconds, before the torque reaches its limits; that model can itself be
        what holds the actuators at their limits, and a pure freeze then keeps it, and the
        saturation, for good.  With a pure freeze this happened in 5 of 200 Monte-Carlo
        draws on the two-link arm (errors of 7 mm to 2.1 m) and in 27 of 50 on the Panda
        (``benchmarks/monte_carlo.py``, docs/robustness.md).  Relaxing towards the URDF prior
        undoes such a model in a few ``1 / r`` while never integrating the
        actuator-dominated error: at ``r`` = 5, 20, 50 and 100 /s the Panda failures drop to
        11, 4, 2 and 0 of 50, the two-link ones to 0 of 200 (largest error 0.70 mm at 5 /s,
        0.46 mm from 20 /s on), and the saturation benchmark above is unchanged; hence the
        default ``r = 100 /s``.  The price is that a saturation lasting much longer than
        ``1 / r`` forgets what was learned (back to ``theta0``): with limits at 97 % of the
        torques the circle needs, the two-link arm ends at 0.48 mm instead of 0.18 mm.  Set
        ``saturation_relax = 0`` for a pure freeze.
        """
        self.saturated = bool(saturated)
        if self.saturated and self.saturation_relax:
            self._relax_estimates()

    def _relax_estimates(self) -> None:
        """One step of ``x -= dt r (x - x0)`` for ``theta_hat`` and ``a_hat`` (when learned)."""
        k = min(1.0, self.dt * self.saturation_relax)
        theta0 = getattr(self, "theta0", None)
        if theta0 is not None and self.theta_hat.size:
            self.theta_hat -= k * (self.theta_hat - theta0)
        a0 = getattr(self, "a0", None)
        if a0 is not None:
            self.a_hat -= k * (self.a_hat - a0)

    @property
    def signals(self) -> ControllerSignals:
        """A copy of the last step's signals."""
        return ControllerSignals(
            self.tau.copy(),
            self.tau_pd.copy(),
            self.tau_nn.copy(),
            self.tau_r.copy(),
            self.e.copy(),
            self.s.copy(),
            float(self.rho_hat),
            float(self.Phi),
            self.a_hat.copy(),
            self.theta_hat.copy(),
        )

    @property
    def weight_norm(self) -> float:
        """``||theta_hat||`` (0 for controllers that do not learn)."""
        return float(np.linalg.norm(self.theta_hat)) if self.theta_hat.size else 0.0

    def reset(self) -> None:
        """Forget the learning state and the last signals (back to the initial state)."""
        for arr in (self.tau, self.tau_pd, self.tau_nn, self.tau_r, self.e, self.e_dot, self.s):
            arr[:] = 0.0
        self.rho_hat = 0.0
        self.saturated = False
        self.steps = 0

    def gains(self) -> dict[str, Any]:
        """The controller's gains and options (for ``repr``, tables and result metadata)."""
        return {"dt": self.dt}

    def __repr__(self) -> str:
        parts = ", ".join(f"{k}={_fmt(v)}" for k, v in self.gains().items())
        return f"{type(self).__name__}({self.robot.name!r}, {parts})"

    # ------------------------------------------------------------------ for subclasses
    @abstractmethod
    def _compute(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        a_d: FloatArray,
    ) -> FloatArray:
        """One control period on checked inputs (``simulate`` calls it directly): computes the
        torque, stores the step's signals on the controller, integrates the learning laws
        over ``dt`` (unless saturated), and returns the torque [N m], shape ``(nv,)``."""

    def _errors(
        self, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """``e = q_d (-) q`` [rad] and ``edot = v_d - v`` [rad/s], shape ``(nv,)`` each
        (``(-)`` is Pinocchio's ``difference``, so continuous joints work)."""
        vector_space = self.robot.nq == self.robot.nv
        e = q_d - q if vector_space else pin.difference(self.model, q, q_d)
        return e, v_d - v


def _time(t: Any) -> float:
    """``t`` as a finite float [s], or a typed error."""
    if type(t) is float and math.isfinite(t):
        return t
    try:
        t = float(t)
    except (TypeError, ValueError) as exc:
        raise check.InvalidInput(f"t must be a number of seconds; got {t!r}") from exc
    if not math.isfinite(t):
        raise check.NonFiniteInput(f"t must be finite; got {t}")
    return t


def _fmt(v: Any) -> str:
    if isinstance(v, np.ndarray):
        if v.ndim == 2 and np.allclose(v, np.diag(np.diag(v))):
            d = np.diag(v)
            return (
                f"{d[0]:.4g}"
                if np.allclose(d, d[0])
                else f"diag({np.array2string(d, precision=3)})"
            )
        return np.array2string(v, precision=3)
    if isinstance(v, float):
        return f"{v:.4g}"
    return repr(v)
