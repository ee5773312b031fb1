"""The cheaper plant step (issue 7) integrates what a plain RK4 integrates.

``Plant.advance`` runs compiled, joint-by-joint code on Python floats for a few joints and
stacked numpy buffers for more, and evaluates the library's disturbances at a step's three
stage times in one ``at_times`` call.  Each case is checked against a plain RK4 written here
with numpy and ``pin.aba`` (fresh arrays, ``d(t)`` called at every stage), on both paths for
a two-link arm (nv = 2) and a Panda (nv = 7), with friction and Sinusoids, a Sum of
Sinusoids and Noise, a plain lambda, a Step, and nothing, for 1 and 3 substeps.
"""

from __future__ import annotations

import copy
import pickle
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import rfel_pin.simulation.plant as plant_module
from rfel_pin import Robot
from rfel_pin.simulation import Noise, Plant, Sinusoids, Step, Sum, robustness_scenario
from rfel_pin.simulation.disturbance import is_vectorised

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
    return base.friction_v, base.friction_c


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


@pytest.fixture(params=["scalar", "vector"])
def path(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """Every arm through the float path, then through the stacked-buffer path."""
    monkeypatch.setattr(plant_module, "_SCALAR_MAX_DOF", 100 if request.param == "scalar" else 0)
    return str(request.param)


@pytest.mark.parametrize("name", ["twolink", "panda"])
@pytest.mark.parametrize("case", ["sinusoids", "sum", "lambda", "step", "none"])
@pytest.mark.parametrize("substeps", [1, 3])
def test_one_step_equals_the_reference_rk4(
    cached_robot: Callable[[str], Robot], path: str, name: str, case: str, substeps: int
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
@pytest.mark.parametrize("case", ["sinusoids", "sum", "lambda"])
@pytest.mark.parametrize("substeps", [1, 3])
def test_a_run_equals_the_reference_rk4(
    cached_robot: Callable[[str], Robot], path: str, name: str, case: str, substeps: int
) -> None:
    """200 steps under gravity compensation plus a push follow the plain RK4 to 1e-12."""
    robot = cached_robot(name)
    plant = _plant(robot, case)
    data = robot.model.createData()
    q = q_ref = pin.neutral(robot.model)
    v = v_ref = np.zeros(robot.nv)
    for k in range(200):
        tau = pin.computeGeneralizedGravity(robot.model, data, q_ref).copy() + 0.5
        q_ref, v_ref = reference_rk4(plant, q_ref, v_ref, tau, k * DT, DT, substeps)
        q, v = plant.advance(q, v, tau, k * DT, DT, substeps)
    np.testing.assert_allclose(q, q_ref, **TOL)
    np.testing.assert_allclose(v, v_ref, **TOL)


@pytest.mark.parametrize("name", ["twolink", "panda"])
@pytest.mark.parametrize("case", ["sinusoids", "lambda", "none"])
def test_without_friction_equals_the_reference_rk4(
    cached_robot: Callable[[str], Robot], path: str, name: str, case: str
) -> None:
    """A frictionless plant, with or without a disturbance, equals the plain RK4 to 1e-12."""
    robot = cached_robot(name)
    plant = _plant(robot, case, friction=False)
    q, v, tau = _state(robot, 5)
    q_ref, v_ref = reference_rk4(plant, q, v, tau, 0.21, DT, 2)
    q_new, v_new = plant.advance(q, v, tau, 0.21, DT, 2)
    np.testing.assert_allclose(q_new, q_ref, **TOL)
    np.testing.assert_allclose(v_new, v_ref, **TOL)


def test_general_loop_with_nq_not_nv_equals_the_reference_rk4(
    cached_robot: Callable[[str], Robot],
) -> None:
    """The Kinova (continuous joints, nq != nv) keeps pin.integrate and equals the plain RK4."""
    robot = cached_robot("kinova")
    assert robot.nq != robot.nv
    sines = Sinusoids(np.full(robot.nv, 0.5), np.arange(1.0, robot.nv + 1.0))
    plant = Plant(robot, friction_v=0.5, friction_c=0.3, disturbance=sines)
    q, v, tau = _state(robot, 2)
    q_ref, v_ref = reference_rk4(plant, q, v, tau, 0.1, DT, 2)
    q_new, v_new = plant.advance(q, v, tau, 0.1, DT, 2)
    np.testing.assert_allclose(q_new, q_ref, **TOL)
    np.testing.assert_allclose(v_new, v_ref, **TOL)


@pytest.mark.parametrize("name", ["twolink", "panda"])
def test_a_callable_is_called_once_per_distinct_stage_time(
    cached_robot: Callable[[str], Robot], path: str, name: str
) -> None:
    """A user disturbance sees t, t + h/2, t + h per substep, and may return its own buffer."""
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
    assert calls == [0.5, 0.5 + h / 2, 0.5 + h, 0.5 + h + h / 2, 0.5 + h + h]
    q_ref, v_ref = reference_rk4(plant, q, v, tau, 0.5, DT, 2)
    np.testing.assert_allclose(v_new, v_ref, **TOL)


def test_a_disturbance_of_the_wrong_shape_fails_as_before(
    cached_robot: Callable[[str], Robot], path: str
) -> None:
    """A callable that later returns the wrong shape raises numpy's ValueError on both paths."""
    robot = cached_robot("twolink")
    sizes = iter([2, 3])
    plant = Plant(robot, disturbance=lambda t: np.zeros(next(sizes)))
    q, v, tau = _state(robot, 0)
    with pytest.raises(ValueError):
        plant.advance(q, v, tau, 0.0, DT, 1)


@pytest.mark.parametrize("name", ["twolink", "panda"])
def test_changes_to_the_plant_take_effect_at_the_next_step(
    cached_robot: Callable[[str], Robot], path: str, name: str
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
        lambda: plant.disturbance.amplitude.__imul__(3.0),
        lambda: setattr(plant, "disturbance", None),
    ):
        change()
        q_ref, v_ref = reference_rk4(plant, q, v, tau, 0.25, DT, 1)
        q_new, v_new = plant.advance(q, v, tau, 0.25, DT, 1)
        np.testing.assert_allclose(v_new, v_ref, **TOL)


def test_copied_and_unpickled_plants_step_like_the_original(
    cached_robot: Callable[[str], Robot], path: str
) -> None:
    """deepcopy and pickle of a used plant (views of buffers rebuilt) give the same state."""
    robot = cached_robot("twolink")  # a Panda with its meshes takes seconds to copy
    plant = _plant(robot, "sum")
    q, v, tau = _state(robot, 6)
    first = plant.advance(q, v, tau, 0.1, DT, 2)
    for twin in (copy.deepcopy(plant), pickle.loads(pickle.dumps(plant))):
        for a, b in zip(first, twin.advance(q, v, tau, 0.1, DT, 2), strict=True):
            assert np.array_equal(a, b)
    again = plant.advance(q, v, tau, 0.1, DT, 2)
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert again[0] is not first[0] and again[1] is not first[1]  # fresh arrays each call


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
