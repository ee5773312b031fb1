"""The compiled fast paths (rfel_pin.compiled) equal their readable originals to 1e-12.

Each test runs the readable form (``compiled=False``) and the compiled one on the same inputs:
RobustFEL's step over every option that changes its arithmetic, the friction columns of the
Pinocchio basis, and the plant's RK4 with friction, disturbance and substeps.  The readable
forms are the oracle; the kernels never check themselves.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from rfel_pin import compiled, load_robot
from rfel_pin.bases import PinocchioBasis
from rfel_pin.controllers import RobustFEL
from rfel_pin.controllers.robust import AS_STATED
from rfel_pin.simulation import Plant
from rfel_pin.simulation.disturbance import paper_disturbance
from rfel_pin.trajectories import CircleTrajectory

pytestmark = pytest.mark.skipif(not compiled.AVAILABLE, reason="numba is not installed")

RTOL = 1e-12


def close(a: Any, b: Any, what: str) -> None:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = max(1.0, float(np.abs(b).max())) if b.size else 1.0
    assert np.abs(a - b).max(initial=0.0) <= RTOL * scale, what


OPTIONS = {
    "defaults": {},
    "measured regressor": {"regressor": "measured"},
    "desired regressor, no leak": {"regressor": "desired", "sigma_noise": 0.0},
    "hybrid regressor": {"regressor": "hybrid"},
    "strong noise leak": {"sigma_noise": 5.0, "noise_width": 40.0},
    "as stated": AS_STATED,
    "matrix Gamma and leaks": {"Gamma": "matrix", "sigma_theta": 0.3, "sigma": 0.5},
    "floors": {"Phi_min": 0.05, "noise_width": 4.0, "noise_window": 0.01, "boundary_gain": 0.2},
    "weights": {"P": "vector", "Lambda": "vector", "K_D": "vector", "a0": (0.5, 0.1, 0.02)},
}


def _options(robot: Any, options: dict[str, Any], p: int) -> dict[str, Any]:
    out = dict(options)
    rng = np.random.default_rng(3)
    if out.get("Gamma") == "matrix":
        A = rng.standard_normal((p, p))
        out["Gamma"] = 0.05 * (A @ A.T / p + np.eye(p))
    for name in ("P", "Lambda", "K_D"):
        if out.get(name) == "vector":
            out[name] = rng.uniform(0.5, 3.0, robot.nv) * (20.0 if name != "P" else 1.0)
    return out


@pytest.mark.parametrize("noise", [1.0, 1e-6], ids=["noisy", "smooth"])
@pytest.mark.parametrize("arm", ["twolink", "panda"])
@pytest.mark.parametrize("case", list(OPTIONS))
def test_robust_fel_step_compiled_equals_readable(arm: str, case: str, noise: float) -> None:
    """80 steps on a state near the circle, saturation reported on some: every signal and
    estimate of the compiled step equals the readable one's.  With noisy states the hybrid
    model's share is mostly 0 (inside the noise band), with smooth ones mostly above 0."""
    robot = load_robot(arm)
    traj = CircleTrajectory.paper(robot) if arm == "twolink" else CircleTrajectory(robot)
    probe = RobustFEL(robot, dt=1e-3)
    options = _options(robot, OPTIONS[case], probe.basis.p)
    readable = RobustFEL(robot, dt=1e-3, compiled=False, **options)
    fast = RobustFEL(robot, dt=1e-3, compiled=True, **options)
    rng = np.random.default_rng(7)
    for k in range(80):
        t = k * 1e-3
        q_d, v_d, a_d = traj.sample(t)
        q = q_d + 2e-3 * (0.5 + noise * rng.standard_normal(robot.nq))
        v = v_d + 5e-2 * (0.5 + noise * rng.standard_normal(robot.nv))
        tau_r, tau_f = readable.step(t, q, v, q_d, v_d, a_d), fast.step(t, q, v, q_d, v_d, a_d)
        close(tau_f, tau_r, f"tau at step {k}")
        for name in ("tau_pd", "tau_nn", "tau_r", "e", "e_dot", "s", "v_r", "a_r"):
            close(getattr(fast, name), getattr(readable, name), f"{name} at step {k}")
        for name in ("theta_hat", "a_hat", "rho_hat", "Phi", "Phi_eff", "s_norm"):
            close(getattr(fast, name), getattr(readable, name), f"{name} at step {k}")
        close(fast.noise_power, readable.noise_power, f"noise_power at step {k}")
        saturated = k % 9 in (4, 5)
        readable.report_saturation(saturated)
        fast.report_saturation(saturated)
    assert fast.steps == readable.steps == 80
    assert np.abs(fast.theta_hat - fast.theta0).max() > 1e-9  # the weights did learn


def test_robust_fel_compiled_on_a_continuous_joint(tmp_path: Any) -> None:
    """A continuous joint (nq != nv): the error goes through Pinocchio's difference, then the
    same kernels."""
    import urdf_models as um

    path = tmp_path / "chain.urdf"
    path.write_text(um.continuous_chain(3))
    robot = load_robot(path)
    assert robot.nq != robot.nv
    traj = CircleTrajectory(robot)
    readable = RobustFEL(robot, dt=1e-3, compiled=False)
    fast = RobustFEL(robot, dt=1e-3, compiled=True)
    for k in range(30):
        q_d, v_d, a_d = traj.sample(k * 1e-3)
        v = v_d + 0.01
        close(
            fast.step(k * 1e-3, q_d, v, q_d, v_d, a_d),
            readable.step(k * 1e-3, q_d, v, q_d, v_d, a_d),
            "tau",
        )
    close(fast.theta_hat, readable.theta_hat, "theta_hat")


GAIN_CHANGES = {
    "alpha and Gamma": {"alpha": 40.0, "Gamma": 0.5},
    "packed scalars": {"gamma": 7.0, "sigma": 0.4, "noise_width": 3.0, "sigma_noise": 2.0},
    "packed matrices": {"Lambda": 30.0, "K_D": 2.0, "P": 1.0},
    "dt and floors": {"dt": 2e-3, "Phi_min": 0.3, "boundary_gain": 0.1},
    "cap off": {"sampled_boundary": False, "noise_width": 0.0, "a_hat": np.array([40.0, 5, 1])},
}


@pytest.mark.parametrize("change", list(GAIN_CHANGES))
def test_changed_gain_reaches_the_compiled_step(change: str) -> None:
    """A gain changed between steps acts on the compiled step as on the readable one: the
    compiled step reads its gains packed (rfel_pin.compiled.robust_fel_gains), re-packed when a
    gain is assigned; ``sampled_boundary``, a plain attribute, is read at every step."""
    robot = load_robot("twolink")
    traj = CircleTrajectory.paper(robot)
    ctrls = [RobustFEL(robot, dt=1e-3, compiled=c) for c in (False, True)]
    q_d, v_d, a_d = traj.sample(0.1)
    for c in ctrls:
        for k in range(3):
            c.step(0.1 + k * 1e-3, q_d + 1e-3 * k, v_d, q_d, v_d, a_d)
        for name, value in GAIN_CHANGES[change].items():
            setattr(c, name, value)
        for k in range(3, 6):
            c.step(0.1 + k * 1e-3, q_d + 1e-3 * k, v_d + 0.05, q_d, v_d, a_d)
    for name in ("Phi", "Phi_eff", "rho_hat", "theta_hat", "a_hat", "tau"):
        close(getattr(ctrls[1], name), getattr(ctrls[0], name), name)


def test_upper_mat_vec_is_the_mass_matrix_product() -> None:
    """The hybrid damping's product: ``upper_mat_vec(crba(q), x)`` is ``M(q) x`` with the
    full, symmetric ``M`` of ``Robot.mass_matrix`` (numpy's product), whatever the lower
    triangle of its input holds."""
    robot = load_robot("panda")
    rng = np.random.default_rng(3)
    q = robot.random_configuration(rng)
    x = rng.standard_normal(7)
    upper = robot.mass_matrix_upper_unchecked(q).copy()
    upper[np.tril_indices(7, -1)] = 1e3  # garbage below the diagonal: never read
    expected = robot.mass_matrix(q) @ x
    np.testing.assert_allclose(compiled.upper_mat_vec(upper, x), expected, rtol=1e-12, atol=1e-12)


def test_friction_columns_compiled_equal_readable() -> None:
    robot = load_robot("panda")
    readable, fast = PinocchioBasis(robot, friction=True), PinocchioBasis(robot, friction=True)
    readable.compiled = False
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, v, v_r, a_r = (rng.standard_normal(robot.nv) for _ in range(4))
        close(fast.slotine_li(q, v, v_r, a_r), readable.slotine_li(q, v, v_r, a_r).copy(), "Y")
        close(fast.classic(q, v, a_r), readable.classic(q, v, a_r).copy(), "Y classic")


@pytest.mark.parametrize("substeps", [1, 3])
@pytest.mark.parametrize("arm", ["twolink", "panda"])
def test_plant_compiled_rk4_equals_rk4_step(arm: str, substeps: int) -> None:
    """The compiled RK4 equals :func:`rk4_step` with viscous and Coulomb friction and a
    disturbance, over 50 control periods."""
    robot = load_robot(arm)
    n = robot.nv
    disturbance = paper_disturbance() if n == 2 else (lambda t: np.sin(3.0 * t + np.arange(n)))
    plants = [
        Plant(robot, friction_v=2.0, friction_c=1.5, disturbance=disturbance) for _ in range(2)
    ]
    plants[0].compiled = False
    assert plants[1].compiled
    rng = np.random.default_rng(5)
    q0 = robot.neutral() + 0.2 * rng.standard_normal(robot.nq)
    states = [(q0.copy(), np.zeros(n)) for _ in range(2)]
    for k in range(50):
        tau = 5.0 * rng.standard_normal(n)
        states = [
            p.advance(q, v, tau, k * 1e-3, 1e-3, substeps)
            for p, (q, v) in zip(plants, states, strict=True)
        ]
        close(states[1][0], states[0][0], f"q at period {k}")
        close(states[1][1], states[0][1], f"v at period {k}")
    assert np.abs(states[0][1]).max() > 1e-2  # the arm moved


def test_compiled_refused_without_numba(monkeypatch: pytest.MonkeyPatch) -> None:
    from rfel_pin.controllers import robust
    from rfel_pin.exceptions import MissingDependency

    monkeypatch.setattr(robust, "COMPILED", False)
    with pytest.raises(MissingDependency, match="numba"):
        RobustFEL(load_robot("twolink"), dt=1e-3, compiled=True)
    assert not RobustFEL(load_robot("twolink"), dt=1e-3).compiled


def test_saturation_compiled_equals_readable() -> None:
    """Clipping and the clipped flag, with entries inside, at, beyond the limits and NaN."""
    robot = load_robot("panda")
    readable, fast = Plant(robot), Plant(robot)
    readable.compiled = False
    limit = fast.torque_limit
    assert limit is not None
    rng = np.random.default_rng(2)
    cases = [rng.uniform(-2, 2, robot.nv) * limit for _ in range(20)]
    cases += [0.5 * limit, limit.copy(), -limit, np.where(np.arange(robot.nv) == 3, np.nan, 0.0)]
    for tau in cases:
        (a, clip_a), (b, clip_b) = readable.saturate(tau), fast.saturate(tau)
        np.testing.assert_array_equal(b, a)
        assert clip_a == clip_b


def test_divergence_test_compiled_equals_readable(monkeypatch: pytest.MonkeyPatch) -> None:
    from rfel_pin.simulation.divergence import DivergenceLimits

    robot = load_robot("panda")
    limits = DivergenceLimits.of(robot, robot.neutral())
    n = robot.nv
    bounds = limits.bounds
    cases = [(np.zeros(n), np.zeros(n))]
    for i in range(2 * n):
        for value in (1.5 * bounds[i], -1.5 * bounds[i], bounds[i], np.nan, np.inf):
            x = np.zeros(2 * n)
            x[i] = value
            x[(i + 3) % (2 * n)] = 2.0 * bounds[(i + 3) % (2 * n)]  # a second one after it
            cases.append((x[:n].copy(), x[n:].copy()))
    fast = [limits.exceeded(v, tau) for v, tau in cases]
    monkeypatch.setattr(compiled, "AVAILABLE", False)
    readable = [limits.exceeded(v, tau) for v, tau in cases]
    assert fast == readable
    assert fast[0] is None and sum(r is not None for r in fast) == len(cases) - 1


def test_sinusoids_compiled_equal_readable(monkeypatch: pytest.MonkeyPatch) -> None:
    d = paper_disturbance()
    ts = np.linspace(0.0, 7.0, 41)
    fast = [d(float(t)) for t in ts]
    monkeypatch.setattr(compiled, "AVAILABLE", False)
    for t, value in zip(ts, fast, strict=True):
        close(value, d(float(t)), f"d({t})")


def test_plant_compiled_takes_a_disturbance_that_returns_a_list() -> None:
    """A user's d(t) may return a plain list (Plant checks d(0) converts): the compiled RK4
    gives what the readable one gives."""
    robot = load_robot("twolink")
    plants = [Plant(robot, disturbance=lambda t: [np.sin(t), 0.5]) for _ in range(2)]
    plants[0].compiled = False
    q, v, tau = robot.neutral() + 0.3, np.zeros(2), np.array([1.0, -2.0])
    (q0, v0), (q1, v1) = (p.advance(q, v, tau, 0.2, 1e-3, 2) for p in plants)
    close(q1, q0, "q")
    close(v1, v0, "v")


@pytest.mark.parametrize("arm", ["twolink", "panda"])
def test_recorder_compiled_equals_readable(arm: str) -> None:
    """The compiled sample writer fills every series as the readable one does, over a run of
    RobustFEL's steps (the readable step's fresh arrays and the compiled step's rows), with
    and without an x_d and a Lyapunov value."""
    from rfel_pin.simulation.recording import EndEffector, Recorder
    from rfel_pin.simulation.result import SERIES

    robot = load_robot(arm)
    traj = CircleTrajectory.paper(robot) if arm == "twolink" else CircleTrajectory(robot)
    recorders = [Recorder(robot, 40) for _ in range(2)]
    recorders[0].compiled = False
    ee, rng = EndEffector(robot), np.random.default_rng(4)
    for ctrl in (RobustFEL(robot, dt=1e-3, compiled=c) for c in (False, True)):
        for k in range(20):
            q_d, v_d, a_d = traj.sample(k * 1e-3)
            q, v = q_d + 1e-3 * rng.standard_normal(robot.nq), v_d + 0.1
            tau = ctrl.step(k * 1e-3, q, v, q_d, v_d, a_d)
            x, x_d = ee.position(q), (traj.cartesian(k * 1e-3) if k % 3 else None)
            lyap = float(k) if k % 2 else np.nan
            for rec in recorders:
                rec.add(k * 1e-3, q, v, q_d, v_d, x, x_d, tau, ctrl, lyap)
    results = [rec.result({}, "completed") for rec in recorders]
    for name in SERIES:
        a, b = getattr(results[0], name), getattr(results[1], name)
        assert a.shape == b.shape == (40,) + a.shape[1:], name
        np.testing.assert_array_equal(np.isnan(b), np.isnan(a), err_msg=name)
        close(np.nan_to_num(b), np.nan_to_num(a), name)
    assert np.isnan(results[1].x_d[0]).all() and np.isfinite(results[1].x_d[1]).all()
    assert (results[1].weight_norm > 0).all() and np.isfinite(results[1].lyapunov[1::2]).all()
