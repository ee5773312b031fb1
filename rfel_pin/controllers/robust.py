"""Robust feedback-error learning: Theorem 1, eqs. (15), (19)-(21), sigma-modification (28),
and what keeps it smooth with real sensors (docs/sensing.md)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import _validation as check
from .. import compiled
from .._validation import FloatArray
from ..bases import Basis
from ..exceptions import MissingDependency, UnknownName
from ..robot import Robot
from .defaults import default_adaptation_gain, inverse_inertia_bound, sampled_gain, start_damping
from .gains import Gain
from .learning import SlotineLiController
from .robust_terms import bound_estimate, bound_regressor, damping_share, robust_term

#: The sampled loop of ``s`` under ``K_D`` and the boundary layer's gain together: their shares
#: ``dt lambda_max(M^-1 K)`` add up to at most this (of the stability limit 2), see
#: :meth:`RobustFEL.boundary_cap`.
LOOP_BUDGET = 1.5


__all__ = [
    "AS_STATED",
    "COMPILED",
    "LOOP_BUDGET",
    "REGRESSORS",
    "RobustFEL",
    "bound_estimate",
    "bound_regressor",
    "damping_share",
    "robust_term",
]

#: The options that make :class:`RobustFEL` Theorem 1 exactly as the paper states it: no
#: boundary-layer floor, no sigma-leak, the regressor on the measured state and no
#: noise-sized layer (docs/math.md §5, §9); ``RobustFEL(robot, dt=dt, **AS_STATED)``.
AS_STATED: dict[str, Any] = {
    "Phi_min": 0.0,
    "sampled_boundary": False,
    "sigma": 0.0,
    "regressor": "measured",
    "noise_width": 0.0,
}

#: Whether :class:`RobustFEL` runs its compiled step by default (numba importable).
COMPILED = compiled.AVAILABLE

#: Values of :attr:`RobustFEL.regressor`.
REGRESSORS = ("desired", "hybrid", "measured")


class RobustFEL(SlotineLiController):
    """Robust FEL (Theorem 1): ``tau = K_D s + Y theta_hat + tau_r`` (by default plus the
    damping ``k M0(q_d) Lambda edot``: *Real sensors* below).

    Learning law (20): ``theta_hat_dot = Gamma Y^T s``, with ``Y = Y_SL(q_d, v_d, v_d, a_d)``
    by default (see *Real sensors* below; ``regressor="measured"``: ``Y_SL(q, v, v_r, a_r)``).
    Bound estimate (15): ``rho_hat = a0 + a1 ||ebar|| + a2 ||ebar||^2 = Y_rho^T a_hat`` with
    ``ebar = [e; edot]``, adapted by (21)/(28): ``a_hat_dot = gamma Y_rho ||s||_P - sigma
    a_hat``.  Boundary layer ``Phi_dot = -alpha Phi``, ``Phi(0) = Phi0``.  Robust term (19), in
    the ``P``-weighted norm ``||s||_P = sqrt(s^T P s)``::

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
    :meth:`~rfel_pin.controllers.Controller.report_saturation`), (20) and (28) are not
    integrated: (22)-(27) do not hold while the input is clipped, and the error then reflects
    the actuator, not the model, so both estimates would wind up.  Instead they relax towards
    ``theta0`` and ``a0`` at ``saturation_relax`` (100 /s), which undoes a wrong model that is
    itself holding the actuators at their limits (measurements: ``report_saturation``).

    **Deviations (optional, documented).**  ``Phi_min`` floors the boundary layer.  With
    ``sampled_boundary=True`` (default) the layer is also kept wide enough that its gain ``k =
    rho_hat^2 / Phi`` satisfies ``k dt lambda_max(P^1/2 M^-1 P^1/2) <= c`` (``c = boundary_gain``,
    default 0.5, ``M`` at the start pose: the first step's ``q``): the largest gain a loop sampled
    at ``dt`` holds without chattering; the switching torque of the outer case then moves ``s`` by
    at most ``c`` times the layer's width per period.  Either floor makes the inner case give ``Vdot
    <= -ebar^T Q ebar + Phi_eff / 4 - Phi`` instead of (26): the error is then uniformly ultimately
    bounded in a set that shrinks with ``dt`` instead of converging to zero.  Turn both off
    (``Phi_min=0, sampled_boundary=False``) for the theorem exactly as stated.

    **Real sensors (docs/sensing.md).**  With encoder positions and a differenced velocity, the
    regressor on the measured ``v`` passes the noise into the torque (through ``M Lambda dv``,
    Coriolis and friction), the bound law (21) integrates the noise in ``||s||_P`` (never
    negative, so its mean is not zero) and ``rho_hat`` drifts up, and the layer, held at its
    sampled-loop floor, applies the largest gain the loop holds to the noise.  The defaults:

    * the model is evaluated on the desired trajectory, ``Y_d =
      Y_SL(q_d, v_d, v_d, a_d)``, as classic FEL feeds its inverse model and as the desired
      compensation adaptation law (Sadegh and Horowitz, 1990) does; no noise enters ``Y``.
      The difference ``(Y_SL(q, v, v_r, a_r) - Y_d) theta`` is, on a bounded set, at most
      ``z1 ||ebar|| + z2 ||ebar||^2``: the form of the bound (15), so ``rho_hat`` covers it as
      part of the modelling error and (22)-(27) hold with that error enlarged.
    * ``noise_width=16``: the noise of ``s`` is measured as the run goes, ``w = sqrt(nu / 2)``
      [rad/s] with ``nu`` the mean of ``||s_k - s_k-1||_P^2`` over the last ``noise_window``
      seconds, the part of ``s`` that changes from one period to the next
      (smooth tracking adds only ``sdot dt``: ``w`` stays near 0 with exact sensors).  The layer
      is kept at least ``rho_hat noise_width w`` wide, so the noise stays inside it and moves
      the robust torque by about ``rho_hat / noise_width`` at most, and the bound adapts on
      ``max(||s||_P - noise_width w, 0)`` instead of ``||s||_P`` (a dead zone: the noise's
      share of ``||s||`` no longer feeds ``rho_hat``).  The weight law keeps the whole ``s``:
      it is linear in ``s``, so zero-mean noise averages out.  Like the floors above, this
      bounds the error ultimately instead of driving it to zero, in a set that grows with the
      noise.  ``noise_width=0`` turns it off.

    * ``regressor="hybrid"`` (docs/math.md §9.17) adds ``k M0(q_d) Lambda edot`` to the torque,
      the velocity error's share of ``M a_r`` through the URDF's inertia ``M0``, ``k = max(0,
      1 - noise_width w / ||edot||_P)`` (:func:`damping_share`): zero inside the noise band.
      Under a diagonal ``K_D`` it damps a coupled chain's heavy mode (0.165 mm, 2.66
      without).  The learned inertia, never kept positive definite, made it a negative
      damping on the Panda; ``"desired"`` is ``k = 0``.
    * ``sigma_noise=0.01``: inside the noise band the weights also leak towards ``theta0``
      (:meth:`leak_weights`, docs/math.md §9.19): the noise's bias over a period otherwise
      makes them drift.
    * The default ``K_D`` is fitted to the start pose (:meth:`fit_damping`): lowered to the
      sampled loop's budget there, or on a continuous chain ``60 M(q0)`` with ``Gamma`` at
      60 /s (docs/math.md §9.18).

    ``RobustFEL(regressor="measured", noise_width=0)`` is the controller before issue 14.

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
        regressor: ``"hybrid"`` (default), ``"desired"`` or ``"measured"``: where ``Y`` is
            evaluated, and the hybrid damping (docs/math.md §9.14, §9.17).
        noise_width: the layer's least width and the bound's dead zone, in noise levels ``w``
            of ``s`` (>= 0; 0: off); default 16.
        noise_window: averaging time of the noise level [s] (> 0); default 0.05.
        sigma_noise: the weights' leak towards ``theta0`` inside the noise band [1/s] (>= 0;
            0: off; off too without a band, ``noise_width=0``); default 0.01.
        compiled: run the step compiled (:mod:`rfel_pin.compiled`: the same equations,
            tested equal to 1e-12); default on when numba is installed; its signals (``e``,
            ``s``, ``tau``, ...) are then rows of a buffer the next step overwrites (copy them,
            or read :attr:`signals`).  ``False``: :meth:`_equations`, the readable form.
    """

    name = "robust_fel"

    gamma = Gain("positive")
    alpha = Gain("positive")
    Phi0 = Gain("positive")
    sigma = Gain("non_negative")
    Phi_min = Gain("non_negative")
    boundary_gain = Gain("positive")
    P = Gain("matrix")
    noise_width = Gain("non_negative")
    noise_window = Gain("positive")
    sigma_noise = Gain("non_negative")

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
        regressor: str = "hybrid",
        noise_width: float = 16.0,
        noise_window: float = 0.05,
        sigma_noise: float = 0.01,
        compiled: bool | None = None,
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
        if Gamma is None and K_D is None and sc.coupled:  # K_D: bandwidth M(q0), fit_damping
            self.Gamma = default_adaptation_gain(robot, self.basis, sc, kappa=sc.bandwidth)
        self.gamma = 2.0 * sc.tau_scale if gamma is None else gamma
        self.alpha = alpha
        self.Phi0 = Phi0
        self.sigma = sigma
        self.Phi_min = Phi_min
        self.P = sc.P if P is None else P
        self.a0 = check.vector("a0", a0, 3)
        if (self.a0 < 0).any():
            raise check.InvalidInput(f"a0 must be >= 0 (bounding constants); got {self.a0}")
        self.sampled_boundary = bool(sampled_boundary)
        self.boundary_gain = boundary_gain
        if regressor not in REGRESSORS:
            raise UnknownName("regressor", regressor, REGRESSORS)
        self.regressor = regressor
        self.noise_width = noise_width
        self.noise_window = noise_window
        self.sigma_noise = sigma_noise
        # the default K_D, fitted to the start pose's sampled loop at the first step
        self._kd_default = self.K_D if K_D is None else None
        self._kd_fitted = self._kd_default
        if compiled and not COMPILED:
            raise MissingDependency("numba", "RobustFEL(compiled=True)", "compiled")
        self.compiled = COMPILED if compiled is None else bool(compiled)
        self._no_rows, self._vector_space = np.zeros(0), robot.nq == robot.nv  # _compiled_step
        self.reset()
        self._finish_init()

    def reset(self) -> None:
        super().reset()
        self.a_hat = self.a0.copy()
        self.Phi = self.Phi0
        self.Phi_eff = self.Phi0
        self.s_norm = 0.0
        self.M_start: FloatArray | None = None  # M(q) at the first step (boundary_cap)
        self._inverse_inertia = math.nan
        self._kd_share = 0.0  # dt lambda_max(M_start^-1 K_D), see boundary_cap
        self.noise_power = 0.0  # nu [rad^2/s^2], the mean of ||s_k - s_k-1||_P^2
        self.s_last: FloatArray | None = None  # s of the last step (measure_noise)
        self._rows = compiled.RowBuffer(compiled.ROWS, self.robot.nv)  # compiled signals
        kd_default = getattr(self, "_kd_default", None)
        if kd_default is not None and self.K_D is self._kd_fitted:  # undo fit_damping
            self.K_D = kd_default
            self._kd_fitted = self.K_D

    def _derive(self) -> None:
        """``lambda_max(P^1/2 M_start^-1 P^1/2)`` and ``K_D``'s share ``dt lambda_max(M_start^-1
        K_D)`` of the sampled loop for the boundary cap, once ``M_start`` is known (at the first
        step) and again whenever a gain changes."""
        if self.M_start is not None:
            self._inverse_inertia = inverse_inertia_bound(self.P, (self.M_start,))
            self._kd_share = sampled_gain(self.M_start, self.K_D, self.dt)
        self._noise_keep = 1.0 - math.exp(-self.dt / self.noise_window)  # the mean's step
        self._decay = math.exp(-self.alpha * self.dt)  # Phi's decay factor over dt
        # for the compiled step: Gamma as a matrix ((1, 1) for a scalar), the other gains
        # packed (rfel_pin.compiled.robust_fel_gains), the cap once M_start is known
        Gamma = self.Gamma
        self._Gamma_2d = np.full((1, 1), Gamma) if isinstance(Gamma, float) else Gamma
        self._gains, self._constants = compiled.robust_fel_gains(self)
        self._cap = math.nan if self.M_start is None else self.boundary_cap()

    def _compute(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        a_d: FloatArray,
    ) -> FloatArray:
        """One period: :meth:`_equations`, or with :attr:`compiled` the same equations compiled
        (:mod:`rfel_pin.compiled`, tested equal to them)."""
        if self.M_start is None:
            self.M_start = self.robot.mass_matrix(q)
            self._derive()
            self.fit_damping()
        if self.compiled:
            return self._compiled_step(q, v, q_d, v_d, a_d)
        return self._equations(q, v, q_d, v_d, a_d)

    def _equations(
        self, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray, a_d: FloatArray
    ) -> FloatArray:
        """Theorem 1's step as the paper writes it, on checked inputs (see :meth:`_compute`)."""
        # filtered error and reference signals: s = edot + Lambda e, v_r, a_r, each (nv,)
        e, e_dot, s, v_r, a_r = self.reference_signals(q, v, q_d, v_d, a_d)
        noise = self.measure_noise(s)  # w [rad/s], the noise level of s
        # the learned model: Y theta = M a_r + C(q, v) v_r + g (+ friction), Y is (nv, p),
        # at the desired trajectory (v_r = v_d, a_r = a_d there) or the measured state
        if self.regressor == "measured":
            Y = self.basis.slotine_li(q, v, v_r, a_r)
        else:
            Y = self.basis.slotine_li(q_d, v_d, v_d, a_d)
        tau_pd = self.K_D @ s  # (nv,) [N m], the "PD" part K_D s
        if self.regressor == "hybrid":
            # "hybrid" (§9.17): + k M0(q_d) Lambda edot, a_r's velocity-error share outside
            # the noise band, through the URDF's inertia M0 (positive definite whatever
            # theta_hat is; the learned one is not, and then this term is negative damping)
            e_dot_norm = math.sqrt(e_dot @ self.P @ e_dot)  # ||edot||_P
            share = damping_share(e_dot_norm, self.noise_width * noise)
            if share > 0.0:
                M0 = self.robot.mass_matrix(q_d)  # (nv, nv) [kg m^2]
                tau_pd = tau_pd + share * (M0 @ (self.Lambda @ e_dot))
        tau_nn = Y @ self.theta_hat  # (nv,) [N m], the paper's W phi
        # (15) bound estimate, ebar = [e; edot]
        e_bar_norm = math.sqrt(e @ e + e_dot @ e_dot)
        rho_hat = bound_estimate(self.a_hat, e_bar_norm)  # [N m]
        # (19) robust term in the P-norm, in a boundary layer no thinner than Phi_eff
        P_s = self.P @ s  # (nv,)
        s_norm = math.sqrt(s @ P_s)  # ||s||_P
        Phi_eff = self.effective_layer(rho_hat)
        tau_r = robust_term(rho_hat, P_s, s_norm, Phi_eff)  # (nv,) [N m]
        # (10): the torque
        tau = tau_pd + tau_nn + tau_r
        # learning laws over dt (explicit Euler), frozen while the actuators saturate
        if not self.saturated:
            self.adapt_weights(Y, s)  # (20): theta_hat_dot = Gamma Y^T s
            # and, inside the noise band, a leak towards theta0 (docs/math.md §9.19)
            self.leak_weights(s_norm, self.noise_width * noise)
            # (21)/(28): a_hat_dot = gamma ||s||_P Y_rho - sigma a_hat, kept >= 0, with
            # ||s||_P less its noise band noise_width w (the dead zone)
            Y_rho = bound_regressor(e_bar_norm)  # (3,)
            s_out = max(s_norm - self.noise_width * noise, 0.0)
            a_dot = self.gamma * s_out * Y_rho - self.sigma * self.a_hat
            self.a_hat = np.maximum(self.a_hat + self.dt * a_dot, 0.0)
        # the boundary layer: Phi_dot = -alpha Phi, exactly over dt
        self.Phi = self.Phi * self._decay  # exp(-alpha dt)

        self.e, self.e_dot, self.s, self.v_r, self.a_r = e, e_dot, s, v_r, a_r
        self.tau_pd, self.tau_nn, self.tau_r, self.tau = tau_pd, tau_nn, tau_r, tau
        self.rho_hat, self.s_norm, self.Phi_eff = rho_hat, s_norm, Phi_eff
        self.steps += 1
        return tau

    def leak_weights(self, s_norm: float, band: float) -> None:
        """One explicit-Euler step of the weights' leak inside the noise band (docs/math.md
        §9.19): ``theta_hat_dot = -Gamma sigma_b (theta_hat - theta0)`` with ``sigma_b =
        sigma_noise min(1, band / ||s||_P)``, ``band = noise_width w``: the full leak while
        ``s`` is inside the band (its change is then mostly noise, whose bias over a period the
        weights would integrate), fading as ``s`` leaves it; 0 without a band."""
        if not (self.sigma_noise and band > 0.0):
            return
        rate = self.sigma_noise * (1.0 if s_norm <= band else band / s_norm)  # [1/s]
        pull = rate * (self.theta_hat - self.theta0)  # (p,)
        Gamma = self.Gamma
        step = Gamma * pull if isinstance(Gamma, float) else Gamma @ pull
        self.theta_hat = self.theta_hat - self.dt * step

    def fit_damping(self) -> None:
        """Fit the default ``K_D`` to ``M(q0)`` at the first step (docs/math.md §9.18,
        :func:`~rfel_pin.controllers.defaults.start_damping`); a ``K_D`` given by the user (or
        assigned later) is kept.  :meth:`reset` restores the unfitted default."""
        if self._kd_fitted is None or self.K_D is not self._kd_fitted or self.M_start is None:
            return
        fitted = start_damping(self.scales, self.K_D, self.M_start, self.dt)
        if fitted is not self.K_D:
            self.K_D = fitted  # re-derives the cap's share
            self._kd_fitted = self.K_D

    def _compiled_step(
        self, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray, a_d: FloatArray
    ) -> FloatArray:
        """:meth:`_equations` through :func:`rfel_pin.compiled.robust_fel_signals` and
        :func:`~rfel_pin.compiled.robust_fel_step`, the basis's regressors between them, on
        the rows of one buffer (``_rows``, ``(ROWS, nv)``) that the kernels write in place."""
        rows = self._rows.array
        e, e_dot, s, v_r, a_r, _, tau_pd, tau_nn, tau_r, tau = self._rows.views  # _: k Lambda edot
        # e = q_d (-) q: computed by the kernel on a vector-space arm, else Pinocchio's
        e_q = self._no_rows if self._vector_space else self._errors(q, v, q_d, v_d)[0]
        self.noise_power, share = compiled.robust_fel_signals(
            q, v, q_d, v_d, a_d, e_q, self._gains, self._constants,
            self._no_rows if self.s_last is None else self.s_last, self.noise_power, rows,
        )  # fmt: skip
        if self.regressor == "measured":
            Y = self.basis.slotine_li(q, v, v_r, a_r)
        else:
            Y = self.basis.slotine_li(q_d, v_d, v_d, a_d)
        cap = self._cap if self.sampled_boundary else 0.0
        theta_hat, a_hat = np.empty_like(self.theta_hat), np.empty(3)
        self.rho_hat, self.s_norm, self.Phi_eff, self.Phi = compiled.robust_fel_step(
            rows, Y, self._gains, self._constants, self.theta_hat, self.theta0,
            self._Gamma_2d, self.a_hat, self.Phi, self.noise_power, cap, self.saturated,
            theta_hat, a_hat,
        )  # fmt: skip
        if self.regressor == "hybrid" and share > 0.0:
            # §9.17's damping k M0(q_d) Lambda edot, added to tau_pd and tau; M0 from crba
            M0_upper = self.robot.mass_matrix_upper_unchecked(q_d)  # (nv, nv), upper part
            compiled.add_hybrid_damping(M0_upper, rows)
        self.theta_hat, self.a_hat, self.s_last = theta_hat, a_hat, s.copy()  # not a view
        self.e, self.e_dot, self.s, self.v_r, self.a_r = e, e_dot, s, v_r, a_r
        self.tau_pd, self.tau_nn, self.tau_r, self.tau = tau_pd, tau_nn, tau_r, tau
        self.steps += 1
        return tau

    def effective_layer(self, rho_hat: float) -> float:
        """The boundary layer (19) is evaluated in: ``Phi``, floored at ``Phi_min``, at
        ``rho_hat noise_width w`` (the noise level of :meth:`measure_noise`) and, with
        ``sampled_boundary``, at ``rho_hat^2`` times :meth:`boundary_cap`."""
        layer = max(self.Phi, self.Phi_min, rho_hat * self.noise_width * self.noise)
        if self.sampled_boundary:
            layer = max(layer, rho_hat * rho_hat * self.boundary_cap())
        return layer

    def measure_noise(self, s: FloatArray) -> float:
        """Update and return the noise level :attr:`noise` of ``s`` with this step's ``s``:
        ``nu`` (:attr:`noise_power`) is the exponential mean, over ``noise_window``, of
        ``||s - s_last||_P^2``."""
        if self.s_last is not None:
            d = s - self.s_last  # (nv,)
            self.noise_power += self._noise_keep * (float(d @ self.P @ d) - self.noise_power)
        self.s_last = s
        return self.noise

    @property
    def noise(self) -> float:
        """``w = sqrt(nu / 2)`` [rad/s]: the size of the noise in ``||s||_P`` (white noise of
        size ``w`` in each sample gives ``nu = 2 w^2``); 0 before the second step."""
        return math.sqrt(0.5 * self.noise_power)

    def boundary_cap(self) -> float:
        """``dt lambda_max(P^1/2 M^-1 P^1/2) / c_eff`` [1/(N m)] with ``M`` at the first step's
        ``q``: a layer at least ``rho_hat^2`` times this wide keeps the layer's gain ``k =
        rho_hat^2 / Phi`` within ``k dt lambda_max(...) <= c_eff``.

        ``c_eff = min(c, LOOP_BUDGET - dt lambda_max(M^-1 K_D))`` (``c = boundary_gain``, at
        least ``c / 10``): ``K_D`` and the layer act on the same ``s``, and the sampled loop
        ``s+ = (I - dt M^-1 (K_D + k P)) s`` is stable only while ``dt lambda_max(M^-1 (K_D +
        k P)) < 2``, a number at most the sum of the two shares.  Sized on its own share, the
        layer let a chain of continuous joints (``K_D`` share 1.6, layer 0.5) flip ``s`` every
        step once ``Phi`` had decayed to the cap; ``rho_hat`` then grew with ``||s||_P``.
        """
        c_eff = min(self.boundary_gain, max(LOOP_BUDGET - self._kd_share, 0.1 * self.boundary_gain))
        return self.dt * self._inverse_inertia / c_eff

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
            boundary_gain=self.boundary_gain,
            regressor=self.regressor,
            noise_width=self.noise_width,
            noise_window=self.noise_window,
            sigma_noise=self.sigma_noise,
        )
        return g
