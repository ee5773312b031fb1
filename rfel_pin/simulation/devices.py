"""What stands between the controller and the engine: sensor, estimator, actuator, engine.

One control period of :func:`~rfel_pin.simulation.simulate`::

    q_m, v_m     = sensor.measure(t, q, v)          # encoders, noise, measurement delay
    q_hat, v_hat = estimator.update(t, q_m, v_m)    # e.g. velocity by filtered difference
    tau_cmd      = controller.step(t, q_hat, v_hat, q_d, v_d, a_d)
    tau          = actuator.apply(t, tau_cmd)       # torque delay, lag, ripple, deadband
    tau, clipped = engine.saturate(tau)             # the engine's torque limits
    controller.report_saturation(clipped)
    q, v         = engine.advance(q, v, tau, t, dt, substeps)

Each device may state the delay it adds to the loop, ``loop_delay(dt)`` [s];
:meth:`Devices.loop` adds them up into a :class:`~rfel_pin.loop.Loop`.

A user's own loop keeps the same shape: on a real robot the driver is the sensor and the
actuator, and the estimator is the same class as in simulation.  The ideal devices here
change nothing, so a run without sensing conditions is the exact-sensor loop.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol, runtime_checkable

from .._validation import FloatArray
from ..loop import Loop


@runtime_checkable
class Sensor(Protocol):
    """Turns the engine's state into what the controller's host reads."""

    def measure(
        self, t: float, q: FloatArray, v: FloatArray
    ) -> tuple[FloatArray, FloatArray | None]:
        """Measured ``(q_m, v_m)`` at time ``t`` [s]; ``v_m`` is ``None`` when the sensor gives
        positions only (the estimator then makes the velocity)."""
        ...

    def reset(self) -> None:
        """Forget the state of a previous run (delay lines, held noise)."""
        ...


@runtime_checkable
class Estimator(Protocol):
    """Turns measurements into the state estimate the controller is given."""

    def update(
        self, t: float, q_m: FloatArray, v_m: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """Estimated ``(q_hat, v_hat)`` after the measurement at time ``t`` [s]."""
        ...

    def reset(self) -> None:
        """Forget the state of a previous run."""
        ...


@runtime_checkable
class Actuator(Protocol):
    """Turns the commanded torque into the torque the engine receives (before its limits)."""

    def apply(self, t: float, tau: FloatArray) -> FloatArray:
        """The torque [N m] applied over the period that starts at ``t`` [s]."""
        ...

    def reset(self) -> None:
        """Forget the state of a previous run."""
        ...


@runtime_checkable
class Engine(Protocol):
    """Integrates the true arm: :class:`~rfel_pin.simulation.Plant` (Pinocchio, RK4) or a
    MuJoCo model of the same URDF."""

    torque_limit: FloatArray | None

    def saturate(self, tau: FloatArray) -> tuple[FloatArray, bool]:
        """``tau`` clipped at the torque limits, and whether any joint was clipped."""
        ...

    def advance(
        self, q: FloatArray, v: FloatArray, tau: FloatArray, t: float, dt: float, substeps: int
    ) -> tuple[FloatArray, FloatArray]:
        """The state after ``dt`` [s] with ``tau`` held."""
        ...

    def auto_substeps(self, q: FloatArray, dt: float) -> int:
        """Integration substeps per control period that resolve the dynamics at ``q``."""
        ...


class ExactSensor:
    """The engine's state, unchanged."""

    def measure(
        self, t: float, q: FloatArray, v: FloatArray
    ) -> tuple[FloatArray, FloatArray | None]:
        return q, v

    def loop_delay(self, dt: float) -> float:
        """No delay [s]."""
        return 0.0

    def reset(self) -> None:
        pass

    def __repr__(self) -> str:
        return "ExactSensor()"


class PassThrough:
    """The measurement as the estimate (needs a measured velocity)."""

    def update(
        self, t: float, q_m: FloatArray, v_m: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        if v_m is None:
            from ..exceptions import InvalidInput

            raise InvalidInput(
                "the sensor gives positions only; use an estimator that makes the velocity "
                "(e.g. a filtered difference) instead of PassThrough"
            )
        return q_m, v_m

    def loop_delay(self, dt: float) -> float:
        """No delay [s]."""
        return 0.0

    def reset(self) -> None:
        pass

    def __repr__(self) -> str:
        return "PassThrough()"


class IdealActuator:
    """The commanded torque, applied at once."""

    def apply(self, t: float, tau: FloatArray) -> FloatArray:
        return tau

    def loop_delay(self, dt: float) -> float:
        """No delay [s]."""
        return 0.0

    def reset(self) -> None:
        pass

    def __repr__(self) -> str:
        return "IdealActuator()"


class Devices(NamedTuple):
    """The sensor, estimator and actuator of one run (see the module docstring)."""

    sensor: Sensor
    estimator: Estimator
    actuator: Actuator

    @classmethod
    def ideal(cls) -> Devices:
        """Exact sensing, no estimator, ideal actuation."""
        return cls(ExactSensor(), PassThrough(), IdealActuator())

    def loop(self, dt: float) -> Loop:
        """The :class:`~rfel_pin.loop.Loop` these devices make at period ``dt`` [s]: each
        device's ``loop_delay(dt)`` [s] (the sensor's as ``measurement_delay``, the
        estimator's as ``velocity_lag``, the actuator's as ``torque_delay``).  A device that
        does not state its delay (no ``loop_delay``) is taken at
        :meth:`Loop.assumed <rfel_pin.loop.Loop.assumed>`'s value for its part (0 for a
        sensor).  The ideal devices give :meth:`Loop.exact <rfel_pin.loop.Loop.exact>`."""
        assumed = Loop.assumed(dt)

        def part(device: object, default: float) -> float:
            stated = getattr(device, "loop_delay", None)
            return default if stated is None else float(stated(dt))

        return Loop(
            torque_delay=part(self.actuator, assumed.torque_delay),
            measurement_delay=part(self.sensor, assumed.measurement_delay),
            velocity_lag=part(self.estimator, assumed.velocity_lag),
        )

    @property
    def is_ideal(self) -> bool:
        """Whether every device is the ideal one (``simulate`` may then skip them)."""
        return (
            type(self.sensor) is ExactSensor
            and type(self.estimator) is PassThrough
            and type(self.actuator) is IdealActuator
        )
