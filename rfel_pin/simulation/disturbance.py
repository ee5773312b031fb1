"""External disturbance torques ``d(t)`` of eq. (9): sinusoids, steps, seeded noise, sums.

Besides ``d(t)``, each class has ``at_times(ts)``: ``d`` at several times at once, row ``k``
computed with the floating-point operations of ``d(ts[k])``, so equal to it.  The plant uses
it for the three distinct stage times of an RK4 step (see :func:`is_vectorised`): on a few
joints a numpy call costs far more than its arithmetic, so one call for all the times beats
one per time.  Its operands have the shape of the result (numpy's broadcasting costs more
than the arithmetic, copying into a buffer does not), and they are copied from the public
attributes at each call, so that changes to those take effect as they do in ``d(t)``.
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
        self._out = np.zeros(n)
        self._work: tuple[FloatArray, ...] = ()  # at_times: t, omega, phase, amplitude

    def __call__(self, t: float) -> FloatArray:
        np.sin(self.omega * t + self.phase, out=self._out)
        self._out *= self.amplitude
        return self._out

    def at_times(self, ts: FloatArray, out: FloatArray | None = None) -> FloatArray:
        """``d(ts[k])`` in row ``k`` of a ``(len(ts), n)`` array (``out`` if given)."""
        shape = (len(ts), self.amplitude.size)
        if out is None:
            out = np.empty(shape)
        if not self._work or self._work[0].shape != shape:
            self._work = tuple(np.empty(shape) for _ in range(4))
        t, omega, phase, amplitude = self._work
        t.T[...] = ts
        omega[...] = self.omega
        phase[...] = self.phase
        amplitude[...] = self.amplitude
        np.multiply(omega, t, out)
        np.add(out, phase, out)
        np.sin(out, out)
        np.multiply(out, amplitude, out)
        return out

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
        self._zero = np.zeros_like(self.value)

    def __call__(self, t: float) -> FloatArray:
        return self.value if t >= self.time else self._zero

    def at_times(self, ts: FloatArray, out: FloatArray | None = None) -> FloatArray:
        """``d(ts[k])`` in row ``k`` of a ``(len(ts), n)`` array (``out`` if given)."""
        if out is None:
            out = np.empty((len(ts), self.value.size))
        out[...] = self.value
        for k, t in enumerate(np.asarray(ts, dtype=float).tolist()):
            if not t >= self.time:  # not t < time: a NaN time gives 0, as d(nan) does
                out[k] = 0.0
        return out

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
        self._std: FloatArray | None = None  # at_times: std in rows

    def __call__(self, t: float) -> FloatArray:
        block, row = divmod(self._interval(t), self.BLOCK)
        return self.std * self._load(block)[row]

    def at_times(self, ts: FloatArray, out: FloatArray | None = None) -> FloatArray:
        """``d(ts[k])`` in row ``k`` of a ``(len(ts), n)`` array (``out`` if given)."""
        times = np.asarray(ts, dtype=float).tolist()
        shape = (len(times), self.n)
        if out is None:
            out = np.empty(shape)
        where = [divmod(self._interval(t), self.BLOCK) for t in times]
        block = where[0][0] if where else self._block
        if all(b == block for b, _ in where):
            values = self._load(block)
            for k, (_, row) in enumerate(where):
                out[k] = values[row]
            std = self._std
            if std is None or std.shape != shape:
                std = self._std = np.empty(shape)
            std[...] = self.std
            np.multiply(std, out, out)
        else:  # the times straddle blocks, and one block is held at a time: row by row
            for k, t in enumerate(times):
                out[k] = self(t)
        return out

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
        self._scratch: FloatArray | None = None

    def __call__(self, t: float) -> FloatArray:
        total = np.array(self.parts[0](t), dtype=float)
        for p in self.parts[1:]:
            total += p(t)
        return total

    def at_times(self, ts: FloatArray, out: FloatArray | None = None) -> FloatArray:
        """``d(ts[k])`` in row ``k`` of a ``(len(ts), n)`` array (``out`` if given).

        Every part must have ``at_times`` (see :func:`is_vectorised`).
        """
        first = self.parts[0].at_times(ts, out)
        if len(self.parts) > 1:
            scratch = self._scratch
            if scratch is None or scratch.shape != first.shape:
                scratch = self._scratch = np.empty_like(first)
            for p in self.parts[1:]:
                np.add(first, p.at_times(ts, scratch), out=first)
        return first

    def __repr__(self) -> str:
        return " + ".join(repr(p) for p in self.parts)


def is_vectorised(disturbance: Any) -> bool:
    """Whether ``disturbance.at_times`` gives exactly what calls of ``disturbance`` give.

    True for this module's classes, and sums of them only; not for subclasses, which may
    override ``__call__`` and not ``at_times``, nor for other callables.
    """
    kind = type(disturbance)
    if kind is Sum:
        return all(is_vectorised(p) for p in disturbance.parts)
    return kind is Sinusoids or kind is Step or kind is Noise


def paper_disturbance() -> Sinusoids:
    """``d(t) = [2 sin 3t, cos 5t]`` [N m] (MATH.md section 8; the paper gives no values)."""
    return Sinusoids([2.0, 1.0], [3.0, 5.0], [0.0, math.pi / 2])


def _broadcast(name: str, value: Any, n: int) -> FloatArray:
    """``value`` (a scalar or ``n`` values) as ``n`` floats, or a typed error naming it."""
    try:
        return np.broadcast_to(np.asarray(value, dtype=float), (n,))
    except (TypeError, ValueError) as exc:
        raise check.InvalidInput(
            f"{name} must be a number or {n} numbers (one per joint); got {value!r}"
        ) from exc
