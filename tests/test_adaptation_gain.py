"""The default adaptation gain (docs/math.md §10.4, (L8)): ``Gamma = c F^+``.

The oracles are written here from the loop they describe, not taken from the library: the
adaptation loop ``M sdot = -K_D s + Y theta_tilde``, ``theta_tilde_dot = -Gamma Y^T s`` at a
frozen state has squared frequencies ``eig(M^-1 Y Gamma Y^T)`` (numpy's general eigenvalues
of that product, no Cholesky factor), with ``M`` from Pinocchio's CRBA and ``Y`` from the
regressor at the state's ``(q, v, v_r = v, a_r)``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from rfel_pin import RobustFEL, list_robots
from rfel_pin.controllers.defaults import EXCITED
from rfel_pin.robot import Robot

ARMS = list_robots()
MATH = Path(__file__).resolve().parents[1] / "docs" / "math.md"


def mass(robot: Robot, q: np.ndarray) -> np.ndarray:
    """``M(q)`` from Pinocchio's CRBA (its upper triangle, mirrored)."""
    m = pin.crba(robot.model, robot.model.createData(), q)
    return np.triu(m) + np.triu(m, 1).T


def frequency(m: np.ndarray, y: np.ndarray, gamma: np.ndarray) -> float:
    """The adaptation loop's fastest frequency [1/s]: ``sqrt max |eig(M^-1 Y Gamma Y^T)|``."""
    return float(np.sqrt(np.abs(np.linalg.eigvals(np.linalg.solve(m, y @ gamma @ y.T))).max()))


def kappa_of(ctrl: RobustFEL) -> float:
    """The bandwidth the default Gamma is taken at (§9.9: the budget's on a coupled arm)."""
    sc = ctrl.scales
    return sc.bandwidth if sc.coupled else sc.kappa


@pytest.mark.parametrize("name", ARMS)
def test_the_fastest_sampled_mode_is_a_third_of_kappa(
    cached_robot: Callable[[str], Robot], name: str
) -> None:
    """Gamma is symmetric positive definite, and over the sampled states (each pose at
    gravity, and each unit acceleration and unit velocity added) the adaptation loop's
    fastest frequency is kappa / 3, reached on one of them."""
    robot = cached_robot(name)
    ctrl = RobustFEL(robot, dt=1e-3)
    gamma = np.asarray(ctrl.Gamma)
    assert gamma.shape == (ctrl.basis.p, ctrl.basis.p)
    np.testing.assert_allclose(gamma, gamma.T, rtol=0, atol=1e-12 * np.abs(gamma).max())
    assert np.linalg.eigvalsh(gamma).min() > 0
    n, worst, zero = robot.nv, 0.0, np.zeros(robot.nv)
    for q in ctrl.scales.poses:
        m = mass(robot, q)
        y_g = np.array(ctrl.basis.slotine_li(q, zero, zero, zero))
        worst = max(worst, frequency(m, y_g, gamma))
        for e in np.eye(n):  # what a unit acceleration, or a unit velocity, adds to gravity
            worst = max(worst, frequency(m, ctrl.basis.slotine_li(q, zero, zero, e) - y_g, gamma))
            worst = max(worst, frequency(m, ctrl.basis.slotine_li(q, e, e, zero) - y_g, gamma))
    assert worst == pytest.approx(kappa_of(ctrl) / 3, rel=1e-6)


def test_off_the_samples_the_fastest_mode_stays_within_five_times(
    cached_robot: Callable[[str], Robot],
) -> None:
    """At 60 seeded states off the samples (random pose, unit-norm velocity and acceleration,
    with gravity) the fastest frequency stays below 5 kappa / 3 on every registered arm; the
    range over the arms is the one docs/math.md §10.4 quotes."""
    ratios = []
    for name in (*ARMS, "baxter"):
        robot = cached_robot(name) if name != "baxter" else _baxter()
        ctrl = RobustFEL(robot, dt=1e-3)
        rng = np.random.default_rng(123)
        worst = 0.0
        for _ in range(60):
            q = robot.random_configuration(rng)
            v, a = (x / np.linalg.norm(x) for x in rng.standard_normal((2, robot.nv)))
            y = np.array(ctrl.basis.slotine_li(q, v, v, a))
            worst = max(worst, frequency(mass(robot, q), y, np.asarray(ctrl.Gamma)))
        ratios.append(worst / (kappa_of(ctrl) / 3))
        print(f"{name}: fastest off the samples {ratios[-1]:.2f} x kappa/3")
    assert max(ratios) < 5.0
    quoted = f"it is {min(ratios):.1f} to {max(ratios):.1f}\n  times `κ/3` on the registered arms"
    assert quoted in MATH.read_text(encoding="utf-8")


def _baxter() -> Robot:
    """example-robot-data's Baxter, its right arm (7 joints) to ``right_gripper``."""
    import warnings

    from rfel_pin import load_robot
    from rfel_pin.loading.registry import example_robot_data_dir

    path = example_robot_data_dir() / "robots" / "baxter_description" / "urdf" / "baxter.urdf"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_robot(path, ee_frame="right_gripper")


def test_every_joint_adapts_faster_than_with_a_scalar_gain(
    cached_robot: Callable[[str], Robot],
) -> None:
    """On the UR10 (a heavy shoulder, a light wrist), at the neutral pose under each unit
    acceleration, the slowest joint's own mode ``sqrt(e_i^T M^-1 Y Gamma Y^T e_i)`` is faster
    with the default than with the scalar gain that puts the same fastest mode at kappa / 3
    (written here: ``(kappa/3)^2 / max eig(M^-1 Y Y^T)`` over the same states)."""
    robot = cached_robot("ur10")
    ctrl = RobustFEL(robot, dt=1e-3)
    q, n = robot.neutral(), robot.nv
    m = mass(robot, q)
    zero = np.zeros(n)
    y_g = np.array(ctrl.basis.slotine_li(q, zero, zero, zero))
    ys = [np.array(ctrl.basis.slotine_li(q, zero, zero, e)) - y_g for e in np.eye(n)]
    top = max(np.abs(np.linalg.eigvals(np.linalg.solve(m, y @ y.T))).max() for y in ys)
    scalar = (kappa_of(ctrl) / 3) ** 2 / top

    def slowest_joint(gamma: np.ndarray) -> float:
        """The least over joints of the joint's fastest own mode over the states [1/s]."""
        rates = [np.sqrt(np.abs(np.diag(np.linalg.solve(m, y @ gamma @ y.T)))) for y in ys]
        return float(np.max(rates, axis=0).min())

    default = slowest_joint(np.asarray(ctrl.Gamma))
    plain = slowest_joint(scalar * np.eye(ctrl.basis.p))
    print(f"UR10 slowest joint: {default:.3g} /s with the default, {plain:.3g} /s scalar")
    assert default > 3 * plain
    quoted = f"slowest joint's own mode is {plain:.2g} /s against {default:.2g} /s below"
    assert quoted in MATH.read_text(encoding="utf-8")


def test_no_gain_exceeds_the_least_by_more_than_the_ridge_allows(
    cached_robot: Callable[[str], Robot],
) -> None:
    """With the ridge ``r = EXCITED lambda_max(F)`` no gain exceeds ``c / r`` and none is below
    ``c / (lambda_max(F) + r)``: Gamma's condition number is at most ``1 + 1 / EXCITED`` on
    every registered arm, and a direction the samples barely move (the SO-101's first link's
    ``m c_x``) cannot get a gain orders of magnitude above the rest."""
    for name in ARMS:
        w = np.linalg.eigvalsh(np.asarray(RobustFEL(cached_robot(name), dt=1e-3).Gamma))
        assert w.min() > 0 and w.max() / w.min() <= (1 + 1 / EXCITED) * (1 + 1e-9), name
