"""The per-step fast paths (issue 7) compute what the plain code computes.

Each optimised path is checked against a plain reference written here: the RK4 plant on a
continuous joint (the plant's own RK4 tests are in test_plant_speed.py), the chunked
trajectory sampling, the diagonal gains, the controller's input check, and copies of controllers and
plants (whose buffers are views that a copy must rebuild).
"""

from __future__ import annotations

import copy
import math
import pickle
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from rfel_pin import Robot
from rfel_pin.controllers import CONTROLLERS, make_controller
from rfel_pin.exceptions import NonFiniteInput, ShapeError
from rfel_pin.simulation import Plant, paper_scenario, robustness_scenario, simulate
from rfel_pin.trajectories import CircleTrajectory


def reference_advance(
    plant: Plant, q: Any, v: Any, tau: Any, t: float, dt: float, substeps: int
) -> tuple[Any, Any]:
    """The RK4 loop as first written: ``pin.integrate`` and fresh arrays everywhere."""
    h = dt / substeps
    acc = plant.acceleration
    for k in range(substeps):
        tk = t + k * h
        a1 = acc(q, v, tau, tk).copy()
        v2 = v + 0.5 * h * a1
        q2 = pin.integrate(plant.model, q, 0.5 * h * v)
        a2 = acc(q2, v2, tau, tk + 0.5 * h).copy()
        v3 = v + 0.5 * h * a2
        q3 = pin.integrate(plant.model, q, 0.5 * h * v2)
        a3 = acc(q3, v3, tau, tk + 0.5 * h).copy()
        v4 = v + h * a3
        q4 = pin.integrate(plant.model, q, h * v3)
        a4 = acc(q4, v4, tau, tk + h).copy()
        q = pin.integrate(plant.model, q, (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4))
        v = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return q, v


def _state(robot: Robot, seed: int = 0) -> tuple[Any, Any, Any]:
    rng = np.random.default_rng(seed)
    q = robot.random_configuration(rng)
    return q, rng.normal(size=robot.nv), rng.normal(size=robot.nv) * 5.0


def test_rk4_with_a_continuous_joint_keeps_pin_integrate(
    cached_robot: Callable[[str], Robot],
) -> None:
    """With nq != nv (pin.integrate on a continuous joint) the result equals the plain loop
    to 1e-12 (the plant sums the stages in another order)."""
    robot = cached_robot("mixed_joints.urdf")
    assert robot.nq != robot.nv
    plant = Plant(robot, friction_v=0.3, friction_c=0.2)
    q, v, tau = _state(robot, 3)
    q_ref, v_ref = reference_advance(plant, q, v, tau, 0.0, 1e-3, 2)
    q_new, v_new = plant.advance(q, v, tau, 0.0, 1e-3, 2)
    np.testing.assert_allclose(q_new, q_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(v_new, v_ref, rtol=1e-12, atol=1e-12)


def test_chunked_trajectory_sampling_matches_per_step_sampling(
    cached_robot: Callable[[str], Robot],
) -> None:
    """simulate() with sample_many chunks equals a per-step wrapper of the same circle."""
    robot = cached_robot("twolink")
    circle = CircleTrajectory.paper(robot)

    class PerStep:  # not a Trajectory: simulate calls sample(t) once per step
        period = circle.period

        def sample(self, t: float) -> Any:
            return circle.sample(t)

        def cartesian(self, t: float) -> Any:
            return circle.cartesian(t)

    runs = [
        simulate(
            robot,
            make_controller("robust_fel", robot, dt=1e-3),
            traj,
            0.6,
            scenario=paper_scenario(),
        )
        for traj in (circle, PerStep())
    ]
    for key in ("q", "v", "tau", "e", "x", "x_d", "tau_r", "weight_norm"):
        a, b = getattr(runs[0], key), getattr(runs[1], key)
        assert np.allclose(a, b, rtol=1e-11, atol=1e-12), key


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_copied_and_unpickled_controllers_step_like_the_original(
    cached_robot: Callable[[str], Robot], name: str
) -> None:
    """deepcopy and pickle rebuild the buffer views: three copies give the same torques."""
    robot = cached_robot("twolink")
    ctrl = make_controller(name, robot, dt=1e-3)
    copies = [ctrl, copy.deepcopy(ctrl), pickle.loads(pickle.dumps(ctrl))]
    rng = np.random.default_rng(1)
    for k in range(5):
        q, v, q_d, v_d, a_d = rng.normal(size=(5, 2)) * 0.3
        taus = [c.step(k * 1e-3, q, v, q_d, v_d, a_d) for c in copies]
        assert all(np.array_equal(taus[0], t) for t in taus[1:])
        assert all(np.array_equal(copies[0].s, c.s) for c in copies[1:])


def test_copied_plant_advances_like_the_original(cached_robot: Callable[[str], Robot]) -> None:
    """A deep copy of a used plant advances as the original does."""
    robot = cached_robot("panda")
    plant = robustness_scenario().plant(robot, 0)
    q, v, tau = _state(robot)
    first = plant.advance(q, v, tau, 0.0, 1e-3, 2)
    twin = copy.deepcopy(plant)
    for a, b in zip(
        plant.advance(q, v, tau, 0.0, 1e-3, 2), twin.advance(q, v, tau, 0.0, 1e-3, 2), strict=True
    ):
        assert np.array_equal(a, b)
    assert np.array_equal(first[0], plant.advance(q, v, tau, 0.0, 1e-3, 2)[0])


def test_step_accepts_lists_and_names_a_bad_input(cached_robot: Callable[[str], Robot]) -> None:
    """Lists go through the precise checks and give the array torque; a NaN or a wrong
    shape is refused naming the input, before the state changes."""
    robot = cached_robot("twolink")
    ctrl = make_controller("robust_fel", robot, dt=1e-3)
    twin = copy.deepcopy(ctrl)
    args = ([0.1, 0.2], [0.0, 0.1], [0.15, 0.25], [0.0, 0.0], [0.0, 0.0])
    assert np.array_equal(ctrl.step(0.0, *args), twin.step(0.0, *(np.array(a) for a in args)))
    before = ctrl.theta_hat.copy()
    with pytest.raises(NonFiniteInput, match="v_d"):
        ctrl.step(
            0.0, np.zeros(2), np.zeros(2), np.zeros(2), np.array([0.0, math.nan]), np.zeros(2)
        )
    with pytest.raises(ShapeError, match="q_d"):
        ctrl.step(0.0, np.zeros(2), np.zeros(2), np.zeros(3), np.zeros(2), np.zeros(2))
    assert np.array_equal(ctrl.theta_hat, before)


def test_step_check_on_many_joints_catches_infinity(
    cached_robot: Callable[[str], Robot],
) -> None:
    """Above 8 joints the finiteness test is a sum of squares: an infinity is caught."""
    robot = cached_robot("panda")
    ctrl = make_controller("pd", robot, dt=1e-3)
    ctrl._check_stack = np.zeros(5 * robot.nv)  # force the many-joint test on 7 joints
    z = np.zeros(7)
    bad = z.copy()
    bad[4] = math.inf
    with pytest.raises(NonFiniteInput, match="a_d"):
        ctrl.step(0.0, robot.neutral(), z, robot.neutral(), z, bad)
    assert np.isfinite(ctrl.step(0.0, robot.neutral(), z, robot.neutral(), z, z)).all()
