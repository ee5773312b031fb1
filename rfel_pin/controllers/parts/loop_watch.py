"""The loop watch: a warning naming the likely cause when the loop of ``s`` oscillates, growing."""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING, Any

from ... import _validation as check
from ..._validation import FloatArray
from ...exceptions import LoopWarning
from .base import Part

if TYPE_CHECKING:
    from ..robust import RobustFEL


class LoopWatch(Part):
    """Warns (:class:`~rfel_pin.exceptions.LoopWarning`, once) when the loop of ``s``
    oscillates and grows: over blocks of ``block`` periods, the mean power of the change
    ``||s_k - s_k-1||^2``

    * rose in each of the last ``blocks`` blocks, to at least 8 times the least block power
      seen so far (growth, not a stationary noise level), and
    * is at least ``ratio^2`` times the block's mean ``||s||^2`` (``s`` turns by at least
      ``2 arcsin(ratio / 2)`` rad a period: an oscillation, not smooth tracking, whose ``s``
      turns by its bandwidth times ``dt``).

    A sampled loop pushed past its margin by a delay of ``delta`` periods it was not sized for
    oscillates near ``pi / (2 delta + 1)`` rad a period, ``2 sin(pi / 18) = 0.35`` at four
    periods: hence the default ``ratio = 0.25``; the tracking loop's own bandwidth (60 /s at
    1 ms: 0.06) stays far below it.  The message names the likely cause (a torque delay or a
    velocity-filter lag larger than the declared ``loop``) and the ``loop=`` to declare.

    Proof: none is changed; the law is not touched.  Off: leave it out.

    Args:
        block: periods per block (a whole number >= 2); default 25.
        blocks: consecutive rising blocks that count as growth (>= 2); default 3.
        ratio: the least ``||s_k - s_k-1|| / ||s||`` of an oscillation (> 0); default 0.25.
    """

    def __init__(self, block: int = 25, blocks: int = 3, ratio: float = 0.25) -> None:
        for name, value in (("block", block), ("blocks", blocks)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 2:
                raise check.InvalidInput(f"LoopWatch {name} must be an integer >= 2; got {value!r}")
        self.block, self.blocks = block, blocks
        self.ratio = check.positive("LoopWatch ratio", ratio)
        self.reset(None)  # type: ignore[arg-type]

    def reset(self, ctrl: RobustFEL) -> None:
        self.s_last: FloatArray | None = None
        self.change, self.size, self.count = 0.0, 0.0, 0  # the block's sums
        self.powers: list[float] = []  # the last blocks' mean ||s_k - s_k-1||^2 [rad^2/s^2]
        self.least = math.inf  # the least block power so far
        self.warned = False

    def watch(self, ctrl: RobustFEL, s: FloatArray) -> None:
        if self.s_last is not None:
            d = s - self.s_last
            self.change += float(d @ d)
            self.size += float(s @ s)
            self.count += 1
        self.s_last = s
        if self.count < self.block:
            return
        power, size = self.change / self.count, self.size / self.count
        self.change, self.size, self.count = 0.0, 0.0, 0
        self.powers = [*self.powers[-self.blocks :], power]
        self.least = min(self.least, power)
        p = self.powers
        rising = len(p) > self.blocks and all(p[i + 1] > p[i] for i in range(len(p) - 1))
        oscillating = power >= self.ratio**2 * size and power >= 8.0 * self.least
        if rising and oscillating and not self.warned and math.isfinite(power):
            self.warned = True
            warnings.warn(_message(ctrl, power / self.least, self.block), LoopWarning, stacklevel=5)

    def options(self) -> dict[str, Any]:
        return {"block": self.block, "blocks": self.blocks, "ratio": self.ratio}


def _message(ctrl: RobustFEL, grown: float, block: int) -> str:
    dt, loop = ctrl.dt, ctrl.loop
    return (
        f"{type(ctrl).__name__} on {ctrl.robot.name!r}: the change of s from one period to "
        f"the next grew {grown:.3g}-fold in power (blocks of {block} periods) and s turns "
        f"like an oscillation: the loop of s oscillates and grows. "
        f"Likely cause: a torque delay or a velocity-filter lag larger than the declared "
        f"loop ({loop}, {loop.delay_periods(dt):.3g} periods of delay). Declare the loop the "
        f"controller runs in, e.g. loop=rfel_pin.Loop(torque_delay={2 * dt:g}, "
        f"velocity_lag={1 / (2 * math.pi * 50):.3g}) for two periods of torque delay and a "
        f"50 Hz velocity filter"
    )
