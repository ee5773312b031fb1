"""Default gains derived from the robot, the control period and the loop's budget.

Gains tuned for the two-link arm (joint inertias of a few kg m^2) destroy a Panda wrist
(~1e-2 kg m^2): a velocity gain ``K_v`` is discretely unstable once ``K_v dt / M_ii > 2``.
So every default here is a *bandwidth* times the joint's own inertia, with the bandwidths
from the loop's budget (:func:`rfel_pin.loop.loop_bandwidths`, docs/math.md §10):

* ``m_i`` = median of ``M_ii(q)`` over ``q_ref`` and seeded configurations — the per-joint
  inertia scale [kg m^2].  A light joint's is raised towards 1e-3 of the largest, but only
  while its own share ``kappa dt m_i / M_ii`` keeps a gain margin of ``GAIN_MARGIN = 2`` to
  the budget's damping limit ``damping dt`` (below);
* ``kappa`` = the budget's ``kappa`` [1/s] (``min(60, 0.15 / dt)`` on an exact loop),
  ``K_D = kappa diag(m)``;
* the fastest mode of ``s`` under ``K_D`` alone, ``lambda_max(M^-1 K_D)``, at most the budget's
  ``damping`` bandwidth: on a coupled ``M`` (far from diagonal) that number exceeds ``kappa``
  by the *coupling* ``A`` = the median of ``lambda_max(M^-1 diag m)`` (1 on a diagonal ``M``),
  so ``kappa`` would be lowered until the median over the sampled configurations is
  ``damping``.  Where that would take ``kappa`` below the budget's, the diagonal fits only by
  slowing the heavy modes, and RobustFEL's default ``K_D`` takes the inertia's shape
  instead (:func:`start_damping`, and the desired pose's inertia at every period after:
  every mode then at the budget's ``kappa``);
* ``Lambda = lambda I``, ``lambda`` the budget's (``min(40, 0.1 / dt)`` on an exact loop);
* ``P = diag(m) / max(m)`` — the weight of the norm of the robust term
  (:class:`~rfel_pin.controllers.parts.WeightedNorm`);
* ``Gamma = c (B + r I)^-1``, ``B`` the block diagonal (one block per body's ten inertial
  parameters) of ``F = sum_j Y_j^T M_j^-1 Y_j``, the basis's Gram weighted by the inverse
  inertia over the sampled poses at gravity, unit accelerations and unit velocities, ``r`` a
  ridge, ``c`` such that the adaptation loop ``M sdot = -Y theta_tilde``,
  ``theta_tilde_dot = -Gamma Y^T s`` oscillates at most at ``kappa / 3``, the budget's
  adaptation frequency, at every sampled state (:func:`default_adaptation_gain`): each
  body's parameters are scaled by the inertia they move, not by the lightest body's;
* ``tau_scale = max_q ||g(q)||_inf`` over seeded configurations [N m] — the torque scale
  for the robust bound's adaptation rate ``gamma``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validation as check
from .._validation import FloatArray
from ..bases import Basis
from ..exceptions import UncontrollableModel
from ..loop import Loop, loop_bandwidths
from ..robot import Robot


@dataclass(frozen=True)
class RobotScales:
    """Per-robot scales from which default gains are built (see the module docstring).

    Attributes:
        m: per-joint inertia scale ``M_ii(q_ref)`` [kg m^2], floored.
        kappa: filtered-error bandwidth [1/s].
        lam: ``Lambda`` scalar [1/s].
        tau_scale: gravity torque scale [N m].
        mass_samples: ``M(q)`` at the configurations the scales were taken from.
        poses: those configurations, ``(nq,)`` each.
        bandwidth: the budget's ``kappa`` [1/s], before a coupled ``M`` lowered it;
            ``nan``: not given.
        coupling: ``A``, the median over ``mass_samples`` of ``lambda_max(M^-1 diag m)``
            (dimensionless, 1 on a diagonal ``M``): a diagonal ``K_D``'s fastest mode is
            ``A kappa``.
        damping: the budget's damping limit [1/s] on ``lambda_max(M^-1 K_D)``.
    """

    m: FloatArray
    kappa: float
    lam: float
    tau_scale: float
    mass_samples: tuple[FloatArray, ...] = ()
    poses: tuple[FloatArray, ...] = ()
    bandwidth: float = float("nan")
    coupling: float = 1.0
    damping: float = float("inf")

    @property
    def coupled(self) -> bool:
        """Whether ``M`` is too coupled for a diagonal ``K_D``: the diagonal fits the damping
        limit only below the budget's ``kappa`` (``A bandwidth > damping``)."""
        return self.coupling * self.bandwidth > self.damping

    @property
    def P(self) -> FloatArray:
        """Norm weight ``diag(m) / max(m)`` (dimensionless, largest entry 1)."""
        return np.diag(self.m / self.m.max())

    @property
    def K_D(self) -> FloatArray:
        """``kappa diag(m)`` [N m s/rad]."""
        return np.diag(self.kappa * self.m)


def robot_scales(
    robot: Robot, dt: float, q_ref: FloatArray | None = None, loop: Loop | None = None
) -> RobotScales:
    """Scales of ``robot`` for control period ``dt`` in ``loop`` (default the exact loop).

    ``m`` is the median of ``diag M(q)`` over ``q_ref`` (default: the neutral configuration)
    and eight seeded random configurations within the limits, so that a special pose (a Panda
    standing straight up has a tiny joint-1 inertia) does not set the gains.
    """
    check.positive("dt", dt)
    rng = np.random.default_rng(0)
    qs = [robot.neutral() if q_ref is None else np.asarray(q_ref, dtype=float)]
    qs += [robot.random_configuration(rng) for _ in range(8)]
    masses = tuple(robot.mass_matrix(q) for q in qs)
    _require_positive_definite(robot, masses)
    diags = np.array([np.diag(m) for m in masses])
    raw = np.median(diags, axis=0)
    raw = np.maximum(raw, 1e-12 * raw.max())  # M_ii > 0 once load_robot's audit passed
    bw = loop_bandwidths(Loop.exact() if loop is None else loop, dt)
    kappa = bw.kappa
    # a light joint raised towards 1e-3 of the heaviest, while its own share kappa dt m_i / M_ii
    # keeps the gain margin GAIN_MARGIN to the damping limit (never lowered below M_ii)
    raise_limit = max(1.0, bw.damping / (GAIN_MARGIN * kappa))  # largest m_i / M_ii
    mdiag = np.minimum(np.maximum(raw, 1e-3 * raw.max()), raw * raise_limit)
    # the coupled sampled-loop number dt lambda_max(M^-1 K_D) (module docstring)
    coupled = float(np.median([sampled_gain(m, kappa * mdiag, dt) for m in masses]))
    coupling = coupled / (kappa * dt)  # A: the factor over a diagonal M's kappa dt
    if coupled > bw.damping * dt:
        kappa *= bw.damping * dt / coupled
    g = max(float(np.abs(robot.gravity(q)).max()) for q in qs)
    tau_scale = max(g, float(mdiag.max()))
    return RobotScales(
        m=mdiag,
        kappa=kappa,
        lam=bw.lam,
        tau_scale=tau_scale,
        mass_samples=masses,
        poses=tuple(qs),
        bandwidth=bw.kappa,
        coupling=coupling,
        damping=bw.damping,
    )


#: The gain margin a raised light joint keeps to the damping limit: its scale is raised
#: (towards 1e-3 of the heaviest) only while ``kappa dt m_i / M_ii <= damping dt / GAIN_MARGIN``.
#: The learned model's ``M_hat Lambda edot`` (through ``a_r``) acts on the same joint's ``s``
#: and grows when adaptation overestimates its inertia, so the raised gain keeps the
#: classical least gain margin, 2 (6 dB), for it.
#: Without delay ``damping dt = 1``: the share is at most 0.5.
GAIN_MARGIN = 2.0


def start_damping(
    scales: RobotScales, K_D: FloatArray, M_start: FloatArray, dt: float
) -> FloatArray:
    """RobustFEL's default ``K_D`` fitted to the start pose, ``M_start = M(q0)`` [kg m^2]
    (nv, nv), at its first step (docs/math.md §9.9) [N m s/rad], (nv, nv).

    * The diagonal default ``K_D = kappa diag(m)`` is kept, lowered by ``damping dt / share``
      when its share ``dt lambda_max(M_start^-1 K_D)`` at ``q0`` exceeds the damping limit's
      ``damping dt`` (a pose lighter than the median).
    * Unless ``M`` is too coupled for a diagonal gain (:attr:`RobotScales.coupled`): its
      light relative modes would take the damping limit and starve the heavy whole-chain
      modes.  The default is then ``bandwidth M_start``: at ``q0`` every mode of ``s`` decays
      at the budget's ``kappa`` (:class:`~rfel_pin.controllers.parts.FittedDamping` then
      takes ``bandwidth M0(q_d)`` at each period's desired pose).

    Returns ``K_D`` itself when it is kept unchanged.
    """
    if scales.coupled:
        return scales.bandwidth * 0.5 * (M_start + M_start.T)
    share, limit = sampled_gain(M_start, K_D, dt), scales.damping * dt
    return K_D * (limit / share) if share > limit else K_D


def start_pd(
    scales: RobotScales, K_p: FloatArray, K_v: FloatArray, M_start: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """PD's default ``(K_p, K_v)`` at the start pose, ``M_start = M(q0)`` [kg m^2]: on an arm
    too coupled for a diagonal gain in this loop (:attr:`RobotScales.coupled`), the inertia's
    shape ``K_v = bandwidth M_start``, ``K_p = (bandwidth / 4) K_v``: every mode at ``q0``
    critically damped at ``bandwidth / 2``, as the diagonal default is at ``kappa / 2``.
    Otherwise ``(K_p, K_v)`` themselves, unchanged."""
    if not scales.coupled:
        return K_p, K_v
    K_v = scales.bandwidth * 0.5 * (M_start + M_start.T)
    return 0.25 * scales.bandwidth * K_v, K_v


def sampled_gain(m: FloatArray, k: FloatArray, dt: float) -> float:
    """``dt lambda_max(M^-1 K)`` for an SPD ``K`` (a vector: ``diag(K)``), dimensionless.

    The feedback ``tau = K s`` held over a period ``dt`` maps ``s`` to about
    ``(I - dt M^-1 K) s``: stable while this number is below 2, without oscillation below 1.
    Computed as the largest eigenvalue of ``dt K^1/2 M^-1 K^1/2`` (symmetric, same spectrum).
    """
    k = np.asarray(k, dtype=float)
    if k.ndim == 1:
        root = np.sqrt(k)
        w = root[:, None] * np.linalg.inv(m) * root[None, :]
    else:
        chol = np.linalg.cholesky(k)
        w = chol.T @ np.linalg.inv(m) @ chol
    return dt * float(np.linalg.eigvalsh(0.5 * (w + w.T)).max())


def max_inverse_inertia(scales: RobotScales, P: FloatArray) -> float:
    """``max_q lambda_max(P^1/2 M(q)^-1 P^1/2)`` over the sampled configurations [1/(kg m^2)].

    A gain ``k P`` on the filtered error is a stable, non-oscillating sampled loop at period
    ``dt`` when ``k dt`` times this number stays below about 1.
    """
    return inverse_inertia_bound(P, scales.mass_samples)


def inverse_inertia_bound(P: FloatArray, masses: tuple[FloatArray, ...]) -> float:
    """``max lambda_max(P^1/2 M^-1 P^1/2)`` over the inertia matrices ``masses`` (diagonal
    ``P``'s square root; see :func:`max_inverse_inertia`)."""
    root = np.sqrt(np.clip(np.diag(P), 0.0, None))
    worst = 0.0
    for m in masses:
        w = root[:, None] * np.linalg.inv(m) * root[None, :]
        worst = max(worst, float(np.linalg.eigvalsh(0.5 * (w + w.T)).max()))
    return worst


def default_adaptation_gain(
    robot: Robot,
    basis: Basis,
    scales: RobotScales,
    kappa: float | None = None,
) -> FloatArray:
    """``Gamma`` (p x p, SPD) that scales each body's parameters by the inertia they move and
    puts the adaptation loop's fastest sampled mode at ``kappa / 3`` (docs/math.md §10.4).

    Per frozen state the loop ``M sdot = -K_D s + Y theta_tilde``,
    ``theta_tilde_dot = -Gamma Y^T s`` is an oscillator whose squared frequencies are the
    eigenvalues of ``A Gamma A^T``, ``A = L^T Y`` with ``M^-1 = L L^T``.  With the
    inverse-inertia-weighted Gram ``F = sum_j A_j^T A_j`` over the sampled states ``j``
    (:func:`regressor_samples` at the poses of ``scales``), ``Gamma = c (B + r I)^-1`` where
    ``B`` is ``F``'s block diagonal over the basis's blocks (:func:`parameter_blocks`: one
    body's ten inertial parameters; every other column alone) and ``r = EXCITED
    lambda_max(F)`` a ridge (a direction that no sample moves gets ``c / lambda_max(F)``
    instead), and ``c`` puts the fastest sampled mode, ``max_j lambda_max(A_j Gamma A_j^T)``,
    at ``(kappa / 3)^2`` exactly, as a scalar gain would, while a heavy body's parameters are
    no longer held back by a light body's.  ``kappa`` defaults to ``scales.kappa``, the
    bandwidth of the diagonal ``K_D``.
    """
    kappa = scales.kappa if kappa is None else kappa
    weighted, gram = weighted_gram(basis, scales)
    top = float(np.linalg.eigvalsh(gram).max())
    ridge = EXCITED * top  # r [the units of F]
    shape = np.zeros_like(gram)  # Gamma / c, block by block
    for block in parameter_blocks(basis):
        w, u = np.linalg.eigh(gram[np.ix_(block, block)])
        moved = w > top * len(w) * np.finfo(float).eps  # not zero to rounding
        gain = np.where(moved, 1.0 / (np.clip(w, 0.0, None) + ridge), 1.0 / top)
        shape[np.ix_(block, block)] = (u * gain) @ u.T
    leverage = max(float(np.linalg.eigvalsh(a @ shape @ a.T).max()) for a in weighted)
    gamma = (kappa / 3.0) ** 2 / leverage * shape
    return 0.5 * (gamma + gamma.T)


def weighted_gram(basis: Basis, scales: RobotScales) -> tuple[list[FloatArray], FloatArray]:
    """The sampled states' weighted regressors ``A_j = L^T Y_j`` (each ``(nv, p)``, ``M^-1 =
    L L^T`` at the sample's pose; :func:`regressor_samples` at the poses of ``scales``) and
    their Gram ``F = sum_j A_j^T A_j`` ``(p, p)``."""
    weighted = []
    for q, m in zip(scales.poses, scales.mass_samples, strict=True):
        lower = np.linalg.cholesky(np.linalg.inv(m))
        weighted += [lower.T @ y for y in regressor_samples(basis, q)]
    p = basis.p
    gram: FloatArray = sum((a.T @ a for a in weighted), np.zeros((p, p)))
    return weighted, gram


def parameter_blocks(basis: Basis) -> list[list[int]]:
    """The basis's columns in blocks: one body's ten inertial parameters (the names that
    share the body's name before the ``.``, ``link.m`` ... ``link.Izz``), and every other
    column (a friction coefficient, a weight of the paper's basis) alone."""
    blocks: dict[str, list[int]] = {}
    for i, name in enumerate(basis.names):
        body, dot, field = name.partition(".")
        key = body if dot and field in INERTIAL_FIELDS else f"#{i}"
        blocks.setdefault(key, []).append(i)
    return list(blocks.values())


#: The names of a body's ten inertial parameters in the basis (Pinocchio's order).
INERTIAL_FIELDS = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


#: The ridge ``r`` of :func:`default_adaptation_gain`, relative to ``F``'s largest eigenvalue:
#: a direction whose eigenvalue ``w`` of ``B`` is well above it is normalized (gain about
#: ``c / w``), and none gets more than ``c / r``, 1/EXCITED times the gain of the most-moved
#: direction.  A URDF prints its numbers to about four significant digits, so the samples
#: resolve the energy of a direction to about 1e-4 of the largest; a direction moved less is
#: not one the samples can scale, and one barely moved at the samples may be moved far more
#: elsewhere.  A direction the samples do not move at all (``w`` zero to rounding: a Coriolis
#: term of two joints' velocities at once, which no single-joint sample has) gets the least
#: gain, ``c / lambda_max(F)`` (docs/math.md §10.4).
EXCITED = 1e-4


def regressor_samples(basis: Basis, q: FloatArray) -> list[FloatArray]:
    """``Y_SL`` at ``q`` (each ``(nv, p)``) at gravity only, ``Y(q, 0, 0, 0)``, and the
    parts that each unit acceleration ``e_k`` and each unit velocity ``v = v_r = e_k`` add to
    it: the states whose modes :func:`default_adaptation_gain` normalizes."""
    n = basis.n
    zero = np.zeros(n)
    y_g = basis.slotine_li(q, zero, zero, zero).copy()
    samples = [y_g]
    for k in np.eye(n):
        samples.append(basis.slotine_li(q, zero, zero, k) - y_g)
        samples.append(basis.slotine_li(q, k, k, zero) - y_g)
    return samples


def _require_positive_definite(robot: Robot, masses: tuple[FloatArray, ...]) -> None:
    """Raise :class:`~rfel_pin.exceptions.UncontrollableModel` (naming the joints that move no
    mass) when some ``M(q)`` is not positive definite: no gain can be computed then.  A robot
    from :func:`~rfel_pin.load_robot` has passed this check in its audit already."""
    names = robot.joint_names if robot.nq == robot.nv else [str(i) for i in range(robot.nv)]
    for m in masses:
        if not np.isfinite(m).all() or np.linalg.eigvalsh(m).min() <= 1e-12 * abs(m).max():
            dead = [names[i] for i in np.flatnonzero(np.diag(m) <= 1e-12 * abs(m).max())]
            which = f" (joints moving no mass: {', '.join(dead)})" if dead else ""
            raise UncontrollableModel(
                f"robot {robot.name!r} has a singular inertia matrix M(q){which}: no gain can "
                f"be computed; give its links inertials, or load it with "
                f"load_robot(path, inertia='geometry')"
            )
