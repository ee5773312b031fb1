"""The :class:`Basis`: one interface for the paper's ``W phi`` and Pinocchio's ``Y theta``.

The paper writes the learned model as ``tau_nn = W phi`` with ``W`` an ``n x m`` weight matrix
and ``phi`` an ``m``-vector of basis functions shared by all joints (1), (17).  Pinocchio's
regressor writes the same linear-in-parameters model as ``Y(q, ...) theta`` with ``Y`` an
``n x p`` matrix.  The two meet in the regressor form: with ``theta = vec(W)`` (row-major, joint
``i`` owns entries ``i m .. i m + m - 1``)

.. math:: W \\phi = (I_n \\otimes \\phi^T)\\, \\mathrm{vec}(W) = Y \\theta ,

and the paper's learning law ``Wdot^T = Gamma phi s^T`` (20) is ``thetadot = Gamma Y^T s``
for a scalar ``Gamma``.  Every basis therefore returns an ``n x p`` matrix ``Y`` and every
controller learns a parameter vector ``theta`` of length ``p``; :meth:`Basis.weight_matrix`
turns ``theta`` back into the paper's ``W`` when the basis is of the shared-``phi`` kind.

Two evaluations are offered:

* ``classic(q, v, a)`` — ``Y theta = M a + C(q, v) v + g`` (classic FEL, eqs. 4-6);
* ``slotine_li(q, v, v_r, a_r)`` — ``Y theta = M a_r + C(q, v) v_r + g`` (Theorems 1, 2).

Returned matrices may be internal buffers reused by the next call: copy to keep one.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np

from .._validation import FloatArray
from ..exceptions import InvalidInput, UnknownName


class Basis(ABC):
    """An ``n x p`` linear-in-parameters model of the robot's inverse dynamics.

    Attributes:
        n: number of rows (the robot's ``nv``).
        names: one name per column (parameter).
        groups: named sets of columns that :meth:`without` can drop together.
    """

    n: int
    names: tuple[str, ...]
    groups: dict[str, tuple[int, ...]]

    @property
    def p(self) -> int:
        """Number of parameters (columns)."""
        return len(self.names)

    @abstractmethod
    def classic(self, q: FloatArray, v: FloatArray, a: FloatArray) -> FloatArray:
        """``Y`` with ``Y theta = M(q) a + C(q, v) v + g(q)`` (+ friction if modelled)."""

    @abstractmethod
    def slotine_li(
        self, q: FloatArray, v: FloatArray, v_r: FloatArray, a_r: FloatArray
    ) -> FloatArray:
        """``Y`` with ``Y theta = M(q) a_r + C(q, v) v_r + g(q)`` (+ friction if modelled)."""

    @abstractmethod
    def nominal(self) -> FloatArray:
        """The parameter vector ``theta`` that the robot's URDF implies (length ``p``)."""

    def weight_matrix(self, theta: FloatArray) -> FloatArray | None:
        """The paper's ``W`` (``n x m``) for a shared-``phi`` basis, else ``None``."""
        return None

    def without(self, *drop: str | int) -> Basis:
        """The same basis with columns removed: names of groups, of columns, or indices.

        ``Table1Basis(robot).without("phi_8")`` is the paper's ablation.
        """
        return ColumnSubset(self, self._columns_to_keep(drop))

    def _columns_to_keep(self, drop: Sequence[str | int]) -> list[int]:
        removed: set[int] = set()
        for item in drop:
            if isinstance(item, (int, np.integer)) and not isinstance(item, bool):
                if not 0 <= int(item) < self.p:
                    raise InvalidInput(f"column index {item} out of range 0..{self.p - 1}")
                removed.add(int(item))
            elif isinstance(item, str) and item in self.groups:
                removed.update(self.groups[item])
            elif isinstance(item, str) and item in self.names:
                removed.add(self.names.index(item))
            else:
                raise UnknownName("basis column or group", item, [*self.groups, *self.names])
        keep = [i for i in range(self.p) if i not in removed]
        if not keep:
            raise InvalidInput("cannot drop every column of a basis")
        return keep

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n={self.n}, p={self.p})"


class ColumnSubset(Basis):
    """A basis restricted to some columns of another (ablation)."""

    def __init__(self, parent: Basis, keep: Sequence[int]) -> None:
        self.parent = parent
        self.keep = np.asarray(keep, dtype=np.intp)
        self.n = parent.n
        self.names = tuple(parent.names[i] for i in self.keep)
        position = {int(c): k for k, c in enumerate(self.keep)}
        self.groups = {
            g: tuple(position[c] for c in cols if c in position)
            for g, cols in parent.groups.items()
            if any(c in position for c in cols)
        }
        self.dropped = tuple(n for n in parent.names if n not in self.names)

    def classic(self, q: FloatArray, v: FloatArray, a: FloatArray) -> FloatArray:
        return self.parent.classic(q, v, a)[:, self.keep]

    def slotine_li(
        self, q: FloatArray, v: FloatArray, v_r: FloatArray, a_r: FloatArray
    ) -> FloatArray:
        return self.parent.slotine_li(q, v, v_r, a_r)[:, self.keep]

    def nominal(self) -> FloatArray:
        return self.parent.nominal()[self.keep]

    def __repr__(self) -> str:
        return f"{self.parent!r}.without({len(self.dropped)} columns)"
