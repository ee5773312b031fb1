"""Joint-space trajectories from user callables, and a per-joint sinusoid."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from .. import _validation as check
from .._validation import FloatArray
from ..exceptions import InvalidInput, NonFiniteInput, ShapeError
from ..robot import Robot
from ._kinematics import (
    POSTURE_MARGIN,
    DofLimits,
    configuration,
    dof_limits,
    is_prismatic,
    middle_configuration,
    seeded_postures,
)
from .base import Trajectory, TrajectorySample, check_time, check_times

#: Default finite-difference step [s] for a missing ``v_fn`` (and ``a_fn`` given ``v_fn``).
FD_STEP = 1e-4

#: Defaults of :meth:`JointTrajectory.sinusoid` (``rfel-pin ... --trajectory joint``): the
#: frequency [Hz] (a 2 s period, the paper circle's), and the largest amplitude of a
#: revolute or continuous joint [rad] and of a prismatic joint [m], each also kept within a
#: tenth of the joint's range and half its velocity limit.
SINUSOID_FREQUENCY = 0.5
SINUSOID_AMPLITUDE = 0.2
SINUSOID_AMPLITUDE_PRISMATIC = 0.05

#: :func:`default_centre` keeps the middle of the limits when its score is at least this
#: share of the best candidate's (the circle's rule for its natural postures).
NATURAL_SHARE = 0.75

TimeFunction = Callable[[float], Any]


class JointTrajectory(Trajectory):
    """Joint references from callables ``q_fn(t)``, ``v_fn(t)``, ``a_fn(t)``.

    A missing derivative is approximated by central finite differences in the tangent space
    (``pin.difference``), so it is *approximate*:

    * ``v_d(t) = (q(t + h) (-) q(t - h)) / (2 h)`` with ``h = fd_step``, error ``O(h^2)``;
    * ``a_d(t) = (v(t + h) - v(t - h)) / (2 h)`` when ``v_fn`` is given, else the second
      difference ``((q(t + h) (-) q(t)) - (q(t) (-) q(t - h))) / h^2``, error
      ``O(h^2) + O(eps |q| / h^2)``: about 1e-7 [rad/s^2] of round-off for the default step.

    The callables are evaluated once at ``t = 0`` by the constructor to check their output
    shapes and finiteness; ``sample`` then trusts them (``np.asarray`` only).

    Args:
        robot: the robot.
        q_fn: ``t [s] -> q_d``, shape ``(nq,)``, a valid configuration.
        v_fn: ``t -> v_d`` [rad/s or m/s], shape ``(nv,)``; ``None`` for finite differences.
        a_fn: ``t -> a_d`` [rad/s^2 or m/s^2], shape ``(nv,)``; ``None`` for finite differences.
        period: period [s] if the motion is periodic, else ``None``.
        fd_step: finite-difference step ``h`` [s], > 0.

    Raises:
        InvalidInput: a callable is not callable or returns a wrong shape, non-finite values or
            an invalid configuration at ``t = 0`` (the message names it), or a bad
            ``period`` / ``fd_step``.
    """

    def __init__(
        self,
        robot: Robot,
        q_fn: TimeFunction,
        v_fn: TimeFunction | None = None,
        a_fn: TimeFunction | None = None,
        *,
        period: float | None = None,
        fd_step: float = FD_STEP,
    ) -> None:
        for name, fn in (("q_fn", q_fn), ("v_fn", v_fn), ("a_fn", a_fn)):
            if fn is not None and not callable(fn):
                raise InvalidInput(f"{name} must be a callable t -> array; got {fn!r}")
        super().__init__(robot, None if period is None else check.positive("period", period))
        self._q_fn, self._v_fn, self._a_fn = q_fn, v_fn, a_fn
        self.fd_step = check.positive("fd_step", fd_step)
        self._model = robot.model
        # (q_d, v_d, a_d) at an array of times at once, for trajectories that have it
        # (sinusoid); None: sample_many stacks sample
        self._stacked: Callable[[FloatArray], TrajectorySample] | None = None
        _checked_output("q_fn", q_fn, robot.nq, robot)
        if v_fn is not None:
            _checked_output("v_fn", v_fn, robot.nv, None)
        if a_fn is not None:
            _checked_output("a_fn", a_fn, robot.nv, None)

    @classmethod
    def sinusoid(
        cls,
        robot: Robot,
        amplitude: Any = None,
        frequency: Any = SINUSOID_FREQUENCY,
        q0: Any = None,
    ) -> JointTrajectory:
        """``q_d(t) = q0 (+) A sin(2 pi f t)`` per joint, with exact derivatives.

        It starts at ``q0`` (``q_d(0) = q0``), so the motion is about the start pose.  With
        the defaults it suits any arm, one joint or many (``rfel-pin simulate ARM
        --trajectory joint``): every joint swings at 0.5 Hz by at most 0.2 rad (0.05 m for
        a prismatic joint), a tenth of its range and half its velocity limit over
        ``2 pi f``, about a posture where the arm has no almost inertia-free mode
        (:func:`default_centre`: the middle of the limits unless the arm is much lighter
        there than elsewhere, as the Kinova standing straight up with three joint axes
        lined up; then the best of seeded postures, the swing kept inside the limits).

        Args:
            robot: the robot.
            amplitude: ``A`` [rad or m], >= 0, a scalar or one per joint (``(nv,)``);
                ``None``: the default above.
            frequency: ``f`` [Hz], > 0, a scalar or one per joint.
            q0: centre configuration; ``None``: :func:`default_centre` (the middle of the
                joint limits, neutral for continuous and unbounded joints, when it is well
                conditioned), or the middle of the limits for a swing too wide about it.

        The period is ``1 / f`` when all frequencies are equal, else ``None``.

        Raises:
            InvalidInput: a negative amplitude, a non-positive frequency, or a motion that
                would leave a joint's limits (the message names the joint).
        """
        nv = robot.nv
        freq = _per_joint("frequency", frequency, nv)
        if amplitude is None:
            amplitude = _default_amplitude(robot, freq)
        amp = _per_joint("amplitude", amplitude, nv)
        if (amp < 0).any():
            i = int(np.flatnonzero(amp < 0)[0])
            raise InvalidInput(f"amplitude must be >= 0; got {amp[i]} for joint {i}")
        if (freq <= 0).any():
            i = int(np.flatnonzero(freq <= 0)[0])
            raise InvalidInput(f"frequency must be > 0 [Hz]; got {freq[i]} for joint {i}")
        model = robot.model
        limits = dof_limits(model)
        if q0 is not None:
            centre = configuration("q0", q0, robot).copy()
        else:
            centre = default_centre(robot)
            if _outside(limits, centre, amp).size:  # wider than the default swing: the middle
                centre = middle_configuration(model)
        bad = _outside(limits, centre, amp)
        if bad.size:
            i = int(bad[0])
            lo = centre[limits.q_index] - amp[limits.v_index]
            hi = centre[limits.q_index] + amp[limits.v_index]
            raise InvalidInput(
                f"amplitude: joint {limits.names[i]!r} would move over [{lo[i]:.4g}, "
                f"{hi[i]:.4g}], outside its limits [{limits.lower[i]:.4g}, "
                f"{limits.upper[i]:.4g}]"
            )
        omega = 2.0 * math.pi * freq
        vector_space = model.nq == model.nv

        def q_fn(t: float) -> FloatArray:
            delta = amp * np.sin(omega * t)
            return centre + delta if vector_space else np.array(pin.integrate(model, centre, delta))

        def v_fn(t: float) -> FloatArray:
            return amp * omega * np.cos(omega * t)

        def a_fn(t: float) -> FloatArray:
            return -amp * omega**2 * np.sin(omega * t)

        def stacked(ts: FloatArray) -> TrajectorySample:
            # the three callables at every time of ts, one row each: the same operations on
            # (m, nv) arrays (omega * t, then sin and cos, then the same products)
            theta = ts[:, None] * omega
            sin, cos = np.sin(theta), np.cos(theta)
            delta = amp * sin
            if vector_space:
                q = centre + delta
            else:
                q = np.array([pin.integrate(model, centre, d) for d in delta]).reshape(-1, model.nq)
            return TrajectorySample(q, amp * omega * cos, -amp * omega**2 * sin)

        period = 1.0 / float(freq[0]) if np.all(freq == freq[0]) else None
        trajectory = cls(robot, q_fn, v_fn, a_fn, period=period)
        trajectory._stacked = stacked
        return trajectory

    def sample(self, t: float) -> TrajectorySample:
        """``(q_d, v_d, a_d)`` at ``t`` [s] from the callables (or finite differences)."""
        try:
            finite = math.isfinite(t)
        except TypeError:
            finite = False
        if not finite:
            check_time(t)
        q = np.array(self._q_fn(t), dtype=np.float64)
        v = self._velocity(t) if self._v_fn is None else np.array(self._v_fn(t), dtype=float)
        if self._a_fn is not None:
            a = np.array(self._a_fn(t), dtype=np.float64)
        elif self._v_fn is not None:
            h = self.fd_step
            a = (np.asarray(self._v_fn(t + h)) - np.asarray(self._v_fn(t - h))) / (2.0 * h)
        else:
            h = self.fd_step
            q_minus, q_plus = self._q(t - h), self._q(t + h)
            a = pin.difference(self._model, q, q_plus) - pin.difference(self._model, q_minus, q)
            a = np.array(a) / h**2
        return TrajectorySample(q, v, a)

    def sample_many(self, ts: Any) -> TrajectorySample:
        """:meth:`sample` at each time of ``ts`` [s], stacked: shapes ``(m, nq)``, ``(m, nv)``
        (for :meth:`sinusoid`, computed for all times at once)."""
        if self._stacked is None:
            return super().sample_many(ts)
        return self._stacked(check_times(ts))

    def _q(self, t: float) -> FloatArray:
        return np.asarray(self._q_fn(t), dtype=np.float64)

    def _velocity(self, t: float) -> FloatArray:
        h = self.fd_step
        diff = pin.difference(self._model, self._q(t - h), self._q(t + h))
        return np.array(diff) / (2.0 * h)

    def __repr__(self) -> str:
        given = [n for n, f in (("v_fn", self._v_fn), ("a_fn", self._a_fn)) if f is not None]
        derivs = "exact " + ", ".join(given) if given else "finite differences"
        return (
            f"JointTrajectory(robot={self.robot.name!r}, period={self.period!r}, "
            f"derivatives={derivs!r}, fd_step={self.fd_step:g})"
        )


def _checked_output(name: str, fn: TimeFunction, size: int, robot: Robot | None) -> None:
    """Evaluate ``fn(0.0)`` and check that it is a finite vector of ``size`` (a configuration)."""
    value = fn(0.0)
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(f"{name}(0.0) must return a numeric vector; got {value!r}") from exc
    if arr.shape != (size,):
        raise ShapeError(f"{name}(0.0) must return shape ({size},); got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise NonFiniteInput(f"{name}(0.0) must be finite; got {arr.tolist()}")
    if robot is not None:
        configuration(f"{name}(0.0)", arr, robot)


def _default_amplitude(robot: Robot, frequency: FloatArray) -> FloatArray:
    """The default amplitude of :meth:`JointTrajectory.sinusoid` per velocity index [rad or
    m]: the cap of the joint's kind, at most a tenth of its range and half its velocity limit
    over ``2 pi f`` (limits that are missing or not positive leave the cap)."""
    model = robot.model
    amp = np.full(robot.nv, SINUSOID_AMPLITUDE)
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if is_prismatic(joint):
            amp[joint.idx_v : joint.idx_v + joint.nv] = SINUSOID_AMPLITUDE_PRISMATIC
    limits = dof_limits(model)
    span = limits.upper - limits.lower
    amp[limits.v_index] = np.minimum(amp[limits.v_index], 0.1 * span)
    vmax = np.asarray(robot.velocity_limit, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        reach = np.where(np.isfinite(vmax) & (vmax > 0), 0.5 * vmax, np.inf)
        reach = reach / (2.0 * math.pi * np.abs(frequency))
    return np.minimum(amp, reach)


def default_centre(robot: Robot) -> FloatArray:
    """The default centre ``q0`` of :meth:`JointTrajectory.sinusoid`: a posture where the arm
    is not unusually light in any direction of motion.

    Default gains and the default scenario's friction are scaled to an arm's typical inertia
    (the median of ``diag M`` over configurations); where one combination of joints is far
    lighter than that, the sampled feedback is too stiff for it and the friction too strong
    (the Kinova at the middle of its limits stands straight up with joints 1, 4 and 6 on one
    axis: ``dt lambda_max(M^-1 K_D)`` of RobustFEL's default ``K_D`` is there above 2, the
    limit of the held feedback alone; benchmarks/results/joint_default.md).

    Candidates are the middle of the joint limits, neutral and seeded postures, as the
    circle's (:func:`~rfel_pin.trajectories._kinematics.seeded_postures`), kept when the
    default swing (the default amplitude at the default frequency) stays
    :data:`POSTURE_MARGIN` of each range inside the limits.  Each is scored by the smallest
    eigenvalue of ``S^-1/2 M(q0) S^-1/2`` (:func:`centre_scores`, ``S`` the median over the
    candidates of ``diag M``): dimensionless, near 0 where the arm has an almost
    inertia-free mode, 1 for uncoupled joints at their typical inertia.  The middle of the
    limits is kept when it scores at least :data:`NATURAL_SHARE` of the best candidate (an
    arm whose inertia does not depend on its posture keeps it), otherwise the best candidate
    is the centre.  It depends on the robot only (seeded), not on the sinusoid's arguments.

    Returns:
        A configuration, shape ``(nq,)``; the middle of the limits when no candidate is kept.
    """
    middle = middle_configuration(robot.model)
    postures = centre_candidates(robot)
    if not postures:
        return middle
    scores = centre_scores(robot, postures)
    best = int(np.argmax(scores))
    if np.array_equal(postures[0], middle) and scores[0] >= NATURAL_SHARE * scores[best]:
        return middle
    return postures[best]


def centre_candidates(robot: Robot) -> list[FloatArray]:
    """The candidates of :func:`default_centre` whose default swing keeps
    :data:`POSTURE_MARGIN` of each range inside the limits, the middle of the limits first."""
    limits = dof_limits(robot.model)
    swing = _default_amplitude(robot, np.full(robot.nv, SINUSOID_FREQUENCY))[limits.v_index]
    swing = swing + POSTURE_MARGIN * limits.span
    postures = []
    for q in seeded_postures(robot.model, limits):
        values = q[limits.q_index]
        if ((values - swing >= limits.lower) & (values + swing <= limits.upper)).all():
            postures.append(q)
    return postures


def centre_scores(
    robot: Robot, postures: list[FloatArray], at: list[FloatArray] | None = None
) -> FloatArray:
    """``lambda_min(S^-1/2 M(q) S^-1/2)`` at each ``q`` of ``at`` (default ``postures``), with
    ``S`` the median of ``diag M`` over ``postures`` [kg m^2] (:func:`default_centre`)."""
    masses = [robot.mass_matrix(q) for q in postures]
    scale = np.median([np.diag(m) for m in masses], axis=0)  # S, (nv,) [kg m^2]
    root = 1.0 / np.sqrt(np.maximum(scale, 1e-12 * scale.max()))
    if at is not None:
        masses = [robot.mass_matrix(q) for q in at]
    return np.array([np.linalg.eigvalsh(root[:, None] * m * root[None, :])[0] for m in masses])


def _outside(limits: DofLimits, centre: FloatArray, amp: FloatArray) -> np.ndarray:
    """Indices (into ``limits``) of the bounded joints the swing ``centre +- amp`` takes
    outside their limits."""
    lo = centre[limits.q_index] - amp[limits.v_index]
    hi = centre[limits.q_index] + amp[limits.v_index]
    return np.flatnonzero((lo < limits.lower) | (hi > limits.upper))


def _per_joint(name: str, value: Any, nv: int) -> FloatArray:
    arr = np.asarray(value, dtype=np.float64) if np.ndim(value) else None
    if arr is None:
        return np.full(nv, check.positive(name, value, allow_zero=True), dtype=np.float64)
    return check.vector(name, arr, nv)
