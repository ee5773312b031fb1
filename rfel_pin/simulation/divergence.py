"""When a simulated run counts as diverged, on the robot's own scales, and the likely cause.

A fixed bound (say 1e4 N m) calls a heavy industrial arm diverged at rest, whose gravity
alone is thousands of N m, and lets a light wrist spin at 1e3 rad/s unnoticed.  Instead each
joint ``i`` gets scales from the arm at the start of the run, ``q0``:

* torque [N m]: ``tau_i = max(effort limit_i, |g_i(q0)|, M_ii(q0) a_ref)``, the largest of
  the URDF's limit (when it gives one), the gravity torque and the torque that gives the
  joint's own inertia the reference acceleration ``a_ref`` (:data:`REFERENCE_ACCELERATION`);
* velocity [rad/s]: ``v_i = max(velocity limit_i, sqrt(2 tau_i / M_ii))``, the URDF's limit
  or the speed the joint reaches when its torque scale works over one radian
  (``M_ii v^2 / 2 = tau_i * 1 rad``; 1 m on a prismatic joint);

and the run diverges when ``|tau_i|`` or ``|v_i|`` exceeds :data:`DIVERGENCE_MARGIN` times
its scale, or ``tau``, ``v`` or a learned estimate is not finite (``q``, the integral of a
bounded ``v``, stays finite with it).  The message then names the signal, its bound and the
term that set it, and :meth:`DivergenceLimits.likely_cause`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import FloatArray
from ..robot import Robot

#: A torque or velocity beyond this many times its joint's scale counts as diverged.
DIVERGENCE_MARGIN = 100.0

#: ``a_ref`` [rad/s^2]: a joint's inertial torque scale is ``M_ii a_ref`` (about the
#: acceleration gravity gives a 1 m pendulum).
REFERENCE_ACCELERATION = 10.0

#: ``K dt / M_ii`` beyond which a velocity gain ``K`` makes the sampled loop of a joint of
#: inertia ``M_ii`` unstable: ``v+ = (1 - K dt / M_ii) v`` grows once the factor is below -1.
SAMPLED_LOOP_BOUND = 2.0

_NAMES = {"v": "velocity v", "tau": "torque tau"}
_UNITS = {"v": "rad/s", "tau": "N m"}


@dataclass
class DivergenceLimits:
    """Per-joint bounds of a run (see the module docstring), shapes ``(nv,)``.

    Attributes:
        torque: the torque bound ``margin * tau_i`` [N m].
        velocity: the velocity bound ``margin * v_i`` [rad/s].
        torque_scale: ``tau_i`` [N m]; ``torque_source`` says which term set it.
        velocity_scale: ``v_i`` [rad/s]; ``velocity_source`` says which term set it.
        inertia: ``M_ii(q0)`` [kg m^2].
        gravity: ``g(q0)`` [N m].
        margin: :data:`DIVERGENCE_MARGIN` when the limits were made.
    """

    torque: FloatArray
    velocity: FloatArray
    torque_scale: FloatArray
    torque_source: tuple[str, ...]
    velocity_scale: FloatArray
    velocity_source: tuple[str, ...]
    inertia: FloatArray
    gravity: FloatArray
    margin: float

    #: ``[velocity; torque]``: the bounds of :meth:`exceeded`, in the order it tests them.
    bounds: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.bounds = np.concatenate((self.velocity, self.torque))

    @classmethod
    def of(cls, robot: Robot, q0: FloatArray) -> DivergenceLimits:
        """The limits of ``robot`` (the controller's model) started at ``q0``."""
        inertia = np.diag(robot.mass_matrix(q0)).copy()
        gravity = robot.gravity(q0)
        effort = _given(robot.effort_limit)
        terms = {
            "effort limit": effort,
            "gravity torque at the start": np.abs(gravity),
            f"inertia M_ii times {REFERENCE_ACCELERATION:g} rad/s^2": (
                inertia * REFERENCE_ACCELERATION
            ),
        }
        torque, torque_source = _largest(terms)
        speed = {
            "velocity limit": _given(robot.velocity_limit),
            "speed of the torque scale over 1 rad": np.sqrt(_ratio(2.0 * torque, inertia)),
        }
        velocity, velocity_source = _largest(speed)
        margin = DIVERGENCE_MARGIN
        return cls(
            margin * torque,
            margin * velocity,
            torque,
            torque_source,
            velocity,
            velocity_source,
            inertia,
            gravity,
            margin,
        )

    def exceeded(self, v: FloatArray, tau: FloatArray) -> tuple[str, int] | None:
        """``(quantity, joint)`` of the first of ``v``, ``tau`` beyond its bound or not
        finite, or ``None``.  (``q`` cannot run away or become NaN while ``v`` stays
        finite and bounded.)"""
        # On Python floats: for a few joints cheaper than numpy's calls (run at every step).
        values = v.tolist() + tau.tolist()
        for i, (x, bound) in enumerate(zip(values, self.bounds.tolist(), strict=True)):
            if not abs(x) <= bound:  # also for a NaN
                n = len(v)
                return ("v", i) if i < n else ("tau", i - n)
        return None

    def describe(self, robot: Robot, quantity: str, joint: int | None, value: float) -> str:
        """What is out of bounds, in words: the signal, its joint, its value and its bound."""
        if quantity not in _NAMES or joint is None:
            return "a learned estimate (theta_hat or rho_hat) is non-finite"
        text = f"{_NAMES[quantity]} on joint {joint} ({_joint_of(robot, joint)!r}) is {value:.4g}"
        unit = _UNITS[quantity]
        scale, source = (
            (self.torque_scale[joint], self.torque_source[joint])
            if quantity == "tau"
            else (self.velocity_scale[joint], self.velocity_source[joint])
        )
        return (
            f"{text}, non-finite or beyond {self.margin * scale:.4g} {unit} ({self.margin:g} x "
            f"the joint's scale {scale:.4g} {unit}, its {source})"
        )

    def likely_cause(
        self,
        robot: Robot,
        controller: Any,
        quantity: str,
        joint: int | None,
        reference: tuple[FloatArray, ...],
        torque_limit: FloatArray | None,
    ) -> str:
        """The most likely reason of a divergence, with what to do, in one sentence.

        Tried in order: a learned estimate overflowed; the trajectory gave a non-finite
        reference; the torque limits cannot hold the arm against gravity at the start; a
        velocity gain ``K`` with ``K dt / M_ii > 2`` on some joint (the sampled loop is
        unstable there); otherwise an unstable closed loop in general.
        """
        if quantity == "estimate":
            return (
                "the learning laws diverged; lower the adaptation gains (Gamma, gamma) or "
                "check the reference"
            )
        if not all(np.isfinite(x).all() for x in reference):
            return "the trajectory gave a non-finite reference (q_d, v_d or a_d); check it"
        if torque_limit is not None:
            short = np.flatnonzero(torque_limit < np.abs(self.gravity))
            if short.size:
                j = int(short[0])
                name = _joint_of(robot, j)
                return (
                    f"the torque limit of joint {j} ({name!r}), "
                    f"{torque_limit[j]:.4g} N m, is below its gravity torque at the start, "
                    f"{abs(self.gravity[j]):.4g} N m: the arm cannot hold itself up; raise "
                    f"the limits (Scenario(torque_limit=False)) or start it supported"
                )
        ratio = _ratio(_velocity_gain(controller, robot.nv) * controller.dt, self.inertia)
        j = int(np.argmax(ratio))
        if ratio[j] > SAMPLED_LOOP_BOUND:
            return (
                f"the velocity gain is too high for the control period on joint {j} "
                f"({_joint_of(robot, j)!r}): K dt / M_jj = {ratio[j]:.3g} > "
                f"{SAMPLED_LOOP_BOUND:g} (M_jj = {self.inertia[j]:.3g} kg m^2 at the start), "
                f"which makes the sampled loop unstable; lower the gain on that joint or dt"
            )
        light = int(np.argmin(self.inertia))
        spread = float(_ratio(self.inertia.max(), self.inertia[light]))
        return (
            f"the closed loop is unstable; lower the gains or the control period dt, or check "
            f"the model (its lightest joint, {light}, has M_ii = {self.inertia[light]:.3g} kg "
            f"m^2, {spread:.3g} times below the heaviest)"
        )


def estimates_finite(controller: Any) -> bool:
    """Whether the controller's learned estimates ``rho_hat`` and ``theta_hat`` are finite
    (``||theta_hat||^2`` finite: an entry beyond ~1e154 counts as diverged too)."""
    theta = controller.theta_hat
    return math.isfinite(controller.rho_hat) and math.isfinite(theta.dot(theta))


def _ratio(num: FloatArray, den: FloatArray) -> FloatArray:
    """``num / den``, infinite where ``den`` is not > 0 (a massless joint)."""
    return np.divide(num, den, out=np.full(np.shape(num), np.inf), where=den > 0)


def _given(limit: FloatArray) -> FloatArray:
    """A URDF limit where it is set (finite and > 0), else 0 (no scale)."""
    return np.where(np.isfinite(limit) & (limit > 0), limit, 0.0)


def _largest(terms: dict[str, FloatArray]) -> tuple[FloatArray, tuple[str, ...]]:
    """The entrywise largest of ``terms``, and for each entry the name of the term."""
    names = list(terms)
    stacked = np.array([terms[name] for name in names])
    which = np.argmax(stacked, axis=0)
    return stacked.max(axis=0), tuple(names[i] for i in which)


def _velocity_gain(controller: Any, n: int) -> FloatArray:
    """The diagonal of the controller's velocity gain (``K_D`` or ``K_v``), else zeros."""
    for name in ("K_D", "K_v"):
        gain = getattr(controller, name, None)
        if gain is not None:
            gain = np.asarray(gain, dtype=float)
            return np.diag(gain).copy() if gain.ndim == 2 else np.broadcast_to(gain, (n,))
    return np.zeros(n)


def _joint_of(robot: Robot, index: int) -> str:
    """Name of the joint owning entry ``index`` of ``v``."""
    model = robot.model
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.idx_v <= index < joint.idx_v + joint.nv:
            return str(model.names[j])
    return "?"
