"""Torque actuators of a real arm: delay, jitter, lag, deadband and ripple (an :class:`Actuator`).

The torque a drive applies is not the one commanded.  Per control period ``k``, in order:

1. **torque delay**: the command of period ``k - delay`` is the one in effect (``delay`` in
   control periods; a host that answers the state of period ``k`` in time for period
   ``k + 1``, as Franka's FCI and UR's RTDE do, has ``delay = 1``);
2. **control-period jitter**: the command reaches the drive ``u_k`` seconds late, ``u_k``
   uniform in ``[0, jitter]`` (seeded): the drive holds the previous command for ``u_k`` and
   the new one for ``dt - u_k``; the engine, which holds one torque per period, gets their
   time average;
3. **first-order lag** of time constant ``lag`` [s] (the current loop, or libfranka's
   low-pass on commanded torques): ``y += (1 - exp(-dt / lag)) (u - y)``;
4. **deadband** ``b`` [N m] (static friction of the gear train, drive dead zone): torques
   with ``|tau| <= b`` give nothing, larger ones lose ``b`` (``tau - clip(tau, -b, b)``,
   continuous);
5. **torque ripple**: a seeded relative error ``tau (1 + ripple xi)``, ``xi`` standard
   normal, new at every period (cogging and current-sensing error).

The engine's torque limits are applied after this, by the engine.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from .. import _validation as check
from .._validation import FloatArray
from ..exceptions import InvalidInput
from .sensors import delay_periods


class TorqueActuator:
    """A drive with torque delay, jitter, lag, deadband and ripple (module docstring).

    Args:
        nv: number of joints.
        dt: control period [s] (> 0).
        delay: torque delay [control periods] (>= 0).
        jitter: largest lateness of a command within its period [s] (0 <= jitter <= dt).
        lag: time constant of the first-order lag [s] (>= 0; 0: none).
        deadband: deadband [N m] (>= 0), scalar or per joint.
        ripple: relative standard deviation of the torque ripple (>= 0).
        seed: seed of the jitter and the ripple.

    Raises:
        InvalidInput: a negative value, a delay that is not a whole number, a jitter beyond
            one period.
    """

    def __init__(
        self,
        nv: int,
        *,
        dt: float,
        delay: int = 0,
        jitter: float = 0.0,
        lag: float = 0.0,
        deadband: float | FloatArray = 0.0,
        ripple: float = 0.0,
        seed: int = 0,
    ) -> None:
        self.nv = int(nv)
        self.dt = check.positive("dt", dt)
        self.delay = delay_periods("torque delay", delay)
        self.jitter = check.positive("jitter", jitter, allow_zero=True)
        if self.jitter > self.dt:
            raise InvalidInput(
                f"jitter must be at most one control period ({self.dt:g} s); got {jitter!r} "
                f"(a command later than a period is a torque delay: use delay)"
            )
        self.lag = check.positive("lag", lag, allow_zero=True)
        band = np.broadcast_to(np.asarray(deadband, dtype=float), (self.nv,)).copy()
        if not np.isfinite(band).all() or (band < 0).any():
            raise InvalidInput(f"deadband must be finite and >= 0 on every joint; got {deadband!r}")
        self.deadband = band
        self.ripple = check.positive("ripple", ripple, allow_zero=True)
        self.seed = int(seed)
        self._keep = 1.0 - math.exp(-self.dt / self.lag) if self.lag else 1.0
        self.reset()

    def reset(self) -> None:
        """Empty the delay line, zero the lag state, restart the random draws."""
        self._rng = np.random.default_rng(self.seed)
        self._line: deque[FloatArray] = deque()
        self._held = np.zeros(self.nv)  # the command the drive held at the end of last period
        self._y = np.zeros(self.nv)  # the lag's output

    def loop_delay(self, dt: float) -> float:
        """The torque delay [s] this drive adds to a loop of period ``dt`` [s]: ``delay dt``
        plus ``jitter`` (the latest a command arrives within its period) plus ``lag`` (a
        first-order lag's phase ``atan(w lag)`` is at most that of a dead time ``lag``)."""
        return self.delay * dt + self.jitter + self.lag

    def apply(self, t: float, tau: FloatArray) -> FloatArray:
        """The torque [N m] applied over the period that starts at ``t`` [s] (zero before the
        first command has come through the delay line)."""
        line = self._line
        line.append(np.array(tau, dtype=float))
        # zero until the first command has come through the line
        u = line.popleft() if len(line) > self.delay else np.zeros(self.nv)
        if self.jitter:
            late = self.jitter * self._rng.random() / self.dt  # fraction of the period
            u_eff = late * self._held + (1.0 - late) * u
        else:
            u_eff = u
        self._held = u
        y = self._y
        y += self._keep * (u_eff - y)
        out = y - np.clip(y, -self.deadband, self.deadband) if self.deadband.any() else y.copy()
        if self.ripple:
            out *= 1.0 + self.ripple * self._rng.standard_normal(self.nv)
        return out

    def __repr__(self) -> str:
        return (
            f"TorqueActuator(nv={self.nv}, dt={self.dt:g}, delay={self.delay}, "
            f"jitter={self.jitter:g}, lag={self.lag:g}, deadband={self.deadband.max():g}, "
            f"ripple={self.ripple:g}, seed={self.seed})"
        )
