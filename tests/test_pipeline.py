"""simulate() runs the pipeline of devices.py, with devices and engines chosen by the scenario.

Each control period is sensor -> estimator -> controller -> actuator -> engine.saturate ->
report_saturation -> engine.advance, in that order; what a device changes is what the
controller sees or the engine gets; ``Devices.ideal()`` changes nothing; an engine is picked
by name (``"pinocchio"``, ``"mujoco"``) or given as any object with the Engine methods.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from rfel_pin import Robot
from rfel_pin.controllers import PD, RobustFEL
from rfel_pin.exceptions import InvalidInput, UnknownName
from rfel_pin.simulation import Plant, Scenario, paper_scenario, simulate
from rfel_pin.simulation.devices import Devices, ExactSensor, IdealActuator, PassThrough
from rfel_pin.trajectories import CircleTrajectory

DT = 1e-3


class Log(list[str]):
    """The names of the calls, in order."""


class SpySensor(ExactSensor):
    def __init__(self, log: Log, offset: float = 0.0) -> None:
        self.log, self.offset, self.resets = log, offset, 0

    def measure(self, t: float, q: Any, v: Any) -> Any:
        self.log.append("measure")
        return q + self.offset, v

    def reset(self) -> None:
        self.resets += 1


class SpyEstimator(PassThrough):
    def __init__(self, log: Log) -> None:
        self.log = log

    def update(self, t: float, q_m: Any, v_m: Any) -> Any:
        self.log.append("update")
        return q_m, v_m


class SpyActuator(IdealActuator):
    def __init__(self, log: Log, gain: float = 1.0) -> None:
        self.log, self.gain = log, gain

    def apply(self, t: float, tau: Any) -> Any:
        self.log.append("apply")
        return self.gain * tau


class SpyEngine:
    """A Plant behind the Engine methods, logging them (not a Plant subclass)."""

    engine = "spy"

    def __init__(self, plant: Plant, log: Log) -> None:
        self.plant, self.log, self.robot = plant, log, plant.robot
        self.torque_limit = plant.torque_limit

    def saturate(self, tau: Any) -> Any:
        self.log.append("saturate")
        return self.plant.saturate(tau)

    def advance(self, q: Any, v: Any, tau: Any, t: float, dt: float, substeps: int) -> Any:
        self.log.append("advance")
        return self.plant.advance(q, v, tau, t, dt, substeps)

    def auto_substeps(self, q: Any, dt: float) -> int:
        return self.plant.auto_substeps(q, dt)


class SpyPD(PD):
    def __init__(self, robot: Robot, log: Log) -> None:
        super().__init__(robot, dt=DT)
        self.log = log

    def update(self, *args: Any) -> Any:
        self.log.append("compute")
        return super().update(*args)

    def report_saturation(self, saturated: bool) -> None:
        self.log.append("report")
        super().report_saturation(saturated)


@pytest.fixture(scope="module")
def twolink(cached_robot: Callable[[str], Robot]) -> Robot:
    return cached_robot("twolink")


def test_each_period_runs_the_pipeline_in_order(twolink: Robot) -> None:
    """measure, update, compute, apply, saturate, report, advance per step; none after the last."""
    log = Log()
    sensor = SpySensor(log)
    devices = Devices(sensor, SpyEstimator(log), SpyActuator(log))
    engine = SpyEngine(paper_scenario().plant(twolink, 0), log)  # type: ignore[arg-type]
    result = simulate(
        twolink,
        SpyPD(twolink, log),
        CircleTrajectory.paper(twolink),
        0.003,
        plant=engine,
        devices=devices,
    )
    period = ["measure", "update", "compute", "apply", "saturate", "report", "advance"]
    assert log == period * 3 + period[:-1]
    assert sensor.resets == 1
    assert result.meta["engine"] == "spy" and result.n_samples == 4


def test_devices_change_what_the_controller_sees_and_the_engine_gets(twolink: Robot) -> None:
    """A sensor offset shows in the controller's error; a halving actuator in the applied tau."""
    log = Log()
    circle = CircleTrajectory.paper(twolink)
    offset = 0.01
    devices = Devices(SpySensor(log, offset), SpyEstimator(log), SpyActuator(log, 0.5))
    ctrl = PD(twolink, dt=DT)
    result = simulate(twolink, ctrl, circle, 0.05, devices=devices, plant=Plant(twolink))
    np.testing.assert_allclose(result.e, result.q_d - (result.q + offset), atol=1e-12)
    pd = PD(twolink, dt=DT)  # the controller's torque at the recorded (measured) states
    for k in (0, 17, 50):
        commanded = pd.step(
            result.t[k], result.q[k] + offset, result.v[k], *circle.sample(result.t[k])
        )
        np.testing.assert_allclose(result.tau[k], 0.5 * commanded, rtol=1e-12, atol=1e-12)


def test_ideal_devices_change_nothing(twolink: Robot) -> None:
    """Devices.ideal() given explicitly equals the default run, sample for sample."""
    circle = CircleTrajectory.paper(twolink)
    runs = [
        simulate(twolink, RobustFEL(twolink, dt=DT), circle, 0.2, scenario=paper_scenario(), **kw)
        for kw in ({}, {"devices": Devices.ideal()})
    ]
    for name in ("q", "v", "tau", "e", "tau_r", "weight_norm"):
        assert np.array_equal(getattr(runs[0], name), getattr(runs[1], name)), name
    assert runs[0].meta["devices"] == repr(Devices.ideal())


def test_the_scenario_chooses_the_devices(twolink: Robot) -> None:
    """simulate() uses Scenario.devices(robot, seed); devices= overrides it."""
    log = Log()

    @dataclass(frozen=True)
    class Sensed(Scenario):
        def devices(self, robot: Robot, seed: int = 0) -> Devices:
            log.append(f"devices seed {seed}")
            return Devices(SpySensor(log, 0.02), PassThrough(), IdealActuator())

    circle = CircleTrajectory.paper(twolink)
    result = simulate(twolink, PD(twolink, dt=DT), circle, 0.01, scenario=Sensed(), seed=4)
    assert log[0] == "devices seed 4" and "measure" in log
    np.testing.assert_allclose(result.e, result.q_d - (result.q + 0.02), atol=1e-12)
    assert Scenario().devices(twolink, 0).is_ideal
    log.clear()
    simulate(twolink, PD(twolink, dt=DT), circle, 0.01, scenario=Sensed(), devices=Devices.ideal())
    assert log == []


def test_bad_devices_are_refused_by_name(twolink: Robot) -> None:
    """Not a Devices, or a member without its protocol's methods: InvalidInput naming it."""
    circle = CircleTrajectory.paper(twolink)
    with pytest.raises(InvalidInput, match="devices must be an rfel_pin Devices"):
        simulate(twolink, PD(twolink, dt=DT), circle, 0.01, devices=(1, 2, 3))  # type: ignore[arg-type]
    bad = Devices(ExactSensor(), object(), IdealActuator())  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match="devices.estimator must implement the Estimator"):
        simulate(twolink, PD(twolink, dt=DT), circle, 0.01, devices=bad)


def test_engines_are_chosen_by_name(twolink: Robot) -> None:
    """ "pinocchio" builds a Plant and is recorded; an unknown name is refused listing the
    valid ones, by the scenario and by simulate; plant= and engine= together are refused."""
    scenario = paper_scenario()
    assert type(scenario.plant(twolink, 0, engine="pinocchio")) is Plant
    with pytest.raises(UnknownName, match="bullet") as info:
        scenario.plant(twolink, 0, engine="bullet")
    assert "pinocchio" in str(info.value) and "mujoco" in str(info.value)
    circle = CircleTrajectory.paper(twolink)
    result = simulate(twolink, PD(twolink, dt=DT), circle, 0.01, engine="pinocchio")
    assert result.meta["engine"] == "pinocchio"
    with pytest.raises(UnknownName, match="engine"):
        simulate(twolink, PD(twolink, dt=DT), circle, 0.01, engine="bullet")
    with pytest.raises(InvalidInput, match="either plant"):
        simulate(
            twolink, PD(twolink, dt=DT), circle, 0.01, plant=Plant(twolink), engine="pinocchio"
        )
    with pytest.raises(InvalidInput, match="plant must be None or an engine"):
        simulate(twolink, PD(twolink, dt=DT), circle, 0.01, plant=object())  # type: ignore[arg-type]


def test_a_wrapped_engine_gives_the_plants_run(twolink: Robot) -> None:
    """An Engine that is not a Plant but delegates to one reproduces the Plant's run exactly."""
    circle = CircleTrajectory.paper(twolink)
    plant = paper_scenario().plant(twolink, 0)
    direct = simulate(twolink, RobustFEL(twolink, dt=DT), circle, 0.1, plant=plant)
    wrapped = simulate(
        twolink,
        RobustFEL(twolink, dt=DT),
        circle,
        0.1,
        plant=SpyEngine(plant, Log()),  # type: ignore[arg-type]
    )
    assert np.array_equal(direct.q, wrapped.q) and np.array_equal(direct.tau, wrapped.tau)


def test_mujoco_is_built_with_the_plants_arguments(
    twolink: Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """engine="mujoco" imports MujocoPlant lazily and builds it as Plant would be built
    (a stand-in module here: the real one is the mujoco extra's)."""
    import sys
    import types

    built: list[tuple[Any, dict[str, Any]]] = []

    class FakeMujocoPlant(SpyEngine):
        engine = "mujoco"

        def __init__(self, robot: Robot, **kwargs: Any) -> None:
            built.append((robot, kwargs))
            super().__init__(Plant(robot, **kwargs), Log())

    module = types.ModuleType("rfel_pin.simulation.mujoco_plant")
    module.MujocoPlant = FakeMujocoPlant  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "rfel_pin.simulation.mujoco_plant", module)
    scenario = paper_scenario()
    reference = scenario.plant(twolink, 0)
    engine = scenario.plant(twolink, 0, engine="mujoco")
    assert isinstance(engine, FakeMujocoPlant)
    robot, kwargs = built[0]
    assert robot is reference.robot  # type: ignore[attr-defined]
    assert set(kwargs) == {"friction_v", "friction_c", "disturbance", "torque_limit", "period"}
    assert np.array_equal(kwargs["friction_c"], reference.friction_c)  # type: ignore[attr-defined]
    circle = CircleTrajectory.paper(twolink)
    result = simulate(twolink, PD(twolink, dt=DT), circle, 0.01, scenario=scenario, engine="mujoco")
    assert result.meta["engine"] == "mujoco"
