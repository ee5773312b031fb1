"""The :class:`Controller` contract shared by every controller of the paper.

One call per control period::

    tau = ctrl.step(t, q, v, q_d, v_d, a_d)

returns the joint torque to apply [N m] and advances the controller's learning state
(weights ``theta_hat``, bound estimate ``a_hat``, boundary layer ``Phi``) by ``dt``, with
explicit Euler integration of the learning laws.  The signals of the last step are kept on
the controller (``tau_pd``, ``tau_nn``, ``tau_r``, ``s``, ``rho_hat``, ``Phi``, ``a_hat``,
``theta_hat``) and as a snapshot in :attr:`Controller.signals`.

Errors follow MATH.md section 4: ``e = q_d (-) q`` (Pinocchio's ``difference``, so continuous
joints work), ``edot = v_d - v``, ``s = edot + Lambda e``, ``v_r = v_d + Lambda e``,
``a_r = a_d + Lambda edot``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from .. import _validation as check
from .._fast_numpy import concatenate
from .._validation import FloatArray
from ..exceptions import ControllerDiverged
from ..robot import Robot

_ndarray = np.ndarray
_F64 = np.dtype(np.float64)


class Setting:
    """A plain controller setting (``dt``, ``Gamma``, ...) that a precomputed step depends on.

    Reads and writes go to ``_<name>``; every write also drops the controller's ``_plan``
    (the matrices its per-step code folds the gains into, rebuilt at the next step), so
    changing a gain between steps takes effect, as it would with the gains read every step.
    """

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name
        self.attr = f"_{name}"

    def __get__(self, obj: Any, objtype: Any = None) -> Any:
        if obj is None:
            return self
        return obj.__dict__[self.attr]

    def __set__(self, obj: Any, value: Any) -> None:
        obj.__dict__[self.attr] = value
        obj.__dict__["_plan"] = None


class GainMatrix(Setting):
    """A gain-matrix attribute (``K_D``, ``Lambda``, ``P``, ``K_p``, ``K_v``): a
    :class:`Setting` stored as a read-only float array.

    Its diagonal goes to ``_<name>_diag`` when the matrix is diagonal (the usual case) and
    ``None`` otherwise: per-step code then multiplies by the diagonal, which gives the numbers
    of the matrix product at a fraction of its cost.  Assign a new value to change a gain; the
    array is read-only so that an in-place edit, which the cached diagonal and the plan would
    miss, raises instead.
    """

    def __set__(self, obj: Any, value: Any) -> None:
        m = np.array(value, dtype=float)
        m.flags.writeable = False
        diag = None
        if m.ndim == 2 and m.shape[0] == m.shape[1]:
            d = np.diagonal(m).copy()
            if not np.count_nonzero(m - np.diag(d)):
                diag = d
        obj.__dict__[f"{self.attr}_diag"] = diag
        super().__set__(obj, m)


def _stacked_square_sum(stack: FloatArray, *arrays: FloatArray) -> float:
    """``sum x^2`` over the concatenated ``arrays`` (written into ``stack``)."""
    concatenate(arrays, out=stack)
    return float(stack.dot(stack))


def _plain_vectors(ctrl: Controller, q: Any, v: Any, q_d: Any, v_d: Any, a_d: Any) -> bool:
    """Whether the five inputs of a step are float64 ndarrays of the controller's shapes."""
    return bool(
        type(q) is type(v) is type(q_d) is type(v_d) is type(a_d) is _ndarray
        and q.dtype is v.dtype is q_d.dtype is v_d.dtype is a_d.dtype is _F64
        and q.shape == q_d.shape == ctrl._q_shape
        and v.shape == v_d.shape == a_d.shape == ctrl._v_shape
    )


def apply_gain(matrix: FloatArray, diag: FloatArray | None, x: FloatArray, out: FloatArray) -> None:
    """``out = matrix @ x``, as ``diag * x`` when the matrix is diagonal (same numbers)."""
    if diag is None:
        np.matmul(matrix, x, out)
    else:
        np.multiply(diag, x, out)


class PDTerm:
    """The feedback ``K_p e + K_v edot`` shared by :class:`PD`, :class:`ComputedTorque` (at the
    acceleration level) and classic :class:`FEL` (its ``tau_PD``, eq. 4).

    A mixin for :class:`Controller` subclasses: :meth:`_init_pd` validates and stores the two
    gains, :meth:`_pd_into` evaluates the term from the step's ``e`` and ``edot``.
    """

    K_p = GainMatrix()
    K_v = GainMatrix()
    _K_p: FloatArray
    _K_v: FloatArray
    _K_p_diag: FloatArray | None
    _K_v_diag: FloatArray | None
    e: FloatArray
    e_dot: FloatArray

    def _init_pd(self, K_p: Any, K_v: Any, default_kp: Any, default_kv: Any, n: int) -> None:
        self.K_p = check.gain_matrix("K_p", default_kp if K_p is None else K_p, n)
        self.K_v = check.gain_matrix("K_v", default_kv if K_v is None else K_v, n)
        self._pd_tmp = np.zeros(n)

    def _pd_into(self, out: FloatArray) -> FloatArray:
        """``out = K_p e + K_v edot`` (no temporaries)."""
        tmp = self._pd_tmp
        apply_gain(self._K_p, self._K_p_diag, self.e, out)
        apply_gain(self._K_v, self._K_v_diag, self.e_dot, tmp)
        np.add(out, tmp, out)
        return out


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

    dt = Setting()
    _dt: float

    #: Rate [1/s] at which learning controllers relax ``theta_hat`` and ``a_hat`` back to
    #: ``theta0`` and ``a0`` while the actuators saturate (see :meth:`report_saturation`);
    #: set it on an instance, 0 for a pure freeze.
    saturation_relax: float = 100.0

    def __init__(self, robot: Robot, *, dt: float) -> None:
        if not isinstance(robot, Robot):
            raise check.InvalidInput(f"robot must be an rfel_pin.Robot; got {type(robot).__name__}")
        self.robot = robot
        self.dt = check.positive("dt", dt)
        self.model = robot.model
        self.data = robot.model.createData()  # own workspace, independent of robot.data
        nv = robot.nv
        self._nq, self._nv = robot.nq, nv
        self._q_shape, self._v_shape = (robot.nq,), (nv,)
        # above ~8 joints, one concatenate and one dot beat five Python sums (step's check)
        self._check_stack = np.zeros(2 * robot.nq + 3 * nv) if nv > 8 else None
        self._loaded: tuple[FloatArray, ...] = ()  # the inputs of the step in progress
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
                learned estimates or the signals overflowed.  Checked with one dot product
                over the torque, so an estimate that became non-finite during this step's
                learning update is caught at the next call.  Call :meth:`reset` before
                using the controller again.
        """
        # Fast path: _load takes float64 ndarrays of the right shapes and returns a number
        # that is finite iff all of them are (a NaN or an infinity anywhere makes it NaN or
        # infinite).  Anything else (wrong shapes, lists, other dtypes, a non-finite value, a
        # mere overflow) goes through the precise checks, which name the culprit or convert,
        # and is loaded again.
        if not math.isfinite(self._load(q, v, q_d, v_d, a_d)):
            nq, nv = self._nq, self._nv
            q, v = check.vector("q", q, nq), check.vector("v", v, nv)
            q_d, v_d = check.vector("q_d", q_d, nq), check.vector("v_d", v_d, nv)
            a_d = check.vector("a_d", a_d, nv)
            self._load(q, v, q_d, v_d, a_d)
        if type(t) is not float or t - t != 0.0:  # (t - t is nan for an infinite or nan t)
            try:
                t = float(t)
            except (TypeError, ValueError) as exc:
                raise check.InvalidInput(f"t must be a number of seconds; got {t!r}") from exc
            if not math.isfinite(t):
                raise check.NonFiniteInput(f"t must be finite; got {t}")
        tau = self._compute_loaded(t)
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
            f"{self.robot._dof_names()[joint]!r} = {tau[joint]:.4g}); call reset() before "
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
        grows with them, the command saturates harder and the loop never leaves saturation
        (wind-up).  On the two-link arm started 0.5 rad off with 35 N m limits
        (``benchmarks/saturation.py``), learning through stays saturated for the whole 6 s
        with ``||theta_hat||`` above 1000 and errors of 0.13 m; a leak of 1 or 10 /s on top
        of the learning does not help; freezing (with or without the relaxation below)
        leaves saturation after 0.54-0.59 s, keeps ``||theta_hat|| <= 2.93`` (``theta0``:
        2.83) and tracks to 0.25 mm.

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
        """Unchecked step: returns ``self.tau`` (a buffer reused by the next call)."""

    def _load(self, q: Any, v: Any, q_d: Any, v_d: Any, a_d: Any) -> float:
        """Take a step's inputs for :meth:`_compute_loaded`: float64 ndarrays of the right
        shapes; returns a number that is finite iff all of them are (their sum, or for many
        joints their sum of squares), or NaN for inputs of another kind or shape.

        Subclasses that stack the inputs into a buffer of their own override this (and
        :meth:`_compute_loaded`) so that :meth:`step` checks and stacks in one pass.
        """
        if not _plain_vectors(self, q, v, q_d, v_d, a_d):
            return math.nan
        self._loaded = (q, v, q_d, v_d, a_d)
        stack = self._check_stack
        if stack is None:
            return (
                sum(q.tolist())
                + sum(v.tolist())
                + sum(q_d.tolist())
                + sum(v_d.tolist())
                + sum(a_d.tolist())
            )
        return _stacked_square_sum(stack, q, v, q_d, v_d, a_d)

    def _compute_loaded(self, t: float) -> FloatArray:
        """:meth:`_compute` on the inputs of the last :meth:`_load`."""
        return self._compute(t, *self._loaded)

    def _errors(self, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray) -> None:
        """Fill ``self.e = q_d (-) q`` and ``self.e_dot = v_d - v``."""
        if self._nq == self._nv:
            np.subtract(q_d, q, out=self.e)
        else:
            self.e[:] = pin.difference(self.model, q, q_d)
        np.subtract(v_d, v, out=self.e_dot)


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
