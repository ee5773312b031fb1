"""Robust feedback-error learning: Theorem 1, eqs. (10), (15), (19)-(21), and its parts."""

from __future__ import annotations

import copy
import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from .. import _validation as check
from .._validation import FloatArray
from ..bases import Basis
from ..exceptions import InvalidInput
from ..loop import Loop
from ..robot import Robot
from .base import Signals
from .gains import Gain
from .learning import SlotineLiController
from .parts import DEFAULT_PARTS, HOOKS, Part, Point, implements
from .robust_terms import bound_regressor, robust_term


class RobustFEL(SlotineLiController):
    """Robust FEL, Theorem 1: with ``parts=()`` the law exactly as the paper states it.

    One period, in the paper's order (docs/math.md §5)::

        s    = edot + Lambda e,  v_r = v_d + Lambda e,  a_r = a_d + Lambda edot
        Y    = Y_SL(q, v, v_r, a_r)                        Y theta = M a_r + C v_r + g (+ F)
        rho  = Y_rho^T a_hat,  Y_rho = [1, ||ebar||, ||ebar||^2],  ebar = [e; edot]   (15)
        tau_r = rho s / ||s||        if rho ||s|| > Phi                                   (19)
              = rho^2 s / Phi        otherwise
        tau  = K_D s + Y theta_hat + tau_r                                                 (10)
        theta_hat += dt Gamma Y^T s                                                       (20)
        a_hat     += dt gamma ||s|| Y_rho                                                 (21)
        Phi       *= exp(-alpha dt)                                 Phi_dot = -alpha Phi

    The learning laws are integrated by explicit Euler over ``dt``, ``Phi`` exactly.

    **Parts.**  Each deviation from that law is a :class:`~rfel_pin.controllers.parts.Part`
    passed in ``parts``, which changes the law through one stated hook and whose docstring
    gives what it costs the proof.  The default, :data:`~rfel_pin.controllers.parts.
    DEFAULT_PARTS`, computes:

    * the norm of ``s`` in (19), (21) weighted by ``P = diag(m) / max(m)`` (``WeightedNorm``);
    * the diagonal ``K_D`` fitted at the first step to ``M(q0)``, or on an arm too coupled for
      a diagonal gain ``K_D = kappa0 M0(q_d)`` at the desired pose (``FittedDamping``);
    * the layer no thinner than ``rho_hat^2 cap`` (``LayerCap``): once that floor exceeds
      ``Phi`` (it does within seconds, as ``Phi`` decays), the robust term inside the layer
      is the fixed linear gain ``tau_r = P s / cap``, whatever ``rho_hat`` is;
    * the noise of ``s`` kept out of the layer and of (21) (``NoiseBand``);
    * ``Y = Y_SL(q_d, v_d, v_d, a_d)`` (``DesiredRegressor``) and, outside the noise band,
      ``+ k M0(q_d) Lambda edot`` (``HybridDamping``);
    * the leaks ``-sigma a_hat`` in (21) (``BoundLeak``, the paper's (28)) and, inside the
      noise band, of the weights towards ``theta0`` (``WeightLeak``);
    * (20), (21) frozen and relaxed while the actuators saturate (``SaturationFreeze``);
    * a warning when the loop of ``s`` oscillates and grows (``LoopWatch``; the law unchanged).

    With them the errors are uniformly ultimately bounded (in a set that shrinks with ``dt``
    and the noise) instead of converging to zero.

    Args:
        robot: the arm.
        dt: control period [s].
        loop: the delays of the loop it runs in (:class:`~rfel_pin.loop.Loop`; default
            undeclared, sized for ``Loop.assumed(dt)``: see :class:`~rfel_pin.controllers.
            Controller`): the default gains and the layer cap are sized within its budget.
        parts: the deviations from Theorem 1 (a sequence of parts; ``()``: none); default
            :data:`~rfel_pin.controllers.parts.DEFAULT_PARTS`.  Each is copied.
        basis, theta0, Lambda, K_D, Gamma: see
            :class:`~rfel_pin.controllers.learning.SlotineLiController`.
        gamma: bound adaptation rate (21) [N m s/rad per s]; default ``2 tau_scale``.
        alpha: boundary-layer decay rate [1/s] (> 0); default 0.5.
        Phi0: initial boundary layer ``Phi(0)`` [N m rad/s] (> 0); default 1.
        a0: initial ``a_hat`` (3 values >= 0); default zeros.

    The gains are attributes: a gain assigned between steps takes effect at the next step,
    exactly as if the controller had been built with it.
    """

    name = "robust_fel"

    gamma = Gain("positive")
    alpha = Gain("positive")
    Phi0 = Gain("positive")
    #: The weight of the norm of ``s`` (I, or the WeightedNorm part's): an nv x nv SPD gain.
    P = Gain("matrix")

    def __init__(
        self,
        robot: Robot,
        *,
        dt: float,
        loop: Loop | None = None,
        parts: Iterable[Part] = DEFAULT_PARTS,
        basis: str | Basis | None = None,
        theta0: str | Any = "urdf",
        Lambda: Any = None,
        K_D: Any = None,
        Gamma: Any = None,
        gamma: float | None = None,
        alpha: float = 0.5,
        Phi0: float = 1.0,
        a0: Any = (0.0, 0.0, 0.0),
    ) -> None:
        super().__init__(
            robot, dt=dt, loop=loop, basis=basis, theta0=theta0, Lambda=Lambda, K_D=K_D,
            Gamma=Gamma,
        )  # fmt: skip
        self.parts = _copy_parts(parts)
        #: The theorem's gains the user left to their defaults.
        self.defaulted = frozenset(
            name for name, value in (("K_D", K_D), ("Gamma", Gamma), ("gamma", gamma))
            if value is None
        )  # fmt: skip
        self.gamma = 2.0 * self.scales.tau_scale if gamma is None else gamma
        self.alpha = alpha
        self.Phi0 = Phi0
        self.a0 = check.vector("a0", a0, 3)
        if (self.a0 < 0).any():
            raise InvalidInput(f"a0 must be >= 0 (bounding constants); got {self.a0}")
        self._hooks = {h: [p for p in self.parts if implements(p, h)] for h in HOOKS}
        norm = self._hooks["norm"]
        self.P = norm[-1].norm(self) if norm else np.eye(robot.nv)  # the norm's weight
        for part in self._hooks["build"]:
            part.build(self)
        self.reset()
        self._finish_init()

    def reset(self) -> None:
        self.a_hat = self.a0.copy()
        self.Phi = self.Phi0
        self.started = False  # the first step's start hooks have run
        for part in self._hooks["reset"]:
            part.reset(self)
        super().reset()

    def _derive(self) -> None:
        """The parts' derived values, once started, whenever a gain changes."""
        self._decay = math.exp(-self.alpha * self.dt)  # Phi's decay factor over dt
        if self.started:
            for part in self._hooks["derive"]:
                part.derive(self)

    def _start(self, q: FloatArray) -> None:
        """The first step: the parts that need ``M(q0)`` get it; then every derived value
        follows the gains they set, whatever their order."""
        M_start = self.robot.mass_matrix(q)  # (nv, nv) [kg m^2]
        for part in self._hooks["start"]:
            part.start(self, M_start)
        self.started = True
        self._derive()

    def update(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        a_d: FloatArray,
    ) -> Signals:
        """One period of the law (see the class docstring), the parts' hooks in place."""
        if not self.started:
            self._start(q)
        hooks = self._hooks
        q_c, v_c = q_d, v_d  # the desired point the measured state is compared with
        for part in hooks["reference"]:
            q_c, v_c = part.reference(self, q_d, v_d, a_d)
        # filtered error and reference signals, each (nv,): s [rad/s], v_r, a_r
        e, e_dot, s, v_r, a_r = self.reference_signals(q, v, q_c, v_c, a_d)
        band = 0.0  # the noise band of s [rad/s]
        for part in hooks["band"]:
            band = part.band(self, s)
        # the learned model: Y theta = M a_r + C(q, v) v_r + g (+ friction), Y is (nv, p)
        x = Point(q, v, v_r, a_r, q_d, v_d, a_d)
        if hooks["regressor"]:
            Y = hooks["regressor"][-1].regressor(self, x)
        else:
            Y = self.basis.slotine_li(q, v, v_r, a_r)
        K_D = self.K_D  # (nv, nv) [N m s/rad]
        for part in hooks["damping_gain"]:
            K_D = part.damping_gain(self, q_d)
        tau_pd = K_D @ s  # (nv,) [N m]
        share = 0.0
        for part in hooks["damping"]:
            tau_h, share = part.damping(self, e_dot, q_d, band)
            if tau_h is not None:
                tau_pd = tau_pd + tau_h
        tau_nn = Y @ self.theta_hat  # (nv,) [N m], the paper's W phi
        # (15) the bound estimate [N m]
        Y_rho = bound_regressor(math.sqrt(e @ e + e_dot @ e_dot))  # (3,), ebar = [e; edot]
        rho_hat = float(Y_rho @ self.a_hat)
        # (19) the robust term, in the norm ||s||_P (P = I: the paper's)
        P_s = self.P @ s  # (nv,)
        s_norm = math.sqrt(s @ P_s)
        Phi_eff = self.Phi
        for part in hooks["layer"]:
            Phi_eff = part.layer(Phi_eff, rho_hat, band)
        tau_r = robust_term(rho_hat, P_s, s_norm, Phi_eff)  # (nv,) [N m]
        # (10) the torque [N m]
        tau = tau_pd + tau_nn + tau_r
        for part in hooks["torque"]:
            part.torque(self, x, tau)
        if all(part.learns(self.saturated) for part in hooks["learns"]):
            # (20) theta_hat_dot = Gamma Y^T s, one Euler step
            theta = self.theta_hat + self.dt * _times(self.Gamma, Y.T @ s)
            for part in hooks["weights"]:
                theta = part.weights(self, theta, s_norm, band)
            self.theta_hat = theta
            # (21) a_hat_dot = gamma ||s|| Y_rho, one Euler step
            s_bound = s_norm
            for part in hooks["bound_error"]:
                s_bound = part.bound_error(s_bound, band)
            a_dot = self.gamma * s_bound * Y_rho  # (3,)
            for part in hooks["bound_rate"]:
                a_dot = part.bound_rate(a_dot, self.a_hat)
            self.a_hat = self.a_hat + self.dt * a_dot
        # the boundary layer: Phi_dot = -alpha Phi, exactly over dt
        self.Phi = self.Phi * self._decay
        for part in hooks["watch"]:
            part.watch(self, s)
        extras = {"band": band, "share": share, "s_norm": s_norm}
        return Signals(
            t, tau, tau_pd, tau_nn, tau_r, e, e_dot, s, rho_hat, Phi_eff,
            self.theta_hat, self.a_hat, extras,
        )  # fmt: skip

    def report_saturation(self, saturated: bool) -> None:
        """Tell the controller whether its last torque was clipped; the parts that handle
        saturation act on it (:class:`~rfel_pin.controllers.parts.SaturationFreeze`).  Without
        such a part Theorem 1 learns through the clipping."""
        self.saturated = bool(saturated)
        for part in self._hooks["saturation"]:
            part.saturation(self, self.saturated)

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

        with ``K_D`` this period's (the parts' ``damping_gain`` at ``q_d``).

        Args:
            M: true inertia at ``q``.
            theta_true: true parameters in this basis.
            a_true: true bounding constants (default zeros: the ideal case, ``eps = 0``).
        """
        e, _, s = self._filtered_error(q, v, q_d, v_d)
        a_t = np.zeros(3) if a_true is None else np.asarray(a_true, dtype=float)
        a_tilde = a_t - self.a_hat
        K_D = self.K_D  # (nv, nv): this period's, as the law uses it
        for part in self._hooks["damping_gain"]:
            K_D = part.damping_gain(self, q_d)
        return (
            0.5 * float(s @ M @ s)
            + float(e @ self.Lambda @ K_D @ e)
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
            a0=self.a0,
            theta0=self.theta0_name,
            parts=self.parts,
        )
        return g


def _times(Gamma: float | FloatArray, x: FloatArray) -> FloatArray:
    """``Gamma x`` for a scalar or matrix gain."""
    return Gamma * x if isinstance(Gamma, float) else Gamma @ x


def _copy_parts(parts: Iterable[Part]) -> tuple[Part, ...]:
    """Each part copied (a part keeps state over a run); a non-part is a typed error."""
    if isinstance(parts, Part):
        raise InvalidInput(f"parts must be a sequence of parts; got the single part {parts!r}")
    out = tuple(parts)
    for part in out:
        if not isinstance(part, Part):
            raise InvalidInput(
                f"parts must hold rfel_pin.controllers.parts.Part objects; got {part!r}"
            )
    return tuple(copy.deepcopy(part) for part in out)
