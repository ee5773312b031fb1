"""Exceptions raised by rfel_pin.

Every error the library raises on purpose derives from :class:`RfelError`, and each subclass
also inherits the matching built-in exception, so ``except ValueError`` keeps working for code
that does not know this package.  Messages name the offending input, the value received and
what would be valid.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any


class RfelError(Exception):
    """Base class of every error raised by rfel_pin."""


class InvalidInput(RfelError, ValueError):
    """An argument has a wrong value, type or shape."""


class ShapeError(InvalidInput):
    """An array argument has the wrong shape."""


class NonFiniteInput(InvalidInput):
    """An array argument contains NaN or infinity."""


class InvalidGain(InvalidInput):
    """A controller gain is not positive (definite) or has the wrong shape."""


class UnknownName(RfelError, LookupError):
    """A name (robot, controller, frame, ...) is not one of the valid ones."""

    def __init__(self, kind: str, name: object, valid: Iterable[str], hint: str = "") -> None:
        self.kind = kind
        self.name = name
        self.valid = tuple(valid)
        shown = ", ".join(self.valid[:40]) + (", ..." if len(self.valid) > 40 else "")
        message = f"unknown {kind} {name!r}; valid {kind} names: {shown}"
        if hint:
            message += f". {hint}"
        super().__init__(message)

    def __str__(self) -> str:  # LookupError would otherwise quote the message like a key
        return str(self.args[0])


class UnknownRobot(UnknownName):
    """``load_robot`` got a name that is neither a known robot nor an existing file."""

    def __init__(self, name: object, valid: Iterable[str]) -> None:
        super().__init__(
            "robot", name, valid, hint="Or pass the path of a URDF file (ending in .urdf)."
        )


class FrameNotFound(UnknownName):
    """A frame name does not exist in the robot model."""

    def __init__(self, name: object, valid: Iterable[str]) -> None:
        super().__init__("frame", name, valid)


class JointNotFound(UnknownName):
    """A joint name does not exist in the robot model."""

    def __init__(self, name: object, valid: Iterable[str]) -> None:
        super().__init__("joint", name, valid)


class RobotFileNotFound(RfelError, FileNotFoundError):
    """A URDF path does not exist."""


class RobotLoadError(RfelError, ValueError):
    """A URDF could not be parsed or describes a model rfel_pin cannot control."""


class FloatingBaseError(RobotLoadError):
    """The model has a floating (free-flyer or planar) base joint."""


class UncontrollableModel(RobotLoadError):
    """The URDF loads but no controller can run on it (its inertia matrix is singular...).

    Attributes:
        findings: the :class:`~rfel_pin.loading.audit.Finding` errors, one per offending
            link or joint, each with its fix.
    """

    def __init__(self, message: str, findings: Iterable[Any] = ()) -> None:
        super().__init__(message)
        self.findings = tuple(findings)


class ModelWarning(UserWarning):
    """The model audit at load found suspect physics or missing files (warned once)."""


class LoopWarning(RuntimeWarning):
    """A controller saw its own loop oscillate and grow: the loop is slower than declared (a
    torque delay or a velocity-filter lag larger than its ``loop=``)."""


class MetricsWindowWarning(UserWarning):
    """A trajectory's ``period`` cannot be the final window of a run's metrics (it is longer
    than the run, or not a positive number): the metrics use the default window instead."""


class UnreachableTrajectory(RfelError, ValueError):
    """A Cartesian trajectory leaves the robot's reachable, well-conditioned workspace."""


class Diverged(RfelError, RuntimeError):
    """A state, torque or learned estimate became non-finite or unreasonably large.

    Attributes:
        step: index of the control step at which divergence was detected.
        time: time of that step [s].
        joint: index of the first offending joint (``None`` if not joint-specific).
        quantity: which signal diverged (``"q"``, ``"v"``, ``"tau"``, ``"estimate"``).
    """

    def __init__(
        self, message: str, *, step: int, time: float, joint: int | None, quantity: str
    ) -> None:
        super().__init__(message)
        self.step = step
        self.time = time
        self.joint = joint
        self.quantity = quantity


class SimulationDiverged(Diverged):
    """:func:`~rfel_pin.simulation.simulate` stopped: the simulated state, the torque or an
    estimate became non-finite or left the robot's own scales.

    Attributes:
        result: the partial :class:`~rfel_pin.simulation.SimulationResult` up to that step.
        (and those of :class:`Diverged`)
    """

    def __init__(
        self,
        message: str,
        *,
        step: int,
        time: float,
        joint: int | None,
        quantity: str,
        result: Any = None,
    ) -> None:
        super().__init__(message, step=step, time=time, joint=joint, quantity=quantity)
        self.result = result


class ControllerDiverged(Diverged):
    """:meth:`Controller.step <rfel_pin.controllers.Controller.step>` produced a non-finite
    torque: its learned estimates (``theta_hat``, ``a_hat``) or its signals overflowed.

    Raised in a user's own loop instead of returning NaN torques to the actuators; the
    controller's state is unusable until :meth:`~rfel_pin.controllers.Controller.reset`.
    """


class MissingDependency(RfelError, ImportError):
    """An optional dependency needed for a feature is not installed."""

    def __init__(self, package: str, feature: str, extra: str) -> None:
        super().__init__(
            f"{feature} needs the package {package!r}, which is not installed; "
            f"install it with: pip install 'rfel-pin[{extra}]'"
        )
