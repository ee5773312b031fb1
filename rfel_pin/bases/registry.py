"""Build a basis from a short name (for controllers, the CLI and sweeps)."""

from __future__ import annotations

from ..exceptions import UnknownName
from ..robot import Robot
from .base import Basis
from .pinocchio_basis import PinocchioBasis
from .table1 import Table1Basis

#: Names accepted by :func:`make_basis`.
BASIS_NAMES = ("pinocchio", "pinocchio-rigid", "table1", "table1-no-phi8")


def make_basis(robot: Robot, spec: str | Basis | None = None) -> Basis:
    """A basis for ``robot``.

    Args:
        spec: a :class:`Basis` (returned as is), or one of :data:`BASIS_NAMES`:
            ``"pinocchio"`` (default: the regressor plus viscous and Coulomb friction
            columns), ``"pinocchio-rigid"`` (rigid-body columns only), ``"table1"`` (the
            paper's two-link basis) and ``"table1-no-phi8"`` (its ablation).
    """
    if isinstance(spec, Basis):
        return spec
    if spec is None or spec == "pinocchio":
        return PinocchioBasis(robot, friction=True)
    if spec == "pinocchio-rigid":
        return PinocchioBasis(robot, friction=False)
    if spec == "table1":
        return Table1Basis(robot)
    if spec == "table1-no-phi8":
        return Table1Basis(robot).without("phi_8")
    raise UnknownName("basis", spec, BASIS_NAMES)
