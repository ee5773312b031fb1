"""The disturbances' ``at_times`` (issue 7): several times in one call, the values of calls.

``Plant.advance`` evaluates the library's disturbances at a step's three stage times with
``at_times``; a user callable, a subclass or a sum holding one is called per time instead.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from rfel_pin.simulation import Noise, Sinusoids, Step, Sum
from rfel_pin.simulation.disturbance import is_vectorised


@pytest.mark.parametrize(
    "d",
    [
        Sinusoids([2.0, 1.0, 0.5], [3.0, 5.0, 7.0], [0.0, 1.6, -0.3]),
        Sinusoids([1.0, 2.0], 4.0),
        Step(0.3705, [1.0, -2.0, 3.0]),
        Noise([0.1, 2.0, 0.5], 3, seed=7, hold=1e-3),
        Sum(Sinusoids([2.0, 1.0, 0.5], [3.0, 5.0, 7.0]), Noise(0.3, 3, seed=1), Step(0.1, 1.0)),
    ],
    ids=repr,
)
def test_at_times_gives_the_values_of_calls(d: Any) -> None:
    """Row k of d.at_times(ts) is d(ts[k]), bit for bit, within a Noise block and across."""
    n = len(d(0.0))
    for ts in ([0.37, 0.3705, 0.371], [4.0955, 4.0960, 4.0965], [0.0], [float("nan")]):
        if isinstance(d, Noise | Sum) and np.isnan(ts[0]):
            continue  # Noise refuses a NaN time, in both forms
        expected = np.array([np.array(d(t), dtype=float) for t in ts])
        out = np.full((len(ts), n), np.nan)
        assert d.at_times(np.array(ts), out) is out
        np.testing.assert_array_equal(out, expected)
        np.testing.assert_array_equal(d.at_times(np.array(ts)), expected)


def test_only_the_library_disturbances_are_vectorised() -> None:
    """Subclasses, lambdas and sums holding one are called per stage time, not through at_times."""

    class Shifted(Sinusoids):
        def __call__(self, t: float) -> Any:
            return super().__call__(t + 1.0)

    sines = Sinusoids([1.0], [2.0])
    assert is_vectorised(sines) and is_vectorised(Sum(sines, Noise(1.0, 1), Step(0.0, 1.0)))
    assert not is_vectorised(Shifted([1.0], [2.0]))
    assert not is_vectorised(lambda t: np.zeros(1))
    assert not is_vectorised(Sum(sines, lambda t: np.zeros(1)))
