"""Single laws checked one step at a time against formulas written here: the bound estimate
(15) and its adaptation (21)/(28), the boundary layer, the recorded Lyapunov functions (22)
and (32), saturation and the plant's friction (docs/math.md, Theorem 1 and Theorem 2)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import rfel_pin as rp
from rfel_pin import PD, AdaptiveFEL, PinocchioBasis, Plant, RobustFEL, simulate
from rfel_pin.controllers.parts import BoundLeak, WeightedNorm
from rfel_pin.trajectories import CircleTrajectory

Q = np.array([0.3, -0.7])
V = np.array([0.4, -0.2])
Q_D = np.array([0.31, -0.69])
V_D = np.array([0.45, -0.25])
A_D = np.array([1.0, -2.0])


@pytest.fixture(scope="module")
def twolink() -> rp.Robot:
    return rp.load_robot("twolink")


def _mat(x: Any, n: int) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    return a * np.eye(n) if a.ndim == 0 else np.diag(a) if a.ndim == 1 else a


def _sym(m: np.ndarray) -> np.ndarray:
    return np.triu(m) + np.triu(m, 1).T


def _true_theta(robot: rp.Robot) -> np.ndarray:
    model = robot.model
    return np.concatenate(
        [model.inertias[i].toDynamicParameters() for i in range(1, model.njoints)]
    )


def test_bound_estimate_follows_15_and_21(twolink: rp.Robot) -> None:
    """One step of RobustFEL with ``a_hat = (0.5, 2, 3)``: ``rho_hat = a0 + a1 ||ebar|| +
    a2 ||ebar||^2`` (15), and afterwards ``a_hat += dt (gamma ||s||_P Y - sigma a_hat)`` with
    ``Y = [1, ||ebar||, ||ebar||^2]`` (21)/(28), ``P = diag(2, 1)``."""
    a0 = np.array([0.5, 2.0, 3.0])
    p = np.diag([2.0, 1.0])
    parts = (WeightedNorm(p), BoundLeak(0.3))
    ctrl = RobustFEL(twolink, dt=1e-3, a0=a0, gamma=7.0, parts=parts)
    ctrl.step(0.0, Q, V, Q_D, V_D, A_D)
    e, e_dot = Q_D - Q, V_D - V
    s = e_dot + _mat(ctrl.Lambda, 2) @ e
    nb = float(np.linalg.norm(np.concatenate([e, e_dot])))
    y = np.array([1.0, nb, nb**2])
    assert ctrl.rho_hat == pytest.approx(float(a0 @ y), rel=1e-12)
    s_p = float(np.sqrt(s @ p @ s))
    expected = a0 + 1e-3 * (7.0 * s_p * y - 0.3 * a0)
    np.testing.assert_allclose(ctrl.a_hat, expected, rtol=1e-12)


def test_boundary_layer_decays_at_alpha(twolink: rp.Robot) -> None:
    """``Phi_dot = -alpha Phi``: after 200 steps of 1 ms, ``Phi = Phi0 exp(-alpha 0.2 s)``
    (to 1e-4: explicit Euler or the exact factor both pass)."""
    ctrl = RobustFEL(twolink, dt=1e-3, Phi0=2.0, alpha=3.0)
    for k in range(200):
        ctrl.step(k * 1e-3, Q, V, Q_D, V_D, A_D)
    assert ctrl.Phi == pytest.approx(2.0 * np.exp(-3.0 * 0.2), rel=1e-4)


def _v22(ctrl: Any, m: np.ndarray, theta: np.ndarray, q: Any, v: Any, q_d: Any, v_d: Any) -> float:
    lam, kd = _mat(ctrl.Lambda, 2), _mat(ctrl.K_D, 2)
    e = q_d - q
    s = (v_d - v) + lam @ e
    tt = theta - ctrl.theta_hat
    return float(
        0.5 * s @ m @ s
        + e @ lam @ kd @ e
        + 0.5 * tt @ np.linalg.solve(_mat(ctrl.Gamma, len(tt)), tt)
        + 0.5 * ctrl.a_hat @ ctrl.a_hat / float(ctrl.gamma)
        + ctrl.Phi / float(ctrl.alpha)
    )


def _v32(ctrl: Any, m: np.ndarray, theta: np.ndarray, q: Any, v: Any, q_d: Any, v_d: Any) -> float:
    s = (v_d - v) + _mat(ctrl.Lambda, 2) @ (q_d - q)
    tt = theta - ctrl.theta_hat
    return float(0.5 * s @ m @ s + 0.5 * tt @ np.linalg.solve(_mat(ctrl.Gamma, len(tt)), tt))


@pytest.mark.parametrize(("cls", "formula"), [(RobustFEL, _v22), (AdaptiveFEL, _v32)])
def test_recorded_lyapunov_is_22_and_32(twolink: rp.Robot, cls: type, formula: Any) -> None:
    """``simulate(..., lyapunov=True)`` records (22) for RobustFEL and (32) for AdaptiveFEL:
    its first sample (state q_d(0) at rest, weights zero, ``a_hat = a0 = 0``, ``Phi = Phi0``)
    equals the formula written here, and so does the controller's ``lyapunov`` along a loop
    of our own."""
    traj = CircleTrajectory.paper(twolink)
    basis = PinocchioBasis(twolink, friction=False)
    theta = _true_theta(twolink)
    data = twolink.model.createData()
    ctrl = cls(twolink, dt=1e-3, basis=basis, theta0="zero")
    res = simulate(twolink, ctrl, traj, 0.05, lyapunov=True)
    fresh = cls(twolink, dt=1e-3, basis=basis, theta0="zero")
    q_d, v_d, _ = traj.sample(0.0)
    q, v = np.array(q_d, dtype=float), np.zeros(2)
    m = _sym(pin.crba(twolink.model, data, q))
    assert res.lyapunov[0] == pytest.approx(formula(fresh, m, theta, q, v, q_d, v_d), rel=1e-9)
    plant = Plant(twolink, torque_limit=False)
    for k in range(50):
        t = k * 1e-3
        q_d, v_d, a_d = traj.sample(t)
        m = _sym(pin.crba(twolink.model, data, q))
        got = fresh.lyapunov(q, v, q_d, v_d, m, theta)
        assert got == pytest.approx(formula(fresh, m, theta, q, v, q_d, v_d), rel=1e-9)
        q, v = plant.advance(q, v, fresh.step(t, q, v, q_d, v_d, a_d), t, 1e-3, 1)


def test_simulated_torque_never_exceeds_the_effort_limits(twolink: rp.Robot) -> None:
    """A plant limited to (5, 2) N m holding the arm against gravity: the applied torque
    stays within the limits and reaches them (gravity alone needs ~30 N m); and
    ``Plant.saturate`` is a clip with a flag."""
    plant = Plant(twolink, torque_limit=[5.0, 2.0])
    clipped, flag = plant.saturate(np.array([3.0, -7.0]))
    np.testing.assert_array_equal(clipped, [3.0, -2.0])
    assert flag
    assert not plant.saturate(np.array([1.0, 1.0]))[1]
    traj = CircleTrajectory.paper(twolink)
    res = simulate(twolink, PD(twolink, dt=1e-3), traj, 0.2, plant=plant)
    peak = np.abs(res.tau).max(axis=0)
    np.testing.assert_allclose(peak, [5.0, 2.0], rtol=0, atol=1e-12)


def test_plant_friction_is_viscous_plus_smoothed_coulomb(twolink: rp.Robot) -> None:
    """``f(v) = F_v v + F_c tanh(v / v_eps)``, and one ``advance`` of 1 ms equals an RK4
    step written here on ``qdd = aba(q, v, tau - f(v))`` (Pinocchio's ABA)."""
    fv, fc = np.array([2.0, 1.0]), np.array([1.5, 0.5])
    plant = Plant(twolink, friction_v=fv, friction_c=fc, torque_limit=False)
    eps = plant.v_eps
    np.testing.assert_allclose(plant.friction(V), fv * V + fc * np.tanh(V / eps), rtol=1e-12)
    tau = np.array([10.0, -3.0])
    model, data = twolink.model, twolink.model.createData()

    def acc(q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.array(pin.aba(model, data, q, v, tau - fv * v - fc * np.tanh(v / eps)))

    h = 1e-3
    k1v, k1q = acc(Q, V), V
    k2v, k2q = acc(Q + h / 2 * k1q, V + h / 2 * k1v), V + h / 2 * k1v
    k3v, k3q = acc(Q + h / 2 * k2q, V + h / 2 * k2v), V + h / 2 * k2v
    k4v, k4q = acc(Q + h * k3q, V + h * k3v), V + h * k3v
    q1 = Q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
    v1 = V + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    q, v = plant.advance(Q.copy(), V.copy(), tau, 0.0, h, 1)
    np.testing.assert_allclose(q, q1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, v1, rtol=0, atol=1e-10)


@pytest.mark.parametrize("name", ["twolink", "panda"])
def test_slotine_li_regressor_is_m_a_r_plus_c_v_r_plus_g(name: str) -> None:
    """``Robot.slotine_li_regressor`` and ``PinocchioBasis.slotine_li`` (rigid, the
    polarized two-call form) times the URDF's parameters equal ``M a_r + C(q, v) v_r + g``
    from Pinocchio's CRBA, Coriolis matrix and gravity, at a random state (2 and 7 DOF: the
    float and the array paths)."""
    robot = rp.load_robot(name)
    rng = np.random.default_rng(3)
    n = robot.nv
    q = robot.random_configuration(rng)
    v, v_r, a_r = (rng.uniform(-1.0, 1.0, n) for _ in range(3))
    model, data = robot.model, robot.model.createData()
    m = _sym(pin.crba(model, data, q))
    c = pin.computeCoriolisMatrix(model, data, q, v)
    g = pin.computeGeneralizedGravity(model, data, q)
    expected = m @ a_r + c @ v_r + g
    theta = _true_theta(robot)
    np.testing.assert_allclose(
        robot.slotine_li_regressor(q, v, v_r, a_r) @ theta, expected, rtol=1e-9, atol=1e-9
    )
    basis = PinocchioBasis(robot, friction=False)
    np.testing.assert_allclose(
        basis.slotine_li(q, v, v_r, a_r) @ theta, expected, rtol=1e-9, atol=1e-9
    )


def test_divergence_stops_at_the_first_step_beyond_the_limit(twolink: rp.Robot) -> None:
    """A PD far too stiff for dt (``K_v dt / M_ii`` >> 2, no torque limits) blows up; the run
    stops at the first sample where a joint's ``|v|`` or ``|tau|`` exceeds 100 times its own
    scale (rfel_pin/simulation/divergence.py, computed here from the URDF's limits, g(q0) and
    M(q0)): every earlier sample is within it, and the last is not."""
    traj = CircleTrajectory.paper(twolink)
    ctrl = PD(twolink, dt=1e-3, K_p=1.0, K_v=3e4)
    plant = Plant(twolink, torque_limit=False)
    q_d, v_d, _ = traj.sample(0.0)  # start on the reference: the torque starts small
    res = simulate(twolink, ctrl, traj, 1.0, plant=plant, q0=q_d, v0=v_d, on_divergence="stop")
    assert res.status == "diverged"
    m_diag = np.diag(twolink.mass_matrix(q_d))
    effort = np.where(twolink.effort_limit > 0, twolink.effort_limit, 0.0)
    tau_scale = np.maximum.reduce([effort, np.abs(twolink.gravity(q_d)), 10.0 * m_diag])
    v_limit = np.where(twolink.velocity_limit > 0, twolink.velocity_limit, 0.0)
    v_scale = np.maximum(v_limit, np.sqrt(2.0 * tau_scale / m_diag))
    within = (np.abs(res.v) <= 100.0 * v_scale).all(axis=1) & (
        np.abs(res.tau) <= 100.0 * tau_scale
    ).all(axis=1)
    assert res.n_samples > 2
    assert within[:-1].all()
    assert not within[-1]  # beyond the limit, or not finite
