"""External disturbance torques ``d(t)`` of eq. (9): sinusoids, steps, seeded noise, sums.

Each is a callable ``d(t) -> (nv,)`` torque [N m], called by the plant at the RK4 stage
times; any other callable of that shape works as well.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import _validation as check
from .._validation import FloatArray


class Sinusoids:
    """``d_i(t) = A_i sin(w_i t + p_i)`` [N m]; the paper's is ``[2 sin 3t, cos 5t]``.

    Args:
        amplitude: ``A`` per joint [N m].
        omega: ``w`` per joint [rad/s].
        phase: ``p`` per joint [rad].
    """

    def __init__(self, amplitude: Any, omega: Any, phase: Any = 0.0) -> None:
        amp = np.atleast_1d(np.asarray(amplitude, dtype=float))
        n = amp.size
        self.amplitude = check.vector("amplitude", amp, n)
        self.omega = check.vector("omega", _broadcast("omega", omega, n), n)
        self.phase = check.vector("phase", _broadcast("phase", phase, n), n)

    def __call__(self, t: float) -> FloatArray:
        return self.amplitude * np.sin(self.omega * t + self.phase)

    def scaled(self, factor: float) -> Sinusoids:
        """The same disturbance with amplitudes times ``factor``."""
        return Sinusoids(self.amplitude * factor, self.omega, self.phase)

    def __repr__(self) -> str:
        return f"Sinusoids(A={self.amplitude.tolist()}, w={self.omega.tolist()})"


class Step:
    """``d(t) = value`` for ``t >= time``, else 0 [N m]."""

    def __init__(self, time: float, value: Any) -> None:
        self.time = check.positive("time", time, allow_zero=True)
        value = np.atleast_1d(np.asarray(value, dtype=float))
        self.value = check.vector("value", value, value.size)

    def __call__(self, t: float) -> FloatArray:
        return self.value.copy() if t >= self.time else np.zeros_like(self.value)

    def __repr__(self) -> str:
        return f"Step(t={self.time}, value={self.value.tolist()})"


class Noise:
    """Seeded Gaussian noise, held constant over intervals of ``hold`` seconds [N m].

    ``d(t)`` is a deterministic function of ``t`` and ``seed`` alone: the value of interval
    ``k`` is entry ``k mod 4096`` of block ``k // 4096``, drawn from its own generator
    (``SeedSequence(seed, spawn_key=(block,))``).  RK4 stages, reruns and calls in any order
    see the same noise, and memory stays at one block however long the run.
    """

    BLOCK = 4096

    def __init__(self, std: Any, n: int, *, seed: int = 0, hold: float = 1e-3) -> None:
        self.std = check.vector("std", _broadcast("std", std, n), n).copy()
        if (self.std < 0).any():
            raise check.InvalidInput(f"std must be >= 0 on every joint; got {self.std.tolist()}")
        self.n, self.seed = n, int(seed)
        self.hold = check.positive("hold", hold)
        self._block = -1
        self._values = np.zeros((self.BLOCK, n))

    def __call__(self, t: float) -> FloatArray:
        block, row = divmod(self._interval(t), self.BLOCK)
        return self.std * self._load(block)[row]

    def _interval(self, t: float) -> int:
        """Index of the hold interval holding ``t``."""
        return max(int(math.floor(t / self.hold + 1e-9)), 0)

    def _load(self, block: int) -> FloatArray:
        """The values of ``block`` (drawn when it is not the one held)."""
        if block != self._block:
            rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(block,)))
            self._values = rng.standard_normal((self.BLOCK, self.n))
            self._block = block
        return self._values

    def __repr__(self) -> str:
        return f"Noise(std={self.std.tolist()}, seed={self.seed})"


class Sum:
    """The sum of several disturbances."""

    def __init__(self, *parts: Any) -> None:
        if not parts or not all(callable(p) for p in parts):
            raise check.InvalidInput(
                f"Sum needs one or more disturbances (callables t -> torque); got {parts!r}"
            )
        self.parts = parts

    def __call__(self, t: float) -> FloatArray:
        total = np.array(self.parts[0](t), dtype=float)
        for p in self.parts[1:]:
            total += p(t)
        return total

    def __repr__(self) -> str:
        return " + ".join(repr(p) for p in self.parts)


def paper_disturbance() -> Sinusoids:
    """``d(t) = [2 sin 3t, cos 5t]`` [N m] (docs/math.md, "The paper's simulation": the
    paper gives no values)."""
    return Sinusoids([2.0, 1.0], [3.0, 5.0], [0.0, math.pi / 2])


def _broadcast(name: str, value: Any, n: int) -> FloatArray:
    """``value`` (a scalar or ``n`` values) as ``n`` floats, or a typed error naming it."""
    try:
        return np.broadcast_to(np.asarray(value, dtype=float), (n,))
    except (TypeError, ValueError) as exc:
        raise check.InvalidInput(
            f"{name} must be a number or {n} numbers (one per joint); got {value!r}"
        ) from exc
