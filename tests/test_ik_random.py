"""The circle's inverse kinematics on random serial chains: a circle or a typed refusal.

The chains (written here, seeded) mix revolute, continuous and prismatic joints about world
or skew axes, with random offsets, so that some put the end effector on the last joint's axis
(its position then moves in two directions only, a singular square Newton system) and some
cannot reach or hold a circle at all.
"""

from __future__ import annotations

import collections
import warnings
from pathlib import Path

import numpy as np
import pytest
import urdf_models as um

from rfel_pin import CircleTrajectory, load_robot
from rfel_pin.exceptions import RfelError, UnreachableTrajectory
from rfel_pin.trajectories._kinematics import _solve

#: Random chains tried; the first 150 seeds include every layout that once escaped untyped.
N_SEEDS = 160

_WORLD_AXES = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def random_chain(seed: int) -> str:
    """A URDF of 2 to 7 joints drawn with ``seed``: mostly revolute, some continuous or
    prismatic; axes along a world axis or skew; offsets, masses and inertias random."""
    rng = np.random.default_rng(seed)
    bodies = []
    for i in range(int(rng.integers(2, 8))):
        kind = str(rng.choice(["revolute"] * 6 + ["continuous"] * 2 + ["prismatic"]))
        axis = (
            _WORLD_AXES[int(rng.integers(3))]
            if rng.random() < 0.7
            else tuple(float(a) for a in rng.normal(size=3).round(3))
        )
        origin = tuple(float(o) for o in (rng.uniform(-0.3, 0.3, 3) * (rng.random(3) < 0.6)))
        span = 0.2 if kind == "prismatic" else float(rng.uniform(0.3, 3.1))
        bodies.append(
            um.Body(
                f"j{i}",
                kind,
                axis=axis,  # type: ignore[arg-type]
                origin=origin,  # type: ignore[arg-type]
                mass=float(rng.uniform(0.1, 5.0)),
                com=tuple(float(c) for c in rng.uniform(-0.1, 0.1, 3)),  # type: ignore[arg-type]
                inertia=tuple(float(x) for x in rng.uniform(1e-3, 0.05, 3)),  # type: ignore[arg-type]
                lower=-span,
                upper=span,
            )
        )
    return um.arm(f"random{seed}", bodies)


def test_circle_on_random_chains_succeeds_or_is_refused_typed(tmp_path: Path) -> None:
    """On every random chain, loading and CircleTrajectory(robot) either work or raise an
    RfelError, never a bare numpy or Pinocchio exception; the singular case (an end effector
    moving in fewer directions than the task) occurs and is refused saying what to do."""
    outcome: collections.Counter[str] = collections.Counter()
    rank_deficit = []
    for seed in range(N_SEEDS):
        path = um.write(tmp_path / f"random{seed}.urdf", random_chain(seed))
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the audit's warnings are not the point
                robot = load_robot(path)
            CircleTrajectory(robot)
            outcome["circle"] += 1
        except RfelError as exc:
            outcome[type(exc).__name__] += 1
            if "position Jacobian of rank" in str(exc) and "where the IK stopped" in str(exc):
                rank_deficit.append(str(exc))
    assert outcome["circle"] >= N_SEEDS // 4, outcome
    assert rank_deficit, outcome
    assert all("JointTrajectory.sinusoid(robot)" in m for m in rank_deficit)
    assert all("--trajectory joint" in m for m in rank_deficit)


def test_end_effector_on_the_last_axis_is_refused_typed(tmp_path: Path) -> None:
    """A 3-joint arm whose end effector sits on its last joint's axis (reachable set: a
    curved surface, no circle on it) gets UnreachableTrajectory naming the rank, not a
    LinAlgError from its singular Newton system."""
    bodies = [
        um.Body("j0", axis=(0.0, 0.0, 1.0), origin=(0.0, 0.0, 0.1)),
        um.Body("j1", axis=(0.0, 1.0, 0.0), origin=(0.2, 0.0, 0.1)),
        um.Body("j2", axis=(0.6, -0.3, 0.7), origin=(0.15, 0.1, -0.1)),
    ]
    robot = load_robot(um.write(tmp_path / "on_axis.urdf", um.arm("on_axis", bodies)))
    assert robot.ee_frame == "j2_link" and robot.nv == 3
    with pytest.raises(UnreachableTrajectory, match=r"moves in only 2 of 3 directions"):
        CircleTrajectory(robot)


def test_solve_singular_system_gives_the_minimum_norm_least_squares_step() -> None:
    """A singular square system gets pinv(A) b (the minimum-norm least-squares solution);
    a regular one its exact solution."""
    rng = np.random.default_rng(7)
    singular = np.array([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0, 0.0, 3.0]])
    b = rng.normal(size=3)
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.solve(singular, b)
    np.testing.assert_allclose(_solve(singular, b), np.linalg.pinv(singular) @ b, atol=1e-12)
    regular = rng.normal(size=(4, 4)) + 4.0 * np.eye(4)
    rhs = rng.normal(size=(4, 2))
    np.testing.assert_allclose(regular @ _solve(regular, rhs), rhs, atol=1e-12)
