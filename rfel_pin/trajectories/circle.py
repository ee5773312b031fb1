"""A circle of the end effector, eq. (36), turned into joint references by inverse kinematics.

The desired end-effector position is

.. math:: x_d(t) = c + r\\,\\big(\\sin(\\omega t)\\,u + \\cos(\\omega t)\\,w\\big),
          \\qquad \\omega = 2\\pi / T,

with ``w`` the unit projection of the world ``z`` axis on the circle's plane (world ``x`` when
the normal ``n`` is nearly vertical) and ``u = n x w``.  For ``n = (0, 1, 0)`` this is the
paper's eq. (36) in the world x-z plane: ``x = c_x + r sin(wt)``, ``z = c_z + r cos(wt)``.
Only the position is prescribed; the orientation is free and redundant joints follow a posture.

The joint path is computed once, at construction:

1. ``q_d(0)`` is reached from ``q_start`` (or the posture) by Gauss-Newton IK whose
   null-space steps pull the redundant joints towards the posture (``min |q_posture (-) q|``
   subject to ``x(q) = x_d(0)``).  The other points of a periodic grid of ``N`` phases
   are solved by Newton's method on the square system ``x(q) = x_d``,
   ``N_0^T (q (-) q_d(0)) = 0`` (``N_0`` a basis of the Jacobian's null space at
   ``q_d(0)``), each warm started from the previous point: the redundant joints keep their
   null-space coordinates, the solution is a function of the point alone, so the joint path
   closes after one turn;
2. its tangent coordinates around ``q_d(0)`` (``pin.difference``, so continuous joints unwrap)
   are fitted by a truncated Fourier series, whose analytic derivatives give ``v_d`` and
   ``a_d``: the three references are exactly consistent, smooth and periodic;
3. the series is checked against the circle between the grid points, the Jacobian's smallest
   singular value and the joint limits along the whole path.

``sample(t)`` then costs one small matrix-vector product.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from .. import _validation as check
from .._validation import FloatArray
from ..exceptions import UnreachableTrajectory
from ..robot import Robot
from ._fourier import FourierSeries
from ._kinematics import JOINT_OPTION, ArmKinematics, configuration, rate_unit
from .base import Trajectory, TrajectorySample, check_time, check_times
from .plane import center_of, normal_of, plane_axes

#: Grid points per period of the IK, first try (doubled up to :data:`MAX_GRID` if needed).
GRID = 256
MAX_GRID = 1024

#: Largest distance [m] allowed between the fitted ``x(q_d(t))`` and the circle.
CARTESIAN_TOL = 1e-7

#: The task Jacobian's smallest singular value must stay above this fraction of the reach
#: [m/rad] along the circle.
SIGMA_MIN_FRACTION = 0.02

#: Joints must stay this fraction of their range (at most 2 pi) inside their limits.
LIMIT_MARGIN = 0.02

#: Default circle: radius as a fraction of the reach, clamped to [0.05, 0.2] m.
RADIUS_FRACTION = 0.12
RADIUS_BOUNDS = (0.05, 0.2)

#: Default period: at least this long [s] ...
MIN_PERIOD = 2.0
#: ... with joint speeds at most this fraction of the URDF velocity limits ...
VELOCITY_FRACTION = 0.5
#: ... and joint accelerations at most this many times the velocity limit per second.
ACCELERATION_RATIO = 2.0

#: The paper's circle, eq. (36): centre [m], radius [m], period [s], normal.
PAPER_CIRCLE = ((1.0, 0.0, 0.4), 0.2, 2.0, (0.0, 1.0, 0.0))


def _fmt(x: Any) -> str:
    return "(" + ", ".join(f"{float(v):.4g}" for v in np.ravel(x)) + ")"


class CircleTrajectory(Trajectory):
    """The end effector on a circle, eq. (36); joint references from inverse kinematics.

    Every circle argument left ``None`` gets a default where the arm is well conditioned:

    * **posture**: the middle of the joint limits, or neutral, if its score (the position
      Jacobian's smallest singular value times the square root of the inertia matrix's eigenvalue
      ratio, which is small where joint axes line up) is close to the best found; otherwise the best
      of 48 seeded postures within 40 % of each range around its middle.  All candidates stay 10 %
      of their range inside the limits.  If the circle built on a posture fails a check below, the
      next candidate is tried (up to six).
    * **center**: the end-effector position at that posture (the circle is centred on it).
    * **radius**: 12 % of the arm's reach (sum of its link offsets), clamped to [0.05, 0.2] m.
    * **normal**: a planar arm's plane normal; otherwise the world axis (``y``, ``x``, then
      ``z``, the first within 80 % of the best) whose plane has the best conditioned
      in-plane Jacobian at the posture, a vertical plane being preferred.
    * **period**: the shortest multiple of 0.1 s, at least 2 s, keeping every joint speed at
      most half of its URDF velocity limit and every joint acceleration at most twice that
      limit per second.

    The elbow branch (and, for a redundant arm, the self-motion) is the one reached by IK
    from ``q_start`` if given, else from ``posture``; along the circle the redundant joints
    keep the null-space coordinates of ``q_d(0)`` (see the module's notes).

    Args:
        robot: the robot; its end-effector frame ``robot.ee_frame_id`` follows the circle.
        center: centre ``c`` [m], a 3-vector in the world; a 2-vector ``(x, z)`` is read in
            the paper's vertical plane, as ``(x, 0, z)``.
        radius: radius ``r`` [m], > 0.
        period: period ``T`` [s], > 0.
        normal: normal of the circle's plane (non-zero 3-vector, normalised here).
        q_start: configuration from which the IK reaches ``x_d(0)``: selects the branch.
        posture: configuration the redundant joints stay closest to (null-space objective);
            defaults to ``q_start`` if given, else to the default posture above.

    Attributes:
        center, radius, period, normal: the circle (as validated or chosen).
        axes: the in-plane unit vectors ``(u, w)``.
        q_start: ``q_d(0)``, where a simulation should start.
        posture: the null-space posture used.
        harmonics: number of Fourier harmonics of the joint path.
        max_cartesian_error: largest distance [m] from ``x(q_d)`` to the circle, measured.
        min_singular_value: smallest singular value of the task Jacobian on the path [m/rad].

    Raises:
        InvalidInput: a bad argument (the message names it), or a robot with a multi-DoF joint.
        UnreachableTrajectory: the circle leaves the reach, the plane of a planar arm, the
            joint limits, the well-conditioned workspace, or needs joint speeds above the
            URDF limits; the message says which point and why.
    """

    def __init__(
        self,
        robot: Robot,
        center: Any = None,
        radius: float | None = None,
        period: float | None = None,
        normal: Any = None,
        *,
        q_start: Any = None,
        posture: Any = None,
    ) -> None:
        c = None if center is None else center_of(center)
        r = None if radius is None else check.positive("radius", radius)
        T = None if period is None else check.positive("period", period)
        n = None if normal is None else normal_of(normal)
        seed = None if q_start is None else configuration("q_start", q_start, robot).copy()
        post = None if posture is None else configuration("posture", posture, robot).copy()
        super().__init__(robot, period=None)
        kin = ArmKinematics(robot)
        self._kin = kin
        if post is None and seed is not None:
            post = seed
        if c is None:
            postures = [post] if post is not None else kin.candidate_postures()[:6]
            reasons = []
            for candidate in postures:
                centre = kin.position(candidate)
                try:
                    self._build(c=centre, r=r, T=T, n=n, posture=candidate, seed=seed)
                    return
                except UnreachableTrajectory as exc:
                    reasons.append(f"around {_fmt(centre)} m: {exc}")
            raise UnreachableTrajectory(
                f"no default circle found for {robot.name!r}; tried "
                + "; ".join(reasons)
                + f". Track a joint-space trajectory instead (JointTrajectory.sinusoid(robot)); "
                f"{JOINT_OPTION}"
            )
        if post is None:
            post = kin.candidate_postures()[0]
        self._build(c=c, r=r, T=T, n=n, posture=post, seed=seed)

    @classmethod
    def paper(cls, robot: Robot, *, q_start: Any = None, posture: Any = None) -> CircleTrajectory:
        """The paper's circle, eq. (36): ``c = (1.0, 0, 0.4)`` m, ``r = 0.2`` m, ``T = 2`` s.

        In the world x-z plane (normal ``+y``), so that
        ``x_d = (1.0 + 0.2 sin(2 pi t / T), 0, 0.4 + 0.2 cos(2 pi t / T))`` exactly.  For a
        two-DoF arm without ``q_start`` the IK starts from ``q = (0, pi/2)``: the branch with
        ``q_2 > 0`` (the elbow below the line from the base to the tip, for the twolink).
        """
        if q_start is None and posture is None and robot.nv == 2:
            q_start = robot.integrate(robot.neutral(), np.array([0.0, 0.5 * math.pi]))
        centre, radius, period, normal = PAPER_CIRCLE
        return cls(robot, centre, radius, period, normal, q_start=q_start, posture=posture)

    # ------------------------------------------------------------------ construction
    def _build(
        self,
        *,
        c: FloatArray,
        r: float | None,
        T: float | None,
        n: FloatArray | None,
        posture: FloatArray,
        seed: FloatArray | None,
    ) -> None:
        kin = self._kin
        robot = kin.robot
        if r is None:
            r = float(np.clip(RADIUS_FRACTION * kin.reach, *RADIUS_BOUNDS))
        if n is None:
            n = self._defaultnormal_of(posture)
        u, w = plane_axes(n)
        self._check_plane(c, n)
        n_points = GRID
        while True:
            qs, sigma = self._solve_grid(c, r, u, w, posture, seed, n_points, T)
            series, resolved = self._fit(qs)
            err = self._cartesian_error(series, qs[0], c, r, u, w, 4 * n_points)
            if resolved and err <= CARTESIAN_TOL:
                break
            if n_points >= MAX_GRID:
                raise UnreachableTrajectory(
                    f"the joint path of the circle (centre {_fmt(c)} m, radius {r:.4g} m) is not "
                    f"smooth enough to represent: error {err:.2e} m with {n_points} points "
                    f"(is it close to a singularity?)"
                )
            n_points *= 2
        self.center, self.radius, self.normal = c, r, n
        self.axes = (u, w)
        self.posture = posture
        self.harmonics = series.harmonics
        self.max_cartesian_error = err
        self.min_singular_value = sigma
        self._series = series
        self._q_ref = qs[0]
        self._T = self._choose_period(series) if T is None else self._check_period(series, T)
        self.period = self._T
        self._omega = 2.0 * math.pi / self._T
        self._K = series.time_matrix(self._omega)
        self._drift_rate = series.drift * self._omega
        self._orders = series.orders
        self._vector_space = robot.nq == robot.nv
        self._q_offset = self._q_ref + series.a0 if self._vector_space else None
        self._q_start = np.array(self.sample(0.0).q_d)  # the series at 0, not the IK point

    def _defaultnormal_of(self, posture: FloatArray) -> FloatArray:
        kin = self._kin
        if kin.planar:
            return kin.plane_normal
        jac = kin.jacobian(posture)[1]
        scores = []
        for axis in (1, 0, 2):  # y, x, z: vertical planes first
            normal = np.eye(3)[axis]
            u, w = plane_axes(normal)
            sv = np.linalg.svd(np.vstack((u, w)) @ jac, compute_uv=False)
            scores.append((float(sv[-1]), normal))
        best = max(s for s, _ in scores)
        return next(normal for s, normal in scores if s >= 0.8 * best)

    def _check_plane(self, c: FloatArray, n: FloatArray) -> None:
        kin = self._kin
        if not kin.planar:
            return
        normal = kin.plane_normal
        offset = float(normal @ kin.position(kin.robot.neutral()))
        tilted = np.linalg.norm(np.cross(n, normal)) > 1e-6
        shifted = abs(normal @ c - offset) > 1e-9 * max(kin.reach, 1.0)
        if tilted or shifted:
            raise UnreachableTrajectory(
                f"{kin.robot.name!r} is planar: its end effector moves only in the plane "
                f"n . x = {offset:.4g} m with n = {_fmt(normal)}; the circle (centre {_fmt(c)} m, "
                f"normal {_fmt(n)}) must lie in it: use normal={_fmt(normal)} and a centre in "
                f"that plane"
            )

    def _where(self, k: int, n_points: int, T: float | None) -> str:
        phase = 2.0 * math.pi * k / n_points
        when = f", t = {phase / (2.0 * math.pi) * T:.4g} s" if T is not None else ""
        return f"phase {phase:.3f} rad{when}"

    def _solve_grid(
        self,
        c: FloatArray,
        r: float,
        u: FloatArray,
        w: FloatArray,
        posture: FloatArray,
        seed: FloatArray | None,
        n_points: int,
        T: float | None,
    ) -> tuple[list[FloatArray], float]:
        kin = self._kin
        phases = 2.0 * math.pi * np.arange(n_points + 1) / n_points
        points = c + r * (np.outer(np.sin(phases), u) + np.outer(np.cos(phases), w))
        dist = np.linalg.norm(points - kin.base, axis=1)
        far = int(np.argmax(dist))
        if kin.reach_bounds and dist[far] > kin.reach:
            raise UnreachableTrajectory(
                f"the circle leaves the reach of {kin.robot.name!r}: its point "
                f"{_fmt(points[far])} m ({self._where(far, n_points, T)}) is "
                f"{dist[far]:.4g} m from the base {_fmt(kin.base)} m, beyond the maximum "
                f"reach of {kin.reach:.4g} m"
            )
        q = posture if seed is None else seed
        qs: list[FloatArray] = []
        tol = 0.1 * CARTESIAN_TOL
        null = np.zeros((kin.model.nv, 0))
        for k in range(n_points + 1):
            if k == 0:
                q, err = kin.solve(q, points[0], posture, max_iter=300)
                null = kin.null_basis(q)
            else:
                q, err = kin.solve_slice(q, points[k], qs[0], null, max_iter=20)
            if err > tol:
                raise UnreachableTrajectory(
                    f"inverse kinematics cannot reach the circle point {_fmt(points[k])} m "
                    f"({self._where(k, n_points, T)}): residual {err:.2e} m; the point is "
                    f"{dist[k]:.4g} m from the base, the arm's reach is at most {kin.reach:.4g} m"
                    + self._rank_deficit(q)
                )
            qs.append(q)
        self._check_closed(np.array(pin.difference(kin.model, qs[0], qs[-1])))
        qs.pop()
        sigmas = []
        for k, qk in enumerate(qs):
            sigma = kin.sigma_min(qk)
            sigmas.append(sigma)
            if sigma < SIGMA_MIN_FRACTION * kin.reach:
                raise UnreachableTrajectory(
                    f"the circle nears a singularity at {_fmt(points[k])} m "
                    f"({self._where(k, n_points, T)}): smallest singular value of the position "
                    f"Jacobian {sigma:.3g} m/rad < {SIGMA_MIN_FRACTION} x reach = "
                    f"{SIGMA_MIN_FRACTION * kin.reach:.3g} m/rad"
                )
            bad = kin.limits.violation(qk, LIMIT_MARGIN)
            if bad is not None:
                raise UnreachableTrajectory(
                    f"the circle leaves the joint limits at {_fmt(points[k])} m "
                    f"({self._where(k, n_points, T)}): {bad}"
                )
        return qs, min(sigmas)

    def _rank_deficit(self, q: FloatArray) -> str:
        """Why the IK stopped at ``q`` if the end effector cannot move in every task direction
        there (and what to do), else ``""``."""
        kin = self._kin
        rank, k = kin.task_rank(q), kin.task_basis.shape[1]
        if rank >= k:
            return ""
        return (
            f"; the end effector {kin.robot.ee_frame!r} moves in only {rank} of {k} directions "
            f"where the IK stopped (position Jacobian of rank {rank}): choose an end-effector "
            "frame off the last joint's axis (load_robot(path, ee_frame=...)) or track a "
            "joint-space trajectory (JointTrajectory.sinusoid(robot))"
        )

    def _check_closed(self, gap: FloatArray) -> None:
        """Refuse a joint path whose end differs from its start by ``gap`` (tangent vector)."""
        if np.linalg.norm(gap) <= 1e-6:
            return
        i = int(np.argmax(np.abs(gap)))
        turns = abs(gap[i]) / (2.0 * math.pi)
        why = (
            f"joint {self._kin.robot.joint_names[i]!r} turns by {gap[i]:.4g} rad per period "
            f"(the circle winds around its axis); move the circle off that axis"
            if abs(turns - round(turns)) < 1e-3 and round(turns) > 0
            else "the IK changed branch; pass another q_start or posture"
        )
        raise UnreachableTrajectory(
            f"the joint path does not close over one turn of the circle (gap "
            f"{np.linalg.norm(gap):.2e} rad): {why}"
        )

    def _fit(self, qs: list[FloatArray]) -> tuple[FourierSeries, bool]:
        model = self._kin.model
        deltas = np.zeros((len(qs), model.nv))
        for k in range(1, len(qs)):  # accumulate small steps: continuous joints unwrap
            deltas[k] = deltas[k - 1] + pin.difference(model, qs[k - 1], qs[k])
        # a continuous joint may turn by whole revolutions per period: the series drifts
        gap = deltas[-1] + pin.difference(model, qs[-1], qs[0])
        turns = np.zeros(model.nv)
        for j in range(1, model.njoints):
            joint = model.joints[j]
            if joint.nq == 2 and joint.nv == 1:
                turns[joint.idx_v] = round(gap[joint.idx_v] / (2.0 * math.pi))
        self._check_closed(gap - 2.0 * math.pi * turns)
        return FourierSeries.fit(deltas, tol=1e-10, drift=turns)

    def _cartesian_error(
        self,
        series: FourierSeries,
        q_ref: FloatArray,
        c: FloatArray,
        r: float,
        u: FloatArray,
        w: FloatArray,
        n_check: int,
    ) -> float:
        kin = self._kin
        phases = 2.0 * math.pi * (np.arange(n_check) + 0.5) / n_check
        deltas = series.evaluate(phases)[0]
        points = c + r * (np.outer(np.sin(phases), u) + np.outer(np.cos(phases), w))
        errors = [
            np.linalg.norm(kin.position(np.array(pin.integrate(kin.model, q_ref, d))) - p)
            for d, p in zip(deltas, points, strict=True)
        ]
        return float(max(errors))

    def _joint_rates(self, series: FourierSeries) -> tuple[FloatArray, FloatArray]:
        """Largest ``|dq/dtheta|`` and ``|d2q/dtheta2|`` of each joint over one period."""
        phases = np.linspace(0.0, 2.0 * math.pi, 1024, endpoint=False)
        _, first, second = series.evaluate(phases)
        return np.abs(first).max(axis=0), np.abs(second).max(axis=0)  # drift included

    def _choose_period(self, series: FourierSeries) -> float:
        vlim = self._kin.robot.velocity_limit
        known = np.isfinite(vlim) & (vlim > 0)
        d1, d2 = self._joint_rates(series)
        needed = MIN_PERIOD
        if known.any():
            t_vel = 2.0 * math.pi * d1[known] / (VELOCITY_FRACTION * vlim[known])
            t_acc = 2.0 * math.pi * np.sqrt(d2[known] / (ACCELERATION_RATIO * vlim[known]))
            needed = max(needed, 1.01 * float(t_vel.max()), 1.01 * float(t_acc.max()))
        return math.ceil(round(needed * 10.0, 9)) / 10.0

    def _check_period(self, series: FourierSeries, T: float) -> float:
        robot = self._kin.robot
        vlim = robot.velocity_limit
        speed = self._joint_rates(series)[0] * 2.0 * math.pi / T
        over = np.flatnonzero(np.isfinite(vlim) & (vlim > 0) & (speed > vlim))
        if over.size:
            i = int(over[0])
            shortest = T * float(np.max(speed[over] / vlim[over]))
            raise UnreachableTrajectory(
                f"period {T:g} s is too short for {robot.name!r}: joint "
                f"{robot.joint_names[i]!r} would move at {speed[i]:.4g} {rate_unit(robot, i)}, "
                f"above its URDF velocity limit {vlim[i]:.4g}; use period >= {shortest:.3g} s"
            )
        return T

    # ------------------------------------------------------------------ evaluation
    @property
    def q_start(self) -> FloatArray:
        """``q_d(0)``: where a simulation should start (a copy)."""
        return self._q_start.copy()

    def sample(self, t: float) -> TrajectorySample:
        """``(q_d, v_d, a_d)`` at ``t`` [s]: the Fourier series and its time derivatives."""
        try:
            finite = math.isfinite(t)
        except TypeError:
            finite = False
        if not finite:
            check_time(t)
        phase = self._omega * (t % self._T)
        ang = self._orders * phase
        out = self._K @ np.concatenate((np.cos(ang), np.sin(ang)))
        nv = self._kin.model.nv
        if self._q_offset is not None:  # no continuous joint, hence no drift
            q = out[:nv] + self._q_offset
        else:
            series = self._series
            out[nv : 2 * nv] += self._drift_rate
            q = pin.integrate(
                self._kin.model, self._q_ref, out[:nv] + series.a0 + series.drift * phase
            )
        return TrajectorySample(q, out[nv : 2 * nv], out[2 * nv :])

    def sample_many(self, ts: Any) -> TrajectorySample:
        """:meth:`sample` at each time of ``ts`` [s], vectorised: ``(m, nq)``, ``(m, nv)``."""
        times = check_times(ts)
        phases = self._omega * np.mod(times, self._T)
        ang = np.outer(self._orders, phases)
        out = (self._K @ np.vstack((np.cos(ang), np.sin(ang)))).T
        nv = self._kin.model.nv
        deltas = out[:, :nv] + self._series.a0 + np.outer(phases, self._series.drift)
        out[:, nv : 2 * nv] += self._drift_rate
        if self._vector_space:
            q = deltas + self._q_ref
        else:
            q = np.array([pin.integrate(self._kin.model, self._q_ref, d) for d in deltas])
            q = q.reshape(len(times), self.robot.nq)
        return TrajectorySample(q, out[:, nv : 2 * nv].copy(), out[:, 2 * nv :].copy())

    def cartesian(self, t: float) -> FloatArray:
        """Desired end-effector position ``x_d(t)`` [m], eq. (36)."""
        phase = self._omega * check_time(t)
        u, w = self.axes
        return self.center + self.radius * (math.sin(phase) * u + math.cos(phase) * w)

    def cartesian_many(self, ts: Any) -> FloatArray:
        """``x_d`` at each time of ``ts`` [s], shape ``(m, 3)``."""
        phase = self._omega * check_times(ts)
        u, w = self.axes
        return self.center + self.radius * (np.outer(np.sin(phase), u) + np.outer(np.cos(phase), w))

    def __repr__(self) -> str:
        return (
            f"CircleTrajectory(robot={self.robot.name!r}, center={_fmt(self.center)}, "
            f"radius={self.radius:.4g}, period={self.period:.4g}, normal={_fmt(self.normal)}, "
            f"harmonics={self.harmonics})"
        )
