"""The loop's description and its bandwidth budget (rfel_pin/loop.py, docs/math.md §10).

The oracles are independent of the formulas under test: the roots of the delayed loop's
characteristic polynomial (numpy), a bisection on its spectral radius, and the crossover of
its frequency response found numerically.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rfel_pin.exceptions import InvalidInput
from rfel_pin.loop import (
    ASSUMED_FILTER_HZ,
    ASSUMED_TORQUE_PERIODS,
    DAMPING_MARGIN,
    PHASE_MARGIN,
    Loop,
    loop_bandwidths,
    margin_gain,
    phase_margin,
    stability_limit,
)
from rfel_pin.simulation.devices import Devices
from rfel_pin.simulation.estimators import FilteredDifference, KalmanVelocity
from rfel_pin.simulation.sensing import PRESETS, Sensing, sensing_devices


def spectral_radius(a: float, d: int) -> float:
    """Largest |root| of ``z^(d+1) - z^d + a``: the loop ``s_{j+1} = s_j - a s_{j-d}``."""
    coefficients = np.polyadd(np.r_[1.0, -1.0, np.zeros(d)], [a])  # z^(d+1) - z^d + a
    return float(np.abs(np.roots(coefficients)).max())


def critical_share(d: int) -> float:
    """The ``a`` at which the spectral radius reaches 1, by bisection on (0, 2]."""
    lo, hi = 1e-9, 2.0 + 1e-9
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if spectral_radius(mid, d) < 1.0 else (lo, mid)
    return 0.5 * (lo + hi)


def numeric_phase_margin(a: float, d: float) -> float:
    """Phase margin [rad] of ``L(z) = a z^-d / (z - 1)`` from its frequency response: the
    crossover ``|L| = 1`` by bisection on the frequency, then ``pi + arg L`` there."""

    def L(w: float) -> complex:
        z = complex(math.cos(w), math.sin(w))
        return a * z ** (-d) / (z - 1.0) if d == int(d) else a * np.exp(-1j * w * d) / (z - 1.0)

    lo, hi = 1e-9, math.pi
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if abs(L(mid)) > 1.0 else (lo, mid)
    w = 0.5 * (lo + hi)
    phase = math.atan2(L(w).imag, L(w).real)  # in (-pi, pi]
    while phase > 0.0:
        phase -= 2.0 * math.pi
    return math.pi + phase


@pytest.mark.parametrize("d", range(8))
def test_stability_limit_is_the_delayed_loops_root_condition(d: int) -> None:
    assert stability_limit(d) == pytest.approx(critical_share(d), rel=1e-7)
    assert spectral_radius(0.99 * stability_limit(d), d) < 1.0
    assert spectral_radius(1.01 * stability_limit(d), d) > 1.0


@pytest.mark.parametrize("d", [0, 0.5, 1, 2, 3.7, 6])
@pytest.mark.parametrize("margin", [PHASE_MARGIN, DAMPING_MARGIN, 0.2])
def test_margin_gain_leaves_that_phase_margin(d: float, margin: float) -> None:
    a = margin_gain(d, margin)
    assert numeric_phase_margin(a, d) == pytest.approx(margin, abs=1e-7)
    assert phase_margin(a, d) == pytest.approx(margin, abs=1e-12)
    if d == int(d):  # a positive margin is inside the stable range
        assert spectral_radius(a, int(d)) < 1.0


def test_bandwidth_of_a_whole_period_delay_is_the_margin_of_that_loop() -> None:
    dt = 1e-3
    for periods in range(5):
        loop = Loop(torque_delay=periods * dt)
        assert loop.delay_periods(dt) == pytest.approx(periods)
        assert loop.limit(dt) * dt == pytest.approx(critical_share(periods), rel=1e-7)
        a = loop.bandwidth(dt) * dt
        assert numeric_phase_margin(a, periods) == pytest.approx(PHASE_MARGIN, abs=1e-7)
        assert loop.dead_time(dt) == pytest.approx((periods + 0.5) * dt)


def test_budget_falls_with_every_delay_and_tends_to_the_continuous_limit() -> None:
    dt = 1e-3
    base = Loop(torque_delay=1e-3, measurement_delay=1e-3, velocity_lag=1e-3)
    for name in ("torque_delay", "measurement_delay", "velocity_lag"):
        values = [Loop(**{**base.__dict__, name: x}).bandwidth(dt) for x in (0, 1e-3, 3e-3, 1e-2)]
        assert all(b > c for b, c in zip(values, values[1:], strict=False)), name
    # dt -> 0 with the delays fixed: (pi/2 - margin) / dead time
    loop = Loop(torque_delay=2e-3, velocity_lag=3e-3)
    fine = 1e-6
    continuous = (0.5 * math.pi - PHASE_MARGIN) / loop.dead_time(fine)
    assert loop.bandwidth(fine) == pytest.approx(continuous, rel=1e-6)
    assert loop.bandwidth(dt) < continuous  # sampling only lowers it


def test_exact_and_assumed_loops() -> None:
    dt = 1e-3
    exact = Loop.exact()
    assert exact == Loop() and exact.is_exact() and exact.delay == 0.0
    assert exact.dead_time(dt) == pytest.approx(dt / 2)
    assert exact.bandwidth(dt) * dt == pytest.approx(2 * math.sin(math.pi / 4))
    for step in (1e-3, 2e-3):
        assumed = Loop.assumed(step)
        assert assumed.torque_delay == pytest.approx(ASSUMED_TORQUE_PERIODS * step)
        assert ASSUMED_TORQUE_PERIODS >= 2 and ASSUMED_FILTER_HZ <= 50.0
        assert assumed.velocity_lag == pytest.approx(1 / (2 * math.pi * 50.0))
        assert assumed.bandwidth(step) < exact.bandwidth(step)


def test_bandwidths_on_the_exact_loop_are_the_exact_sensor_defaults() -> None:
    bw = loop_bandwidths(Loop.exact(), 1e-3)
    assert (bw.kappa, bw.lam, bw.adaptation) == pytest.approx((60.0, 40.0, 20.0))
    assert bw.damping == pytest.approx(1000.0)  # KD_BUDGET = 1 of today's defaults
    assert bw.layer_limit == pytest.approx(500.0)  # boundary_gain = 0.5 of today's cap
    assert bw.layer(0.0) == pytest.approx(500.0)
    # a K_D whose fastest mode takes 1000 /s leaves the budget's rest, 414 /s
    assert bw.layer(1000.0) == pytest.approx(1000 * (math.sqrt(2) - 1))
    assert bw.layer(5000.0) == pytest.approx(50.0)  # the floor: a tenth
    # the cap of today's RobustFEL.boundary_cap, dt lambda_max / c with c = 0.5, on this loop
    assert bw.layer_cap(3.0, 87.0) == pytest.approx(1e-3 * 3.0 / 0.5)
    assert bw.layer_cap(3.0, 1200.0) == pytest.approx(3.0 / (1000 * math.sqrt(2) - 1200.0))
    two = loop_bandwidths(Loop.exact(), 2e-3)
    assert (two.kappa, two.lam, two.layer_limit) == pytest.approx((60.0, 40.0, 250.0))


def test_bandwidths_fall_with_the_delay_and_keep_their_order() -> None:
    dt = 1e-3
    last = loop_bandwidths(Loop.exact(), dt)
    for periods in (1, 2, 4, 8, 16, 64):
        bw = loop_bandwidths(Loop(torque_delay=periods * dt, velocity_lag=3e-3), dt)
        assert bw.budget < last.budget and bw.damping < last.damping
        assert bw.layer_limit < last.layer_limit
        assert bw.kappa <= bw.damping < bw.budget
        assert bw.lam <= 2 * bw.kappa / 3 + 1e-12 and bw.adaptation == pytest.approx(bw.kappa / 3)
        last = bw


@pytest.mark.parametrize("bad", [-1e-3, math.nan, math.inf, -math.inf, True, "1e-3", None, 1j])
@pytest.mark.parametrize("field", ["torque_delay", "measurement_delay", "velocity_lag"])
def test_loop_refuses_bad_input(field: str, bad: object) -> None:
    with pytest.raises(InvalidInput, match=field):
        Loop(**{field: bad})  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", [0.0, -1e-3, math.nan, math.inf, True, "0.001"])
def test_derived_quantities_refuse_a_bad_period(bad: object) -> None:
    with pytest.raises(InvalidInput, match="dt"):
        Loop().bandwidth(bad)  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match="dt"):
        Loop.assumed(bad)  # type: ignore[arg-type]


def test_loop_is_frozen_and_takes_integers() -> None:
    loop = Loop(torque_delay=0, velocity_lag=1)
    assert loop.torque_delay == 0.0 and isinstance(loop.velocity_lag, float)
    with pytest.raises(AttributeError):
        loop.torque_delay = 1.0  # type: ignore[misc]


def test_ideal_devices_give_the_exact_loop(cached_robot) -> None:  # noqa: ANN001
    robot_twolink = cached_robot("twolink")
    assert Devices.ideal().loop(1e-3) == Loop.exact()
    assert sensing_devices("exact", robot_twolink, 1e-3).loop(1e-3) == Loop.exact()


def test_devices_loop_on_the_presets(cached_robot) -> None:  # noqa: ANN001
    robot_twolink = cached_robot("twolink")
    dt = 1e-3
    beta = 1 - math.exp(-2 * math.pi * 100 * dt)
    lag_100 = dt / 2 + (1 - beta) * dt / beta  # backward difference through 100 Hz
    enc = sensing_devices("encoder16", robot_twolink, dt).loop(dt)
    assert (enc.torque_delay, enc.measurement_delay) == (dt, 0.0)
    assert enc.velocity_lag == pytest.approx(lag_100, rel=1e-12)
    assert enc.velocity_lag == pytest.approx(1.64e-3, abs=1e-5)  # the docs' figure
    franka = sensing_devices("franka", robot_twolink, dt).loop(dt)
    assert franka.torque_delay == pytest.approx(dt + 1e-4 + 1 / (2 * math.pi * 100))
    assert franka.velocity_lag == pytest.approx(lag_100)
    ur = sensing_devices("ur", robot_twolink, 2e-3).loop(2e-3)
    beta_ur = 1 - math.exp(-2 * math.pi * 100 * 2e-3)
    assert ur.torque_delay == pytest.approx(2e-3 + 2e-4)
    assert ur.velocity_lag == pytest.approx((1 - beta_ur) * 2e-3 / beta_ur)  # driver: no hold
    delayed = PRESETS["encoder16"].with_(measurement_delay=2, torque_delay=3)
    loop = sensing_devices(delayed, robot_twolink, dt).loop(dt)
    assert (loop.measurement_delay, loop.torque_delay) == pytest.approx((2 * dt, 3 * dt))
    # every preset's loop is slower than the exact one
    for name, spec in PRESETS.items():
        step = spec.dt or dt
        got = sensing_devices(spec, robot_twolink, step).loop(step)
        assert (got == Loop.exact()) == (name == "exact")


def test_filtered_difference_lag_is_the_simulated_delay_of_a_slow_sine() -> None:
    """Independent of the transfer function: fit the delay of v_hat on a 0.2 Hz sine."""
    dt, f = 1e-3, 0.2
    for cutoff, velocity in ((20.0, "difference"), (100.0, "difference"), (50.0, "driver")):
        est = FilteredDifference(1, dt=dt, cutoff=cutoff, velocity=velocity)
        w = 2 * math.pi * f
        t = np.arange(int(20 / dt)) * dt
        v_hat = np.array(
            [est.update(tk, np.array([math.sin(w * tk)]), np.array([w * math.cos(w * tk)]))[1][0]
             for tk in t]
        )  # fmt: skip
        keep = t > 5.0  # past the start
        # v_hat ~ w cos(w (t - tau)) = w cos(wt) cos(w tau) + w sin(wt) sin(w tau)
        A = np.column_stack([np.cos(w * t[keep]), np.sin(w * t[keep])])
        c, s = np.linalg.lstsq(A, v_hat[keep], rcond=None)[0]
        tau = math.atan2(s, c) / w
        assert est.velocity_lag() == pytest.approx(tau, rel=2e-3, abs=2e-6)
        assert est.loop_delay(dt) == est.velocity_lag()


def test_kalman_states_a_non_negative_lag() -> None:
    est = KalmanVelocity(1, dt=1e-3)
    lag = est.loop_delay(1e-3)
    assert lag >= 0.0
    assert lag >= est.velocity_delay(10.0)


def test_a_device_without_a_stated_delay_is_taken_at_the_assumed_loop(
    cached_robot,  # noqa: ANN001
) -> None:
    robot_twolink = cached_robot("twolink")

    class Mystery:
        def apply(self, t: float, tau: np.ndarray) -> np.ndarray:
            return tau

        def reset(self) -> None:
            pass

    dt = 1e-3
    devices = sensing_devices(Sensing(counts_per_revolution=2**16), robot_twolink, dt)
    loop = devices._replace(actuator=Mystery()).loop(dt)
    assert loop.torque_delay == pytest.approx(Loop.assumed(dt).torque_delay)


@pytest.mark.parametrize(
    "loop, dt",
    [
        (Loop.exact(), 1e-3),
        (Loop.exact(), 2e-3),
        (Loop.assumed(1e-3), 1e-3),
        (Loop(torque_delay=1e-3, velocity_lag=2e-3), 1e-3),
    ],
)
def test_a_light_joint_is_raised_only_within_half_the_damping_limit(loop: Loop, dt: float) -> None:
    """The UR10's wrist, the lightest joint of a registered arm: its inertia scale ``m_i`` is
    the median ``M_ii`` raised towards 1e-3 of the heaviest joint's, but its own share
    ``kappa dt m_i / M_ii`` stays within half the damping limit ``D dt`` (a gain margin of 2;
    0.5 without delay), and no joint is ever lowered below its median ``M_ii``.  The limit is
    written here from the loop's two bandwidths alone."""
    from rfel_pin import load_robot
    from rfel_pin.controllers.defaults import robot_scales

    robot = load_robot("ur10")
    scales = robot_scales(robot, dt, loop=loop)
    raw = np.median([np.diag(m) for m in scales.mass_samples], axis=0)
    bw = loop_bandwidths(loop, dt)
    ratio = max(1.0, 0.5 * bw.damping * dt / (bw.kappa * dt))  # largest m_i / M_ii
    expected = np.minimum(np.maximum(raw, 1e-3 * raw.max()), raw * ratio)
    np.testing.assert_allclose(scales.m, expected, rtol=1e-12)
    assert (scales.m >= raw * (1 - 1e-12)).all()
    if loop.delay == 0:  # raised: the wrist is far below 1e-3 of the base
        assert scales.m[-1] > 3 * raw[-1]
    if loop == Loop.assumed(dt):  # D dt / 2 < kappa dt: no joint raised
        assert ratio == 1.0
        np.testing.assert_allclose(scales.m, raw, rtol=1e-12)


def _slotine_li_phase_margin(k: float, lam: float, dt: float, periods: int) -> float:
    """Phase margin [deg] of the sampled loop of ``edot`` under ``K_D s + M Lambda edot``
    (docs/math.md §10.4, the bullet on Lambda), written here from its frequency response: a
    unit inertia held over ``dt`` (position ``dt^2 (z + 1) / (2 (z - 1)^2)``, velocity
    ``dt / (z - 1)`` per unit torque), fed back as ``(k + lam) edot + k lam e`` ``periods``
    periods late."""
    w = np.linspace(1e-4, math.pi, 400_001)  # [rad/period]
    z = np.exp(1j * w)
    position, velocity = dt * dt * (z + 1) / (2 * (z - 1) ** 2), dt / (z - 1)
    L = z ** (-periods) * ((k + lam) * velocity + k * lam * position)
    crossover = int(np.argmax(np.abs(L) < 1.0))
    return math.degrees(math.pi + np.unwrap(np.angle(L))[crossover])


@pytest.mark.parametrize("dt", [1e-3, 2e-3])
def test_k_d_with_lambda_keeps_the_phase_margin_math_md_states(dt: float) -> None:
    """docs/math.md §10.4: ``K_D`` at ``kappa = D`` with ``Lambda`` at ``2 kappa / 3`` keeps
    about 25 degrees; where the delay does not set ``kappa`` (the caps do), more."""
    for periods in range(9):
        bw = loop_bandwidths(Loop(torque_delay=periods * dt), dt)
        margin = _slotine_li_phase_margin(bw.kappa, bw.lam, dt, periods)
        if bw.kappa == pytest.approx(bw.damping):
            assert 24.5 <= margin <= 26.5, periods
        else:
            assert margin > 26.5, periods


def test_the_inertia_shape_lines_math_md_states() -> None:
    """docs/math.md §10.4: the diagonal K_D gives way to the inertia's shape above the
    coupling D / kappa: 16.7 at 1 kHz and 8.3 at 500 Hz without delay, 1.5 under the
    assumed loop at 1 kHz; and the sampled loop of edot keeps 25.5 degrees where D sets kappa."""
    text = " ".join((Path(__file__).resolve().parents[1] / "docs" / "math.md").read_text().split())
    lines = [
        loop_bandwidths(loop, dt).damping / loop_bandwidths(loop, dt).kappa
        for loop, dt in ((Loop.exact(), 1e-3), (Loop.exact(), 2e-3), (Loop.assumed(1e-3), 1e-3))
    ]
    quoted = (
        f"above `D/κ`: {lines[0]:.1f} at 1 kHz without delay, {lines[1]:.1f} at 500 Hz, "
        f"{lines[2]:.1f} under"
    )
    assert quoted in text
    bw = loop_bandwidths(Loop(torque_delay=6 * 2e-3), 2e-3)
    assert bw.kappa == pytest.approx(bw.damping)
    margin = _slotine_li_phase_margin(bw.kappa, bw.lam, 2e-3, 6)
    assert f"its phase margin is {margin:.1f}°" in text
