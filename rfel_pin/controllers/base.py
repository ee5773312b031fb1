"""The :class:`Controller` contract shared by every controller of the paper.

One call per control period::

    tau = ctrl.step(t, q, v, q_d, v_d, a_d)          # the torque [N m], (nv,)
    sig = ctrl.compute(t, q, v, q_d, v_d, a_d)       # the period's Signals; sig.tau is tau

Both check their inputs and advance the controller's learning state (weights ``theta_hat``,
bound estimate ``a_hat``, boundary layer ``Phi``) by ``dt``, with explicit Euler integration of
the learning laws.  :meth:`Controller.compute` returns an immutable :class:`Signals` record of
the period (its arrays are read-only and belong to that record alone, so a record, and an
attribute such as ``ctrl.tau_pd`` read after a step, keep that step's values after later
steps).  A subclass implements :meth:`Controller.update`, the period on checked inputs.

Errors follow docs/math.md §2: ``e = q_d (-) q``
(Pinocchio's ``difference``, so continuous joints work), ``edot = v_d - v``,
``s = edot + Lambda e``, ``v_r = v_d + Lambda e``, ``a_r = a_d + Lambda edot``.
"""

from __future__ import annotations

import inspect
import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from .. import _validation as check
from .._validation import FloatArray
from ..exceptions import ControllerDiverged
from ..loop import Loop
from ..robot import Robot
from .gains import Gain, gain_values, same_value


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


_EMPTY = np.zeros(0)
_EMPTY.flags.writeable = False


class Signals(NamedTuple):
    """The signals of one control period, an immutable record (read-only arrays, each
    ``(nv,)`` unless said; zeros where a controller has no such term).

    Attributes:
        t: time [s].
        tau: the torque to apply (10) [N m]; ``tau_pd + tau_nn + tau_r``.
        tau_pd: the feedback [N m] (``K_D s`` for Theorems 1 and 2, ``K_p e + K_v edot``
            for PD and FEL).
        tau_nn: the learned (or nominal) model's torque [N m].
        tau_r: the robust term (19) [N m].
        e: ``q_d (-) q`` [rad]; e_dot: ``v_d - v`` [rad/s].
        s: the filtered error ``edot + Lambda e`` [rad/s] (zeros without ``Lambda``).
        rho_hat: the bound estimate (15) [N m].
        Phi_eff: the boundary layer (19) was evaluated in [N m rad/s].
        theta_hat: the weights after this period's learning step, ``(p,)``.
        a_hat: the bound's constants after this period, ``(3,)``.
        extras: what a controller's parts add, by name (floats; the record's own dict).
    """

    t: float
    tau: FloatArray
    tau_pd: FloatArray
    tau_nn: FloatArray
    tau_r: FloatArray
    e: FloatArray
    e_dot: FloatArray
    s: FloatArray
    rho_hat: float = 0.0
    Phi_eff: float = 0.0
    theta_hat: FloatArray = _EMPTY
    a_hat: FloatArray = _EMPTY
    extras: Mapping[str, float] = {}  # noqa: RUF012 (never written: each record has its own)


def frozen(*arrays: FloatArray) -> None:
    """Make ``arrays`` read-only (the arrays of a :class:`Signals` record)."""
    for array in arrays:
        array.flags.writeable = False


class Controller(ABC):
    """Base class: input checks, error signals, the last period's :class:`Signals`.

    Args:
        robot: the controller's model of the arm (its nominal model).
        dt: control period [s] (> 0); the learning laws integrate over it.
        loop: the delays of the loop the controller runs in (:class:`~rfel_pin.loop.Loop`);
            the default gains are sized within its budget (docs/math.md §10).  Without it the
            loop is undeclared: the gains are sized for the conservative
            :meth:`Loop.assumed <rfel_pin.loop.Loop.assumed>` (two periods of torque delay and
            a 50 Hz velocity filter's lag) until :meth:`declare_loop` is called, which
            :func:`~rfel_pin.simulation.simulate` does with its devices' loop.

    Subclasses implement :meth:`update` (one period on checked inputs, returning its
    :class:`Signals`) and, when they learn, :meth:`reset`.

    Actuator saturation: after each step, tell the controller whether its torque was
    clipped with :meth:`report_saturation`; the learning controllers then freeze their
    learning laws and relax their estimates towards ``theta0`` and ``a0`` (anti-wind-up,
    docs/math.md §9.16).  A non-finite torque from :meth:`step` or :meth:`compute` raises
    :class:`~rfel_pin.exceptions.ControllerDiverged` instead of reaching the actuators.
    """

    #: Short name used by the CLI and in tables.
    name: str = "controller"

    dt = Gain("period")

    #: Rate [1/s] at which learning controllers relax ``theta_hat`` and ``a_hat`` back to
    #: ``theta0`` and ``a0`` while the actuators saturate (see :meth:`report_saturation`);
    #: set it on an instance, 0 for a pure freeze.
    saturation_relax: float = 100.0

    #: The boundary layer's width (19), for the controllers that have one [N m rad/s].
    Phi: float = 0.0

    _arguments: tuple[tuple[Any, ...], dict[str, Any]]

    def __new__(cls, *args: Any, **kwargs: Any) -> Controller:
        self = super().__new__(cls)
        self._arguments = (args, kwargs)  # the constructor's arguments, for declare_loop
        return self

    def __init__(self, robot: Robot, *, dt: float, loop: Loop | None = None) -> None:
        if not isinstance(robot, Robot):
            raise check.InvalidInput(f"robot must be an rfel_pin.Robot; got {type(robot).__name__}")
        if loop is not None and not isinstance(loop, Loop):
            raise check.InvalidInput(f"loop must be an rfel_pin.Loop or None; got {loop!r}")
        self.robot = robot
        self.dt = dt
        #: Whether the loop was declared (``loop=`` or :meth:`declare_loop`), not assumed.
        self.loop_declared = loop is not None
        self._loop = Loop.assumed(self.dt) if loop is None else loop
        self.model = robot.model
        self.data = robot.model.createData()  # own workspace, independent of robot.data
        self._zeros = np.zeros(robot.nv)  # the signal of a term a controller does not have
        frozen(self._zeros)
        self.theta_hat = np.zeros(0)
        self.a_hat = np.zeros(3)
        #: Whether the last torque was clipped (set by the simulator or by a user loop
        #: through :meth:`report_saturation`); learning freezes and relaxes while saturated.
        self.saturated = False
        self.steps = 0
        self.last = self._initial_signals()

    def _finish_init(self) -> None:
        """Called at the end of the most derived ``__init__``: from now on a changed gain
        calls :meth:`_derive` (see :mod:`~rfel_pin.controllers.gains`)."""
        self._built = True
        self._built_gains = gain_values(self)  # what declare_loop compares the gains with
        self._derive()
        self.last = self._initial_signals()

    def _derive(self) -> None:  # noqa: B027 (a hook: most controllers derive nothing)
        """Compute the values derived from the gains (none here; see RobustFEL)."""

    def _initial_signals(self) -> Signals:
        """The :class:`Signals` before the first step: zeros, the initial estimates."""
        z = self._zeros
        return Signals(0.0, z, z, z, z, z, z, z, theta_hat=self.theta_hat, a_hat=self.a_hat)

    # ------------------------------------------------------------------ public API
    def step(self, t: float, q: Any, v: Any, q_d: Any, v_d: Any, a_d: Any) -> FloatArray:
        """Torque for the measured state and the desired trajectory point; learns over ``dt``.

        The same period as :meth:`compute`; returns its ``tau`` as a fresh writable array.
        """
        return self.compute(t, q, v, q_d, v_d, a_d).tau.copy()

    def compute(self, t: float, q: Any, v: Any, q_d: Any, v_d: Any, a_d: Any) -> Signals:
        """One control period: the torque and every signal of it; learns over ``dt``.

        Args:
            t: time [s].
            q: measured configuration, shape ``(nq,)``.
            v: measured joint velocity [rad/s], shape ``(nv,)``.
            q_d, v_d, a_d: desired configuration, velocity, acceleration.

        Returns:
            The period's :class:`Signals` (immutable; also kept as :attr:`last`).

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
        signals = self.update(t, q, v, q_d, v_d, a_d)
        tau = signals.tau
        if not math.isfinite(tau.dot(tau)):  # NaN, infinity or overflow anywhere in tau
            raise self._divergence(t, tau)
        frozen(tau, signals.tau_pd, signals.tau_nn, signals.tau_r, signals.e, signals.s)
        self.last = signals
        self.steps += 1
        return signals

    @abstractmethod
    def update(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        a_d: FloatArray,
    ) -> Signals:
        """One control period on checked inputs (:meth:`compute` checks them): computes the
        torque and its signals, integrates the learning laws over ``dt`` (unless saturated),
        and returns the period's :class:`Signals`, whose arrays no later call changes."""

    # the last period's signals, by name (each stays valid: a later step makes new arrays)
    @property
    def tau(self) -> FloatArray:
        """The last period's torque [N m] (see :class:`Signals`)."""
        return self.last.tau

    @property
    def tau_pd(self) -> FloatArray:
        """The last period's feedback torque [N m]."""
        return self.last.tau_pd

    @property
    def tau_nn(self) -> FloatArray:
        """The last period's model torque [N m]."""
        return self.last.tau_nn

    @property
    def tau_r(self) -> FloatArray:
        """The last period's robust torque (19) [N m]."""
        return self.last.tau_r

    @property
    def e(self) -> FloatArray:
        """The last period's joint error ``q_d (-) q`` [rad]."""
        return self.last.e

    @property
    def e_dot(self) -> FloatArray:
        """The last period's velocity error ``v_d - v`` [rad/s]."""
        return self.last.e_dot

    @property
    def s(self) -> FloatArray:
        """The last period's filtered error ``edot + Lambda e`` [rad/s]."""
        return self.last.s

    @property
    def rho_hat(self) -> float:
        """The last period's bound estimate (15) [N m]."""
        return self.last.rho_hat

    @property
    def Phi_eff(self) -> float:
        """The boundary layer the last period's robust term was evaluated in."""
        return self.last.Phi_eff

    @property
    def loop(self) -> Loop:
        """The loop the default gains were sized for (:class:`~rfel_pin.loop.Loop`): the
        declared one, or :meth:`Loop.assumed <rfel_pin.loop.Loop.assumed>` (see
        :attr:`loop_declared`)."""
        return self._loop

    def declare_loop(self, loop: Loop) -> None:
        """Size the default gains for ``loop``, exactly as if the controller had been built
        with ``loop=loop``; the gains assigned since construction keep their values.

        Only for a controller built without ``loop=`` that has not stepped yet (its loop is
        fixed once declared or once it runs); declaring the loop it already has is a no-op.
        A subclass whose constructor takes no ``loop=`` sizes nothing by it: the loop is only
        recorded.

        Raises:
            InvalidInput: ``loop`` is not a :class:`~rfel_pin.loop.Loop`, or the controller's
                loop is already declared as another one, or it has already stepped.
        """
        if not isinstance(loop, Loop):
            raise check.InvalidInput(f"loop must be an rfel_pin.Loop; got {loop!r}")
        name = type(self).__name__
        if self.loop_declared:
            if loop == self._loop:
                return
            raise check.InvalidInput(
                f"{name} was built for {self._loop!r}, not {loop!r}; a declared loop is fixed: "
                f"build a new controller with loop={loop!r}"
            )
        if self.steps:
            raise check.InvalidInput(
                f"{name} has run {self.steps} steps in the assumed loop {self._loop!r}; its "
                f"loop is fixed once it runs: call reset() first, or build it with "
                f"loop={loop!r}"
            )
        if not _takes_loop(type(self)):  # a constructor without loop=: its gains do not use it
            self._loop, self.loop_declared = loop, True
            return
        built = self._built_gains
        kept = {k: v for k, v in gain_values(self).items() if not same_value(v, built.get(k))}
        if "saturation_relax" in self.__dict__:
            kept["saturation_relax"] = self.__dict__["saturation_relax"]
        args, kwargs = self._arguments
        if "dt" in kept:  # a period assigned since construction is the one to size for
            kwargs = {**kwargs, "dt": kept.pop("dt")}
        self.__dict__.clear()
        self._arguments = (args, kwargs)
        type(self).__init__(self, *args, **{**kwargs, "loop": loop})
        for key, value in kept.items():
            setattr(self, key, value)

    @property
    def signals(self) -> Signals:
        """The last period's :class:`Signals` (the same record as :attr:`last`)."""
        return self.last

    def _divergence(self, t: float, tau: FloatArray) -> ControllerDiverged:
        """The error :meth:`compute` raises when it computed the non-finite torque ``tau``."""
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
        step = self.steps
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
        relax**: the next step computes its torque as usual but does not integrate the
        learning laws, and each saturated report moves both estimates back towards their
        initial values, ``theta0`` and ``a0``, at the rate :attr:`saturation_relax` [1/s]
        (``x -= dt r (x - x0)``).  The error measured at a step is the response to the torque
        applied over the previous period, so when that torque was clipped the error reflects
        the actuator, not the model: the proofs' (22)-(27) and (32) assume the commanded
        torque is applied, and learning through the clipping winds the estimates up.  The
        relaxation undoes a wrong model that is itself holding the actuators at their limits;
        the price is that a saturation much longer than ``1 / r`` forgets what was learned.
        ``saturation_relax = 0`` is a pure freeze (docs/math.md §9.16; the measurements behind
        the default are in docs/robustness.md).
        """
        self.saturated = bool(saturated)
        if self.saturated and self.saturation_relax:
            self.relax_estimates(self.saturation_relax)

    def relax_estimates(self, rate: float) -> None:
        """One step of ``x -= dt r (x - x0)`` for ``theta_hat`` and ``a_hat`` (when learned),
        ``r = rate`` [1/s]; new arrays, so the records of earlier steps keep theirs."""
        k = min(1.0, self.dt * rate)
        theta0 = getattr(self, "theta0", None)
        if theta0 is not None and self.theta_hat.size:
            self.theta_hat = self.theta_hat - k * (self.theta_hat - theta0)
        a0 = getattr(self, "a0", None)
        if a0 is not None:
            self.a_hat = self.a_hat - k * (self.a_hat - a0)

    @property
    def weight_norm(self) -> float:
        """``||theta_hat||`` (0 for controllers that do not learn)."""
        return float(np.linalg.norm(self.theta_hat)) if self.theta_hat.size else 0.0

    def reset(self) -> None:
        """Forget the learning state and the last signals (back to the initial state)."""
        self.saturated = False
        self.steps = 0
        self.last = self._initial_signals()

    def gains(self) -> dict[str, Any]:
        """The controller's gains and options (for ``repr``, tables and result metadata)."""
        return {"dt": self.dt, **self._loop_gain()}

    def _loop_gain(self) -> dict[str, Any]:
        """``{"loop": ...}`` unless the loop is the exact one (kept out of ``repr`` then)."""
        return {} if self._loop.is_exact() else {"loop": self._loop}

    def __repr__(self) -> str:
        parts = ", ".join(f"{k}={_fmt(v)}" for k, v in self.gains().items())
        return f"{type(self).__name__}({self.robot.name!r}, {parts})"

    # ------------------------------------------------------------------ for subclasses
    def _errors(
        self, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """``e = q_d (-) q`` [rad] and ``edot = v_d - v`` [rad/s], shape ``(nv,)`` each
        (``(-)`` is Pinocchio's ``difference``, so continuous joints work)."""
        vector_space = self.robot.nq == self.robot.nv
        e = q_d - q if vector_space else pin.difference(self.model, q, q_d)
        return e, v_d - v


def _takes_loop(cls: type) -> bool:
    """Whether ``cls(...)`` accepts ``loop=`` (a keyword, or ``**kwargs``)."""
    params = inspect.signature(cls).parameters.values()
    return any(p.name == "loop" or p.kind is p.VAR_KEYWORD for p in params)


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


#: The most rows of a full matrix gain that ``repr`` prints entry by entry.
REPR_ROWS = 8


def _fmt(v: Any) -> str:
    if isinstance(v, np.ndarray):
        if v.ndim == 2 and np.allclose(v, np.diag(np.diag(v))):
            d = np.diag(v)
            return (
                f"{d[0]:.4g}"
                if np.allclose(d, d[0])
                else f"diag({np.array2string(d, precision=3)})"
            )
        if v.ndim == 2 and v.shape[0] > REPR_ROWS:  # e.g. a p x p Gamma: its spectrum
            w = np.linalg.eigvalsh(0.5 * (v + v.T))
            return f"<{v.shape[0]}x{v.shape[1]} matrix, eigenvalues {w.min():.3g} to {w.max():.3g}>"
        return np.array2string(v, precision=3)
    if isinstance(v, float):
        return f"{v:.4g}"
    return repr(v)
