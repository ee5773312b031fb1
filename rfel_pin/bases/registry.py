"""Build a basis from a short name (for controllers, the CLI and sweeps)."""

from __future__ import annotations

from ..exceptions import UnknownName
from ..friction import coulomb_widths
from ..robot import Robot
from .base import Basis
from .pinocchio_basis import PinocchioBasis
from .table1 import Table1Basis

#: Names accepted by :func:`make_basis`.
BASIS_NAMES = ("pinocchio", "pinocchio-rigid", "table1", "table1-no-phi8")


def make_basis(robot: Robot, spec: str | Basis | None = None, dt: float | None = None) -> Basis:
    """A basis for ``robot``.

    Args:
        spec: a :class:`Basis` (returned as is), or one of :data:`BASIS_NAMES`:
            ``"pinocchio"`` (default: the regressor plus viscous and Coulomb friction
            columns), ``"pinocchio-rigid"`` (rigid-body columns only), ``"table1"`` (the
            paper's two-link basis) and ``"table1-no-phi8"`` (its ablation).
        dt: the control period [s]: ``"pinocchio"``'s Coulomb columns then take the widths a
            scenario's plant gives the URDF's declared friction at that period
            (:func:`~rfel_pin.friction.coulomb_widths` of ``robot.urdf_friction``), so the learned
            law is the plant's; ``None``: ``COULOMB_SMOOTHING`` on every joint.
    """
    if isinstance(spec, Basis):
        return spec
    if spec is None or spec == "pinocchio":
        widths = coulomb_widths(robot, robot.urdf_friction, dt)
        return PinocchioBasis(robot, friction=True, v_eps=widths)
    if spec == "pinocchio-rigid":
        return PinocchioBasis(robot, friction=False)
    if spec == "table1":
        return Table1Basis(robot)
    if spec == "table1-no-phi8":
        return Table1Basis(robot).without("phi_8")
    raise UnknownName("basis", spec, BASIS_NAMES)
