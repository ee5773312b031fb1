"""Bases: linear-in-parameters models ``Y theta`` of the robot's inverse dynamics."""

from .base import Basis, ColumnSubset
from .pinocchio_basis import PinocchioBasis
from .registry import BASIS_NAMES, make_basis
from .table1 import PHI_LABELS, Table1Basis, table1_weights

__all__ = [
    "BASIS_NAMES",
    "make_basis",
    "PHI_LABELS",
    "Basis",
    "ColumnSubset",
    "PinocchioBasis",
    "Table1Basis",
    "table1_weights",
]
