"""Disturbances d(t): the paper's values, seeded noise that depends on t and the seed only."""

from __future__ import annotations

import numpy as np

from rfel_pin.simulation import Noise, Sinusoids, Step, Sum, paper_disturbance


def test_paper_disturbance_values() -> None:
    """d(t) = [2 sin 3t, cos 5t] N m."""
    d = paper_disturbance()
    for t in (0.0, 0.3, 1.7):
        np.testing.assert_allclose(d(t), [2 * np.sin(3 * t), np.cos(5 * t)], atol=1e-12)


def test_noise_is_a_function_of_time_and_seed() -> None:
    """Noise gives the same value at a time whatever the order of calls, and differs by seed."""
    ts = [0.0, 3.2, 9.9995, 4.0961, 0.0005]
    forward = Noise(0.5, 3, seed=11, hold=1e-3)
    values = {t: forward(t).copy() for t in sorted(ts)}
    shuffled = Noise(0.5, 3, seed=11, hold=1e-3)
    for t in reversed(ts):
        np.testing.assert_array_equal(shuffled(t), values[t])
    assert not np.array_equal(Noise(0.5, 3, seed=12)(3.2), values[3.2])


def test_noise_is_held_over_each_interval_and_scaled() -> None:
    """Within one hold interval the value is constant; its spread matches std."""
    d = Noise([0.1, 2.0], 2, seed=0, hold=0.01)
    np.testing.assert_array_equal(d(0.0501), d(0.0599))
    draws = np.array([d(0.01 * k) for k in range(20000)])
    np.testing.assert_allclose(draws.std(axis=0), [0.1, 2.0], rtol=0.03)


def test_step_and_sum() -> None:
    """A step switches on at its time; Sum adds its parts."""
    total = Sum(Step(1.0, [1.0, -1.0]), Sinusoids([1.0, 0.0], [0.0, 0.0], [np.pi / 2, 0.0]))
    np.testing.assert_allclose(total(0.5), [1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(total(1.5), [2.0, -1.0], atol=1e-12)
