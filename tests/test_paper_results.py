"""Issue 3's claims, as properties of full simulated runs (these are not timings)."""

from __future__ import annotations

import numpy as np
import pytest

import rfel_pin as rp
from rfel_pin.controllers import FEL, PD, AdaptiveFEL, ComputedTorque, RobustFEL
from rfel_pin.controllers.parts import (
    DEFAULT_PARTS,
    BoundLeak,
    DesiredRegressor,
    HybridDamping,
    NoiseBand,
    WeightLeak,
    replace,
    without,
)
from rfel_pin.simulation import (
    Plant,
    Scenario,
    Sinusoids,
    paper_scenario,
    robustness_scenario,
    simulate,
)
from rfel_pin.trajectories import CircleTrajectory


@pytest.fixture(scope="module")
def twolink() -> rp.Robot:
    return rp.load_robot("twolink")


@pytest.fixture(scope="module")
def circle(twolink: rp.Robot) -> CircleTrajectory:
    return CircleTrajectory.paper(twolink)


#: The law (20) on the measured state without the noise band; the other default parts kept.
PAPER_LAW = without(DEFAULT_PARTS, DesiredRegressor, HybridDamping, NoiseBand)


def _run(robot, ctrl, traj, scenario, duration=None, **kw):
    return simulate(robot, ctrl, traj, duration, scenario=scenario, **kw)


def test_paper_scenario_robust_fel_beats_computed_torque(twolink, circle) -> None:
    """Paper scenario: RobustFEL (Pinocchio basis, default gains) <= 0.2 mm and <= 1/5 of CT."""
    sc = paper_scenario()
    rfel = _run(twolink, RobustFEL(twolink, dt=sc.dt), circle, sc).metrics()["rms_cart_last"]
    ct = _run(twolink, ComputedTorque(twolink, dt=sc.dt), circle, sc).metrics()["rms_cart_last"]
    assert rfel <= 0.2e-3
    assert rfel <= ct / 5


def test_phi8_ablation_robust_fel_beats_classic_fel(twolink, circle) -> None:
    """Table 1 without phi_8: RobustFEL's error <= 1/5 of classic FEL's (both from zero weights)."""
    sc = paper_scenario()
    kw = {"basis": "table1-no-phi8", "theta0": "zero"}
    rfel = _run(twolink, RobustFEL(twolink, dt=sc.dt, **kw), circle, sc).metrics()
    fel = _run(twolink, FEL(twolink, dt=sc.dt, **kw), circle, sc).metrics()
    assert rfel["rms_cart_last"] <= fel["rms_cart_last"] / 5


def test_phi8_omission_degrades_classic_fel(twolink, circle) -> None:
    """The paper's remark: omitting phi_8 alone degrades classic FEL seriously."""
    sc = paper_scenario(friction=False, disturbance=False)
    full = _run(twolink, FEL(twolink, dt=sc.dt, basis="table1", theta0="zero"), circle, sc)
    cut = _run(twolink, FEL(twolink, dt=sc.dt, basis="table1-no-phi8", theta0="zero"), circle, sc)
    assert cut.metrics()["rms_cart_last"] > 1.5 * full.metrics()["rms_cart_last"]


def test_theorem1_ideal_error_keeps_falling_and_lyapunov_decreases(twolink, circle) -> None:
    """Theorem 1, exact basis, no friction or disturbance: e -> 0 (last-2 s joint RMS < 1e-5
    rad at 30 s, falling) and V (22) with the true parameters never increases (the paper's
    law (20) on the measured state, without the noise-sized layer)."""
    ctrl = RobustFEL(
        twolink,
        dt=1e-3,
        basis="pinocchio-rigid",
        alpha=0.2,
        parts=PAPER_LAW,
    )
    res = simulate(
        twolink, ctrl, circle, 30.0, scenario=Scenario(torque_limit=False), lyapunov=True
    )
    rms = []
    for end in (10.0, 20.0, 30.0):
        w = (res.t > end - 2.0) & (res.t <= end)
        rms.append(float(np.sqrt(np.mean(np.sum(res.e[w] ** 2, axis=1)))))
    assert rms[0] > rms[1] > rms[2]
    assert rms[2] < 1e-5
    v = res.lyapunov
    assert np.isfinite(v).all()
    assert np.diff(v).max() <= 1e-9 * v[0]  # integration error only
    assert v[-1] < 0.1 * v[0]


def test_theorem1_from_zero_weights_lyapunov_decreases(twolink, circle) -> None:
    """Theorem 1 learning from zero weights (the paper's setting, law (20) on the measured
    state): V (22) never increases."""
    ctrl = RobustFEL(
        twolink,
        dt=1e-3,
        basis="pinocchio-rigid",
        theta0="zero",
        alpha=0.2,
        parts=PAPER_LAW,
    )
    res = simulate(
        twolink, ctrl, circle, 10.0, scenario=Scenario(torque_limit=False), lyapunov=True
    )
    assert np.diff(res.lyapunov).max() <= 1e-9 * res.lyapunov[0]
    assert res.lyapunov[-1] < res.lyapunov[0]


def test_theorem2_filtered_error_within_ultimate_bound(twolink, circle) -> None:
    """Theorem 2 with ||eps|| <= rho_c: ||s|| ends within rho_c / k_D (31)."""
    d = Sinusoids([2.0, 1.0], [3.0, 5.0], [0.0, np.pi / 2])  # ||d(t)|| <= sqrt(5)
    plant = Plant(twolink, disturbance=d)
    ctrl = AdaptiveFEL(twolink, dt=1e-3, basis="pinocchio-rigid")
    res = simulate(twolink, ctrl, circle, 10.0, plant=plant)
    rho_c = float(np.sqrt(5.0))
    k_d = float(np.linalg.eigvalsh(ctrl.K_D).min())
    s_norm = np.linalg.norm(res.s[res.window(2.0)], axis=1)
    assert s_norm.max() <= rho_c / k_d
    e_norm = np.linalg.norm(res.e[res.window(2.0)], axis=1)  # and (35)
    assert e_norm.max() <= rho_c / (k_d * np.linalg.eigvalsh(ctrl.Lambda).min())


def test_sigma_modification_keeps_estimates_bounded(twolink, circle) -> None:
    """300 s of persistent disturbance: with sigma > 0 a_hat and the weights stay bounded; with
    sigma = 0 and without the noise band's dead zone (the paper's law (21) with noise), the
    bound estimate keeps drifting upward (the drift is printed)."""
    sc = paper_scenario().with_(noise_std=0.5)

    def run(sigma: float, duration: float):
        if sigma:
            parts = replace(DEFAULT_PARTS, BoundLeak(sigma), WeightLeak(sigma))
        else:
            parts = without(DEFAULT_PARTS, BoundLeak, WeightLeak, NoiseBand)
        ctrl = RobustFEL(twolink, dt=1e-3, parts=parts)
        return simulate(twolink, ctrl, circle, duration, scenario=sc, record_every=100), ctrl

    res, ctrl = run(0.05, 300.0)
    rho = res.rho_hat
    half = len(rho) // 2
    assert np.isfinite(ctrl.a_hat).all() and np.isfinite(res.weight_norm).all()
    # bounded: the second half never exceeds the first half's peak by more than 10 %
    assert rho[half:].max() <= 1.1 * rho[:half].max()
    assert res.weight_norm[half:].max() <= 1.1 * res.weight_norm[:half].max()
    res0, ctrl0 = run(0.0, 100.0)
    a0 = ctrl0.a_hat[0]
    drift = float(np.polyfit(res0.t[len(res0.t) // 2 :], res0.rho_hat[len(res0.t) // 2 :], 1)[0])
    print(f"sigma=0: a_hat0 = {a0:.2f} after 100 s, rho_hat drift {drift:.3f} N m/s")
    assert drift > 0


@pytest.mark.parametrize("name", rp.list_robots())
def test_robust_fel_defaults_on_every_arm(name: str) -> None:
    """RobustFEL with defaults on each arm's default circle, plant parameters 20 % off and
    friction: no divergence, last-2 s joint RMS <= 2e-3 rad.  The plant has the URDF's
    declared damping and friction (the default), so the friction estimates start there
    (theta0="urdf", the default; with "nominal" the xArm 7 and the Z1 leave 1e-2 rad)."""
    robot = rp.load_robot(name)
    res = simulate(
        robot,
        RobustFEL(robot, dt=1e-3),
        CircleTrajectory(robot),
        10.0,
        scenario=robustness_scenario(),
        seed=1,
    )
    assert res.status == "completed"
    assert res.metrics(2.0)["rms_joint_last"] <= 2e-3


def test_same_seed_same_result(twolink, circle) -> None:
    """Runs with the same seed are identical, sample by sample (noise and parameter errors)."""
    sc = paper_scenario().with_(noise_std=0.3, parameter_error=0.2)
    a = simulate(twolink, RobustFEL(twolink, dt=1e-3), circle, 1.0, scenario=sc, seed=7)
    b = simulate(twolink, RobustFEL(twolink, dt=1e-3), circle, 1.0, scenario=sc, seed=7)
    c = simulate(twolink, RobustFEL(twolink, dt=1e-3), circle, 1.0, scenario=sc, seed=8)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.tau, b.tau)
    assert not np.array_equal(a.q, c.q)


@pytest.mark.parametrize("cls", [PD, ComputedTorque, FEL, AdaptiveFEL, RobustFEL])
def test_hand_written_loop_matches_simulate(twolink, circle, cls) -> None:
    """ctrl.step in a user's own loop gives the same torques as inside simulate."""
    sc = paper_scenario()
    res = simulate(twolink, cls(twolink, dt=1e-3), circle, 0.5, scenario=sc)
    plant = sc.plant(twolink)
    ctrl = cls(twolink, dt=1e-3)
    q, v = circle.sample(0.0)[0].copy(), np.zeros(2)
    substeps = plant.auto_substeps(q, 1e-3)
    for k in range(len(res.t)):
        t = k * 1e-3
        tau = ctrl.step(t, q, v, *circle.sample(t))
        tau_applied, saturated = plant.saturate(tau)
        ctrl.report_saturation(saturated)
        np.testing.assert_allclose(tau_applied, res.tau[k], rtol=0, atol=1e-9)
        q, v = plant.advance(q, v, tau_applied, t, 1e-3, substeps)
