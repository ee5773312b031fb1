"""Joint friction: the smoothed Coulomb sign, its per-joint widths, and the friction columns of a
regressor (docs/math.md §9.4, §9.5; docs/urdf.md, "The URDF's physics")."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from . import _validation as check
from ._validation import FloatArray
from .exceptions import InvalidInput

if TYPE_CHECKING:
    from .robot import Robot


#: Default velocity scale [rad/s or m/s] of the smoothed Coulomb sign ``tanh(v / v_eps)``.
COULOMB_SMOOTHING = 0.01


def smooth_sign(v: FloatArray, v_eps: float | FloatArray = COULOMB_SMOOTHING) -> FloatArray:
    """Smoothed sign ``tanh(v / v_eps)`` used for Coulomb friction (plant and regressor)."""
    return np.tanh(v / v_eps)


#: ``c`` of the Coulomb smoothing's floor (:func:`coulomb_widths`): each joint's smoothed
#: Coulomb loop has a time constant of at least ``c`` control periods.  RK4 on ``v' = -v / tau``
#: is stable for ``h / tau <= 2.785`` (its real-axis stability limit), i.e. ``c >= 0.36``; at
#: the limit the mode does not decay (``|R| = 1``), so ``c = 1``: one RK4 step of one period
#: then multiplies the mode by ``R(-1) = 0.375``, the exact ``exp(-1) = 0.368`` within 2 %
#: (resolved, not only bounded), the margin the plant's ``auto_substeps`` keeps
#: (``h * rate <= 1``).
COULOMB_PERIODS = 1.0


def joint_inertias(robot: Robot) -> FloatArray:
    """Each joint's effective inertia [kg m^2 or kg], shape ``(nv,)``: ``1 / (M(q)^-1)_ii``,
    the inertia a torque on joint ``i`` accelerates with the other joints free, its median over
    the neutral configuration and eight seeded random ones (the configurations and the median
    of :func:`~rfel_pin.controllers.defaults.robot_scales`: a special pose does not set it)."""
    rng = np.random.default_rng(0)
    qs = [robot.neutral()] + [robot.random_configuration(rng) for _ in range(8)]
    return np.median([1.0 / np.diag(np.linalg.inv(robot.mass_matrix(q))) for q in qs], axis=0)


def coulomb_widths(
    robot: Robot, friction_c: Any, period: float | None, v_eps: float = COULOMB_SMOOTHING
) -> FloatArray:
    """Per-joint smoothing widths [rad/s or m/s] of ``F_c tanh(v / v_eps_i)``, shape ``(nv,)``.

    ``v_eps_i = max(v_eps, c F_c,i period / m_i)`` with ``c =`` :data:`COULOMB_PERIODS` and
    ``m_i`` the joint's effective inertia (:func:`joint_inertias`).  Near ``v = 0``
    the smoothed Coulomb term is a viscous friction of slope ``F_c,i / v_eps_i``: joint ``i``'s
    velocity then relaxes at the rate ``F_c,i / (v_eps_i m_i)`` [1/s].  A time constant below
    the control period is resolved neither by a controller sampled at that period nor by RK4
    at the substep the rest of the dynamics needs (a 1 N m friction over 0.01 rad/s on a
    1.4e-4 kg m^2 wrist: 1.4 us, 747 substeps per millisecond), so the width is floored where
    that time constant is ``c`` periods.  ``period=None`` (or no Coulomb friction) keeps
    ``v_eps`` on every joint.  The plant of a :class:`~rfel_pin.simulation.Scenario` and the
    default basis of the learning controllers (for the URDF's declared friction) use it.
    docs/urdf.md, "The URDF's physics", derives it.
    """
    n = robot.nv
    fc = np.broadcast_to(np.asarray(friction_c, dtype=float), (n,))
    if not np.isfinite(fc).all() or (fc < 0).any():
        raise InvalidInput(f"friction_c must be finite and >= 0 per joint; got {friction_c!r}")
    widths = np.full(n, check.positive("v_eps", v_eps))
    if period is None or not fc.any():
        return widths
    period = check.positive("period", period)
    return np.maximum(widths, COULOMB_PERIODS * fc * period / joint_inertias(robot))


#: Values of ``friction_velocity``: the velocity the friction columns are evaluated at.
FRICTION_VELOCITIES = ("reference", "measured")


def friction_columns(
    w: FloatArray, v_eps: float | FloatArray, out: FloatArray | None = None
) -> FloatArray:
    """``[diag(w), diag(tanh(w / v_eps))]``, shape ``(n, 2 n)``: the columns of viscous and
    (smoothed) Coulomb friction, ``[F_v; F_c]`` being their parameters.  Written into ``out``
    (an ``(n, 2 n)`` array whose off-diagonal entries are zero) when given."""
    n = len(w)
    out = np.zeros((n, 2 * n)) if out is None else out
    rows = np.arange(n)
    out[rows, rows] = w  # diag(w)
    out[rows, rows + n] = smooth_sign(w, v_eps)  # diag(tanh(w / v_eps))
    return out


def friction_velocity_of(name: str, v: FloatArray, v_r: FloatArray) -> FloatArray:
    """The velocity the friction columns of a Slotine–Li regressor are evaluated at."""
    if name == "reference":
        return v_r
    if name == "measured":
        return v
    raise InvalidInput(f"friction_velocity must be 'reference' or 'measured'; got {name!r}")
