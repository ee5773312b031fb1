"""The plant's one RK4 integrates what the textbook scheme integrates, at fourth order.

``Plant.advance`` is :func:`~rfel_pin.simulation.plant.rk4_step` over the substeps, with the
forward dynamics of (9) (``pin.aba``) at each stage.  Checked here against a plain RK4
written in the test (fresh arrays, ``d(t)`` at every stage), against its own order of
convergence and energy balance (independent of any implementation), on the manifold of a
continuous joint, and for the torque limits against ``np.clip``.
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
from rfel_pin.simulation import Noise, Plant, Sinusoids, Step, Sum, robustness_scenario
from rfel_pin.simulation.plant import rk4_step

DT = 1e-3
TOL = {"rtol": 1e-12, "atol": 1e-12}


def reference_rk4(
    plant: Plant, q: Any, v: Any, tau: Any, t: float, dt: float, substeps: int
) -> tuple[Any, Any]:
    """RK4 as in the textbook: ``qdd = aba(q, v, tau - f(v) + d(t))`` at each stage."""
    model, data = plant.model, plant.model.createData()
    fv, fc, v_eps, d = plant.friction_v, plant.friction_c, plant.v_eps, plant.disturbance

    def acc(q: Any, v: Any, t: float) -> Any:
        total = tau - (fv * v + fc * np.tanh(v / v_eps))
        if d is not None:
            total = total + np.array(d(t), dtype=float)
        return pin.aba(model, data, q, v, total).copy()

    h = dt / substeps
    for k in range(substeps):
        tk = t + k * h
        a1 = acc(q, v, tk)
        q2, v2 = pin.integrate(model, q, 0.5 * h * v), v + 0.5 * h * a1
        a2 = acc(q2, v2, tk + 0.5 * h)
        q3, v3 = pin.integrate(model, q, 0.5 * h * v2), v + 0.5 * h * a2
        a3 = acc(q3, v3, tk + 0.5 * h)
        q4, v4 = pin.integrate(model, q, h * v3), v + h * a3
        a4 = acc(q4, v4, tk + h)
        q = pin.integrate(model, q, (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4))
        v = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return q, v


def _friction(robot: Robot) -> tuple[Any, Any]:
    """The paper's friction on the two-link arm, the robustness scenario's on the Panda."""
    if robot.nv == 2:
        return 2.0, 1.5
    base = robustness_scenario().plant(robot, 0)
    return base.friction_v, base.friction_c  # type: ignore[attr-defined]


def _disturbance(case: str, n: int) -> Any:
    sines = Sinusoids(np.linspace(2.0, 1.0, n), np.resize([3.0, 5.0], n), np.resize([0, 1.6], n))
    if case == "sinusoids":
        return sines
    if case == "sum":
        return Sum(sines, Noise(0.5, n, seed=3, hold=DT))
    if case == "lambda":
        return lambda t: 0.3 * np.cos(2.0 * t + np.arange(n))
    if case == "step":
        return Step(0.4, np.linspace(-1.0, 1.0, n))
    return None


def _plant(robot: Robot, case: str, friction: bool = True) -> Plant:
    fv, fc = _friction(robot) if friction else (0.0, 0.0)
    return Plant(robot, friction_v=fv, friction_c=fc, disturbance=_disturbance(case, robot.nv))


def _state(robot: Robot, seed: int) -> tuple[Any, Any, Any]:
    rng = np.random.default_rng(seed)
    q = robot.random_configuration(rng)
    return q, rng.normal(size=robot.nv), rng.normal(size=robot.nv) * 3.0


@pytest.mark.parametrize("name", ["twolink", "panda"])
@pytest.mark.parametrize("case", ["sinusoids", "sum", "lambda", "step", "none"])
@pytest.mark.parametrize("substeps", [1, 3])
def test_one_step_equals_the_reference_rk4(
    cached_robot: Callable[[str], Robot], name: str, case: str, substeps: int
) -> None:
    """One advance from a few states and times equals the plain RK4 to 1e-12."""
    robot = cached_robot(name)
    plant = _plant(robot, case)
    for seed, t in enumerate((0.0, 0.37, 0.3995, 4.0955)):  # 0.3995: the Step; 4.0955: Noise block
        q, v, tau = _state(robot, seed)
        q_ref, v_ref = reference_rk4(plant, q, v, tau, t, DT, substeps)
        q_new, v_new = plant.advance(q, v, tau, t, DT, substeps)
        np.testing.assert_allclose(q_new, q_ref, **TOL)
        np.testing.assert_allclose(v_new, v_ref, **TOL)


@pytest.mark.parametrize("name", ["twolink", "panda"])
def test_a_run_equals_the_reference_rk4(cached_robot: Callable[[str], Robot], name: str) -> None:
    """200 steps under gravity compensation plus a push follow the plain RK4 to 1e-12."""
    robot = cached_robot(name)
    plant = _plant(robot, "sum")
    data = robot.model.createData()
    q = q_ref = pin.neutral(robot.model)
    v = v_ref = np.zeros(robot.nv)
    for k in range(200):
        tau = pin.computeGeneralizedGravity(robot.model, data, q_ref).copy() + 0.5
        q_ref, v_ref = reference_rk4(plant, q_ref, v_ref, tau, k * DT, DT, 2)
        q, v = plant.advance(q, v, tau, k * DT, DT, 2)
    np.testing.assert_allclose(q, q_ref, **TOL)
    np.testing.assert_allclose(v, v_ref, **TOL)


@pytest.mark.parametrize("name", ["twolink", "panda"])
def test_rk4_converges_at_fourth_order(cached_robot: Callable[[str], Robot], name: str) -> None:
    """Halving the step divides the error over 20 ms of a free swing by about 2^4 = 16."""
    robot = cached_robot(name)
    plant = Plant(robot, friction_v=0.3, disturbance=_disturbance("sinusoids", robot.nv))
    q0, v0, _ = _state(robot, 3)
    tau = np.zeros(robot.nv)

    def end(substeps: int) -> Any:
        return plant.advance(q0, v0, tau, 0.0, 0.02, substeps)[1]

    fine = end(256)
    errors = [np.abs(end(s) - fine).max() for s in (2, 4, 8)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(11.0 < r < 22.0 for r in ratios), (errors, ratios)


def test_energy_is_conserved_without_friction_or_torque(
    cached_robot: Callable[[str], Robot],
) -> None:
    """A free, frictionless Panda keeps its energy T + U to 1e-9 relative over 0.5 s."""
    robot = cached_robot("panda")
    plant = Plant(robot, torque_limit=None)
    q, v, tau = robot.neutral() + 0.3, np.full(robot.nv, 0.5), np.zeros(robot.nv)
    model, data = robot.model, robot.model.createData()

    def energy(q: Any, v: Any) -> float:
        return float(pin.computeKineticEnergy(model, data, q, v)) + float(
            pin.computePotentialEnergy(model, data, q)
        )

    start = energy(q, v)
    for k in range(500):
        q, v = plant.advance(q, v, tau, k * DT, DT, 1)
    assert abs(energy(q, v) - start) <= 1e-9 * abs(start)


def test_continuous_joints_stay_on_their_circle(cached_robot: Callable[[str], Robot]) -> None:
    """The Kinova (continuous joints, nq != nv) equals the plain RK4, and each (cos, sin)
    pair of q keeps unit norm to 1e-12 over 200 steps."""
    robot = cached_robot("kinova")
    assert robot.nq != robot.nv
    sines = Sinusoids(np.full(robot.nv, 0.5), np.arange(1.0, robot.nv + 1.0))
    plant = Plant(robot, friction_v=0.5, friction_c=0.3, disturbance=sines)
    q, v, tau = _state(robot, 2)
    q_ref, v_ref = reference_rk4(plant, q, v, tau, 0.1, DT, 2)
    q_new, v_new = plant.advance(q, v, tau, 0.1, DT, 2)
    np.testing.assert_allclose(q_new, q_ref, **TOL)
    np.testing.assert_allclose(v_new, v_ref, **TOL)
    pairs = [j for j in robot.model.joints[1:] if j.nq == 2]
    assert pairs
    for k in range(200):
        q, v = plant.advance(q, v, tau, k * DT, DT, 1)
    for j in pairs:
        assert abs(np.hypot(q[j.idx_q], q[j.idx_q + 1]) - 1.0) < 1e-12


def test_rk4_step_on_a_linear_oscillator() -> None:
    """rk4_step on ``qdd = -w^2 q`` gives the textbook RK4 amplification of the exact
    solution: after one step of ``x = w h``, ``q = 1 - x^2/2 + x^4/24``."""
    model = pin.Model()
    model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "x")
    w, h = 3.0, 0.05
    u = (None, None, None)  # no input
    q, v = rk4_step(model, lambda q, v, u: -(w**2) * q, np.array([1.0]), np.array([0.0]), h, u)
    x = w * h
    assert q[0] == pytest.approx(1.0 - x**2 / 2 + x**4 / 24, abs=1e-15)
    assert v[0] == pytest.approx(w * (-x + x**3 / 6), abs=1e-15)


@pytest.mark.parametrize("name", ["twolink", "panda"])
def test_a_callable_is_called_at_the_stage_times(
    cached_robot: Callable[[str], Robot], name: str
) -> None:
    """A user disturbance is sampled once at each stage time, t + k h/2 for k = 0 .. 2
    substeps (the two middle stages of a substep share theirs), and may return a buffer of its
    own that it overwrites at the next call."""
    robot = cached_robot(name)
    calls: list[float] = []
    buffer = np.zeros(robot.nv)

    def d(t: float) -> Any:
        calls.append(t)
        buffer[:] = np.sin(t + np.arange(robot.nv))
        return buffer

    plant = Plant(robot, friction_v=1.0, friction_c=0.5, disturbance=d)
    q, v, tau = _state(robot, 1)
    calls.clear()  # Plant() called d(0) once to check it
    q_new, v_new = plant.advance(q, v, tau, 0.5, DT, 2)
    h = DT / 2
    assert calls == [0.5, 0.5 + h / 2, 0.5 + h, (0.5 + h) + h / 2, 0.5 + 2 * h]
    q_ref, v_ref = reference_rk4(plant, q, v, tau, 0.5, DT, 2)
    np.testing.assert_allclose(v_new, v_ref, **TOL)


def test_a_disturbance_may_return_a_list(cached_robot: Callable[[str], Robot]) -> None:
    """A user's ``d(t)`` returning a plain list gives what the plain RK4 gives."""
    robot = cached_robot("twolink")
    plant = Plant(robot, friction_v=0.5, disturbance=lambda t: [math.sin(t), 0.5])
    q, v, tau = _state(robot, 2)
    for substeps in (1, 3):
        q_ref, v_ref = reference_rk4(plant, q, v, tau, 0.2, DT, substeps)
        q_new, v_new = plant.advance(q, v, tau, 0.2, DT, substeps)
        np.testing.assert_allclose(q_new, q_ref, **TOL)
        np.testing.assert_allclose(v_new, v_ref, **TOL)


@pytest.mark.parametrize("name", ["twolink", "panda"])
def test_changes_to_the_plant_take_effect_at_the_next_step(
    cached_robot: Callable[[str], Robot], name: str
) -> None:
    """A new disturbance object, and friction or sinusoid arrays changed in place, are used."""
    robot = cached_robot(name)
    plant = _plant(robot, "sinusoids")
    q, v, tau = _state(robot, 4)
    plant.advance(q, v, tau, 0.0, DT, 1)
    plant.disturbance = _disturbance("sum", robot.nv)
    for change in (
        lambda: None,
        lambda: plant.friction_v.__imul__(1.5),
        lambda: setattr(plant, "disturbance", _disturbance("sinusoids", robot.nv)),
        lambda: plant.disturbance.amplitude.__imul__(3.0),  # type: ignore[union-attr]
        lambda: setattr(plant, "disturbance", None),
    ):
        before = plant.advance(q, v, tau, 0.25, DT, 1)[1]
        change()
        q_ref, v_ref = reference_rk4(plant, q, v, tau, 0.25, DT, 1)
        q_new, v_new = plant.advance(q, v, tau, 0.25, DT, 1)
        np.testing.assert_allclose(v_new, v_ref, **TOL)
        assert before is not v_new


def test_copied_and_unpickled_plants_step_like_the_original(
    cached_robot: Callable[[str], Robot],
) -> None:
    """deepcopy and pickle of a used plant give the same state, in fresh arrays."""
    robot = cached_robot("twolink")  # a Panda with its meshes takes seconds to copy
    plant = _plant(robot, "sum")
    q, v, tau = _state(robot, 6)
    first = plant.advance(q, v, tau, 0.1, DT, 2)
    for twin in (copy.deepcopy(plant), pickle.loads(pickle.dumps(plant))):
        for a, b in zip(first, twin.advance(q, v, tau, 0.1, DT, 2), strict=True):
            assert np.array_equal(a, b)
    again = plant.advance(q, v, tau, 0.1, DT, 2)
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert again[0] is not first[0] and again[1] is not first[1]


@pytest.mark.parametrize("name", ["twolink", "panda"])
def test_saturate_is_np_clip_with_a_per_joint_flag(
    cached_robot: Callable[[str], Robot], name: str
) -> None:
    """The clipped torque is np.clip's, flagged when any joint moved (a NaN counts)."""
    robot = cached_robot(name)
    limit = np.linspace(1.0, 2.0, robot.nv)
    plant = Plant(robot, torque_limit=limit)
    ulp = np.spacing(limit)
    cases = [0.5 * limit, limit, -limit, limit + ulp, -limit - ulp, limit - ulp, 3.0 * limit]
    cases.append(np.where(np.arange(robot.nv) == 1, np.nan, 0.0))
    cases.append(np.where(np.arange(robot.nv) == 0, -np.inf, 0.1))
    for tau in cases:
        clipped, flag = plant.saturate(tau)
        expected = np.clip(tau, -limit, limit)
        assert np.array_equal(clipped, expected, equal_nan=True)
        outside = np.isnan(tau) | (np.abs(tau) > limit)
        assert flag is bool(outside.any())
    unlimited = Plant(robot, torque_limit=None)
    tau = 1e9 * np.ones(robot.nv)
    assert unlimited.saturate(tau) == (tau, False)
