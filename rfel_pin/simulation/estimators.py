"""Velocity estimators a user also runs on hardware (an :class:`Estimator`).

Both take the measured positions once per control period and return ``(q_hat, v_hat)``; both
are plain numpy, with no simulation in them, so the same object runs inside
:func:`~rfel_pin.simulation.simulate` and in a user's own loop around
:meth:`~rfel_pin.Controller.step`::

    est = KalmanVelocity(robot.nv, dt=1e-3, position_std=2.8e-5)  # 16-bit encoders
    while running:
        q_m = read_encoders()                  # [rad]
        q_hat, v_hat = est.update(t, q_m, None)
        tau = controller.step(t, q_hat, v_hat, q_d, v_d, a_d)

* :class:`FilteredDifference`: backward difference through a first-order low-pass, the usual
  choice (libfranka's examples filter ``dq`` this way); its velocity lags by about
  ``1 / (2 pi f_c)``.
* :class:`KalmanVelocity`: the steady-state Kalman filter of a constant-acceleration model per
  joint (an alpha-beta-gamma filter); for the same noise its velocity has no lag on motions of
  constant acceleration, and it may predict ``lead`` periods ahead to cancel a known delay.

Each states its delay in :meth:`velocity_delay` (a number a test checks against a simulated
sine), so a user can weigh noise against lag.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validation as check
from .._validation import FloatArray
from ..exceptions import InvalidInput
from .sensors import delay_periods


def _frequency_delay(h: complex, f: float) -> float:
    """Phase delay [s] of a response ``h`` (relative to the true velocity) at ``f`` [Hz]."""
    return -math.atan2(h.imag, h.real) / (2.0 * math.pi * f)


class FilteredDifference:
    """Velocity by backward difference through a first-order low-pass.

    Per control period ``k``::

        v_raw = (q_m[k] - q_m[k-1]) / dt                     # [rad/s]
        v_hat = v_hat + beta (v_raw - v_hat),   beta = 1 - exp(-2 pi f_c dt)

    and ``q_hat = q_m``.  With ``velocity="driver"`` the driver's velocity ``v_m`` is filtered
    instead of ``v_raw`` (what libfranka's examples do with ``dq``).  The first call returns
    ``v_hat = 0`` (the arm is taken to start at rest) or the driver's ``v_m``.

    **Delay.**  Well below ``f_c`` the velocity lags the true one by ``dt / 2 + (1 - beta) dt /
    beta`` (the difference, then the low-pass), about ``1 / (2 pi f_c)``: 1.64 ms at 100 Hz and
    1 kHz.  At any frequency: :meth:`velocity_delay`.  Its noise: a position error
    of standard deviation ``sigma`` gives a velocity noise of about ``sigma sqrt(2 beta / (2 -
    beta)) / dt`` (0.22 rad/s per mrad at 100 Hz and 1 kHz).

    Args:
        nv: number of joints.
        dt: control period [s] (> 0).
        cutoff: low-pass cutoff ``f_c`` [Hz] (> 0); ``math.inf`` for the raw difference.
        velocity: ``"difference"`` (default) or ``"driver"``.
    """

    def __init__(
        self, nv: int, *, dt: float, cutoff: float = 100.0, velocity: str = "difference"
    ) -> None:
        self.nv = int(nv)
        self.dt = check.positive("dt", dt)
        self.cutoff = check.positive("cutoff", cutoff)
        if velocity not in ("difference", "driver"):
            raise InvalidInput(f"velocity must be 'difference' or 'driver'; got {velocity!r}")
        self.velocity = velocity
        self.beta = 1.0 - math.exp(-2.0 * math.pi * self.cutoff * self.dt)
        self.reset()

    def reset(self) -> None:
        """Forget the last position and the filter state."""
        self._q_prev: FloatArray | None = None
        self._v = np.zeros(self.nv)

    def update(
        self, t: float, q_m: FloatArray, v_m: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """``(q_hat, v_hat)`` after the measurement ``q_m`` [rad] (and ``v_m`` [rad/s])."""
        q = np.array(q_m, dtype=float)
        if self.velocity == "driver":
            if v_m is None:
                raise InvalidInput(
                    "FilteredDifference(velocity='driver') needs a sensor that gives a velocity "
                    "(driver_velocity=True); use velocity='difference' for positions only"
                )
            raw = np.asarray(v_m, dtype=float)
            if self._q_prev is None:
                self._v = raw.copy()
        elif self._q_prev is None:
            raw = self._v  # at rest: 0
        else:
            raw = (q - self._q_prev) / self.dt
        self._q_prev = q
        self._v = self._v + self.beta * (raw - self._v)
        return q, self._v.copy()

    def velocity_lag(self) -> float:
        """Low-frequency lag [s] of ``v_hat``: ``dt / 2 + (1 - beta) dt / beta`` for the
        difference (``(1 - beta) dt / beta``, the filter alone, with ``velocity="driver"``),
        the limit of :meth:`velocity_delay` as ``f -> 0``; the phase delay of the first-order
        filter is largest there, so it is the lag :meth:`loop_delay` states."""
        hold = 0.5 * self.dt if self.velocity == "difference" else 0.0
        return hold + (1.0 - self.beta) * self.dt / self.beta

    def loop_delay(self, dt: float) -> float:
        """The lag [s] this estimator adds to a control loop (:class:`~rfel_pin.loop.Loop`'s
        ``velocity_lag``): :meth:`velocity_lag`."""
        return self.velocity_lag()

    def velocity_delay(self, f: float) -> float:
        """Phase delay [s] of ``v_hat`` behind the true velocity of a sine at ``f`` [Hz]
        sampled every ``dt`` (from the transfer function of the difference and the filter)."""
        z = complex(math.cos(2 * math.pi * f * self.dt), math.sin(2 * math.pi * f * self.dt))
        s = complex(0.0, 2 * math.pi * f)
        diff = (1 - 1 / z) / self.dt if self.velocity == "difference" else s
        h = diff * self.beta / (1 - (1 - self.beta) / z)
        return _frequency_delay(h / s, f)

    def __repr__(self) -> str:
        return (
            f"FilteredDifference(nv={self.nv}, dt={self.dt:g}, cutoff={self.cutoff:g}, "
            f"velocity={self.velocity!r})"
        )


class KalmanVelocity:
    """Steady-state Kalman filter of a constant-acceleration model, per joint.

    State ``x = [q, v, a]`` of each joint, driven by white jerk of spectral density
    ``jerk^2`` [rad^2/s^5], measured through ``q_m = q + n`` with ``n`` of standard deviation
    ``position_std`` [rad] (a 16-bit encoder's quantization: ``2 pi / 2^16 / sqrt 12`` =
    2.8e-5 rad)::

        F = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, 1]]           # one period of motion
        x_pred = F x;   x = x_pred + K (q_m - x_pred[0])       # K: steady-state gain

    ``K = [alpha, beta / dt, gamma / (2 dt^2)]`` comes from the discrete Riccati equation
    (iterated to convergence at construction), so a step costs two small products.  Returns
    ``q_hat = x[0]`` and ``v_hat = x[1]``, or with ``lead = m`` the prediction ``F^m x``: a
    measurement ``delay`` of ``m`` periods is then compensated (exactly on motions of constant
    acceleration).

    **Delay.**  The filter is of type 3: on a motion of constant acceleration its estimates
    converge with no error, so its velocity has no lag at low frequency (the lag grows as
    ``f^2`` from zero, where the filtered difference starts at ``1 / (2 pi f_c)``).  Exactly:
    :meth:`velocity_delay`.  ``jerk`` sets the trade-off: larger follows quicker changes of
    the acceleration (a torque step), smaller filters more noise.  On 16-bit encoder readings
    of a 0.5 Hz sine at 1 kHz, the default's velocity error is 3x smaller than the 100 Hz
    filtered difference's (tests/test_sensing.py).

    Args:
        nv: number of joints.
        dt: control period [s] (> 0).
        position_std: standard deviation of the position measurement [rad] (> 0).
        jerk: process-noise scale [rad/s^(5/2)] (> 0); default 30.
        lead: periods to predict ahead (>= 0; the measurement delay to cancel).
    """

    def __init__(
        self,
        nv: int,
        *,
        dt: float,
        position_std: float = 2.8e-5,
        jerk: float = 30.0,
        lead: int = 0,
    ) -> None:
        self.nv = int(nv)
        self.dt = check.positive("dt", dt)
        self.position_std = check.positive("position_std", position_std)
        self.jerk = check.positive("jerk", jerk)
        self.lead = delay_periods("lead", lead)
        h = self.dt
        self.F = np.array([[1.0, h, 0.5 * h * h], [0.0, 1.0, h], [0.0, 0.0, 1.0]])
        self.K = self._steady_gain()
        self._out = np.linalg.matrix_power(self.F, self.lead)[:2]  # rows q and v of F^lead
        self.reset()

    def _steady_gain(self) -> FloatArray:
        """Steady-state Kalman gain ``(3,)`` of the constant-acceleration model."""
        h, F = self.dt, self.F
        Q = self.jerk**2 * np.array(  # white jerk integrated over one period
            [
                [h**5 / 20, h**4 / 8, h**3 / 6],
                [h**4 / 8, h**3 / 3, h**2 / 2],
                [h**3 / 6, h**2 / 2, h],
            ]
        )
        R = self.position_std**2
        P = np.diag([R, R / h**2, R / h**4])
        K = np.zeros(3)
        for _ in range(100000):
            Pp = F @ P @ F.T + Q
            K_new = Pp[:, 0] / (Pp[0, 0] + R)
            P = Pp - np.outer(K_new, Pp[0, :])
            if np.allclose(K_new, K, rtol=1e-12, atol=0.0):
                return K_new
            K = K_new
        return K  # pragma: no cover - the Riccati iteration converges for any R, Q > 0

    def reset(self) -> None:
        """Forget the state (the next measurement starts it, at rest)."""
        self._x: FloatArray | None = None

    def update(
        self, t: float, q_m: FloatArray, v_m: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """``(q_hat, v_hat)`` after the measurement ``q_m`` [rad] (``v_m`` is not used)."""
        q = np.asarray(q_m, dtype=float)
        if self._x is None:
            self._x = np.zeros((3, self.nv))
            self._x[0] = q
        else:
            x = self.F @ self._x  # predict, (3, nv)
            x += np.outer(self.K, q - x[0])  # correct
            self._x = x
        out = self._out @ self._x
        return out[0].copy(), out[1].copy()

    def loop_delay(self, dt: float) -> float:
        """The lag [s] this estimator adds to a control loop (:class:`~rfel_pin.loop.Loop`'s
        ``velocity_lag``): the largest :meth:`velocity_delay` (at least 0) over 64
        frequencies from 0.1 Hz to ``sqrt 2 / (pi dt)``, the crossover of a loop without
        delay at its budget (:meth:`~rfel_pin.loop.Loop.bandwidth`); its phase delay grows
        with the frequency, and no loop's crossover lies above that one."""
        top = math.sqrt(2.0) / (math.pi * self.dt)
        freqs = np.geomspace(0.1, top, 64)
        return max(0.0, max(self.velocity_delay(float(f)) for f in freqs))

    def velocity_delay(self, f: float) -> float:
        """Phase delay [s] of ``v_hat`` behind the true velocity of a sine at ``f`` [Hz]
        sampled every ``dt`` (from the filter's transfer function; negative: a lead)."""
        z = complex(math.cos(2 * math.pi * f * self.dt), math.sin(2 * math.pi * f * self.dt))
        s = complex(0.0, 2 * math.pi * f)
        # x_k = A x_{k-1} + K q_k with A = (I - K H) F; for q_k = z^k, x_k = (I - A / z)^-1 K z^k
        A = (np.eye(3) - np.outer(self.K, [1.0, 0.0, 0.0])) @ self.F
        x = np.linalg.solve(np.eye(3) - A / z, self.K.astype(complex))  # per unit q_k = z^k
        v = (self._out[1] @ x) if self.lead else x[1]
        return _frequency_delay(complex(v) / s, f)

    def __repr__(self) -> str:
        return (
            f"KalmanVelocity(nv={self.nv}, dt={self.dt:g}, position_std={self.position_std:g}, "
            f"jerk={self.jerk:g}, lead={self.lead})"
        )
