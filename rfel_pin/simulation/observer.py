"""Hooks that watch a simulation while it runs (live viewers, progress bars)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from .._validation import FloatArray

if TYPE_CHECKING:
    from ..robot import Robot
    from .result import SimulationResult


@runtime_checkable
class Observer(Protocol):
    """Something :func:`~rfel_pin.simulation.simulate` calls at the start, every control
    step and at the end of a run.

    ``on_step`` must be cheap (it runs at the control rate): subsample inside it.  An
    observer that raises makes ``simulate`` warn and detach it; the run goes on.
    """

    def on_start(self, robot: Robot, trajectory: Any, duration: float, dt: float) -> None:
        """Called once before the first step."""

    def on_step(self, k: int, t: float, q: FloatArray, x: FloatArray, x_d: FloatArray) -> None:
        """Called after control step ``k`` at time ``t`` [s] with the plant's ``q`` and the
        actual and desired end-effector positions [m] (arrays are reused: copy to keep)."""

    def on_end(self, result: SimulationResult) -> None:
        """Called once with the (possibly partial) result."""
