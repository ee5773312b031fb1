"""Controllers of the paper behind one interface: ``tau = ctrl.step(t, q, v, q_d, v_d, a_d)``."""

from __future__ import annotations

from typing import Any

from ..exceptions import UnknownName
from ..robot import Robot
from .adaptive import AdaptiveFEL
from .base import Controller, ControllerSignals
from .computed_torque import ComputedTorque
from .defaults import RobotScales, robot_scales
from .fel import FEL
from .pd import PD
from .robust import RobustFEL

#: Controllers by short name (CLI, sweeps, tables).
CONTROLLERS: dict[str, type[Controller]] = {
    "pd": PD,
    "computed_torque": ComputedTorque,
    "fel": FEL,
    "adaptive_fel": AdaptiveFEL,
    "robust_fel": RobustFEL,
}


def make_controller(name: str, robot: Robot, *, dt: float, **kwargs: Any) -> Controller:
    """Build a controller by short name (one of :data:`CONTROLLERS`)."""
    if name not in CONTROLLERS:
        raise UnknownName("controller", name, CONTROLLERS)
    return CONTROLLERS[name](robot, dt=dt, **kwargs)


__all__ = [
    "CONTROLLERS",
    "FEL",
    "PD",
    "AdaptiveFEL",
    "ComputedTorque",
    "Controller",
    "ControllerSignals",
    "RobotScales",
    "RobustFEL",
    "make_controller",
    "robot_scales",
]
