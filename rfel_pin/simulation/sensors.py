"""Joint sensors of a real arm: encoders, noise and measurement delay (a :class:`Sensor`).

What a host reads from a robot's driver is not the state of the arm:

* **encoder quantization**: an encoder of ``N`` counts per revolution reports ``q`` rounded to
  the step ``2 pi / N`` [rad] (its error is uniform, of standard deviation
  ``2 pi / (N sqrt 12)``); a 16-bit encoder (``N = 2^16``) has a step of 9.6e-5 rad;
* **position and velocity noise**: seeded Gaussian noise of standard deviations
  ``position_noise`` [rad] and ``velocity_noise`` [rad/s], new at every control period;
* **velocity**: with ``driver_velocity=True`` the driver gives a velocity (the arm's ``v`` plus
  noise; Franka's ``dq`` is such a signal), otherwise the sensor gives positions only and the
  estimator (:mod:`~rfel_pin.simulation.estimators`) makes the velocity;
* **measurement delay**: the host gets the sample taken ``delay`` control periods ago
  (0: the sample of this period).

The protocol is :class:`~rfel_pin.simulation.devices.Sensor` (``measure``, ``reset``); a
user's own loop calls ``measure`` once per control period, in time order.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from .. import _validation as check
from .._validation import FloatArray
from ..exceptions import InvalidInput


def encoder_step(counts_per_revolution: float | None) -> float:
    """The quantization step [rad] of an encoder of ``counts_per_revolution`` counts (0 for
    ``None``: no quantization)."""
    if counts_per_revolution is None:
        return 0.0
    counts = check.positive("counts_per_revolution", counts_per_revolution)
    return 2.0 * math.pi / counts


def delay_periods(name: str, value: object) -> int:
    """``value`` as a whole number of control periods >= 0."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise InvalidInput(f"{name} must be a whole number of control periods >= 0; got {value!r}")
    return int(value)


class JointSensor:
    """Encoders with noise and delay (see the module docstring).

    Args:
        nv: number of joints (each with one coordinate: ``nq == nv``).
        counts_per_revolution: encoder resolution [counts/rev]; ``None``: exact positions.
        position_noise: standard deviation of the position noise [rad] (>= 0).
        velocity_noise: standard deviation of the driver's velocity noise [rad/s] (>= 0).
        driver_velocity: whether the driver gives a velocity (else ``measure`` returns
            ``v_m = None``).
        delay: measurement delay [control periods] (>= 0).
        seed: seed of the noise.

    Raises:
        InvalidInput: a negative noise, a non-positive resolution, a delay that is not a whole
            number >= 0, or velocity noise without a driver velocity.
    """

    def __init__(
        self,
        nv: int,
        *,
        counts_per_revolution: float | None = None,
        position_noise: float = 0.0,
        velocity_noise: float = 0.0,
        driver_velocity: bool = False,
        delay: int = 0,
        seed: int = 0,
    ) -> None:
        self.nv = int(nv)
        self.step = encoder_step(counts_per_revolution)  # [rad]
        self.counts_per_revolution = counts_per_revolution
        self.position_noise = check.positive("position_noise", position_noise, allow_zero=True)
        self.velocity_noise = check.positive("velocity_noise", velocity_noise, allow_zero=True)
        self.driver_velocity = bool(driver_velocity)
        if self.velocity_noise and not self.driver_velocity:
            raise InvalidInput(
                "velocity_noise needs driver_velocity=True (a sensor that gives positions only "
                "has no velocity to add noise to)"
            )
        self.delay = delay_periods("delay", delay)
        self.seed = int(seed)
        self.reset()

    def reset(self) -> None:
        """Empty the delay line and restart the noise from the seed."""
        self._rng = np.random.default_rng(self.seed)
        self._line: deque[tuple[FloatArray, FloatArray | None]] = deque()

    def measure(
        self, t: float, q: FloatArray, v: FloatArray
    ) -> tuple[FloatArray, FloatArray | None]:
        """``(q_m, v_m)`` the host reads at ``t`` [s]: the sample of ``delay`` periods ago
        (the first sample while the line fills); ``v_m`` is ``None`` without a driver velocity.
        """
        q_m = np.array(q, dtype=float)
        if self.position_noise:
            q_m += self.position_noise * self._rng.standard_normal(self.nv)
        if self.step:
            q_m = np.round(q_m / self.step) * self.step  # the encoder's count times its step
        v_m: FloatArray | None = None
        if self.driver_velocity:
            v_m = np.array(v, dtype=float)
            if self.velocity_noise:
                v_m += self.velocity_noise * self._rng.standard_normal(self.nv)
        line = self._line
        line.append((q_m, v_m))
        if len(line) > self.delay + 1:
            line.popleft()
        return line[0]

    def loop_delay(self, dt: float) -> float:
        """The measurement delay [s] of a loop of period ``dt`` [s]: ``delay dt``."""
        return self.delay * dt

    @property
    def position_std(self) -> float:
        """Standard deviation of the position error [rad]: noise and quantization together."""
        return math.sqrt(self.position_noise**2 + self.step**2 / 12.0)

    def __repr__(self) -> str:
        return (
            f"JointSensor(nv={self.nv}, counts_per_revolution={self.counts_per_revolution}, "
            f"position_noise={self.position_noise:g}, velocity_noise={self.velocity_noise:g}, "
            f"driver_velocity={self.driver_velocity}, delay={self.delay}, seed={self.seed})"
        )
