"""Shared machinery of the learning controllers: basis, initial weights, adaptation gain."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from .. import _validation as check
from .._fast_numpy import concatenate
from .._validation import FloatArray
from ..bases import Basis, PinocchioBasis, make_basis
from ..exceptions import InvalidGain, InvalidInput
from ..robot import Robot
from .base import Controller, GainMatrix, Setting, _plain_vectors
from .defaults import RobotScales, default_adaptation_gain, robot_scales


class LearningController(Controller):
    """A controller with a basis ``Y`` and a learned parameter vector ``theta_hat``.

    Args:
        robot: the arm.
        dt: control period [s].
        basis: a :class:`~rfel_pin.bases.Basis` or a name of
            :data:`~rfel_pin.bases.BASIS_NAMES` (default ``"pinocchio"``: the Pinocchio
            regressor with friction columns).
        theta0: initial weights: ``"nominal"`` (default: the URDF's parameters, friction
            zero), ``"zero"`` (the paper's setting) or an array of length ``basis.p``.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        dt: float,
        basis: str | Basis | None = None,
        theta0: str | Any = "nominal",
    ) -> None:
        super().__init__(robot, dt=dt)
        self.basis = make_basis(robot, basis)
        if self.basis.n != robot.nv:
            raise InvalidInput(
                f"basis has {self.basis.n} rows but robot {robot.name!r} has nv={robot.nv}"
            )
        self.scales: RobotScales = robot_scales(robot, self.dt)
        self._theta0_spec = theta0
        self.theta0 = self._initial_theta(theta0)
        self.theta_hat = self.theta0.copy()
        # workspace of the learning laws: Y^T x, and dt or dt * rate filled into p entries
        # (numpy multiplies by an array faster than by a Python float)
        p = self.basis.p
        self._grad = np.zeros(p)
        self._step_p = np.zeros(p)
        self._step_of: tuple[float, float | None] | None = None

    def _initial_theta(self, theta0: Any) -> FloatArray:
        p = self.basis.p
        if isinstance(theta0, str):
            if theta0 == "nominal":
                # the URDF's inertial parameters; friction starts at zero: URDF <dynamics>
                # values are often placeholders (xarm7 declares 10 N m s/rad on every joint),
                # and compensating friction that is not there destabilises a light wrist
                theta = np.asarray(self.basis.nominal(), dtype=float).copy()
                for group in ("viscous", "coulomb"):
                    theta[list(self.basis.groups.get(group, ()))] = 0.0
                return theta
            if theta0 == "zero":
                return np.zeros(p)
            raise InvalidInput(f"theta0 must be 'nominal', 'zero' or an array; got {theta0!r}")
        return check.vector("theta0", theta0, p).copy()

    def _gamma_matrix(self, name: str, value: Any, default_scale: float) -> FloatArray | float:
        """A scalar (fast path) or a ``p x p`` SPD adaptation gain."""
        if value is None:
            return float(default_scale)
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidGain(
                f"gain {name} must be a positive number or a {self.basis.p}x{self.basis.p} "
                f"positive-definite matrix; got {value!r}"
            ) from exc
        if arr.ndim == 0:
            return check.positive_gain(name, float(arr))
        return check.gain_matrix(name, arr, self.basis.p)

    def _default_gamma(self) -> float:
        return default_adaptation_gain(self.robot, self.basis, self.scales)

    def reset(self) -> None:
        super().reset()
        self.theta_hat[:] = self.theta0

    def _learn(self, y: FloatArray, x: FloatArray, rate: FloatArray | float, leak: float) -> None:
        """Euler step ``theta_hat += dt rate (Y^T x - leak (theta_hat - theta0))``, in place."""
        g = self._grad
        y.T.dot(x, g)
        if leak:
            g -= leak * (self.theta_hat - self.theta0)
        key: tuple[float, float | None]
        if isinstance(rate, float):
            key, step = (self.dt, rate), self.dt * rate
        else:
            key, step = (self.dt, None), self.dt
            g = rate @ g
        if self._step_of != key:
            self._step_p.fill(step)
            self._step_of = key
        np.multiply(g, self._step_p, g)
        np.add(self.theta_hat, g, self.theta_hat)


class SlotineLiController(LearningController):
    """A learning controller on the filtered error ``s`` (Theorems 1 and 2).

    Adds ``Lambda`` and ``K_D`` and the reference signals of MATH.md section 4:
    ``s = edot + Lambda e``, ``v_r = v_d + Lambda e``, ``a_r = a_d + Lambda edot``.

    Args:
        Lambda: [1/s], scalar, vector or SPD matrix; default ``lambda I``.
        K_D: [N m s/rad]; default ``kappa diag(m)``.
        Gamma: weight adaptation gain (scalar or ``p x p`` SPD); default from
            :func:`~rfel_pin.controllers.defaults.default_adaptation_gain`.
        sigma_theta: leak [1/s] of the weights towards ``theta0`` (the sigma-modification
            (28) applied to the weights: ``theta_hat_dot = Gamma (Y^T s - sigma_theta
            (theta_hat - theta0))``); 0 is (20)/(30) exactly.  A leak bounds the drift of the
            weights along directions the trajectory does not excite under persistent
            disturbance.  With ``theta0`` equal to the true parameters it only adds
            ``-sigma_theta ||theta_tilde||^2`` to ``Vdot``.

    **How a step is computed.**  Every vector signal of a step before the regressor is a
    linear map of the stacked inputs ``x = [q; v; q_d; v_d; a_d]`` (for joints with
    ``nq != nv``, ``[0; v; q_d (-) q; v_d; a_d]``): ``e``, ``edot``, ``s``, ``v_r``, ``a_r``, the
    polarized velocities ``(v +- v_r) / 2`` of the regressor, the friction argument
    ``w / v_eps``, ``dt Gamma s``, ``K_D s`` (and ``P s`` for the robust term).  The controller
    folds its gains into one matrix ``A`` (the *plan*, rebuilt whenever a gain changes) and
    gets them all from one product ``A x``, written into one buffer of which ``e``, ``s``,
    ``tau_pd`` ... are views.  On a small arm a numpy call costs more than the arithmetic it
    does, so one product instead of a dozen vector operations is most of a step's glue.
    """

    #: The signals of the stacked buffer, in order; ``A x`` fills the first ``_FILLED``.
    _BLOCKS: tuple[str, ...] = (
        "e",
        "e_dot",
        "s",
        "v_r",
        "a_r",
        "u",
        "d",
        "w_eps",
        "sg",
        "tau_pd",
        "tau_nn",
        "tau_r",
    )
    _FILLED = len(_BLOCKS) - 2

    Gamma = Setting()
    sigma_theta = Setting()
    Lambda = GainMatrix()
    K_D = GainMatrix()
    _Gamma: FloatArray | float
    _sigma_theta: float
    _Lambda: FloatArray
    _K_D: FloatArray
    # views of the stacked buffer (see _views)
    v_r: FloatArray
    a_r: FloatArray
    u: FloatArray
    d: FloatArray
    w_eps: FloatArray
    sg: FloatArray

    def __init__(
        self,
        robot: Robot,
        *,
        dt: float,
        basis: str | Basis | None = None,
        theta0: str | Any = "nominal",
        Lambda: Any = None,
        K_D: Any = None,
        Gamma: Any = None,
        sigma_theta: float = 0.0,
    ) -> None:
        super().__init__(robot, dt=dt, basis=basis, theta0=theta0)
        sc, n = self.scales, robot.nv
        self.sigma_theta = check.positive_gain("sigma_theta", sigma_theta, allow_zero=True)
        self.Lambda = check.gain_matrix("Lambda", sc.lam if Lambda is None else Lambda, n)
        self.K_D = check.gain_matrix("K_D", sc.kappa * sc.m if K_D is None else K_D, n)
        self.Gamma = self._gamma_matrix(
            "Gamma", Gamma, self._default_gamma() if Gamma is None else 0.0
        )
        self._X = np.zeros(5 * n)  # the stacked inputs x
        self._vector_space = robot.nq == n  # e = q_d - q (else pin.difference)
        self._q_in = np.zeros(robot.nq)  # the step's q (see _stack and _views)
        self._Z = np.zeros(len(self._BLOCKS) * n)  # the signals, see _BLOCKS
        self._theta_tmp = np.zeros(self.basis.p)
        self._plan: _Plan | None = None
        self._views()

    def _views(self) -> None:
        """Make the signals views of the stacked buffer (after ``__init__`` or a copy)."""
        n, z, blocks = self._nv, self._Z, self._BLOCKS
        for i, name in enumerate(blocks):
            setattr(self, name, z[i * n : (i + 1) * n])
        self._ee = z[: 2 * n]  # [e; edot]
        if self._vector_space:  # the step's q is x's first block
            self._q_in = self._X[:n]
        self._head = z[: self._FILLED * n]  # what A x fills
        if "tau" in blocks:  # RobustFEL: [tau_pd; P s; tau_nn] then [tau; tau_r]
            first = blocks.index("tau_pd") * n
            self._torques = z[first : first + 3 * n].reshape(3, n)
            self._tau_tau_r = z[first + 3 * n : first + 5 * n].reshape(2, n)

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Unpickling and ``copy.deepcopy``: make the signals views of their stacked buffer
        again (a copy detaches views); the plan is rebuilt at the next step."""
        self.__dict__.update(state)
        self._plan = None
        self._views()

    # ------------------------------------------------------------------ the plan
    def _plan_rows(self, s_row: FloatArray) -> dict[str, FloatArray]:
        """Extra rows of ``A`` of a subclass, by block name, given the row of ``s``."""
        return {}

    def _make_plan(self) -> _Plan:
        """Fold the gains into ``A`` (see the class docstring); called when one changed."""
        n = self._nv
        eye, zero = np.eye(n), np.zeros((n, n))
        lam = self._Lambda

        def row(*blocks: FloatArray) -> FloatArray:  # x = [q; v; q_d; v_d; a_d]
            return np.hstack(blocks)

        e = row(-eye, zero, eye, zero, zero)
        e_dot = row(zero, -eye, zero, eye, zero)
        v = row(zero, eye, zero, zero, zero)
        s = lam @ e + e_dot
        v_r = lam @ e + row(zero, zero, zero, eye, zero)
        a_r = lam @ e_dot + row(zero, zero, zero, zero, eye)
        basis = self.basis
        regressor: Callable[..., FloatArray]
        arguments: tuple[FloatArray, ...]
        if isinstance(basis, PinocchioBasis):  # polarized: the two regressor calls alone
            polarized, v_eps = True, float(basis.v_eps)
            at_reference = basis.friction_velocity == "reference"
            regressor = basis.slotine_li_polarized
            w = self.v_r if at_reference else self._X[n : 2 * n]  # friction velocity
            arguments = (self.u, self.d, self.a_r, w, self.w_eps)
        else:
            polarized, v_eps, at_reference = False, 1.0, False
            regressor, arguments = basis.slotine_li, (self._X[n : 2 * n], self.v_r, self.a_r)
        gamma = self._Gamma
        scalar_gamma = isinstance(gamma, float)
        rows = {
            "e": e,
            "e_dot": e_dot,
            "s": s,
            "v_r": v_r,
            "a_r": a_r,
            "u": 0.5 * (v + v_r),
            "d": 0.5 * (v - v_r),
            "w_eps": (v_r if at_reference else v) / v_eps,
            "sg": (self._dt * gamma if scalar_gamma else self._dt) * s,
            "tau_pd": self._K_D @ s,
            **self._plan_rows(s),
        }
        A = np.vstack([rows[name] for name in self._BLOCKS[: self._FILLED]])
        return _Plan(
            A=A,
            basis=basis,
            regressor=regressor,
            arguments=arguments,
            polarized=polarized,
            v_eps=v_eps,
            gamma=None if scalar_gamma else np.asarray(gamma),
            leak=self._dt * self._sigma_theta,
            simple=scalar_gamma and not self._sigma_theta,
        )

    # ------------------------------------------------------------------ one step
    def _load(self, q: Any, v: Any, q_d: Any, v_d: Any, a_d: Any) -> float:
        """Stack the inputs into ``x``; returns ``x . x`` (finite iff every input is), or NaN
        for inputs of the wrong lengths or of a kind ``x`` cannot take.

        ``x`` is float64, so for revolute and prismatic joints the lengths are all there is to
        check: ``concatenate`` into ``x`` refuses arrays of another number of dimensions or of
        a type that does not convert to float (a ``TypeError`` or ``ValueError``, sent to the
        precise checks); what it converts (lists, integers) :func:`check.vector` would too.
        """
        x, nq, nv = self._X, self._nq, self._nv
        if self._vector_space:  # _stack inlined: this is Controller.step's path
            try:
                if not (len(q) == len(q_d) == nq and len(v) == len(v_d) == len(a_d) == nv):
                    return math.nan
                concatenate((q, v, q_d, v_d, a_d), out=x)
            except (TypeError, ValueError):
                return math.nan
            return x.dot(x)
        if not _plain_vectors(self, q, v, q_d, v_d, a_d):
            return math.nan
        self._stack(q, v, q_d, v_d, a_d)
        return float(x.dot(x)) + sum(q.tolist())

    def _stack(
        self, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray, a_d: FloatArray
    ) -> FloatArray:
        """Write ``x = [q; v; q_d; v_d; a_d]`` (``[0; v; q_d (-) q; v_d; a_d]``) and return it;
        the step's ``q`` is then ``x``'s view (or, for ``nq != nv``, ``q`` itself)."""
        x = self._X
        if self._vector_space:
            concatenate((q, v, q_d, v_d, a_d), out=x)  # ndarrays: checked or internal
            return x
        n = self._nv
        self._q_in = q
        x[n : 2 * n] = v
        x[2 * n : 3 * n] = pin.difference(self.model, q, q_d)
        x[3 * n : 4 * n] = v_d
        x[4 * n :] = a_d
        return x

    def _compute(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        a_d: FloatArray,
    ) -> FloatArray:
        self._stack(q, v, q_d, v_d, a_d)  # unchecked: the simulator's path
        return self._compute_loaded(t)

    def _current_plan(self) -> _Plan:
        """The plan, rebuilt if a gain, the basis or the basis's ``v_eps`` changed."""
        plan, basis = self._plan, self.basis
        if (
            plan is None
            or plan.basis is not basis
            or (plan.polarized and basis.v_eps != plan.v_eps)  # type: ignore[attr-defined]
        ):
            plan = self._plan = self._make_plan()
        return plan

    def _regress(self, q: FloatArray) -> FloatArray:
        """Fill the signals from ``A x`` and return ``Y_SL`` at them."""
        plan = self._current_plan()
        plan.A.dot(self._X, self._head)
        return plan.regressor(q, *plan.arguments)

    def _adapt_theta(self, y: FloatArray) -> None:
        """Euler step of ``theta_hat_dot = Gamma (Y^T s - sigma_theta (theta_hat - theta0))``
        ((20), (30); the leak is off by default), from the plan's ``dt Gamma s``."""
        plan, theta, g = self._plan, self.theta_hat, self._grad
        assert plan is not None
        self.sg.dot(y, g)  # dt Gamma Y^T s (dt Y^T s for a matrix Gamma)
        if plan.leak:  # - dt sigma_theta (theta_hat - theta0), before theta_hat moves
            tmp = self._theta_tmp
            np.subtract(theta, self.theta0, tmp)
            tmp *= plan.leak
            if plan.gamma is None:
                tmp *= float(self._Gamma)
            g -= tmp
        if plan.gamma is not None:
            g = plan.gamma @ g
        np.add(theta, g, theta)

    def _filtered_error(
        self, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(e, edot, s)`` for a state, without touching the controller's signals."""
        e = q_d - q if self._nq == self._nv else np.array(pin.difference(self.model, q, q_d))
        e_dot = v_d - v
        return e, e_dot, e_dot + self.Lambda @ e

    def _theta_energy(self, theta_true: FloatArray) -> float:
        """``1/2 theta_tilde^T Gamma^-1 theta_tilde`` (the weight term of (22) and (32))."""
        tt = np.asarray(theta_true, dtype=float) - self.theta_hat
        if isinstance(self.Gamma, float):
            return 0.5 * float(tt @ tt) / self.Gamma
        return 0.5 * float(tt @ np.linalg.solve(self.Gamma, tt))

    def gains(self) -> dict[str, Any]:
        return {
            "dt": self.dt,
            "Lambda": self.Lambda,
            "K_D": self.K_D,
            "Gamma": self.Gamma,
            "sigma_theta": self.sigma_theta,
            "basis": repr(self.basis),
        }


class _Plan(NamedTuple):
    """A Slotine–Li controller's gains folded for its per-step code (see its docstring)."""

    A: FloatArray  # rows: the first _FILLED blocks of _BLOCKS; columns: x
    basis: Basis  # the basis the plan was made for
    regressor: Callable[..., FloatArray]  # basis.slotine_li(_polarized), called (q, *arguments)
    arguments: tuple[FloatArray, ...]  # views of the stacked signals
    polarized: bool  # a PinocchioBasis: call its slotine_li_polarized
    v_eps: float  # the basis's v_eps folded into the w_eps rows
    gamma: FloatArray | None  # a matrix Gamma (None: a scalar, folded into sg)
    leak: float  # dt sigma_theta
    simple: bool  # scalar Gamma, no leak: theta_hat += Y^T (dt Gamma s)
