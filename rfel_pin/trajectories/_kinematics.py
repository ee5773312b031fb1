"""End-effector position kinematics on a private Pinocchio ``Data``: IK, reach, limits.

Used by :class:`~rfel_pin.trajectories.CircleTrajectory` to precompute its joint path.  Every
function works on ``robot.model`` with its own ``model.createData()``, so building a trajectory
never disturbs ``robot.data``, which controllers use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from .. import _validation as check
from .._validation import FloatArray
from ..exceptions import InvalidInput, UnreachableTrajectory
from ..robot import Robot

#: Widest joint range [rad] considered when placing postures: a joint that turns through more
#: than one revolution is treated as if it had a range of 2 pi around its middle.
MAX_RANGE = 2.0 * math.pi

#: Reference postures keep at least this fraction of each joint's range from its limits.
POSTURE_MARGIN = 0.10

#: Candidate reference postures drawn (seeded) besides the middle of the limits and neutral.
N_CANDIDATES = 48

_LWA = pin.LOCAL_WORLD_ALIGNED

#: How the circle's refusals name the command line's joint-space trajectory.
JOINT_OPTION = "on the command line: rfel-pin simulate/compare/sweep ARM --trajectory joint"


def is_prismatic(joint: Any) -> bool:
    """Whether a Pinocchio joint model is prismatic: ``JointModelPX`` / ``PY`` / ``PZ`` along
    an axis of its frame, ``JointModelPrismaticUnaligned`` along any other."""
    name = str(joint.shortname())
    return name in ("JointModelPX", "JointModelPY", "JointModelPZ") or "Prismatic" in name


def rate_unit(robot: Robot, dof: int) -> str:
    """The unit of the velocity of degree of freedom ``dof``: ``"m/s"`` or ``"rad/s"``."""
    joint = next(j for j in robot.model.joints[1:] if j.idx_v == dof)
    return "m/s" if is_prismatic(joint) else "rad/s"


def _solve(matrix: FloatArray, rhs: FloatArray) -> FloatArray:
    """The solution ``x`` of ``matrix @ x = rhs``; where ``matrix`` is singular or not square,
    the least-squares solution of minimum norm (so an iteration at a singular configuration
    takes the step it can, and its residual tells whether the target was reached)."""
    if matrix.shape[0] == matrix.shape[1]:
        try:
            return np.asarray(np.linalg.solve(matrix, rhs))
        except np.linalg.LinAlgError:
            pass
    return np.asarray(np.linalg.lstsq(matrix, rhs, rcond=None)[0])


def configuration(name: str, value: Any, robot: Robot) -> FloatArray:
    """Return ``value`` as a valid configuration of ``robot`` (shape, finiteness, unit norms)."""
    q = check.vector(name, value, robot.nq)
    if robot.nq != robot.nv and not pin.isNormalized(robot.model, q, 1e-6):
        raise InvalidInput(
            f"{name} must be a valid configuration: the (cos, sin) pair of each continuous "
            f"joint must have unit norm; got {q.tolist()} (use robot.integrate(robot.neutral(),"
            f" angles) to build one)"
        )
    return q


@dataclass(frozen=True)
class DofLimits:
    """Position limits of the bounded one-DoF joints, in tangent (``v``) and ``q`` indices.

    Attributes:
        v_index: velocity index of each bounded joint.
        q_index: configuration index of the same joints.
        lower: lower limits [rad or m].
        upper: upper limits [rad or m].
        names: joint names.
    """

    v_index: np.ndarray
    q_index: np.ndarray
    lower: FloatArray
    upper: FloatArray
    names: tuple[str, ...]

    @property
    def span(self) -> FloatArray:
        """Range of each joint, at most :data:`MAX_RANGE`."""
        return np.minimum(self.upper - self.lower, MAX_RANGE)

    @property
    def middle(self) -> FloatArray:
        """Middle of each joint's range."""
        return 0.5 * (self.lower + self.upper)

    def violation(self, q: FloatArray, margin: float) -> str | None:
        """Describe the first joint of ``q`` closer than ``margin * span`` to a limit, if any."""
        values = q[self.q_index]
        pad = margin * self.span
        bad = np.flatnonzero((values < self.lower + pad) | (values > self.upper - pad))
        if bad.size == 0:
            return None
        i = int(bad[0])
        return (
            f"joint {self.names[i]!r} reaches {values[i]:.4f}, closer than {margin:.0%} of its "
            f"range to its limits [{self.lower[i]:.4f}, {self.upper[i]:.4f}]"
        )


def dof_limits(model: pin.Model) -> DofLimits:
    """The finite position limits of the one-DoF joints whose ``nq == nv`` (not continuous)."""
    v_idx, q_idx, lo, hi, names = [], [], [], [], []
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nq != 1 or joint.nv != 1:
            continue
        low = float(model.lowerPositionLimit[joint.idx_q])
        high = float(model.upperPositionLimit[joint.idx_q])
        if math.isfinite(low) and math.isfinite(high) and high > low:
            v_idx.append(joint.idx_v)
            q_idx.append(joint.idx_q)
            lo.append(low)
            hi.append(high)
            names.append(str(model.names[j]))
    return DofLimits(
        np.array(v_idx, dtype=int),
        np.array(q_idx, dtype=int),
        np.array(lo, dtype=float),
        np.array(hi, dtype=float),
        tuple(names),
    )


def seeded_postures(model: pin.Model, limits: DofLimits) -> list[FloatArray]:
    """The middle of the limits, neutral, then :data:`N_CANDIDATES` postures drawn (seed 0)
    within 40 % of each range about its middle (:data:`MAX_RANGE` for an unbounded joint):
    the candidates of the circle's reference posture and of the joint sinusoid's centre."""
    rng = np.random.default_rng(0)
    centre = np.zeros(model.nv)
    half = np.full(model.nv, 0.4 * MAX_RANGE)
    centre[limits.v_index] = limits.middle
    half[limits.v_index] = 0.4 * limits.span
    deltas = [centre, np.zeros(model.nv)]
    deltas += [centre + half * rng.uniform(-1.0, 1.0, model.nv) for _ in range(N_CANDIDATES)]
    neutral = pin.neutral(model)
    return [np.array(pin.integrate(model, neutral, delta)) for delta in deltas]


def middle_configuration(model: pin.Model) -> FloatArray:
    """Middle of the joint limits; neutral for continuous and unbounded joints."""
    limits = dof_limits(model)
    delta = np.zeros(model.nv)
    delta[limits.v_index] = limits.middle
    return np.array(pin.integrate(model, pin.neutral(model), delta))


class ArmKinematics:
    """Position kinematics of one robot's end-effector frame, with its own Pinocchio data.

    Attributes:
        robot: the robot.
        task_basis: ``3 x k`` orthonormal basis of the directions the end effector can move in
            (``k = 2`` for a planar arm, else 3).
        base: origin of the first joint of the end effector's chain [m].
        reach: upper bound of the distance from ``base`` to the end effector [m] (sum of the
            chain's link offsets plus prismatic travel); also the arm's length scale.
        reach_bounds: whether ``reach`` is a true bound (no prismatic joint without limits).
        limits: finite joint position limits.

    Raises:
        InvalidInput: if a joint has more than one degree of freedom (spherical, ...).
        UnreachableTrajectory: if the end effector cannot move in at least a plane.
    """

    def __init__(self, robot: Robot) -> None:
        model = robot.model
        for j in range(1, model.njoints):
            if model.joints[j].nv != 1:
                raise InvalidInput(
                    f"robot: trajectories support arms whose joints have one degree of freedom "
                    f"each (revolute, continuous, prismatic); joint {model.names[j]!r} is "
                    f"{model.joints[j].shortname()} with nv = {model.joints[j].nv}"
                )
        self.robot = robot
        self.model = model
        self.data = model.createData()
        self.frame_id = robot.ee_frame_id
        self.limits = dof_limits(model)
        self.reach_bounds = True
        self.base, self.reach = self._reach()
        self.task_basis = self._task_basis()
        self._lambda2 = (1e-7 * self.reach) ** 2
        #: Task error [m] below which the IK has converged.
        self.tol = 1e-12 * max(self.reach, 1.0)

    @property
    def planar(self) -> bool:
        """Whether the end effector moves in a plane only."""
        return self.task_basis.shape[1] == 2

    @property
    def plane_normal(self) -> FloatArray:
        """Unit normal of the plane of a planar arm, a positive world axis when it is one."""
        normal = np.cross(self.task_basis[:, 0], self.task_basis[:, 1])
        axis = int(np.argmax(np.abs(normal)))
        return np.abs(normal) if abs(normal[axis]) > 1.0 - 1e-9 else normal

    def _reach(self) -> tuple[FloatArray, float]:
        model = self.model
        frame = model.frames[self.frame_id]
        chain = [int(j) for j in model.supports[frame.parentJoint]][1:]
        if not chain:
            raise UnreachableTrajectory(
                f"robot: the end-effector frame {self.robot.ee_frame!r} is not moved by any joint"
            )
        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        first = chain[0]
        parent = data.oMi[model.parents[first]]
        base = np.array((parent * model.jointPlacements[first]).translation)
        reach = float(np.linalg.norm(frame.placement.translation))
        for j in chain[1:]:
            reach += float(np.linalg.norm(model.jointPlacements[j].translation))
        for j in chain:
            if "Prismatic" in model.joints[j].shortname():
                iq = model.joints[j].idx_q
                lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
                if np.isfinite([lo, hi]).all():
                    reach += float(max(abs(lo), abs(hi)))
                else:
                    self.reach_bounds = False
        return base, max(reach, 1e-6)

    def _task_basis(self) -> FloatArray:
        robot, model = self.robot, self.model
        chain = [int(j) for j in model.supports[model.frames[self.frame_id].parentJoint]][1:]
        if len(chain) < 2:  # one joint (one coordinate) cannot follow a point in a plane
            names = ", ".join(repr(str(model.names[j])) for j in chain)
            raise UnreachableTrajectory(
                f"robot: {robot.name!r} has nv = {robot.nv} and {len(chain)} joint ({names}) "
                f"moving its end effector {robot.ee_frame!r}; a circle needs a plane of motion, "
                "a task of 2 coordinates, so at least 2 joints moving the end effector. Track a "
                "joint-space trajectory instead, e.g. JointTrajectory.sinusoid(robot) or "
                f"JointTrajectory(robot, q_fn); {JOINT_OPTION}"
            )
        rng = np.random.default_rng(12345)
        blocks = [self.jacobian(robot.random_configuration(rng))[1] for _ in range(6)]
        u, s, _ = np.linalg.svd(np.hstack(blocks))
        threshold = 1e-8 * max(s[0], 1e-12)
        k = int(np.sum(s > threshold))
        if k < 2:
            raise UnreachableTrajectory(
                f"robot: the end effector {robot.ee_frame!r} of {robot.name!r} moves "
                f"along a line at most (position Jacobian of rank {k}); a circle needs a plane. "
                f"Track a joint-space trajectory (JointTrajectory.sinusoid(robot)); {JOINT_OPTION}"
            )
        # a plane swept over configurations is not enough: at each point of a circle the
        # position must move in 2 directions (e.g. not the last joint turning the frame
        # about its own origin)
        local = max(int(np.sum(np.linalg.svd(b, compute_uv=False) > threshold)) for b in blocks)
        if local < 2:
            raise UnreachableTrajectory(
                f"robot: the position of the end effector {robot.ee_frame!r} of {robot.name!r} "
                f"moves in one direction at a time (position Jacobian of rank {local} at each "
                "of 6 random configurations): a circle needs a plane of motion at each point, "
                "so at least 2 joints moving the end effector's position. Choose an "
                "end-effector frame off the last joint's axis (load_robot(path, ee_frame=...)) "
                "or track a joint-space trajectory (JointTrajectory.sinusoid(robot)); "
                f"{JOINT_OPTION}"
            )
        basis = u[:, :k]
        if k == 2:  # snap a planar arm's plane to world axes when it is one (twolink: x-z)
            normal = np.cross(basis[:, 0], basis[:, 1])
            axis = int(np.argmax(np.abs(normal)))
            if abs(normal[axis]) > 1.0 - 1e-9:
                basis = np.delete(np.eye(3), axis, axis=1)
        return basis

    # ------------------------------------------------------------------ kinematics
    def jacobian(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """End-effector position [m] and its ``3 x nv`` world-aligned Jacobian at ``q``."""
        jac = pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, _LWA)
        jac = np.reshape(jac, (6, self.model.nv))[:3]  # Pinocchio gives one joint's as (6,)
        x = pin.updateFramePlacement(self.model, self.data, self.frame_id).translation
        return np.array(x), np.array(jac)

    def position(self, q: FloatArray) -> FloatArray:
        """End-effector position [m] at ``q``."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array(self.data.oMf[self.frame_id].translation)

    def sigma_min(self, q: FloatArray) -> float:
        """Smallest singular value of the task Jacobian at ``q`` [m/rad]."""
        jac = self.task_basis.T @ self.jacobian(q)[1]
        return float(np.linalg.svd(jac, compute_uv=False)[-1])

    def task_rank(self, q: FloatArray) -> int:
        """Number of task directions the end effector can move in at ``q``: singular values
        of the task Jacobian above ``1e-8 reach`` [m/rad]."""
        jac = self.task_basis.T @ self.jacobian(q)[1]
        return int(np.sum(np.linalg.svd(jac, compute_uv=False) > 1e-8 * self.reach))

    def inertia_conditioning(self, q: FloatArray) -> float:
        """``sqrt(lambda_min(M) / lambda_max(M))`` at ``q``, in (0, 1].

        Small when two joint axes line up (a Panda with ``q2 = 0`` has joints 1 and 3 coaxial):
        the position Jacobian may still be fine there, but the joint-space motion needed to
        follow a circle swings the aligned joints against each other through a nearly
        inertia-free mode, which a sampled controller cannot hold.
        """
        m = pin.crba(self.model, self.data, q)
        m = np.triu(m) + np.triu(m, 1).T
        eig = np.linalg.eigvalsh(m)
        return float(np.sqrt(max(eig[0], 0.0) / eig[-1]))

    def solve(
        self,
        q: FloatArray,
        target: FloatArray,
        posture: FloatArray,
        *,
        max_iter: int,
        max_step: float = 0.5,
    ) -> tuple[FloatArray, float]:
        """Reach ``target`` from ``q`` while staying close to ``posture``.

        Gauss-Newton steps on the task with a full step towards ``posture`` projected onto the
        null space of the task Jacobian ``J`` (k x nv),

        .. math:: \\Delta q = J^+ e + (I - J^+ J)\\,(q_{posture} \\ominus q),

        which tend to the solution of ``min |q_posture (-) q|^2`` subject to
        ``x(q) = target`` (linearly, so the null-space part may stop short of it after
        ``max_iter``).  The pseudo-inverse carries a tiny damping ``(1e-7 reach)^2`` only so
        that it stays defined at a singularity; steps are clipped to ``max_step`` [rad].

        Returns:
            The last iterate and its task error [m].
        """
        basis = self.task_basis
        err = math.inf
        for _ in range(max_iter):
            x, jac = self.jacobian(q)
            e = basis.T @ (target - x)
            jt = basis.T @ jac
            g = np.array(pin.difference(self.model, q, posture))
            gram = jt @ jt.T
            gram.flat[:: gram.shape[0] + 1] += self._lambda2
            y = _solve(gram, np.column_stack((e, jt @ g)))
            null = g - jt.T @ y[:, 1]
            err = float(np.linalg.norm(e))
            if err < self.tol and float(np.linalg.norm(null)) < 1e-10:
                break
            dq = jt.T @ y[:, 0] + null
            step = float(np.linalg.norm(dq))
            if step > max_step:
                dq *= max_step / step
            q = np.array(pin.integrate(self.model, q, dq))
        if err >= self.tol:  # polish the task alone
            q, err = self.solve_slice(q, target, q, np.zeros((self.model.nv, 0)), max_iter=20)
        return q, err

    def null_basis(self, q: FloatArray) -> FloatArray:
        """Orthonormal basis ``nv x (nv - k)`` of the null space of the task Jacobian at ``q``."""
        jt = self.task_basis.T @ self.jacobian(q)[1]
        _, _, vt = np.linalg.svd(jt)
        return np.array(vt[jt.shape[0] :].T)

    def solve_slice(
        self,
        q: FloatArray,
        target: FloatArray,
        q_ref: FloatArray,
        null: FloatArray,
        *,
        max_iter: int,
    ) -> tuple[FloatArray, float]:
        """Newton's method on ``x(q) = target`` and ``N^T (q (-) q_ref) = 0``, a square system.

        With ``N`` the null-space basis of the task Jacobian at ``q_ref``, the second equation
        keeps the redundant joints on the slice through ``q_ref`` transverse to the self-motion
        manifold, so that the solution is a smooth function of ``target`` alone (a closed
        Cartesian path gives a closed joint path) close to ``q_ref``; Newton converges
        quadratically, in two or three iterations from a warm start.

        Returns:
            The last iterate and its task error [m].
        """
        basis = self.task_basis
        err = math.inf
        for _ in range(max_iter):
            x, jac = self.jacobian(q)
            e = basis.T @ (target - x)
            slack = null.T @ np.array(pin.difference(self.model, q_ref, q))
            err = float(np.linalg.norm(e))
            if err < self.tol and float(np.linalg.norm(slack)) < 1e-12:
                break
            matrix = np.vstack((basis.T @ jac, null.T))
            dq = _solve(matrix, np.concatenate((e, -slack)))
            q = np.array(pin.integrate(self.model, q, dq))
        return q, err

    # ------------------------------------------------------------------ reference postures
    def candidate_postures(self) -> list[FloatArray]:
        """Reference postures, preferred first, each at least 10 % of its range inside the limits.

        The middle of the limits, neutral and :data:`N_CANDIDATES` seeded postures drawn within 40 %
        of each range around its middle are scored by the smallest singular value of the task
        Jacobian times :meth:`inertia_conditioning`.  Postures holding the end effector at least 10
        % of the reach above the base (against gravity) come before the others; within each group
        the middle of the limits and neutral come first when they reach 75 % of the best score, so
        that a robot's natural posture is used whenever it is well conditioned, then the rest by
        decreasing score.
        """
        model, limits = self.model, self.limits
        postures = seeded_postures(model, limits)
        gravity = np.array(model.gravity.linear)
        up = -gravity / np.linalg.norm(gravity) if np.linalg.norm(gravity) > 0 else np.zeros(3)
        scored = []
        for i, q in enumerate(postures):
            if limits.violation(q, POSTURE_MARGIN) is None:
                height = float(up @ (self.position(q) - self.base))
                score = self.sigma_min(q) * self.inertia_conditioning(q)
                scored.append((score, i, height >= 0.1 * self.reach, q))
        if not scored:
            return [postures[0]]
        best = max(e[0] for e in scored)

        def rank(entry: tuple[float, int, bool, FloatArray]) -> tuple[bool, bool, float]:
            score, i, high, _ = entry
            natural = i < 2 and score >= 0.75 * best
            return (not high, not natural, -score)

        return [e[3] for e in sorted(scored, key=rank)]
