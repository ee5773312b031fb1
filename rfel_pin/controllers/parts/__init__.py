"""The parts of :class:`~rfel_pin.controllers.RobustFEL`: each a named deviation from Theorem 1.

``RobustFEL(robot, dt=dt, parts=())`` is Theorem 1 as the paper states it; the default,
:data:`DEFAULT_PARTS`, is what keeps it stable sampled and smooth with real sensors.  To
change one part, pass a list (:func:`replace` and :func:`without` build one from another)::

    parts = replace(DEFAULT_PARTS, NoiseBand(width=8.0))
    parts = without(DEFAULT_PARTS, HybridDamping)
"""

from __future__ import annotations

from collections.abc import Iterable

from .base import HOOKS, Part, Point, implements
from .desired_regressor import DesiredRegressor
from .fitted_damping import FittedDamping
from .friction_identifier import FrictionIdentifier
from .hybrid_damping import HybridDamping, damping_share
from .layer_cap import LayerCap, inverse_inertia
from .leaks import BoundLeak, WeightLeak
from .loop_watch import LoopWatch
from .matched_lag import MatchedLag
from .noise_band import NoiseBand
from .saturation import SaturationFreeze
from .weighted_norm import WeightedNorm

#: The default parts of :class:`~rfel_pin.controllers.RobustFEL`, in the order they act.
DEFAULT_PARTS: tuple[Part, ...] = (
    MatchedLag(),
    WeightedNorm(),
    FittedDamping(),
    LayerCap(),
    NoiseBand(),
    DesiredRegressor(),
    HybridDamping(),
    WeightLeak(),
    BoundLeak(),
    SaturationFreeze(),
    LoopWatch(),
)


def replace(parts: Iterable[Part], *new: Part) -> tuple[Part, ...]:
    """``parts`` with each part of ``new`` in place of the part of the same class (appended
    when there is none)."""
    out = list(parts)
    for part in new:
        kinds = [type(p) for p in out]
        if type(part) in kinds:
            out[kinds.index(type(part))] = part
        else:
            out.append(part)
    return tuple(out)


def without(parts: Iterable[Part], *kinds: type[Part]) -> tuple[Part, ...]:
    """``parts`` less those of the classes ``kinds``."""
    return tuple(p for p in parts if not isinstance(p, kinds))


__all__ = [
    "DEFAULT_PARTS",
    "HOOKS",
    "BoundLeak",
    "DesiredRegressor",
    "FittedDamping",
    "FrictionIdentifier",
    "HybridDamping",
    "LayerCap",
    "LoopWatch",
    "MatchedLag",
    "NoiseBand",
    "Part",
    "Point",
    "SaturationFreeze",
    "WeightLeak",
    "WeightedNorm",
    "damping_share",
    "implements",
    "inverse_inertia",
    "replace",
    "without",
]
