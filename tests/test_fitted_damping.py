"""FittedDamping (docs/math.md §9.9): on an arm too coupled for a diagonal gain the default
``K_D`` is ``kappa0 M0(q_d)``, the URDF's inertia at the desired pose, so that every mode of
``s`` decays at ``kappa0`` all along the path; elsewhere the constant fitted diagonal."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from rfel_pin import CircleTrajectory, Loop, Robot
from rfel_pin.controllers import RobustFEL
from rfel_pin.controllers.parts import DEFAULT_PARTS, FittedDamping, without

MATH = Path(__file__).resolve().parents[1] / "docs" / "math.md"
#: A delayed loop where the Panda is too coupled for a diagonal K_D: 500 Hz, 3 periods of
#: torque delay, a 100 Hz velocity filter's lag.
DT = 2e-3
LOOP = Loop(torque_delay=3 * DT, velocity_lag=1.6e-3)


def _inertia(robot: Robot, q: np.ndarray) -> np.ndarray:
    """M(q), written here from rnea's acceleration part: column j is M e_j."""
    zero = np.zeros(robot.nv)
    g = robot.rnea(q, zero, zero)
    return np.column_stack([robot.rnea(q, zero, e) - g for e in np.eye(robot.nv)])


def _modes(M: np.ndarray, K: np.ndarray) -> np.ndarray:
    """The rates [1/s] of ``M sdot = -K s``: the eigenvalues of ``M^-1 K``."""
    return np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)


def _damping_torques(ctrl: RobustFEL, path: CircleTrajectory, times: np.ndarray) -> list:
    """(q, q_d, s, tau_pd) at each time, the arm near the path, with small position and velocity
    errors (the hybrid damping's share is then zero after the first period: its noise band
    is the first period's)."""
    out = []
    for k, t in enumerate(times):
        q_d, v_d, a_d = path.sample(float(t))
        q = ctrl.robot.integrate(q_d, 1e-3 * np.sin(np.arange(ctrl.robot.nv) + k))
        v = v_d + 1e-3 * np.cos(np.arange(ctrl.robot.nv) + k)
        sig = ctrl.compute(float(t), q, v, q_d, v_d, a_d)
        out.append((q, q_d, sig.s, sig.tau_pd))
    return out


def test_a_coupled_arm_is_damped_at_kappa0_all_along_the_path(
    cached_robot: Callable[[str], Robot],
) -> None:
    """The Panda in a delayed loop: tau_pd = kappa0 M(q_d) s at every pose of its circle,
    while a constant kappa0 M(q0) would put a mode of s at 4 kappa0 on the same circle (the
    figure docs/math.md §9.9 gives)."""
    robot = cached_robot("panda")
    path = CircleTrajectory(robot)
    ctrl = RobustFEL(robot, dt=DT, loop=LOOP, theta0="nominal")
    assert ctrl.scales.coupled
    kappa0 = ctrl.scales.bandwidth
    times = np.linspace(0.0, 6.0, 31)
    rows = _damping_torques(ctrl, path, times)
    for k, (_, q_d, s, tau_pd) in enumerate(rows):
        M = _inertia(robot, q_d)
        if k:  # the first period's noise band is zero: the hybrid share is on
            np.testing.assert_allclose(tau_pd, kappa0 * M @ s, rtol=1e-9, atol=1e-9)
    # ctrl.K_D holds the start pose's value, the first measured q's
    np.testing.assert_allclose(ctrl.K_D, kappa0 * _inertia(robot, rows[0][0]), rtol=1e-9, atol=1e-9)
    q0 = path.sample(0.0)[0]
    # a constant kappa0 M(q0): the fastest mode over the path, in units of kappa0
    fastest = max(
        _modes(_inertia(robot, path.sample(float(t))[0]), _inertia(robot, q0))[-1]
        for t in np.linspace(0.0, 6.0, 61)
    )
    assert 3.5 < fastest < 4.5
    assert f"reaches {fastest:.1f} times that" in " ".join(MATH.read_text().split())


def test_the_diagonal_and_the_users_gain_stay_constant(
    cached_robot: Callable[[str], Robot],
) -> None:
    """Where the diagonal fits (the Panda on the exact loop) and where the user gives K_D, the
    damping torque is K_D s with the constant K_D; without the part, the built diagonal."""
    robot = cached_robot("panda")
    path = CircleTrajectory(robot)
    times = np.linspace(0.0, 1.0, 5)
    given = np.diag(np.linspace(8.0, 1.0, robot.nv))
    for ctrl in (
        RobustFEL(robot, dt=1e-3, loop=Loop.exact()),
        RobustFEL(robot, dt=DT, loop=LOOP, K_D=given),
        RobustFEL(robot, dt=DT, loop=LOOP, parts=without(DEFAULT_PARTS, FittedDamping)),
    ):
        rows = _damping_torques(ctrl, path, times)
        for _, _, s, tau_pd in rows[1:]:
            np.testing.assert_allclose(tau_pd, ctrl.K_D @ s, rtol=1e-12, atol=1e-12)


def test_reset_forgets_the_path_shape(cached_robot: Callable[[str], Robot]) -> None:
    """After reset() the unfitted diagonal is back, and the next run fits it again."""
    robot = cached_robot("panda")
    ctrl = RobustFEL(robot, dt=DT, loop=LOOP)
    built = ctrl.K_D.copy()
    path = CircleTrajectory(robot)
    _damping_torques(ctrl, path, np.array([0.0, 0.002]))
    assert not np.allclose(ctrl.K_D, built)
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.K_D, built)
    later = _damping_torques(ctrl, path, np.array([0.5, 0.502]))
    _, q_d, s, tau_pd = later[1]
    np.testing.assert_allclose(
        tau_pd, ctrl.scales.bandwidth * _inertia(robot, q_d) @ s, rtol=1e-9, atol=1e-9
    )


@pytest.mark.parametrize(
    "arm", ["twolink", "threelink", "ur3", "ur5", "ur10", "so101", "panda", "kinova", "xarm7", "z1"]
)
def test_the_paths_inertia_changes_slower_than_lambda(
    cached_robot: Callable[[str], Robot], arm: str
) -> None:
    """The proof's condition for K_D = kappa0 M0(q_d) (docs/math.md §9.9): along the default
    circle, lambda_max(M^-1/2 Mdot M^-1/2) < lambda, Mdot by central differences; at most the
    bound the docs give."""
    robot = cached_robot(arm)
    path = CircleTrajectory.paper(robot) if arm == "twolink" else CircleTrajectory(robot)
    lam = RobustFEL(robot, dt=DT, loop=LOOP).scales.lam
    h, worst = 1e-4, 0.0
    for t in np.linspace(0.0, 6.0, 121):
        M = _inertia(robot, path.sample(float(t))[0])
        dM = (
            _inertia(robot, path.sample(float(t) + h)[0])
            - _inertia(robot, path.sample(float(t) - h)[0])
        ) / (2 * h)
        w, V = np.linalg.eigh(0.5 * (M + M.T))
        root_inv = (V / np.sqrt(w)) @ V.T
        worst = max(worst, float(np.abs(np.linalg.eigvalsh(root_inv @ dM @ root_inv)).max()))
    text = " ".join(MATH.read_text().split())
    bound = float(re.search(r"it is at most ([\d.]+) /s", text)[1])
    least = float(re.search(r"against λ ≥ ([\d.]+) /s on every loop of the delay grid", text)[1])
    assert worst <= bound < least <= lam


def test_lambda_on_the_delay_grid_is_at_least_what_the_docs_say() -> None:
    """The least lambda over the delay grid's loops (1 and 2 ms, 0-4 periods of torque delay,
    a backward difference through 20-200 Hz: its lag dt/2 + (1 - beta) dt / beta)."""
    from rfel_pin.loop import loop_bandwidths

    least = min(
        loop_bandwidths(Loop(torque_delay=d * dt, velocity_lag=dt / 2 + (1 - b) * dt / b), dt).lam
        for dt in (1e-3, 2e-3)
        for d in range(5)
        for f in (20.0, 100.0, 200.0)
        for b in [1 - np.exp(-2 * np.pi * f * dt)]
    )
    text = " ".join(MATH.read_text().split())
    stated = float(re.search(r"against λ ≥ ([\d.]+) /s on every loop of the delay grid", text)[1])
    assert stated <= least < stated + 1


def test_the_lyapunov_function_takes_the_periods_k_d(cached_robot: Callable[[str], Robot]) -> None:
    """V (22) of a coupled arm's default uses K_D = kappa0 M0(q_d), as the law does: written
    here with the estimates' errors zero, V = s^T M s / 2 + e^T Lambda K_D e + Phi / alpha."""
    robot = cached_robot("panda")
    path = CircleTrajectory(robot)
    ctrl = RobustFEL(robot, dt=DT, loop=LOOP, theta0="nominal")
    _damping_torques(ctrl, path, np.array([0.0, DT]))  # started: the shape is in place
    q_d, v_d, _ = path.sample(0.3)
    q = robot.integrate(q_d, 1e-2 * np.cos(np.arange(robot.nv)))
    v = v_d + 1e-2 * np.sin(np.arange(robot.nv))
    e, e_dot = robot.difference(q, q_d), v_d - v
    s = e_dot + ctrl.Lambda @ e
    M = _inertia(robot, q)
    K_D = ctrl.scales.bandwidth * _inertia(robot, q_d)
    expected = 0.5 * s @ M @ s + e @ ctrl.Lambda @ K_D @ e + ctrl.Phi / ctrl.alpha
    got = ctrl.lyapunov(q, v, q_d, v_d, M, ctrl.theta_hat.copy(), ctrl.a_hat.copy())
    assert got == pytest.approx(expected, rel=1e-10)


def test_a_gain_assigned_after_the_start_replaces_the_path_shape(
    cached_robot: Callable[[str], Robot],
) -> None:
    """``ctrl.K_D = K`` on a started coupled default: from the next period the damping torque
    is ``K s``, the path shape is dropped."""
    robot = cached_robot("panda")
    path = CircleTrajectory(robot)
    ctrl = RobustFEL(robot, dt=DT, loop=LOOP)
    _damping_torques(ctrl, path, np.array([0.0, DT]))
    given = np.diag(np.linspace(8.0, 1.0, robot.nv))
    ctrl.K_D = given
    for _, _, s, tau_pd in _damping_torques(ctrl, path, np.array([0.5, 0.502, 0.504]))[1:]:
        np.testing.assert_allclose(tau_pd, given @ s, rtol=1e-12, atol=1e-12)
