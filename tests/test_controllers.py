"""Controllers: interface, gains, signals, and the learning laws' algebra."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

import rfel_pin as rp
from rfel_pin.controllers import (
    CONTROLLERS,
    FEL,
    PD,
    AdaptiveFEL,
    ComputedTorque,
    RobustFEL,
    make_controller,
)
from rfel_pin.controllers.parts import (
    DEFAULT_PARTS,
    DesiredRegressor,
    HybridDamping,
    LayerCap,
    without,
)
from rfel_pin.exceptions import InvalidGain, InvalidInput, NonFiniteInput, ShapeError
from rfel_pin.trajectories import CircleTrajectory


@pytest.fixture(scope="module")
def twolink() -> rp.Robot:
    return rp.load_robot("twolink")


@pytest.fixture(scope="module")
def panda() -> rp.Robot:
    return rp.load_robot("panda")


def _state(robot: rp.Robot, seed: int = 0):
    rng = np.random.default_rng(seed)
    q = robot.random_configuration(rng)
    q_d = robot.integrate(q, 0.05 * rng.standard_normal(robot.nv))
    return (
        q,
        rng.standard_normal(robot.nv),
        q_d,
        rng.standard_normal(robot.nv),
        rng.standard_normal(robot.nv),
    )


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_step_returns_fresh_torque_of_right_shape(twolink: rp.Robot, name: str) -> None:
    """step() returns a finite (nv,) array that the next step does not overwrite."""
    ctrl = make_controller(name, twolink, dt=1e-3)
    q, v, q_d, v_d, a_d = _state(twolink)
    tau1 = ctrl.step(0.0, q, v, q_d, v_d, a_d)
    kept = tau1.copy()
    ctrl.step(1e-3, q, 2 * v, q_d, v_d, a_d)
    assert tau1.shape == (2,) and np.isfinite(tau1).all()
    np.testing.assert_array_equal(tau1, kept)


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_torque_is_sum_of_its_parts(twolink: rp.Robot, name: str) -> None:
    """tau == tau_pd + tau_nn + tau_r (eq. 10) for every controller."""
    ctrl = make_controller(name, twolink, dt=1e-3)
    tau = ctrl.step(0.0, *_state(twolink, 3))
    sig = ctrl.signals
    np.testing.assert_allclose(tau, sig.tau_pd + sig.tau_nn + sig.tau_r, atol=1e-12)


def test_pd_is_kp_e_plus_kv_edot(twolink: rp.Robot) -> None:
    """PD computes K_p e + K_v edot with e = q_d - q (eq. 4)."""
    ctrl = PD(twolink, dt=1e-3, K_p=[100.0, 50.0], K_v=10.0)
    q, v, q_d, v_d, a_d = _state(twolink)
    tau = ctrl.step(0.0, q, v, q_d, v_d, a_d)
    np.testing.assert_allclose(tau, [100, 50] * (q_d - q) + 10 * (v_d - v), atol=1e-12)


def test_computed_torque_is_exact_inverse_dynamics(twolink: rp.Robot) -> None:
    """On the trajectory (e = 0) computed torque is rnea(q, v, a_d)."""
    ctrl = ComputedTorque(twolink, dt=1e-3)
    q, v, _, _, a_d = _state(twolink)
    tau = ctrl.step(0.0, q, v, q, v, a_d)
    np.testing.assert_allclose(tau, twolink.rnea(q, v, a_d), atol=1e-10)


def test_adaptive_feedforward_is_exact_with_nominal_weights(twolink: rp.Robot) -> None:
    """With theta0 = URDF parameters, tau_nn = M a_r + C(q, v) v_r + g (Slotine-Li form)."""
    ctrl = AdaptiveFEL(twolink, dt=1e-3, basis="pinocchio-rigid")
    q, v, q_d, v_d, a_d = _state(twolink, 5)
    ctrl.step(0.0, q, v, q_d, v_d, a_d)
    lam = ctrl.Lambda
    e, e_dot = q_d - q, v_d - v
    v_r, a_r = v_d + lam @ e, a_d + lam @ e_dot
    expected = (
        twolink.mass_matrix(q) @ a_r + twolink.coriolis_matrix(q, v) @ v_r + twolink.gravity(q)
    )
    np.testing.assert_allclose(ctrl.tau_nn, expected, atol=1e-9)
    np.testing.assert_allclose(ctrl.s, e_dot + lam @ e, atol=1e-12)


def test_learning_law_matches_eq_20(twolink: rp.Robot) -> None:
    """Without DesiredRegressor, one step changes theta_hat by dt Gamma Y_SL^T s (eq. 20)."""
    measured = without(DEFAULT_PARTS, DesiredRegressor, HybridDamping)
    ctrl = RobustFEL(twolink, dt=1e-3, basis="pinocchio-rigid", Gamma=3.0, parts=measured)
    q, v, q_d, v_d, a_d = _state(twolink, 7)
    before = ctrl.theta_hat.copy()
    ctrl.step(0.0, q, v, q_d, v_d, a_d)
    v_r, a_r = v_d + ctrl.Lambda @ ctrl.e, a_d + ctrl.Lambda @ ctrl.e_dot
    y = twolink.slotine_li_regressor(q, v, v_r, a_r)
    np.testing.assert_allclose(ctrl.theta_hat - before, 1e-3 * 3.0 * y.T @ ctrl.s, atol=1e-12)


def test_hybrid_model_adds_the_urdf_inertia_damping_outside_the_noise_band(
    twolink: rp.Robot,
) -> None:
    """With HybridDamping (a default part), tau_pd = K_D s + k M0(q_d) Lambda edot, M0 the
    URDF's inertia, k = max(0, 1 - noise_width w / ||edot||_P); the model and the law stay
    on the desired trajectory: tau_nn = Y_d theta_hat and theta_hat changes by dt Gamma Y_d^T
    s, Y_d = Y_SL(q_d, v_d, v_d, a_d).  k = 1 at the first step (no noise measured yet); at the
    second, k from the noise level w the first change of s gives, w = sqrt(alpha ||ds||_P^2 /
    2) with alpha = 1 - exp(-dt / noise_window).  M0 Lambda edot is rnea's acceleration part
    here, rnea(q_d, 0, Lambda edot) - rnea(q_d, 0, 0)."""
    ctrl = RobustFEL(twolink, dt=1e-3, basis="pinocchio-rigid", Gamma=3.0)
    width, window = 16.0, 0.05  # NoiseBand's defaults
    lam, zero = ctrl.Lambda, np.zeros(2)
    q, v, q_d, v_d, a_d = _state(twolink, 7)
    before = ctrl.theta_hat.copy()
    ctrl.step(0.0, q, v, q_d, v_d, a_d)
    e_dot = v_d - v
    damping = twolink.rnea(q_d, zero, lam @ e_dot) - twolink.rnea(q_d, zero, zero)
    np.testing.assert_allclose(ctrl.tau_pd, ctrl.K_D @ ctrl.s + damping, atol=1e-9)
    np.testing.assert_allclose(ctrl.tau_nn, twolink.rnea(q_d, v_d, a_d), atol=1e-9)
    y_d = twolink.slotine_li_regressor(q_d, v_d, v_d, a_d)
    np.testing.assert_allclose(ctrl.theta_hat - before, 1e-3 * 3.0 * y_d.T @ ctrl.s, atol=1e-12)
    s1 = ctrl.s.copy()
    v2 = v + np.array([0.01, -0.02])  # s changes by -(v2 - v): a noise level w > 0
    ctrl.step(1e-3, q, v2, q_d, v_d, a_d)
    P = ctrl.P
    ds = ctrl.s - s1
    w = np.sqrt((1 - np.exp(-1e-3 / window)) * (ds @ P @ ds) / 2)
    e_dot2 = v_d - v2
    k = max(0.0, 1 - width * w / np.sqrt(e_dot2 @ P @ e_dot2))
    assert 0.0 < k < 1.0
    damping = twolink.rnea(q_d, zero, lam @ e_dot2) - twolink.rnea(q_d, zero, zero)
    np.testing.assert_allclose(ctrl.tau_pd, ctrl.K_D @ ctrl.s + k * damping, atol=1e-9)


def test_hybrid_damping_does_not_depend_on_the_learned_weights(panda: rp.Robot) -> None:
    """The hybrid model's damping k M0(q_d) Lambda edot is the URDF's, whatever theta_hat is
    (docs/math.md §9.13): with weights whose inertia is not positive definite (theta0
    negated) the feedback part tau_pd is the same as with theta0.  Through the learned
    inertia this term was negative damping on the Panda (rho_hat burst to 1.5e5 N m)."""
    q, v, q_d, v_d, a_d = _state(panda, 3)
    parts = []
    for sign in (1.0, -1.0):
        ctrl = RobustFEL(panda, dt=1e-3)
        assert any(isinstance(p, HybridDamping) for p in ctrl.parts)
        ctrl.theta_hat = sign * ctrl.theta0
        ctrl.step(0.0, q, v, q_d, v_d, a_d)
        parts.append((ctrl.tau_pd.copy(), ctrl.tau_nn.copy()))
    np.testing.assert_allclose(parts[0][0], parts[1][0], atol=1e-12)
    np.testing.assert_allclose(parts[0][1], -parts[1][1], rtol=1e-9)  # the model did flip


def test_desired_model_and_law_are_on_the_desired_trajectory(twolink: rp.Robot) -> None:
    """With DesiredRegressor and no HybridDamping, tau_nn = Y_SL(q_d, v_d, v_d, a_d) theta_hat
    = M(q_d) a_d + C(q_d, v_d) v_d + g(q_d), and one step changes theta_hat by dt Gamma
    Y_SL(q_d, v_d, v_d, a_d)^T s."""
    desired = without(DEFAULT_PARTS, HybridDamping)
    ctrl = RobustFEL(twolink, dt=1e-3, basis="pinocchio-rigid", Gamma=3.0, parts=desired)
    q, v, q_d, v_d, a_d = _state(twolink, 7)
    before = ctrl.theta_hat.copy()
    ctrl.step(0.0, q, v, q_d, v_d, a_d)
    expected = twolink.rnea(q_d, v_d, a_d)  # the URDF's parameters are theta0
    np.testing.assert_allclose(ctrl.tau_nn, expected, atol=1e-9)
    y = twolink.slotine_li_regressor(q_d, v_d, v_d, a_d)
    np.testing.assert_allclose(ctrl.theta_hat - before, 1e-3 * 3.0 * y.T @ ctrl.s, atol=1e-12)


def test_fel_learning_law_matches_eq_6(twolink: rp.Robot) -> None:
    """Classic FEL changes theta_hat by dt eta Y(q_d, v_d, a_d)^T tau_PD (eq. 6)."""
    ctrl = FEL(twolink, dt=1e-3, basis="table1", eta=0.5, theta0="zero")
    q, v, q_d, v_d, a_d = _state(twolink, 8)
    ctrl.step(0.0, q, v, q_d, v_d, a_d)
    phi = rp.Table1Basis(twolink).phi_classic(q_d, v_d, a_d)
    w_dot = np.outer(ctrl.tau_pd, phi)  # W_dot = eta tau_PD phi^T
    np.testing.assert_allclose(ctrl.theta_hat, 1e-3 * 0.5 * w_dot.ravel(), atol=1e-12)


def test_robust_term_outer_and_inner_cases(twolink: rp.Robot) -> None:
    """tau_r = rho P s/||s||_P outside the layer, rho^2 P s/Phi inside (19); ||tau_r|| <= rho."""
    uncapped = without(DEFAULT_PARTS, LayerCap)
    ctrl = RobustFEL(twolink, dt=1e-3, a0=[5.0, 0.0, 0.0], parts=uncapped, Phi0=1e-3)
    q, v, q_d, v_d, a_d = _state(twolink, 9)
    ctrl.step(0.0, q, v, q_d, v_d, a_d)
    s, p = ctrl.s, ctrl.P
    ns = np.sqrt(s @ p @ s)
    assert 5.0 * ns > 1e-3
    np.testing.assert_allclose(ctrl.tau_r, 5.0 * p @ s / ns, atol=1e-12)
    ctrl2 = RobustFEL(twolink, dt=1e-3, a0=[5.0, 0.0, 0.0], parts=uncapped, Phi0=1e6)
    ctrl2.step(0.0, q, v, q_d, v_d, a_d)
    np.testing.assert_allclose(ctrl2.tau_r, 25.0 * p @ s / 1e6, atol=1e-15)
    t = ctrl.tau_r
    assert np.sqrt(t @ np.linalg.solve(p, t)) <= 5.0 + 1e-12


def test_reset_restores_initial_state(twolink: rp.Robot) -> None:
    """reset() brings weights, bound estimate and boundary layer back to their initial values."""
    ctrl = RobustFEL(twolink, dt=1e-3)
    first = ctrl.step(0.0, *_state(twolink, 1))
    for k in range(20):
        ctrl.step(k * 1e-3, *_state(twolink, 2))
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.theta_hat, ctrl.theta0)
    assert ctrl.Phi == ctrl.Phi0 and (ctrl.a_hat == 0).all()
    np.testing.assert_array_equal(ctrl.step(0.0, *_state(twolink, 1)), first)


def test_theta0_zero_and_nominal(twolink: rp.Robot) -> None:
    """theta0='zero' starts from zero weights, the default from the URDF's parameters."""
    assert (RobustFEL(twolink, dt=1e-3, theta0="zero").theta_hat == 0).all()
    nominal = RobustFEL(twolink, dt=1e-3, basis="pinocchio-rigid").theta_hat
    np.testing.assert_array_equal(nominal, twolink.parameters())


def test_theta0_urdf_starts_friction_at_the_urdf_dynamics(
    cached_robot: Callable[[str], rp.Robot],
) -> None:
    """theta0='urdf' (the default) takes <dynamics damping friction> as the friction
    estimates; 'nominal' keeps the same inertial parameters with the friction estimates at
    zero."""
    robot = cached_robot("friction_joints.urdf")
    damping, friction = robot.model.damping.copy(), robot.model.friction.copy()
    assert damping.any() and friction.any()
    urdf = RobustFEL(robot, dt=1e-3).theta_hat
    nominal = RobustFEL(robot, dt=1e-3, theta0="nominal").theta_hat
    n_rb, n = 10 * robot.n_bodies, robot.nv
    np.testing.assert_array_equal(urdf[n_rb : n_rb + n], damping)
    np.testing.assert_array_equal(urdf[n_rb + n :], friction)
    np.testing.assert_array_equal(urdf[:n_rb], nominal[:n_rb])
    assert not nominal[n_rb:].any()


def test_default_gains_scale_with_joint_inertia(panda: rp.Robot) -> None:
    """Default K_D is a bandwidth times each joint's inertia and keeps K_D dt / M_ii small."""
    ctrl = RobustFEL(panda, dt=1e-3)
    kd = np.diag(ctrl.K_D)
    rng = np.random.default_rng(0)
    for _ in range(10):
        m = np.diag(panda.mass_matrix(panda.random_configuration(rng)))
        assert (kd * 1e-3 / m).max() < 1.0
    assert kd.max() / kd.min() > 10  # a wrist gets far less gain than a shoulder


def test_gains_broadcast_and_validate(twolink: rp.Robot) -> None:
    """Scalar gains broadcast to matrices; non-positive-definite ones are refused by name."""
    ctrl = RobustFEL(twolink, dt=1e-3, K_D=10.0, Lambda=[5.0, 6.0])
    np.testing.assert_array_equal(ctrl.K_D, 10 * np.eye(2))
    np.testing.assert_array_equal(ctrl.Lambda, np.diag([5.0, 6.0]))
    with pytest.raises(InvalidGain, match="K_D"):
        RobustFEL(twolink, dt=1e-3, K_D=[[1.0, 2.0], [2.0, 1.0]])
    with pytest.raises(InvalidInput, match="dt"):
        PD(twolink, dt=0.0)


def test_step_rejects_bad_inputs(twolink: rp.Robot) -> None:
    """step() names the argument with a wrong shape or a non-finite value."""
    ctrl = RobustFEL(twolink, dt=1e-3)
    q, v, q_d, v_d, a_d = _state(twolink)
    with pytest.raises(ShapeError, match="v_d"):
        ctrl.step(0.0, q, v, q_d, np.zeros(3), a_d)
    with pytest.raises(NonFiniteInput, match="q"):
        ctrl.step(0.0, np.array([np.nan, 0.0]), v, q_d, v_d, a_d)


def test_repr_shows_gains(twolink: rp.Robot) -> None:
    """repr() of a controller names its class, robot and gains."""
    text = repr(RobustFEL(twolink, dt=1e-3, K_D=12.0))
    assert text.startswith("RobustFEL('twolink'") and "K_D=12" in text and "gamma=" in text


def test_continuous_joints_use_manifold_difference() -> None:
    """On an arm with continuous joints (nq != nv) the joint error is difference(q, q_d)."""
    robot = rp.load_robot("kinova")
    traj = CircleTrajectory(robot)
    q_d, v_d, a_d = traj.sample(0.0)
    q = robot.integrate(q_d, np.full(robot.nv, 0.01))
    ctrl = PD(robot, dt=1e-3, K_p=1.0, K_v=1e-9)
    ctrl.step(0.0, q, v_d, q_d, v_d, a_d)
    np.testing.assert_allclose(ctrl.e, -0.01, atol=1e-9)
