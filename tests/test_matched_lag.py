"""MatchedLag: (10)'s errors compare the measured state with the desired point as late as the
declared loop sees it (docs/math.md §9.19).  The oracles are the formulas written here and a
user loop written here (encoders, a filtered difference, the controller's step)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from rfel_pin import ComputedTorque, Loop, Plant, Robot, RobustFEL
from rfel_pin.controllers.parts import DEFAULT_PARTS, MatchedLag, without
from rfel_pin.trajectories import CircleTrajectory

DT = 1e-3
ROOT = Path(__file__).resolve().parents[1]
LOOP = Loop(torque_delay=0.002, measurement_delay=0.003, velocity_lag=0.008)


def _inputs(robot: Robot) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(5)
    q_d, v_d, a_d = CircleTrajectory(robot).sample(0.3)
    q = np.asarray(pin.integrate(robot.model, q_d, 0.02 * rng.standard_normal(robot.nv)))
    v = np.asarray(v_d) + 0.1 * rng.standard_normal(robot.nv)
    return q, v, np.asarray(q_d), np.asarray(v_d), np.asarray(a_d)


@pytest.mark.parametrize("name", ["twolink", "kinova"])
def test_the_errors_compare_with_the_desired_point_as_late_as_it_is_seen(
    name: str, cached_robot: Callable[[str], Robot]
) -> None:
    """On a declared loop, ``e = (q_d (+) -tau_m v_d) (-) q`` and ``e_dot = v_d - (tau_m +
    tau_v) a_d - v`` (Pinocchio's integrate and difference here; the Kinova has continuous
    joints), while the model's feedforward is the one without the part."""
    robot = cached_robot(name)
    q, v, q_d, v_d, a_d = _inputs(robot)
    ctrl = RobustFEL(robot, dt=DT, loop=LOOP)
    plain = RobustFEL(robot, dt=DT, loop=LOOP, parts=without(DEFAULT_PARTS, MatchedLag))
    got, ref = ctrl.compute(0.0, q, v, q_d, v_d, a_d), plain.compute(0.0, q, v, q_d, v_d, a_d)
    seen = pin.integrate(robot.model, q_d, -0.003 * v_d)
    np.testing.assert_allclose(got.e, pin.difference(robot.model, q, seen), atol=1e-14)
    np.testing.assert_allclose(got.e_dot, v_d - 0.011 * a_d - v, atol=1e-14)
    np.testing.assert_allclose(got.tau_nn, ref.tau_nn, atol=1e-12)
    assert np.abs(got.e_dot - ref.e_dot).max() > 1e-4


def test_an_exact_or_an_assumed_loop_is_not_matched(cached_robot: Callable[[str], Robot]) -> None:
    """Without a declared lag (the exact loop) and without a declared loop at all (the
    assumed one, whose lag is a guess), the part changes no torque."""
    robot = cached_robot("twolink")
    q, v, q_d, v_d, a_d = _inputs(robot)
    for loop in (Loop.exact(), None):
        ctrl = RobustFEL(robot, dt=DT, loop=loop)
        plain = RobustFEL(robot, dt=DT, loop=loop, parts=without(DEFAULT_PARTS, MatchedLag))
        for k in range(5):
            t = k * DT
            np.testing.assert_array_equal(
                ctrl.step(t, q, v, q_d, v_d, a_d), plain.step(t, q, v, q_d, v_d, a_d)
            )


def _user_loop(robot: Robot, ctrl: object, cutoff: float, duration: float = 6.0) -> float:
    """Joint RMS [rad] over the last 2 s: 16-bit encoders, a backward difference through a
    first-order low-pass at ``cutoff`` Hz, 0.5 N m s/rad of viscous friction, no delay."""
    plant = Plant(robot, friction_v=0.5)
    traj = CircleTrajectory.paper(robot)
    step = 2 * math.pi / 2**16
    beta = 1.0 - math.exp(-2.0 * math.pi * cutoff * DT)
    q, v = np.array(traj.sample(0.0)[0]), np.zeros(robot.nv)
    q_prev, v_hat, sq, count = None, np.zeros(robot.nv), 0.0, 0
    for k in range(int(round(duration / DT))):
        t = k * DT
        q_d, v_d, a_d = traj.sample(t)
        if t >= duration - 2.0:
            e = np.asarray(q_d) - q
            sq, count = sq + float(e @ e), count + 1
        q_m = np.round(q / step) * step
        raw = v_hat if q_prev is None else (q_m - q_prev) / DT
        q_prev, v_hat = q_m, v_hat + beta * (raw - v_hat)
        tau = np.asarray(ctrl.step(t, q_m, v_hat, q_d, v_d, a_d))  # type: ignore[attr-defined]
        q, v = plant.advance(q, v, tau, t, DT, 1)
    return math.sqrt(sq / count)


def test_matching_the_filters_lag_removes_the_tracking_floor_it_sets(
    cached_robot: Callable[[str], Robot],
) -> None:
    """The two-link circle behind a 20 Hz velocity filter (its lag ``dt/2 + (1 - beta) dt /
    beta`` declared): with the part RobustFEL tracks at least 3x better than without it, and
    below computed torque's error / 3 in the same loop; without it, above that."""
    robot = cached_robot("twolink")
    beta = 1.0 - math.exp(-2.0 * math.pi * 20.0 * DT)
    loop = Loop(velocity_lag=0.5 * DT + (1.0 - beta) * DT / beta)
    matched = _user_loop(robot, RobustFEL(robot, dt=DT, loop=loop), 20.0)
    plain = _user_loop(
        robot, RobustFEL(robot, dt=DT, loop=loop, parts=without(DEFAULT_PARTS, MatchedLag)), 20.0
    )
    ct = _user_loop(robot, ComputedTorque(robot, dt=DT, loop=loop), 20.0)
    print(f"joint RMS: matched {matched:.3g}, unmatched {plain:.3g}, computed torque {ct:.3g} rad")
    assert matched < plain / 3
    assert matched < ct / 3 < plain

    def short(x: float) -> str:
        return f"{x:.1e}".replace("e-0", "e-")

    quoted = (
        f"measures {short(plain)} rad without the part and {short(matched)} with it, against\n"
        f"computed torque's {short(ct)} in the same loop"
    )
    assert quoted in (ROOT / "docs" / "math.md").read_text(encoding="utf-8")
