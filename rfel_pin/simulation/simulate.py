"""The simulation loop: trajectory -> devices and controller -> engine, into a SimulationResult.

One control period, in the order of :mod:`~rfel_pin.simulation.devices`::

    q_m, v_m      = sensor.measure(t, q, v)
    q_hat, v_hat  = estimator.update(t, q_m, v_m)
    signals       = controller.compute(t, q_hat, v_hat, q_d, v_d, a_d)
    tau_act       = actuator.apply(t, signals.tau)
    tau, clipped  = engine.saturate(tau_act)
    controller.report_saturation(clipped)
    q, v          = engine.advance(q, v, tau, t, dt, substeps)

The controller's public :meth:`~rfel_pin.controllers.Controller.compute` runs inside the loop
and returns the period's signals, which the recorder keeps; a non-finite or runaway signal
stops the run as diverged (:mod:`~rfel_pin.simulation.divergence`).
"""

from __future__ import annotations

import math
import time as _time
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from .. import _validation as check
from .._validation import FloatArray
from ..bases import Basis, ColumnSubset, PinocchioBasis, Table1Basis
from ..controllers.base import Controller, Signals
from ..exceptions import ControllerDiverged, InvalidInput, NonFiniteInput, SimulationDiverged
from ..robot import Robot
from .devices import Actuator, Devices, Engine, Estimator, Sensor
from .divergence import DivergenceLimits, estimates_finite
from .observer import Observer
from .recording import EndEffector, Recorder, Reference
from .result import SimulationResult
from .scenario import Scenario, check_seed


def simulate(
    robot: Robot,
    controller: Controller,
    trajectory: Any,
    duration: float | None = None,
    *,
    scenario: Scenario | None = None,
    plant: Engine | None = None,
    engine: str | None = None,
    devices: Devices | None = None,
    seed: int = 0,
    q0: Any = None,
    v0: Any = None,
    substeps: int | None = None,
    record_every: int = 1,
    observers: Sequence[Observer] = (),
    on_divergence: str = "raise",
    lyapunov: bool = False,
    progress: Any = None,
) -> SimulationResult:
    """Run ``controller`` on a simulated arm tracking ``trajectory``.

    Each control period ``dt = controller.dt``: sample ``(q_d, v_d, a_d)`` at ``t``, measure
    and estimate the state (the devices), compute the torque, pass it through the actuator,
    clip it at the engine's torque limits (and tell the controller, which then freezes its
    learning), and integrate the engine over ``dt`` with the torque held.

    Args:
        robot: the controller's model of the arm (the plant defaults to the same arm).
        controller: any :class:`~rfel_pin.controllers.Controller` built for ``robot``.  One
            built without ``loop=`` that has not stepped gets the devices' loop
            (:meth:`Devices.loop <rfel_pin.simulation.devices.Devices.loop>`) declared
            (:meth:`~rfel_pin.controllers.Controller.declare_loop`) before the first period.
        trajectory: has ``sample(t) -> (q_d, v_d, a_d)``; ``cartesian(t)`` and ``period``
            are used when present.
        duration: simulated time [s]; default the scenario's.
        scenario: plant conditions (friction, disturbance, parameter error, payload) and
            devices; default the ideal plant with torque limits and ideal devices.
        plant: an explicit engine (a :class:`~rfel_pin.simulation.Plant`, or any object with
            the :class:`~rfel_pin.simulation.devices.Engine` methods); then the scenario's
            plant conditions are not used.
        engine: the engine the scenario's plant is built in, ``"pinocchio"`` or ``"mujoco"``
            (see :meth:`Scenario.plant`); default the scenario's :attr:`Scenario.engine`;
            not with ``plant``.
        devices: sensor, estimator and actuator; default the scenario's
            (:meth:`Scenario.devices`).
        seed: seed of everything random in the scenario (parameter errors, noise).
        q0, v0: initial state; default at rest at ``q_d(0)``.
        substeps: integration substeps per control period; default the engine's choice.
        record_every: keep every k-th control step.
        observers: live viewers etc. (see :class:`~rfel_pin.simulation.observer.Observer`).
        on_divergence: ``"raise"`` (raise :class:`SimulationDiverged` carrying the partial
            result) or ``"stop"`` (return the partial result with ``status="diverged"``).
        lyapunov: record the controller's Lyapunov function (22)/(32) with the plant's true
            parameters (``RobustFEL`` and ``AdaptiveFEL`` only).
        progress: a callable ``progress(fraction)`` called about 100 times, or ``None``.

    Returns:
        The :class:`SimulationResult`.  On Ctrl-C the run stops, warns, and returns what it
        has with ``status="interrupted"``.

    Raises:
        InvalidInput: a bad argument (named in the message).
        UnknownName: an unknown ``engine``.
        SimulationDiverged: a signal ran away (``on_divergence="raise"``); the message names
            the signal, joint, bound and the likely cause (see
            :mod:`~rfel_pin.simulation.divergence`).
    """
    _check_models(robot, controller, plant, scenario)
    if duration is None:
        if scenario is None:
            raise InvalidInput("give a duration [s] or a scenario that has one")
        duration = scenario.duration
    duration = check.positive("duration", duration)
    dt = controller.dt
    n_steps = int(round(duration / dt))
    if n_steps < 1:
        raise InvalidInput(
            f"duration must be at least one control period dt = {dt:g} s; got {duration:g} s"
        )
    record_every = _count("record_every", record_every)
    if on_divergence not in ON_DIVERGENCE:
        raise InvalidInput(
            f"on_divergence must be one of {', '.join(map(repr, ON_DIVERGENCE))}; "
            f"got {on_divergence!r}"
        )
    seed = check_seed(seed)
    if progress is not None and not callable(progress):
        raise InvalidInput(
            f"progress must be None or a callable progress(fraction); got {progress!r}"
        )
    _check_observers(observers)
    q_d0 = _check_trajectory(trajectory, robot)
    if plant is not None and engine is not None:
        raise InvalidInput("give either plant= (an engine object) or engine= (a name), not both")
    if plant is None:
        plant = (scenario or Scenario()).plant(robot, seed, engine=engine)
    if devices is None:
        devices = (scenario or Scenario()).devices(robot, seed)
    _check_devices(devices)
    if lyapunov and not hasattr(controller, "lyapunov"):
        raise InvalidInput(
            f"lyapunov=True needs a controller with a Lyapunov function (RobustFEL, "
            f"AdaptiveFEL); {type(controller).__name__} has none"
        )

    q = q_d0.copy() if q0 is None else check.vector("q0", q0, robot.nq).copy()
    v = np.zeros(robot.nv) if v0 is None else check.vector("v0", v0, robot.nv).copy()
    if substeps is None:
        substeps = plant.auto_substeps(q, dt)
    substeps = _count("substeps", substeps)

    # every argument checked: the controller changes only now
    if not controller.loop_declared and controller.steps == 0:
        controller.declare_loop(devices.loop(dt))  # the devices' loop sizes its default gains
    limits = DivergenceLimits.of(robot, q)
    # an rfel_pin engine's _advance is its advance without input checks (checked here once)
    advance = getattr(plant, "_advance", plant.advance)
    sensor, estimator, actuator = devices
    for device in devices:
        device.reset()
    theta_true = _true_parameters(controller, plant) if lyapunov else None
    reference = Reference(trajectory, dt, robot, steps=n_steps + 1)
    rec = Recorder(robot, n_steps // record_every + 1)
    ee = EndEffector(robot)
    meta = {
        "robot": robot.name,
        "controller": type(controller).__name__,
        "controller_repr": repr(controller),
        "loop": repr(controller.loop),
        "scenario": scenario.name if scenario is not None else "custom",
        "engine": getattr(plant, "engine", type(plant).__name__),
        "plant": repr(plant),
        "devices": repr(devices),
        "dt": dt,
        "duration": duration,
        "substeps": substeps,
        "record_every": record_every,
        "seed": seed,
        "period": getattr(trajectory, "period", None),
        "trajectory": repr(trajectory),
    }
    live = list(observers)
    tick = max(1, n_steps // 100)
    status, failure = "completed", None
    k = 0
    try:
        for obs in list(live):
            _notify(live, obs, "on_start", robot, trajectory, duration, dt)
        for k in range(n_steps + 1):
            t = k * dt
            q_d, v_d, a_d, x_d = reference.at(k)
            record = k % record_every == 0
            lyap = math.nan
            if record and theta_true is not None:  # V of the true state, before this step learns
                m_true = plant.robot.mass_matrix(q)  # type: ignore[attr-defined]
                lyap = controller.lyapunov(q, v, q_d, v_d, m_true, theta_true)  # type: ignore[attr-defined]
            q_m, v_m = sensor.measure(t, q, v)
            q_hat, v_hat = estimator.update(t, q_m, v_m)
            try:
                signals = controller.compute(t, q_hat, v_hat, q_d, v_d, a_d)
            except (ControllerDiverged, NonFiniteInput):  # a non-finite input or torque
                nan = np.full(robot.nv, math.nan)  # recorded, and stops the run below
                signals = Signals(t, nan, nan, nan, nan, nan, nan, nan, math.nan, math.nan)
            tau_act = actuator.apply(t, signals.tau)
            tau, saturated = plant.saturate(tau_act)
            controller.report_saturation(saturated)
            if record:
                x = ee.position(q)
                rec.add(t, q, v, q_d, v_d, x, x_d, tau, signals, lyap)
                for obs in list(live):
                    _notify(live, obs, "on_step", k, t, q, x.copy(), x_d)
            bad: tuple[str, int | None] | None = limits.exceeded(v, tau)
            if bad is None and not estimates_finite(controller):
                bad = ("estimate", None)
            if bad is not None:
                state = {"q": q, "v": v, "tau": tau}
                status, failure = "diverged", (k, t, *bad, state, (q_d, v_d, a_d))
                break
            if k == n_steps:
                break
            q, v = advance(q, v, tau, t, dt, substeps)
            if progress is not None and k % tick == 0:
                progress(k / n_steps)
    except KeyboardInterrupt:  # Ctrl-C, or raised by an observer or the trajectory
        status = "interrupted"
        meta["interrupted"] = f"at step {k} (t = {k * dt:.4f} s)"
        warnings.warn(
            f"simulation interrupted at step {k} (t = {k * dt:.3f} s); returning the partial "
            f"result ({rec.n} samples, status 'interrupted')",
            RuntimeWarning,
            stacklevel=2,
        )
    if progress is not None:
        progress(1.0)
    meta["status_time"] = _time.strftime("%Y-%m-%dT%H:%M:%S")
    result = rec.result(meta, status)
    for obs in list(live):
        _notify(live, obs, "on_end", result)
    if failure is not None:
        step, t_fail, quantity, joint, state, desired = failure
        value = float(state[quantity][joint]) if joint is not None else math.nan
        cause = limits.likely_cause(
            robot, controller, quantity, joint, desired, getattr(plant, "torque_limit", None)
        )
        message = (
            f"simulation diverged at step {step} (t = {t_fail:.4f} s): "
            f"{limits.describe(robot, quantity, joint, value)}. Likely cause: {cause}. The "
            f"partial result up to that step is attached (SimulationDiverged.result, or "
            f"on_divergence='stop')"
        )
        meta["failure"] = message
        if on_divergence == "raise":
            raise SimulationDiverged(
                message, step=step, time=t_fail, joint=joint, quantity=quantity, result=result
            )
    return result


#: Values of ``simulate(on_divergence=...)``.
ON_DIVERGENCE = ("raise", "stop")

_OBSERVER_METHODS = ("on_start", "on_step", "on_end")


def _count(name: str, value: Any) -> int:
    """``value`` as an integer >= 1, or a typed error naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InvalidInput(f"{name} must be an integer >= 1; got {value!r}")
    return int(value)


def _same_arm(a: Robot, b: Robot) -> bool:
    return a is b or (a.nq == b.nq and a.nv == b.nv and list(a.model.names) == list(b.model.names))


def _check_models(robot: Any, controller: Any, plant: Any, scenario: Any) -> None:
    """The robot, controller, plant and scenario of a run fit together."""
    if not isinstance(robot, Robot):
        raise InvalidInput(f"robot must be an rfel_pin.Robot; got {type(robot).__name__}")
    if not isinstance(controller, Controller):
        raise InvalidInput(
            f"controller must be an rfel_pin Controller (see rfel_pin.controllers); "
            f"got {controller!r}"
        )
    if plant is not None and not isinstance(plant, Engine):
        raise InvalidInput(
            f"plant must be None or an engine (an rfel_pin Plant, or an object with "
            f"torque_limit, saturate, advance and auto_substeps); got {plant!r}"
        )
    arms = [("controller", controller.robot)]
    plant_robot = getattr(plant, "robot", None)
    if isinstance(plant_robot, Robot):
        arms.append(("plant", plant_robot))
    for owner, other in arms:
        if not _same_arm(other, robot):
            raise InvalidInput(
                f"{owner} was built for robot {other.name!r} (nq={other.nq}, nv={other.nv}, "
                f"joints {other.joint_names}), not for {robot.name!r} (nq={robot.nq}, "
                f"nv={robot.nv}, joints {robot.joint_names}); build it for the simulated robot"
            )
    if scenario is not None and not isinstance(scenario, Scenario):
        raise InvalidInput(f"scenario must be None or an rfel_pin Scenario; got {scenario!r}")


def _check_devices(devices: Any) -> None:
    """``devices`` is a :class:`Devices` whose members follow their protocols."""
    if not isinstance(devices, Devices):
        raise InvalidInput(
            f"devices must be an rfel_pin Devices(sensor, estimator, actuator); got {devices!r}"
        )
    for role, device, protocol in zip(
        Devices._fields, devices, (Sensor, Estimator, Actuator), strict=True
    ):
        if not isinstance(device, protocol):
            raise InvalidInput(
                f"devices.{role} must implement the {protocol.__name__} protocol "
                f"(see rfel_pin.simulation.devices); got {device!r}"
            )


def _check_trajectory(trajectory: Any, robot: Robot) -> FloatArray:
    """``q_d(0)`` after checking that ``trajectory.sample(0.0)`` fits ``robot``."""
    if not callable(getattr(trajectory, "sample", None)):
        raise InvalidInput(
            f"trajectory must have a sample(t) method returning (q_d, v_d, a_d); got {trajectory!r}"
        )
    owner = getattr(trajectory, "robot", None)
    if isinstance(owner, Robot) and not _same_arm(owner, robot):
        raise InvalidInput(
            f"trajectory was built for robot {owner.name!r} (nq={owner.nq}, nv={owner.nv}), "
            f"not for {robot.name!r} (nq={robot.nq}, nv={robot.nv})"
        )
    try:
        q_d, v_d, a_d = trajectory.sample(0.0)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(
            f"trajectory.sample(0.0) must return (q_d, v_d, a_d); it raised {exc!r}"
        ) from exc
    check.vector("trajectory.sample(0.0) q_d", q_d, robot.nq)
    check.vector("trajectory.sample(0.0) v_d", v_d, robot.nv)
    check.vector("trajectory.sample(0.0) a_d", a_d, robot.nv)
    return np.array(q_d, dtype=float)


def _check_observers(observers: Any) -> None:
    if isinstance(observers, (str, bytes)) or not isinstance(observers, Sequence):
        raise InvalidInput(f"observers must be a list of observers; got {observers!r}")
    for obs in observers:
        missing = [m for m in _OBSERVER_METHODS if not callable(getattr(obs, m, None))]
        if missing:
            raise InvalidInput(
                f"observer {obs!r} lacks the method(s) {', '.join(missing)}; an observer "
                f"implements on_start, on_step and on_end (see rfel_pin.simulation.Observer)"
            )


def _notify(live: list[Any], obs: Any, method: str, *args: Any) -> None:
    try:
        getattr(obs, method)(*args)
    except Exception as exc:  # a viewer must never stop a simulation
        warnings.warn(
            f"observer {obs!r} failed in {method} ({exc}); it is detached, the run goes on",
            stacklevel=3,
        )
        if obs in live:
            live.remove(obs)


def _true_parameters(controller: Controller, plant: Any) -> FloatArray:
    """The plant's true parameters expressed in the controller's basis (needs an engine
    with ``robot``, ``friction_v`` and ``friction_c``, as :class:`Plant` has)."""
    basis: Basis | None = getattr(controller, "basis", None)
    if basis is None:
        raise InvalidInput("the controller has no basis")
    if not all(hasattr(plant, name) for name in ("robot", "friction_v", "friction_c")):
        raise InvalidInput(
            f"lyapunov=True needs an engine that exposes its true robot and friction "
            f"(robot, friction_v, friction_c); {type(plant).__name__} does not"
        )
    return _true_in_basis(basis, plant)


def _true_in_basis(basis: Basis, plant: Any) -> FloatArray:
    if isinstance(basis, ColumnSubset):
        return _true_in_basis(basis.parent, plant)[basis.keep]
    if isinstance(basis, PinocchioBasis):
        pi = plant.robot.parameters()
        if basis.friction:
            pi = np.concatenate([pi, plant.friction_v, plant.friction_c])
        return pi
    if isinstance(basis, Table1Basis):
        return Table1Basis(plant.robot).nominal()
    return np.asarray(basis.nominal(), dtype=float)
