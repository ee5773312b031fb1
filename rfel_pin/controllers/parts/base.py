"""The contract of a part: a named deviation from Theorem 1 that changes the law through hooks.

:class:`~rfel_pin.controllers.RobustFEL` computes Theorem 1 as the paper states it; each part
changes one place of that law, and only through the hooks below, in the law's order (the
numbers are the paper's equations)::

    build(ctrl)                       at construction: defaults of the theorem's gains
    reset(ctrl)                       ctrl.reset(): forget the state kept over a run
    start(ctrl, M_start)              at the first step, M_start = M(q0) [kg m^2] (nv, nv)
    derive(ctrl)                      when a gain changes (after the first step)
    reference(ctrl, q_d, v_d, a_d)    the desired point (10)'s errors compare the state with
    norm(ctrl) -> P                   the weight of the norm of s in (19), (21): ||s||_P
    band(ctrl, s) -> float            the noise band of s [rad/s] (0 without such a part)
    regressor(ctrl, x) -> Y           where (20)'s Y is evaluated (default Y_SL(q, v, v_r, a_r))
    damping_gain(ctrl, q_d) -> K_D    the gain of this period's K_D s in (10) (default ctrl.K_D)
    damping(ctrl, e_dot, q_d, band)   a torque added to K_D s [N m], and its share
    layer(Phi, rho_hat, band)         the layer (19) is evaluated in, at least Phi
    torque(ctrl, x, tau)              sees the measured state and the period's torque (10)
    bound_error(s_norm, band)         the ||s|| that drives (21)
    bound_rate(a_dot, a_hat)          (21)'s rate, changed
    weights(ctrl, theta, s_norm, band) the weights after (20)'s Euler step
    learns(saturated) -> bool         whether (20), (21) integrate this period
    watch(ctrl, s)                    sees the period's s (a monitor: changes nothing)
    saturation(ctrl, saturated)       told after every period whether the torque was clipped

A part implements the hooks it needs; the controller calls only those.  A part keeps its own
state (a noise level, a derived cap); the controller copies the parts it is given, so one
part object can configure many controllers.  Each part's docstring says which equation it
changes, what that costs the proof, and how to switch it off (leave it out of ``parts``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple

from ..._validation import FloatArray

if TYPE_CHECKING:
    from ..robust import RobustFEL

#: The hooks of :class:`Part`, in the order the law calls them.
HOOKS = (
    "build",
    "reset",
    "start",
    "derive",
    "reference",
    "norm",
    "band",
    "regressor",
    "damping_gain",
    "damping",
    "layer",
    "torque",
    "bound_error",
    "bound_rate",
    "weights",
    "learns",
    "watch",
    "saturation",
)


class Point(NamedTuple):
    """Where a regressor can be evaluated: the measured state and the desired point, with the
    reference velocity and acceleration, each ``(nv,)`` (``q``, ``q_d``: ``(nq,)``)."""

    q: FloatArray
    v: FloatArray
    v_r: FloatArray
    a_r: FloatArray
    q_d: FloatArray
    v_d: FloatArray
    a_d: FloatArray


class Part:
    """Base class of the parts (see the module docstring); every hook here is the identity."""

    def build(self, ctrl: RobustFEL) -> None:
        """Set defaults of the controller's gains at construction."""

    def start(self, ctrl: RobustFEL, M_start: FloatArray) -> None:
        """The first step's inertia ``M(q0)`` is known."""

    def derive(self, ctrl: RobustFEL) -> None:
        """A gain of ``ctrl`` changed (after the first step): re-derive what depends on it."""

    def reset(self, ctrl: RobustFEL) -> None:
        """Forget the state kept over a run (called by ``ctrl.reset()``)."""

    def reference(
        self, ctrl: RobustFEL, q_d: FloatArray, v_d: FloatArray, a_d: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """The desired position and velocity that the errors of (10) compare the measured
        state with (the desired point itself by default)."""
        raise NotImplementedError

    def norm(self, ctrl: RobustFEL) -> FloatArray:
        """The weight ``P`` (nv, nv) of the norm of ``s``."""
        raise NotImplementedError

    def band(self, ctrl: RobustFEL, s: FloatArray) -> float:
        """The noise band of ``s`` this period [rad/s]."""
        raise NotImplementedError

    def regressor(self, ctrl: RobustFEL, x: Point) -> FloatArray:
        """The regressor ``Y`` (nv, p) of (20) and of ``tau_nn = Y theta_hat``."""
        raise NotImplementedError

    def damping_gain(self, ctrl: RobustFEL, q_d: FloatArray) -> FloatArray:
        """The gain ``K_D`` [N m s/rad] (nv, nv) of this period's ``K_D s`` in (10), at the
        desired pose ``q_d``."""
        raise NotImplementedError

    def damping(
        self, ctrl: RobustFEL, e_dot: FloatArray, q_d: FloatArray, band: float
    ) -> tuple[FloatArray | None, float]:
        """A torque [N m] (nv,) added to ``K_D s`` (``None``: nothing), and its share."""
        raise NotImplementedError

    def layer(self, Phi: float, rho_hat: float, band: float) -> float:
        """The boundary layer (19) is evaluated in, given the layer so far."""
        return Phi

    def torque(self, ctrl: RobustFEL, x: Point, tau: FloatArray) -> None:
        """Sees the period's measured state and reference (``x``) and its torque ``tau``
        [N m] (nv,) of (10), before the learning laws integrate."""

    def bound_error(self, s_norm: float, band: float) -> float:
        """The size of ``s`` that drives the bound law (21)."""
        return s_norm

    def bound_rate(self, a_dot: FloatArray, a_hat: FloatArray) -> FloatArray:
        """The rate of ``a_hat`` (21), changed."""
        return a_dot

    def weights(self, ctrl: RobustFEL, theta: FloatArray, s_norm: float, band: float) -> FloatArray:
        """The weights after (20)'s Euler step, changed."""
        return theta

    def learns(self, saturated: bool) -> bool:
        """Whether the learning laws integrate this period."""
        return True

    def watch(self, ctrl: RobustFEL, s: FloatArray) -> None:
        """Sees the period's filtered error ``s`` (a monitor: changes nothing)."""

    def saturation(self, ctrl: RobustFEL, saturated: bool) -> None:
        """The torque of the last period was (or was not) clipped by the actuators."""

    def options(self) -> dict[str, Any]:
        """The part's settings, for ``repr``."""
        return {}

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={_short(v)}" for k, v in self.options().items())
        return f"{type(self).__name__}({args})"


def implements(part: Part, hook: str) -> bool:
    """Whether ``part`` overrides the hook ``hook`` of :class:`Part`."""
    return getattr(type(part), hook) is not getattr(Part, hook)


def _short(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, float) else repr(value)
