"""Progress bars for long runs: a ``progress(fraction)`` callable drawn with tqdm on stderr.

:func:`~rfel_pin.simulation.simulate` and :func:`~rfel_pin.paper.run_paper` take a
``progress=callable(fraction)``; :class:`ProgressBar` is such a callable.  It draws nothing
unless stderr is a terminal, and nothing for runs shorter than about a second (tqdm's
``delay``), so scripts, pipes and tests stay quiet.

Example::

    with ProgressBar("simulate") as bar:
        result = simulate(robot, ctrl, trajectory, 10.0, progress=bar)
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from types import TracebackType
from typing import Any

#: Seconds before a bar appears (shorter runs never show one).
DELAY = 1.0

#: Resolution of the bar (steps of 0.1 %).
_TOTAL = 1000


def stderr_is_terminal() -> bool:
    """Whether stderr is an interactive terminal (else bars are off)."""
    isatty = getattr(sys.stderr, "isatty", None)
    try:
        return bool(isatty and isatty())
    except ValueError:  # closed stream
        return False


class ProgressBar:
    """A ``progress(fraction)`` callable drawing one tqdm bar on stderr.

    Args:
        description: text left of the bar.
        enabled: draw at all; default only when stderr is a terminal.
        delay: seconds before the bar appears [s].
    """

    def __init__(self, description: str, *, enabled: bool | None = None, delay: float = DELAY):
        self.description = description
        self.enabled = stderr_is_terminal() if enabled is None else bool(enabled)
        self._bar: Any = None
        self._done = 0
        if self.enabled:
            from tqdm import tqdm

            self._bar = tqdm(
                total=_TOTAL,
                desc=description,
                delay=delay,
                leave=False,
                file=sys.stderr,
                bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}",
            )

    def __call__(self, fraction: float) -> None:
        """Move the bar to ``fraction`` (0 to 1) of the work; going backwards is ignored."""
        if self._bar is None:
            return
        done = int(round(min(max(float(fraction), 0.0), 1.0) * _TOTAL))
        if done > self._done:
            self._bar.update(done - self._done)
            self._done = done

    @property
    def fraction(self) -> float:
        """Fraction of the work reported so far (0 when disabled)."""
        return self._done / _TOTAL

    def part(self, index: int, count: int) -> Callable[[float], None]:
        """A callable for run ``index`` of ``count`` equal runs, mapped into this bar."""

        def report(fraction: float) -> None:
            self((index + min(max(fraction, 0.0), 1.0)) / count)

        return report

    def close(self) -> None:
        """Remove the bar from the terminal."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
