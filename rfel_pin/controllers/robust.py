"""Robust feedback-error learning: Theorem 1, eqs. (15), (19)-(21), sigma-modification (28)."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from .. import _validation as check
from .._validation import FloatArray
from ..bases import Basis
from ..robot import Robot
from .base import GainMatrix, Setting
from .defaults import max_inverse_inertia
from .learning import SlotineLiController


class RobustFEL(SlotineLiController):
    """Robust FEL (Theorem 1): ``tau = K_D s + Y_SL theta_hat + tau_r``.

    Learning law (20): ``theta_hat_dot = Gamma Y_SL^T s``.  Bound estimate (15):
    ``rho_hat = a0 + a1 ||ebar|| + a2 ||ebar||^2 = Y_rho^T a_hat`` with ``ebar = [e; edot]``,
    adapted by (21)/(28): ``a_hat_dot = gamma Y_rho ||s||_P - sigma a_hat``.  Boundary layer
    ``Phi_dot = -alpha Phi``, ``Phi(0) = Phi0``.  Robust term (19), in the ``P``-weighted norm
    ``||s||_P = sqrt(s^T P s)``::

        tau_r = rho_hat P s / ||s||_P      if rho_hat ||s||_P > Phi
              = rho_hat^2 P s / Phi        otherwise

    **Why a weighted norm, and why the proof still holds.**  With the Euclidean norm the robust
    torque has the same size on every joint, so a bound sized for a shoulder chatters a light
    wrist.  Take any fixed SPD ``P`` and state the modelling-error bound in the dual norm,
    ``||eps||_{P^-1} = sqrt(eps^T P^-1 eps) <= rho``.  Cauchy–Schwarz gives
    ``s^T eps <= ||s||_P ||eps||_{P^-1} <= ||s||_P rho``, so (23)-(24) hold with ``||s||``
    replaced by ``||s||_P``, and with the laws above ``s^T tau_r`` is exactly ``rho_hat ||s||_P``
    (outer case) or ``rho_hat^2 ||s||_P^2 / Phi`` (inner case): (25)-(27) go through word for
    word.  ``P = I`` is the paper.  The default ``P = diag(M_ii(q_ref)) / max M_ii`` scales each
    joint's robust torque with its inertia.

    **Saturation.**  While the actuators clip the torque (reported through
    :meth:`~rfel_pin.controllers.Controller.report_saturation`), the laws (20) and (28) are
    not integrated, for ``theta_hat`` and ``a_hat`` alike: the Lyapunov argument (22)-(27)
    does not hold while the input is clipped, and the error then reflects the actuator, not
    the model, so integrating it winds both estimates up (``rho_hat`` grows, the command
    saturates harder).  Instead both estimates relax towards ``theta0`` and ``a0`` at
    ``saturation_relax`` (100 /s by default), which undoes a wrong model that is itself
    holding the actuators at their limits; see ``report_saturation`` for the measurements
    behind this choice.

    **Deviations (optional, documented).**  ``Phi_min`` floors the boundary layer.  With
    ``sampled_boundary=True`` (default) the layer is also kept wide enough that its gain ``k =
    rho_hat^2 / Phi`` satisfies ``k dt lambda_max(P^1/2 M^-1 P^1/2) <= c`` (``c = boundary_gain``,
    default 0.5, ``M`` at the start pose: the first step's ``q``): the largest gain a loop sampled
    at ``dt`` holds without chattering; the switching torque of the outer case then moves ``s`` by
    at most ``c`` times the layer's width per period.  Either floor makes the inner case give ``Vdot
    <= -ebar^T Q ebar + Phi_eff / 4 - Phi`` instead of (26): the error is then uniformly ultimately
    bounded in a set that shrinks with ``dt`` instead of converging to zero.  Turn both off
    (``Phi_min=0, sampled_boundary=False``) for the theorem exactly as stated.

    Args:
        robot, dt, basis, theta0, Lambda, K_D, Gamma, sigma_theta: see
            :class:`~rfel_pin.controllers.learning.SlotineLiController`.
        gamma: bound adaptation rate [N m s / rad per s]; default ``2 tau_scale``.
        alpha: boundary-layer decay rate [1/s] (> 0); default 0.5.
        Phi0: initial boundary layer ``Phi(0)`` [N m rad/s] (> 0); default 1.
        sigma: sigma-modification leak [1/s] (>= 0; 0 is (21)); default 0.01.
        a0: initial ``a_hat`` (3 values >= 0); default zeros.
        P: norm weight (scalar, vector or SPD matrix); default inertia-scaled, see above.
        Phi_min: floor of the boundary layer (>= 0); default 0.
        sampled_boundary: keep the layer's gain within what period ``dt`` supports.
        boundary_gain: the constant ``c`` of that cap.
    """

    name = "robust_fel"

    # ... tau_pd, P s (filled by A x), then tau_nn; tau and tau_r side by side after them
    _BLOCKS = (
        *SlotineLiController._BLOCKS[:-3],
        "Ls",
        "tau_pd",
        "Ps",
        "tau_nn",
        "tau",
        "tau_r",
    )
    _FILLED = len(_BLOCKS) - 3  # the blocks A x fills
    alpha = Setting()
    _alpha: float
    Ps: FloatArray
    Ls: FloatArray

    P = GainMatrix()
    _P: FloatArray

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
        gamma: float | None = None,
        alpha: float = 0.5,
        Phi0: float = 1.0,
        sigma: float = 0.01,
        a0: Any = (0.0, 0.0, 0.0),
        P: Any = None,
        Phi_min: float = 0.0,
        sampled_boundary: bool = True,
        boundary_gain: float = 0.5,
    ) -> None:
        super().__init__(
            robot,
            dt=dt,
            basis=basis,
            theta0=theta0,
            Lambda=Lambda,
            K_D=K_D,
            Gamma=Gamma,
            sigma_theta=sigma_theta,
        )
        sc = self.scales
        self.gamma = check.positive_gain("gamma", 2.0 * sc.tau_scale if gamma is None else gamma)
        self.alpha = check.positive_gain("alpha", alpha)
        self.Phi0 = check.positive_gain("Phi0", Phi0)
        self.sigma = check.positive_gain("sigma", sigma, allow_zero=True)
        self.Phi_min = check.positive_gain("Phi_min", Phi_min, allow_zero=True)
        self.P = check.gain_matrix("P", sc.P if P is None else P, robot.nv)
        self.a0 = check.vector("a0", a0, 3)
        if (self.a0 < 0).any():
            raise check.InvalidInput(f"a0 must be >= 0 (bounding constants); got {self.a0}")
        self.sampled_boundary = bool(sampled_boundary)
        self.boundary_gain = check.positive_gain("boundary_gain", boundary_gain)
        # Phi_eff >= rho^2 cap keeps the layer's gain k = rho^2 / Phi_eff within
        # k dt lambda_max(P^1/2 M^-1 P^1/2) <= c, with M taken at the start pose (first step)
        self._cap: float | None = None
        self._decay = math.exp(-self.alpha * self.dt)  # Phi's factor per step (the plan's)
        self.reset()

    def reset(self) -> None:
        super().reset()
        self._cap = None
        self.a_hat = self.a0.copy()
        self.Phi = self.Phi0
        self.Phi_eff = self.Phi0
        self.s_norm = 0.0

    def _plan_rows(self, s_row: FloatArray) -> dict[str, FloatArray]:
        self._decay = math.exp(-self.alpha * self.dt)
        # ||s||_P = ||L^T s|| with P = L L^T: math.hypot of L^T s costs less than s^T P s
        chol = np.linalg.cholesky(self._P)
        return {"Ls": chol.T @ s_row, "Ps": self._P @ s_row}

    def _views(self) -> None:
        super()._views()
        if not hasattr(self, "_coef"):  # [tau; tau_r] = C [tau_pd; P s; tau_nn]
            self._coef = np.array([[1.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
        # what _compute_loaded reads on every step, in one attribute
        self._step_views = (
            self._X,
            self._head,
            self._ee,
            self.Ls,
            self.tau_nn,
            self._coef,
            self._coef.reshape(-1),
            self._torques,
            self._tau_tau_r,
            self.sg,
            self._grad,
        )

    def _compute_loaded(self, t: float) -> FloatArray:
        q = self._q_in
        if self._cap is None:
            self._cap = self.boundary_cap(q)
        x, head, ee, ls, tau_nn, coef, coef_flat, torques, tau_tau_r, sg, g = self._step_views
        plan, basis = self._plan, self.basis  # _current_plan's test, inlined
        if (
            plan is None
            or plan.basis is not basis
            or (plan.polarized and basis.v_eps != plan.v_eps)  # type: ignore[attr-defined]
        ):
            plan = self._current_plan()
        plan.A.dot(x, head)  # e, edot, s, v_r, a_r, L^T s, tau_pd = K_D s, P s, ...
        y = plan.regressor(q, *plan.arguments)
        a_hat, theta = self.a_hat, self.theta_hat
        y.dot(theta, tau_nn)

        # bound estimate (15) and robust term (19) in the P-norm, on floats:
        # ||ebar|| of the stacked [e; edot], rho_hat = Y_rho^T a_hat, ||s||_P = ||L^T s||
        eb = math.hypot(*ee.tolist())
        eb2 = eb * eb
        a0, a1, a2 = a_hat.tolist()
        rho = a0 + a1 * eb + a2 * eb2
        ns = math.hypot(*ls.tolist())
        layer = phi = self.Phi
        if self.Phi_min > phi:
            phi = self.Phi_min
        if self.sampled_boundary:
            widest = rho * rho * self._cap
            if widest > phi:
                phi = widest
        self.rho_hat, self.Phi_eff, self.s_norm = rho, phi, ns
        # tau_r = k P s, tau = tau_pd + tau_nn + tau_r: one product [tau; tau_r] = C W
        # over the stacked W = [tau_pd; P s; tau_nn], with k in C's middle column (entries
        # 1 and 4 of its flat view)
        coef_flat[1] = coef_flat[4] = rho / ns if rho * ns > phi else rho * rho / phi
        coef.dot(torques, tau_tau_r)

        # learning laws (20), (28) and the boundary layer, explicit Euler over dt
        if not self.saturated:
            if plan.simple:  # theta_hat += Y^T (dt Gamma s) (see _adapt_theta)
                sg.dot(y, g)
                np.add(theta, g, theta)
            else:
                self._adapt_theta(y)
            # a_hat += dt (gamma ||s||_P y_rho - sigma a_hat), then a_hat >= 0, on floats
            # (x if not x < 0 else 0 is max(x, 0.0), NaN kept, without the builtin's call)
            dt, gn, sigma = self._dt, self.gamma * ns, self.sigma
            x0 = a0 + dt * (gn - sigma * a0)
            x1 = a1 + dt * (gn * eb - sigma * a1)
            x2 = a2 + dt * (gn * eb2 - sigma * a2)
            a_hat[0] = x0 if not x0 < 0.0 else 0.0
            a_hat[1] = x1 if not x1 < 0.0 else 0.0
            a_hat[2] = x2 if not x2 < 0.0 else 0.0
        self.Phi = layer * self._decay
        self.steps += 1
        return self.tau

    def boundary_cap(self, q: FloatArray) -> float:
        """``dt lambda_max(P^1/2 M(q)^-1 P^1/2) / c``: the layer is kept at least ``rho_hat^2``
        times this wide (``sampled_boundary``).  Evaluated once, at the first step's ``q``."""
        m = self.robot.mass_matrix(q)
        scales = replace(self.scales, mass_samples=(m,))
        return self.dt * max_inverse_inertia(scales, self.P) / self.boundary_gain

    def lyapunov(
        self,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        M: FloatArray,
        theta_true: FloatArray,
        a_true: FloatArray | None = None,
    ) -> float:
        """The Lyapunov function (22) for the state ``(q, v)`` and the current estimates
        (call it before :meth:`step`)::

            V = 1/2 s^T M s + e^T Lambda K_D e + 1/2 theta_tilde^T Gamma^-1 theta_tilde
                + 1/2 a_tilde^T a_tilde / gamma + Phi / alpha

        Args:
            M: true inertia at ``q``.
            theta_true: true parameters in this basis.
            a_true: true bounding constants (default zeros: the ideal case, ``eps = 0``).
        """
        e, _, s = self._filtered_error(q, v, q_d, v_d)
        a_t = np.zeros(3) if a_true is None else np.asarray(a_true, dtype=float)
        a_tilde = a_t - self.a_hat
        return (
            0.5 * float(s @ M @ s)
            + float(e @ self.Lambda @ self.K_D @ e)
            + self._theta_energy(theta_true)
            + 0.5 * float(a_tilde @ a_tilde) / self.gamma
            + self.Phi / self.alpha
        )

    def gains(self) -> dict[str, Any]:
        g = super().gains()
        g.update(
            gamma=self.gamma,
            alpha=self.alpha,
            Phi0=self.Phi0,
            sigma=self.sigma,
            Phi_min=self.Phi_min,
            P=self.P,
            sampled_boundary=self.sampled_boundary,
        )
        return g
