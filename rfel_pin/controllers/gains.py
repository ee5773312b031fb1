"""Controller gains as attributes: checked when set, and what is derived from them re-derived.

A gain is written once in a controller's class body::

    class RobustFEL(...):
        alpha = Gain("positive")     # [1/s]
        P = Gain("matrix")           # n x n SPD

and then read and assigned as a plain attribute (``ctrl.alpha = 2.0``).  Every assignment
is validated (an :class:`~rfel_pin.exceptions.InvalidGain` names the gain and the value) and,
once the controller is built, calls its ``_derive()``: the one place where values computed
from gains (the boundary layer's decay factor and cap of
:class:`~rfel_pin.controllers.RobustFEL`) are computed.  A changed gain therefore takes effect
at the next step exactly as if the controller had been built with it.

Matrix gains are stored read-only, so an in-place edit (``ctrl.K_D[0, 0] = 5``), which no
setter would see, raises instead of being silently ignored by derived values.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _validation as check
from ..exceptions import InvalidGain

#: The kinds of :class:`Gain`: how an assigned value is checked.
KINDS = ("period", "positive", "non_negative", "matrix", "adaptation")


class Gain:
    """A validated controller gain (a data descriptor; see the module docstring).

    Kinds:
        ``"period"``: a time step [s] (> 0), e.g. ``dt``.
        ``"positive"`` / ``"non_negative"``: a scalar gain (> 0 / >= 0).
        ``"matrix"``: an ``nv x nv`` SPD gain; a scalar means ``x I``, a vector ``diag(x)``.
        ``"adaptation"``: a positive scalar or a ``p x p`` SPD matrix (``p`` parameters).
    """

    def __init__(self, kind: str) -> None:
        if kind not in KINDS:
            raise ValueError(f"unknown gain kind {kind!r}; one of {KINDS}")
        self.kind = kind

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    # No ``__get__`` at run time: a data descriptor without one lets every read go straight to
    # the instance's ``__dict__`` (Python's attribute lookup), so reading a gain in a control
    # step costs what reading a plain attribute costs.  (The class attribute is the Gain.)
    if TYPE_CHECKING:

        def __get__(self, obj: Any, objtype: Any = None) -> Any: ...

    def __set__(self, obj: Any, value: Any) -> None:
        obj.__dict__[self.name] = self.validate(obj, value)
        if obj.__dict__.get("_built", False):
            obj._derive()

    def validate(self, obj: Any, value: Any) -> Any:
        """``value`` checked and converted for this gain of ``obj``."""
        name, kind = self.name, self.kind
        if kind == "period":
            return check.positive(name, value)
        if kind in ("positive", "non_negative"):
            return check.positive_gain(name, value, allow_zero=kind == "non_negative")
        if kind == "matrix":
            return _read_only(check.gain_matrix(name, value, obj.robot.nv))
        return adaptation_gain(name, value, obj.basis.p)


def gain_values(obj: Any) -> dict[str, Any]:
    """The values of every :class:`Gain` of ``obj``'s class, by name."""
    classes = type(obj).__mro__
    names = {n for klass in classes for n, a in vars(klass).items() if isinstance(a, Gain)}
    return {name: obj.__dict__[name] for name in sorted(names) if name in obj.__dict__}


def same_value(a: Any, b: Any) -> bool:
    """Whether two gain values are equal (arrays element by element)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.shape(a) == np.shape(b) and np.array_equal(a, b))
    return bool(a == b)


def adaptation_gain(name: str, value: Any, p: int) -> float | np.ndarray:
    """A positive scalar, or a ``p x p`` SPD matrix (stored read-only)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidGain(
            f"gain {name} must be a positive number or a {p}x{p} positive-definite matrix; "
            f"got {value!r}"
        ) from exc
    if arr.ndim == 0:
        return check.positive_gain(name, float(arr))
    return _read_only(check.gain_matrix(name, arr, p))


def _read_only(matrix: np.ndarray) -> np.ndarray:
    matrix.flags.writeable = False
    return matrix
