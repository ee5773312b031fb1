"""Controllers of the paper behind one interface: ``tau = ctrl.step(t, q, v, q_d, v_d, a_d)``."""

from __future__ import annotations

import inspect
from typing import Any

from ..exceptions import UnknownName
from ..robot import Robot
from . import parts
from .adaptive import AdaptiveFEL
from .base import Controller, Signals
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


def controller_class(name: str) -> type[Controller]:
    """The controller class for a short name of :data:`CONTROLLERS` (``"robust_fel"``) or a
    class name (``"RobustFEL"``).

    Raises:
        UnknownName: neither (the message lists both kinds of names).
    """
    if name in CONTROLLERS:
        return CONTROLLERS[name]
    by_class = {cls.__name__: cls for cls in CONTROLLERS.values()}
    if name in by_class:
        return by_class[name]
    raise UnknownName("controller", name, [*CONTROLLERS, *by_class])


def make_controller(name: str, robot: Robot, *, dt: float, **kwargs: Any) -> Controller:
    """Build a controller by short name or class name (see :func:`controller_class`).

    Raises:
        UnknownName: ``name`` is not a known controller, or a keyword is not one of its
            options (the message lists the valid ones).
    """
    cls = controller_class(name)
    options = [
        p.name
        for p in inspect.signature(cls.__init__).parameters.values()
        if p.kind is p.KEYWORD_ONLY and p.name != "dt"
    ]
    for key in kwargs:
        if key not in options:
            raise UnknownName(f"{cls.name} option", key, options)
    return cls(robot, dt=dt, **kwargs)


__all__ = [
    "CONTROLLERS",
    "FEL",
    "PD",
    "AdaptiveFEL",
    "ComputedTorque",
    "Controller",
    "RobotScales",
    "RobustFEL",
    "Signals",
    "controller_class",
    "make_controller",
    "parts",
    "robot_scales",
]
