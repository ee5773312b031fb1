"""The user's control loop, and the one bandwidth budget every default gain is sized within.

A controller runs in a sampled loop of period ``dt``: the state it is given is older than the
arm's, and the torque it returns is held over a period and may reach the motors later still.
:class:`Loop` states those delays in seconds; the period comes from the controller's ``dt``.
The derivation is docs/math.md §10; in short, per mode of the filtered error ``s`` under a
gain of bandwidth ``k`` [1/s] the loop is::

    s_{j+1} = s_j - a s_{j-delta},     a = k dt,     delta = (dead time without the hold) / dt

whose characteristic equation ``z^(delta+1) - z^delta + a = 0`` has its roots inside the unit
circle iff ``a < 2 sin(pi / (2 (2 delta + 1)))`` (exact for a whole ``delta``;
:func:`stability_limit`).  On the unit circle the loop's gain is ``a / (2 sin(w / 2))`` and
its phase ``-(pi / 2 + w (delta + 1/2))``, so the gain ``a`` that leaves the phase margin
``phi`` at the crossover is ``a = 2 sin((pi / 2 - phi) / (2 delta + 1))``
(:func:`margin_gain`).  :meth:`Loop.bandwidth` is that gain over ``dt`` with
``phi = PHASE_MARGIN``: the largest bandwidth of the whole feedback on ``s`` (``K_D`` and the
robust layer's gain together) the loop supports with that margin.  :func:`loop_bandwidths`
divides it among the gains.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from .exceptions import InvalidInput

__all__ = [
    "ASSUMED_FILTER_HZ",
    "ASSUMED_TORQUE_PERIODS",
    "DAMPING_MARGIN",
    "PHASE_MARGIN",
    "Loop",
    "LoopBandwidths",
    "loop_bandwidths",
    "margin_gain",
    "phase_margin",
    "stability_limit",
]

#: Phase margin [rad] the budget leaves on the loop of ``s`` (45 degrees): the classical least
#: margin of a well-damped feedback loop; on the loop without delay it is the share
#: ``k dt = 2 sin(pi / 4) = 1.41`` of the period (docs/math.md §10).
PHASE_MARGIN = math.pi / 4

#: Torque delay [control periods] of :meth:`Loop.assumed`, the loop taken when none is given.
ASSUMED_TORQUE_PERIODS = 2

#: Cutoff [Hz] of the first-order velocity filter whose lag :meth:`Loop.assumed` takes.
ASSUMED_FILTER_HZ = 50.0

#: Phase margin [rad] ``K_D`` alone keeps (60 degrees): the damping is on at every step, the
#: layer's gain only inside the layer; on the loop without delay it is the share
#: ``2 sin(pi / 6) = 1``, the sampled loop's edge of overshoot (docs/math.md §10).
DAMPING_MARGIN = math.pi / 3

#: The exact-sensor defaults' bandwidth caps [1/s] (docs/math.md §10): ``kappa <= min(60,
#: 0.15 / dt)`` and ``lambda <= min(40, 0.1 / dt)``, which a loop's budget lowers, never raises.
KAPPA_CAP = 60.0
LAMBDA_CAP = 40.0


def stability_limit(delta: float) -> float:
    """``2 sin(pi / (2 (2 delta + 1)))``: the share ``a = k dt`` at which the loop
    ``s_{j+1} = s_j - a s_{j-delta}`` (``delta`` [periods] >= 0) reaches the unit circle
    (exact for a whole ``delta``: the roots of ``z^(delta+1) - z^delta + a``)."""
    return margin_gain(delta, 0.0)


def margin_gain(delta: float, margin: float) -> float:
    """The share ``a = k dt`` of the loop ``s_{j+1} = s_j - a s_{j-delta}`` whose phase margin
    is ``margin`` [rad]: ``2 sin((pi / 2 - margin) / (2 delta + 1))`` (module docstring)."""
    if not (math.isfinite(delta) and delta >= 0.0):
        raise InvalidInput(f"delta must be a finite number of periods >= 0; got {delta!r}")
    if not (0.0 <= margin < math.pi / 2):
        raise InvalidInput(f"margin must be in [0, pi/2) rad; got {margin!r}")
    return 2.0 * math.sin((0.5 * math.pi - margin) / (2.0 * delta + 1.0))


def phase_margin(a: float, delta: float) -> float:
    """Phase margin [rad] of the loop ``s_{j+1} = s_j - a s_{j-delta}`` (``0 < a <= 2``):
    ``pi / 2 - w_c (delta + 1/2)`` at the crossover ``w_c = 2 arcsin(a / 2)`` [rad/period]."""
    if not 0.0 < a <= 2.0:
        raise InvalidInput(f"a must be in (0, 2]; got {a!r}")
    return 0.5 * math.pi - 2.0 * math.asin(0.5 * a) * (delta + 0.5)


@dataclass(frozen=True)
class Loop:
    """The delays of a control loop [s], all >= 0 and finite.

    Attributes:
        torque_delay: from the controller's answer to the start of the period the motors
            apply it (a host answering the state of period ``k`` for period ``k + 1``: ``dt``).
        measurement_delay: from the sample of the state to the controller's step.
        velocity_lag: the velocity estimate's lag behind the true velocity at low frequency
            (a backward difference through a first-order low-pass at ``f_c``: about
            ``1 / (2 pi f_c)``; ``FilteredDifference.velocity_lag``).

    Raises:
        InvalidInput: a value that is not a finite number >= 0.
    """

    torque_delay: float = 0.0
    measurement_delay: float = 0.0
    velocity_lag: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise InvalidInput(f"Loop {f.name} must be a number of seconds; got {value!r}")
            if not (math.isfinite(value) and value >= 0.0):
                raise InvalidInput(f"Loop {f.name} must be finite and >= 0 [s]; got {value!r}")
            object.__setattr__(self, f.name, float(value))

    @classmethod
    def exact(cls) -> Loop:
        """No delay and no lag: exact sensors and an ideal actuator (only the hold's ``dt/2``)."""
        return cls()

    @classmethod
    def assumed(cls, dt: float) -> Loop:
        """The loop taken when a user declares none: ``ASSUMED_TORQUE_PERIODS`` periods of
        torque delay and the lag ``1 / (2 pi ASSUMED_FILTER_HZ)`` of a first-order velocity
        filter (docs/math.md §10)."""
        dt = _period(dt)
        return cls(
            torque_delay=ASSUMED_TORQUE_PERIODS * dt,
            velocity_lag=1.0 / (2.0 * math.pi * ASSUMED_FILTER_HZ),
        )

    @property
    def delay(self) -> float:
        """The loop's delays and lag added [s] (the sampling's hold not included)."""
        return self.torque_delay + self.measurement_delay + self.velocity_lag

    def delay_periods(self, dt: float) -> float:
        """:attr:`delay` in control periods: ``delta`` of the module docstring."""
        return self.delay / _period(dt)

    def dead_time(self, dt: float) -> float:
        """Effective dead time [s]: :attr:`delay` plus the zero-order hold's ``dt / 2`` (the
        torque computed at ``t_k`` is held over ``[t_k, t_k + dt)``)."""
        return self.delay + 0.5 * _period(dt)

    def limit(self, dt: float) -> float:
        """Bandwidth [1/s] at which the loop of ``s`` is marginally stable:
        :func:`stability_limit` of :meth:`delay_periods`, over ``dt``."""
        return stability_limit(self.delay_periods(dt)) / _period(dt)

    def bandwidth(self, dt: float) -> float:
        """The budget [1/s]: the largest bandwidth of the whole feedback on ``s`` with phase
        margin :data:`PHASE_MARGIN`, ``(2 / dt) sin((pi/2 - PHASE_MARGIN) / (2 delta + 1))``.
        As ``dt -> 0`` it tends to ``(pi/2 - PHASE_MARGIN) / dead_time``."""
        return margin_gain(self.delay_periods(dt), PHASE_MARGIN) / _period(dt)

    def is_exact(self) -> bool:
        """Whether every delay is zero."""
        return self.delay == 0.0


@dataclass(frozen=True)
class LoopBandwidths:
    """The budget of a loop divided among the default gains (docs/math.md §10) [1/s].

    Attributes:
        budget: :meth:`Loop.bandwidth`, the whole feedback on ``s``.
        damping: the fastest mode of ``M^-1 K_D`` (and of PD's ``M^-1 K_v``) at most this:
            the bandwidth with phase margin :data:`DAMPING_MARGIN`.
        kappa: the diagonal ``K_D = kappa diag(m)``'s bandwidth before a coupled ``M`` lowers
            it to keep :attr:`damping`; PD's ``K_v`` (``(kappa/2)^2`` for ``K_p``) and computed
            torque's ``K_v``.
        lam: ``Lambda``'s bandwidth.
        adaptation: the adaptation loop's frequency, ``kappa / 3`` (``Gamma``).
        layer_limit: the robust layer's gain alone at most this (the switch's excursion over
            the dead time and one period within half the layer).
    """

    budget: float
    damping: float
    kappa: float
    lam: float
    adaptation: float
    layer_limit: float

    def layer(self, kd_bandwidth: float) -> float:
        """The robust layer's largest bandwidth [1/s], ``k lambda_max(P^1/2 M^-1 P^1/2)`` with
        ``k = rho_hat^2 / Phi``, next to a ``K_D`` whose fastest mode ``lambda_max(M^-1 K_D)``
        is ``kd_bandwidth`` [1/s]: what the budget leaves, ``budget - kd_bandwidth``, at most
        :attr:`layer_limit`, and at least a tenth of ``min(layer_limit, budget)``."""
        rest = self.budget - kd_bandwidth
        return min(self.layer_limit, max(rest, 0.1 * min(self.layer_limit, self.budget)))

    def layer_cap(self, inverse_inertia: float, kd_bandwidth: float) -> float:
        """The sampled cap on the boundary layer [1/(N m)]: ``Phi_eff >= rho_hat^2 cap`` keeps
        the layer's gain ``k = rho_hat^2 / Phi_eff`` within :meth:`layer`, ``cap =
        inverse_inertia / layer(kd_bandwidth)`` with ``inverse_inertia = lambda_max(P^1/2
        M(q0)^-1 P^1/2)`` [1/(kg m^2)] and ``kd_bandwidth = lambda_max(M(q0)^-1 K_D)`` [1/s]."""
        return inverse_inertia / self.layer(kd_bandwidth)


def loop_bandwidths(loop: Loop, dt: float) -> LoopBandwidths:
    """The budget of ``loop`` at period ``dt`` [s] divided among the gains (docs/math.md §10).

    * ``damping``: :func:`margin_gain` at :data:`DAMPING_MARGIN`, over ``dt``;
    * ``kappa = min(60, 0.15 / dt, damping)``;
    * ``lam = min(40, 0.1 / dt, 2 kappa / 3)``;
    * ``adaptation = kappa / 3``;
    * ``layer_limit = 1 / (2 (delay + dt))``.

    On :meth:`Loop.exact` at 1 kHz: budget 1414, damping 1000, kappa 60, lam 40, adaptation
    20 and layer limit 500 /s.
    """
    dt = _period(dt)
    budget = loop.bandwidth(dt)
    damping = margin_gain(loop.delay_periods(dt), DAMPING_MARGIN) / dt
    kappa = min(KAPPA_CAP, 0.15 / dt, damping)
    lam = min(LAMBDA_CAP, 0.1 / dt, 2.0 * kappa / 3.0)
    return LoopBandwidths(
        budget=budget,
        damping=damping,
        kappa=kappa,
        lam=lam,
        adaptation=kappa / 3.0,
        layer_limit=0.5 / (loop.delay + dt),
    )


def _period(dt: object) -> float:
    if isinstance(dt, bool) or not isinstance(dt, (int, float)):
        raise InvalidInput(f"dt must be a number of seconds > 0; got {dt!r}")
    if not (math.isfinite(dt) and dt > 0.0):
        raise InvalidInput(f"dt must be finite and > 0 [s]; got {dt!r}")
    return float(dt)
