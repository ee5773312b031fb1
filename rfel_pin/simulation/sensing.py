"""Sensing conditions of a run in one frozen value, named presets, and the devices they build.

``sensing_devices(spec, robot, dt, seed)`` turns a :class:`Sensing` (or a preset's name) into
the :class:`~rfel_pin.simulation.devices.Devices` of one run: a
:class:`~rfel_pin.simulation.sensors.JointSensor`, an estimator of
:mod:`~rfel_pin.simulation.estimators` and a
:class:`~rfel_pin.simulation.actuators.TorqueActuator`.  The presets and the public data
they follow are in docs/sensing.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

from .. import _validation as check
from ..exceptions import InvalidInput, UnknownName
from ..robot import Robot
from .actuators import TorqueActuator
from .devices import Devices, PassThrough
from .estimators import FilteredDifference, KalmanVelocity
from .sensors import JointSensor, delay_periods, encoder_step

#: Values of :attr:`Sensing.estimator`.
ESTIMATORS = ("difference", "kalman", "driver", "driver-filtered")


@dataclass(frozen=True)
class Sensing:
    """What stands between the arm and the controller, with units.

    Attributes:
        name: label for tables.
        dt: the control period the preset was stated for [s] (its delays count periods of
            it), or ``None``: any period.
        counts_per_revolution: encoder resolution [counts/rev]; ``None``: exact positions.
        position_noise: position noise std [rad].
        velocity_noise: noise std of the driver's velocity [rad/s] (needs ``driver_velocity``).
        driver_velocity: the driver gives a velocity.
        measurement_delay: [control periods].
        estimator: ``"difference"`` (backward difference and a first-order low-pass at
            ``velocity_cutoff``), ``"kalman"`` (:class:`KalmanVelocity`), ``"driver"`` (the
            driver's velocity as is) or ``"driver-filtered"`` (it, low-passed).
        velocity_cutoff: low-pass cutoff of the velocity [Hz].
        kalman_jerk: process-noise scale of the Kalman estimator [rad/s^(5/2)].
        torque_delay: [control periods].
        jitter: largest lateness of a command within its period [s].
        torque_lag: time constant of the actuator's first-order lag [s].
        torque_deadband: [N m].
        torque_ripple: relative std of the torque ripple.
    """

    name: str = "custom"
    dt: float | None = None
    counts_per_revolution: float | None = None
    position_noise: float = 0.0
    velocity_noise: float = 0.0
    driver_velocity: bool = False
    measurement_delay: int = 0
    estimator: str = "difference"
    velocity_cutoff: float = 100.0
    kalman_jerk: float = 30.0
    torque_delay: int = 0
    jitter: float = 0.0
    torque_lag: float = 0.0
    torque_deadband: float = 0.0
    torque_ripple: float = 0.0

    def __post_init__(self) -> None:
        """Check every field at once, so a bad spec fails where it is written."""
        if self.dt is not None:
            check.positive("Sensing dt", self.dt)
        encoder_step(self.counts_per_revolution)
        for name in ("position_noise", "velocity_noise", "jitter", "torque_lag"):
            check.positive(f"Sensing {name}", getattr(self, name), allow_zero=True)
        for name in ("torque_deadband", "torque_ripple"):
            check.positive(f"Sensing {name}", getattr(self, name), allow_zero=True)
        check.positive("Sensing velocity_cutoff", self.velocity_cutoff)
        check.positive("Sensing kalman_jerk", self.kalman_jerk)
        delay_periods("Sensing measurement_delay", self.measurement_delay)
        delay_periods("Sensing torque_delay", self.torque_delay)
        if self.estimator not in ESTIMATORS:
            raise UnknownName("estimator", self.estimator, ESTIMATORS)
        if self.estimator.startswith("driver") and not self.driver_velocity:
            raise InvalidInput(
                f"Sensing estimator {self.estimator!r} needs driver_velocity=True; use "
                f"'difference' or 'kalman' for a sensor that gives positions only"
            )
        if self.velocity_noise and not self.driver_velocity:
            raise InvalidInput("Sensing velocity_noise needs driver_velocity=True")

    def with_(self, **changes: Any) -> Sensing:
        """A copy with some fields changed (checked like the constructor's)."""
        unknown = sorted(set(changes) - {f.name for f in fields(self)})
        if unknown:
            raise UnknownName("Sensing field", unknown[0], [f.name for f in fields(self)])
        return replace(self, **changes)

    @property
    def is_exact(self) -> bool:
        """Whether nothing is between the arm and the controller."""
        return self.with_(name="exact", dt=None) == EXACT


#: Exact sensing and ideal actuation.
EXACT = Sensing(name="exact", driver_velocity=True, estimator="driver")

#: The named presets (docs/sensing.md gives the sources of each value).
PRESETS: dict[str, Sensing] = {
    "exact": EXACT,
    # a common host loop: 16-bit encoders, backward difference through 100 Hz, torque 1 period late
    "encoder16": Sensing(name="encoder16", dt=1e-3, counts_per_revolution=2**16, torque_delay=1),
    # a torque-controlled 7-DOF arm at 1 kHz (Franka's FCI): the state of period k is
    # answered in time for period k + 1, libfranka low-passes the commanded torque at 100 Hz
    "franka": Sensing(
        name="franka",
        dt=1e-3,
        counts_per_revolution=2**16,
        position_noise=1e-5,
        torque_delay=1,
        jitter=1e-4,
        torque_lag=1.0 / (2.0 * math.pi * 100.0),
        torque_ripple=0.01,
    ),
    # an industrial arm at 500 Hz with 2 ms of delay (UR's RTDE): velocity from the driver
    "ur": Sensing(
        name="ur",
        dt=2e-3,
        counts_per_revolution=2**16,
        position_noise=1e-5,
        driver_velocity=True,
        velocity_noise=2e-3,
        estimator="driver-filtered",
        torque_delay=1,
        jitter=2e-4,
        torque_deadband=0.05,
        torque_ripple=0.01,
    ),
}


def as_sensing(spec: str | Sensing | None) -> Sensing:
    """``spec`` as a :class:`Sensing`: a preset name of :data:`PRESETS`, a :class:`Sensing`,
    or ``None`` (exact)."""
    if spec is None:
        return EXACT
    if isinstance(spec, Sensing):
        return spec
    if isinstance(spec, str):
        if spec not in PRESETS:
            raise UnknownName("sensing preset", spec, list(PRESETS))
        return PRESETS[spec]
    raise InvalidInput(
        f"sensing must be None, a preset name ({', '.join(PRESETS)}) or a Sensing; got {spec!r}"
    )


def sensing_devices(spec: str | Sensing | None, robot: Robot, dt: float, seed: int = 0) -> Devices:
    """The sensor, estimator and actuator of ``spec`` for ``robot`` at period ``dt`` [s].

    Args:
        spec: a preset name, a :class:`Sensing` or ``None`` (the ideal devices).
        robot: the arm (its joints must have one coordinate each, ``nq == nv``, when the
            sensing quantizes or adds noise).
        dt: control period [s]; must be the preset's ``dt`` when it states one.
        seed: seed of the sensor's noise (``seed``) and the actuator's draws (``seed + 1``).

    Raises:
        UnknownName: an unknown preset.
        InvalidInput: ``dt`` differs from the preset's, a robot with ``nq != nv`` under
            noisy sensing, or a bad seed.
    """
    s = as_sensing(spec)
    if not isinstance(robot, Robot):
        raise InvalidInput(f"robot must be an rfel_pin.Robot; got {type(robot).__name__}")
    dt = check.positive("dt", dt)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InvalidInput(f"seed must be an integer >= 0; got {seed!r}")
    if s.is_exact:
        return Devices.ideal()
    if s.dt is not None and not math.isclose(s.dt, dt, rel_tol=1e-9):
        raise InvalidInput(
            f"sensing {s.name!r} is stated for a control period of {s.dt:g} s (its delays count "
            f"such periods); got dt = {dt:g} s: run at dt = {s.dt:g} or use "
            f"Sensing.with_(dt=None) to take its delays as periods of {dt:g} s"
        )
    if robot.nq != robot.nv:
        raise InvalidInput(
            f"sensing models joints of one coordinate each; robot {robot.name!r} has "
            f"nq = {robot.nq} != nv = {robot.nv} (continuous joints)"
        )
    n = robot.nv
    sensor = JointSensor(
        n,
        counts_per_revolution=s.counts_per_revolution,
        position_noise=s.position_noise,
        velocity_noise=s.velocity_noise,
        driver_velocity=s.driver_velocity,
        delay=s.measurement_delay,
        seed=seed,
    )
    estimator: Any
    if s.estimator == "difference":
        estimator = FilteredDifference(n, dt=dt, cutoff=s.velocity_cutoff)
    elif s.estimator == "driver-filtered":
        estimator = FilteredDifference(n, dt=dt, cutoff=s.velocity_cutoff, velocity="driver")
    elif s.estimator == "kalman":
        estimator = KalmanVelocity(
            n, dt=dt, position_std=max(sensor.position_std, 1e-9), jerk=s.kalman_jerk
        )
    else:
        estimator = PassThrough()
    actuator = TorqueActuator(
        n,
        dt=dt,
        delay=s.torque_delay,
        jitter=s.jitter,
        lag=s.torque_lag,
        deadband=s.torque_deadband,
        ripple=s.torque_ripple,
        seed=seed + 1,
    )
    return Devices(sensor, estimator, actuator)
