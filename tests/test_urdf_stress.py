"""Synthetic stress models (written here): each tracks, or is refused with a typed error.

Models: a 5- and a 12-joint continuous chain, a heavy 6-DOF arm (gravity ~1e4 N m), a 6-DOF
arm with an inertia ratio of 1e6, a 1-DOF pendulum, massless links, a mimic gripper.
"""

from __future__ import annotations

import math
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import urdf_models as um

from rfel_pin import (
    CircleTrajectory,
    ComputedTorque,
    Loop,
    RobustFEL,
    Scenario,
    load_robot,
    simulate,
)
from rfel_pin.controllers.defaults import robot_scales, sampled_gain
from rfel_pin.controllers.parts import DEFAULT_PARTS, DesiredRegressor, HybridDamping, without
from rfel_pin.exceptions import ModelWarning, RfelError, UnreachableTrajectory
from rfel_pin.simulation.scenario import robustness_scenario

#: The exact loop's damping limit as a share of the period, 2 sin(pi/6) (docs/math.md §10).
KD_BUDGET = 2 * math.sin(math.pi / 6)


def _load(tmp_path: Path, name: str, text: str, **kwargs: object):  # noqa: ANN202
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the synthetic models are clean: no audit warning
        return load_robot(um.write(tmp_path / f"{name}.urdf", text), **kwargs)  # type: ignore[arg-type]


@pytest.fixture
def no_fixed_divergence_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    """Lift simulate's fixed 1e4 N m divergence limit (being made relative to the robot's own
    scales in simulate.py): a 1e4 N m arm is not diverged at step 0."""
    module = sys.modules["rfel_pin.simulation.simulate"]
    monkeypatch.setattr(module, "DIVERGENCE_LIMIT", 1e9, raising=False)


@pytest.mark.parametrize("k_d", ["default", "diagonal"])
def test_continuous_chain_bound_does_not_blow_up(tmp_path: Path, k_d: str) -> None:
    """On a 5-joint continuous chain (nominal plant, default circle and gains) RobustFEL's
    bound rho_hat and layer Phi stay bounded and s does not flip sign every step: under the
    default K_D (60 M(q0) there, docs/math.md §9.9) and under the diagonal ``kappa diag(m)``
    given as the user's own, with kappa lowered for the coupled M (18.9 /s).

    Before the fix rho_hat went 6 -> 4e1 and Phi 0.2 -> 12 between 4.0 and 4.6 s (then to
    3e4 and 6e6) while e stayed near 1e-4 rad: K_D's share of the sampled loop
    (dt lambda_max(M^-1 K_D) = 1.6 on this coupled M) plus the robust term's (0.5) passed 2.
    """
    with pytest.warns(ModelWarning, match="no <limit>"):
        robot = load_robot(um.write(tmp_path / "chain5.urdf", um.continuous_chain(5, False)))
    traj = CircleTrajectory(robot)
    sc = robot_scales(robot, 1e-3)
    given = {} if k_d == "default" else {"K_D": sc.kappa * sc.m}
    ctrl = RobustFEL(robot, dt=1e-3, **given)
    result = simulate(robot, ctrl, traj, 5.0, on_divergence="stop")
    assert result.status == "completed"
    t, rho = result.t, result.rho_hat
    rho_2s = rho[np.searchsorted(t, 2.0)]
    assert rho[t > 2.0].max() < 1.5 * rho_2s, (rho_2s, rho.max())
    assert result.Phi[t > 2.0].max() < 5.0 * result.Phi[np.searchsorted(t, 2.0)]
    # Nyquist chatter: consecutive s nearly opposite
    s = result.s[t > 3.0]
    flips = np.einsum("ij,ij->i", s[1:], s[:-1]) < -0.5 * np.einsum("ij,ij->i", s[1:], s[1:])
    assert flips.mean() < 0.05
    assert result.metrics()["rms_cart_last"] < 0.5e-3


def test_default_damping_fits_the_sampled_loop_on_coupled_chains(tmp_path: Path) -> None:
    """The default K_D keeps the median over its sampled configurations of
    dt lambda_max(M^-1 K_D) (an eigenvalue computed here by numpy on M^-1 K_D) within
    KD_BUDGET, for 5- and 12-joint chains whose M is far from diagonal."""
    for n in (5, 12):
        robot = _load(tmp_path, f"chain{n}", um.continuous_chain(n))
        sc = robot_scales(robot, 1e-3)
        k_d = sc.kappa * sc.m
        worst = [
            1e-3 * np.linalg.eigvals(np.linalg.solve(m, np.diag(k_d))).real.max()
            for m in sc.mass_samples
        ]
        assert np.median(worst) <= KD_BUDGET * (1 + 1e-9)
        assert sampled_gain(sc.mass_samples[0], k_d, 1e-3) == pytest.approx(worst[0])


def _chain12_run(tmp_path: Path, **options: Any) -> Any:
    robot = _load(tmp_path, "chain12", um.continuous_chain(12))
    assert (robot.nq, robot.nv) == (24, 12)
    ctrl = RobustFEL(robot, dt=1e-3, **options)
    return simulate(robot, ctrl, CircleTrajectory(robot), 4.0, on_divergence="stop")


def test_twelve_joint_chain_tracks_nominal(tmp_path: Path) -> None:
    """A 12-joint continuous chain (nq = 24, nv = 12) tracks the circle on the nominal plant
    with the model on the measured state: no divergence, the last period within 0.5 mm (0.16
    mm measured) and a bounded rho_hat over 4 s (two periods)."""
    result = _chain12_run(tmp_path, parts=without(DEFAULT_PARTS, DesiredRegressor, HybridDamping))
    assert result.status == "completed"
    assert result.metrics()["rms_cart_last"] < 0.5e-3
    assert result.rho_hat.max() < 1e3


def test_twelve_joint_chain_tracks_nominal_under_the_defaults(tmp_path: Path) -> None:
    """The same chain under RobustFEL's defaults (the hybrid model, docs/math.md §9.13, and the
    inertia-shaped K_D of §9.9): the same claims (0.015 mm and rho_hat <= 13 measured)."""
    result = _chain12_run(tmp_path)
    assert result.status == "completed"
    assert result.metrics()["rms_cart_last"] < 0.5e-3
    assert result.rho_hat.max() < 1e3


def _fitted_diagonal(robot: Any) -> np.ndarray:
    """``kappa diag(m)`` lowered to a share of KD_BUDGET at the circle's start (eigenvalues by
    numpy): the diagonal default before the coupled chain's K_D took the inertia's shape."""
    sc = robot_scales(robot, 1e-3)
    m0 = robot.mass_matrix(CircleTrajectory(robot).q_start)
    share = 1e-3 * float(
        np.linalg.eigvals(np.linalg.solve(m0, np.diag(sc.kappa * sc.m))).real.max()
    )
    return np.diag(sc.kappa * sc.m) * min(1.0, KD_BUDGET / share)


def test_twelve_joint_chain_needs_the_hybrid_damping_under_a_diagonal_k_d(tmp_path: Path) -> None:
    """Why the model is hybrid (docs/math.md §9.13): under a diagonal K_D (the fitted
    ``kappa diag(m)``, as a user's own diagonal gains would be) the chain tracks with the
    hybrid model (0.165 mm measured) and misses with the model on the desired trajectory alone
    (2.66 mm): the heavy mode's start transient is damped mostly by ``k M0 Lambda edot``."""
    robot = _load(tmp_path, "chain12", um.continuous_chain(12))
    traj, k_d = CircleTrajectory(robot), _fitted_diagonal(robot)
    rms = {}
    for regressor in ("hybrid", "desired"):
        parts = DEFAULT_PARTS if regressor == "hybrid" else without(DEFAULT_PARTS, HybridDamping)
        ctrl = RobustFEL(robot, dt=1e-3, K_D=k_d, parts=parts)
        result = simulate(robot, ctrl, traj, 4.0, on_divergence="stop")
        assert result.status == "completed"
        rms[regressor] = result.metrics()["rms_cart_last"]
    assert rms["hybrid"] < 0.5e-3 < 1e-3 < rms["desired"], rms


def _crba(robot: Any, q: np.ndarray) -> np.ndarray:
    """M(q) from Pinocchio's CRBA, its upper triangle mirrored (an independent path)."""
    import pinocchio as pin

    m = pin.crba(robot.model, robot.model.createData(), q)
    return np.triu(m) + np.triu(m, 1).T


def test_default_damping_takes_the_inertia_shape_on_a_coupled_chain(tmp_path: Path) -> None:
    """On the 12-joint chain (kappa lowered below 3 /s for a diagonal K_D) RobustFEL's default
    K_D becomes 60 M(q0) at the first step (docs/math.md §9.9): every mode of M(q0)^-1 K_D
    decays at 60 /s (eigenvalues by numpy), its Gamma is (60 / kappa)^2 times AdaptiveFEL's;
    a K_D given by the user is kept, and reset() restores the unfitted default."""
    from rfel_pin import AdaptiveFEL

    robot = _load(tmp_path, "chain12", um.continuous_chain(12))
    traj = CircleTrajectory(robot)
    q0, v0 = traj.q_start, np.zeros(robot.nv)
    q_d, v_d, a_d = traj.sample(0.0)
    ctrl = RobustFEL(robot, dt=1e-3, loop=Loop.exact())  # robot_scales' loop
    kappa = robot_scales(robot, 1e-3).kappa
    assert kappa < 3.0
    assert ctrl.Gamma == pytest.approx(
        AdaptiveFEL(robot, dt=1e-3, loop=Loop.exact()).Gamma * (60 / kappa) ** 2
    )
    unfitted = ctrl.K_D.copy()
    ctrl.step(0.0, q0, v0, q_d, v_d, a_d)
    np.testing.assert_allclose(ctrl.K_D, 60.0 * _crba(robot, q0), rtol=1e-9)
    rates = np.linalg.eigvals(np.linalg.solve(_crba(robot, q0), ctrl.K_D)).real
    np.testing.assert_allclose(rates, 60.0, rtol=1e-6)
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.K_D, unfitted)
    given = RobustFEL(robot, dt=1e-3, K_D=unfitted)
    given.step(0.0, q0, v0, q_d, v_d, a_d)
    np.testing.assert_array_equal(given.K_D, unfitted)


@pytest.mark.parametrize("dt", [1e-3, 2e-3, 4e-3])
def test_the_diagonal_gives_way_where_it_would_have_to_be_lowered_below_kappa(
    tmp_path: Path, dt: float
) -> None:
    """The coupling A, the median over the sampled poses of lambda_max(M^-1 diag m)
    (eigenvalues of M^-1 diag m by numpy), decides the inertia-shaped K_D: M is too coupled
    for a diagonal when fitting the exact loop's damping limit 1 / dt (2 sin(pi/6) / dt) would
    take kappa = min(60, 0.15 / dt) below itself, A kappa > 1 / dt.  The 5- and 12-joint
    chains (A >= 50) are, at every dt; the registered arms are not at 1 ms (A <= 16.7)."""
    from rfel_pin.loading import list_robots

    robots = {name: load_robot(name) for name in list_robots()}
    for n in (5, 12):
        robots[f"chain{n}"] = _load(tmp_path, f"chain{n}", um.continuous_chain(n))
    for name, robot in robots.items():
        sc = robot_scales(robot, dt)
        a = np.median(
            [
                np.linalg.eigvals(np.linalg.solve(m, np.diag(sc.m))).real.max()
                for m in sc.mass_samples
            ]
        )
        assert sc.coupling == pytest.approx(a, rel=1e-9), name
        chain = name.startswith("chain")
        kappa = min(60.0, 0.15 / dt)
        assert sc.coupled == bool(a * kappa > 1.0 / dt), (name, a)
        if chain:
            assert sc.coupled and a > 50, (name, a)
        elif dt < 1.5e-3:
            assert not sc.coupled, (name, a)
    if dt == 2e-3:  # docs/math.md §10.4 names the registered arms above the 500 Hz line
        arms = [n for n in robots if not n.startswith("chain")]
        shaped = {n for n in arms if robot_scales(robots[n], dt).coupled}
        assert shaped == {"panda", "kinova", "xarm7", "z1", "so101"}
        math_md = (Path(__file__).resolve().parents[1] / "docs" / "math.md").read_text()
        assert "(the Panda, the Kinova, the xArm 7, the Z1 and the SO-101)" in " ".join(
            math_md.split()
        )


def test_default_diagonal_damping_is_lowered_to_the_budget_at_the_start_pose(
    tmp_path: Path,
) -> None:
    """Where M is not too coupled for the diagonal default (here: the chain's scales told
    so), RobustFEL lowers it at the first step until dt lambda_max(M(q0)^-1 K_D) (numpy) is
    KD_BUDGET at the start pose, when it was more; the chain at the circle's start has 1.59."""
    import dataclasses

    robot = _load(tmp_path, "chain12", um.continuous_chain(12))
    traj = CircleTrajectory(robot)
    q0, v0 = traj.q_start, np.zeros(robot.nv)
    q_d, v_d, a_d = traj.sample(0.0)
    ctrl = RobustFEL(robot, dt=1e-3, loop=Loop.exact())  # KD_BUDGET is the exact loop's
    ctrl.scales = dataclasses.replace(ctrl.scales, coupling=1.0)
    assert not ctrl.scales.coupled
    unfitted = ctrl.K_D.copy()

    def share(k_d: np.ndarray) -> float:
        return 1e-3 * float(np.linalg.eigvals(np.linalg.solve(_crba(robot, q0), k_d)).real.max())

    assert share(unfitted) > KD_BUDGET
    ctrl.step(0.0, q0, v0, q_d, v_d, a_d)
    assert share(ctrl.K_D) == pytest.approx(KD_BUDGET, rel=1e-9)
    np.testing.assert_allclose(ctrl.K_D * share(unfitted), unfitted * KD_BUDGET, rtol=1e-9)


def test_heavy_arm_tracks(tmp_path: Path, no_fixed_divergence_limit: None) -> None:
    """A 6-DOF arm whose gravity torque reaches ~1e4 N m tracks the circle with the default
    gains: RobustFEL nominal <= 0.5 mm last-period RMS; with +-20 % parameters and friction
    <= 1 mm and at most half of computed torque's."""
    robot = _load(tmp_path, "heavy", um.heavy_arm())
    assert robot_scales(robot, 1e-3).tau_scale > 5e3  # the gravity scale [N m]
    traj = CircleTrajectory(robot)
    nominal = simulate(robot, RobustFEL(robot, dt=1e-3), traj, 4.0)
    assert nominal.metrics()["rms_cart_last"] <= 0.5e-3
    sc = robustness_scenario().with_(duration=4.0)
    rfel = simulate(robot, RobustFEL(robot, dt=1e-3), traj, scenario=sc)
    ct = simulate(robot, ComputedTorque(robot, dt=1e-3), traj, scenario=sc)
    e_rfel, e_ct = rfel.metrics()["rms_cart_last"], ct.metrics()["rms_cart_last"]
    assert e_rfel <= 1e-3 and e_rfel <= 0.5 * e_ct, (e_rfel, e_ct)


def test_inertia_ratio_of_a_million_tracks(tmp_path: Path) -> None:
    """A 6-DOF arm with max M_ii / min M_ii >= 1e6 (measured here) tracks nominally within
    0.5 mm and stays stable: its light wrist gets no damping beyond its sampled budget."""
    robot = _load(tmp_path, "wide", um.wide_inertia_arm())
    traj = CircleTrajectory(robot)
    diag = np.diag(robot.mass_matrix(traj.q_start))
    assert diag.max() / diag.min() >= 1e6
    sc = robot_scales(robot, 1e-3)
    assert (sc.kappa * 1e-3 * sc.m / diag).max() <= KD_BUDGET * 1.5  # own sampled number
    result = simulate(robot, RobustFEL(robot, dt=1e-3), traj, 4.0)
    assert result.metrics()["rms_cart_last"] <= 0.5e-3


def test_pendulum_is_refused_by_the_circle_with_a_typed_error(tmp_path: Path) -> None:
    """A 1-DOF pendulum loads (nv = 1); the Cartesian circle refuses it with
    UnreachableTrajectory (no bare numpy LinAlgError), and a joint trajectory runs."""
    from rfel_pin import JointTrajectory

    robot = _load(tmp_path, "pendulum", um.pendulum())
    assert robot.nv == 1
    with pytest.raises(UnreachableTrajectory, match="circle needs a plane"):
        CircleTrajectory(robot)
    traj = JointTrajectory(robot, lambda t: np.array([0.3 * np.sin(2 * t)]))
    result = simulate(robot, RobustFEL(robot, dt=1e-3), traj, 1.0, scenario=Scenario())
    assert np.abs(result.e[-200:]).max() < 1e-3


def test_mimic_gripper_locked_and_tool_frame_chosen(tmp_path: Path) -> None:
    """A 6-DOF arm with a mimic two-finger gripper loads as 6 DOF with the end effector on the
    palm's tool frame (not a finger), the audit saying why; locked_joints=[] keeps the
    fingers; RobustFEL beats computed torque by 2x under +-20 % parameters and friction."""
    robot = _load(tmp_path, "gripper", um.mimic_gripper())
    assert robot.nv == 6 and robot.ee_frame == "tcp"
    audit = robot.audit()
    assert set(audit.locked) == {"left_finger_joint", "right_finger_joint"}
    assert "mimics 'left_finger_joint'" in audit.locked["right_finger_joint"]
    assert "tool-named" in audit.ee_reason
    full = _load(tmp_path, "gripper", um.mimic_gripper(), locked_joints=[])
    assert full.nv == 8
    traj = CircleTrajectory(robot)
    sc = robustness_scenario().with_(duration=4.0)
    rfel = simulate(robot, RobustFEL(robot, dt=1e-3), traj, scenario=sc)
    ct = simulate(robot, ComputedTorque(robot, dt=1e-3), traj, scenario=sc)
    e_rfel, e_ct = rfel.metrics()["rms_cart_last"], ct.metrics()["rms_cart_last"]
    assert e_rfel <= 1e-3 and e_rfel <= 0.5 * e_ct, (e_rfel, e_ct)


def test_every_stress_model_tracks_or_is_refused_typed(tmp_path: Path) -> None:
    """No public entry point lets a bare numpy or Pinocchio exception out on any stress model:
    load, controller construction, the circle and one second of simulation either work or
    raise an RfelError."""
    models = {
        "chain5": um.continuous_chain(5),
        "pendulum": um.pendulum(),
        "gripper": um.mimic_gripper(),
        "massless_leaf": um.arm("leaf", [um.Body("j1"), um.Body("j2", inertia=None)]),
    }
    outcome = {}
    for name, text in models.items():
        try:
            robot = load_robot(um.write(tmp_path / f"{name}.urdf", text))
            controller = RobustFEL(robot, dt=1e-3)
            simulate(robot, controller, CircleTrajectory(robot), 1.0)
            outcome[name] = "tracked"
        except RfelError as exc:
            outcome[name] = type(exc).__name__
    assert outcome == {
        "chain5": "tracked",
        "pendulum": "UnreachableTrajectory",
        "gripper": "tracked",
        "massless_leaf": "UncontrollableModel",
    }


def test_wrapped_model_with_singular_inertia_is_refused_by_the_controllers() -> None:
    """A Robot wrapped around a Pinocchio model whose last joint moves no mass (no audit ran)
    makes every controller raise UncontrollableModel naming that joint, not numpy's bare
    LinAlgError from the default gains."""
    import pinocchio as pin

    from rfel_pin import PD, Robot
    from rfel_pin.exceptions import UncontrollableModel

    model = pin.buildModelFromXML(um.arm("h", [um.Body("j1"), um.Body("j2", inertia=None)]))
    robot = Robot(model, ee_frame="j2_link")
    for kind in (RobustFEL, PD, ComputedTorque):
        with pytest.raises(UncontrollableModel, match="joints moving no mass: j2"):
            kind(robot, dt=1e-3)


# ------------------------------------------------------------------ 1-DOF arms: every entry point
ONE_JOINT_KINDS = ("revolute", "continuous", "prismatic")


def _one_joint_arm(tmp_path: Path, kind: str):  # noqa: ANN202
    """A pendulum about ``y`` (revolute or continuous, nq = 2) or a slider along ``x``."""
    axis, travel = ((1.0, 0.0, 0.0), 0.5) if kind == "prismatic" else ((0.0, 1.0, 0.0), 2.8)
    body = um.Body("swing", kind, axis, com=(0.0, 0.0, -0.4), lower=-travel, upper=travel)
    return _load(tmp_path, f"one_{kind}", um.arm(f"one_{kind}", [body]))


@pytest.mark.parametrize("kind", ONE_JOINT_KINDS)
def test_every_controller_steps_and_simulates_a_one_joint_arm(tmp_path: Path, kind: str) -> None:
    """On a 1-DOF arm each controller (learning ones with the friction and the rigid
    PinocchioBasis) builds, steps to a finite (1,) torque and tracks a joint sinusoid in
    every engine; the audit renders and the circle is refused with the reason. Before:
    FEL's basis.classic was Pinocchio's (10,) row and its step raised a bare numba
    TypingError (friction) or numpy ValueError (rigid)."""
    import importlib.util

    from rfel_pin import JointTrajectory, PinocchioBasis
    from rfel_pin.controllers import CONTROLLERS, make_controller
    from rfel_pin.simulation.plant import ENGINES

    robot = _one_joint_arm(tmp_path, kind)
    assert robot.nv == 1 and robot.nq == (2 if kind == "continuous" else 1)
    assert robot.name in str(robot.audit())
    with pytest.raises(UnreachableTrajectory, match="at least 2 joints"):
        CircleTrajectory(robot)
    traj = JointTrajectory.sinusoid(robot, amplitude=0.2, frequency=0.5)
    engines = [e for e in ENGINES if e != "mujoco" or importlib.util.find_spec("mujoco")]
    scenario = Scenario(duration=1.0, friction_v=0.05, parameter_error=0.1)
    for name, cls in CONTROLLERS.items():
        learning = name in ("fel", "adaptive_fel", "robust_fel")
        options = [{"basis": PinocchioBasis(robot, friction=f)} for f in (True, False)]
        for kwargs in options if learning else [{}]:
            controller = make_controller(name, robot, dt=1e-3, **kwargs)
            q_d, v_d, a_d = traj.sample(0.3)
            tau = controller.step(0.3, robot.neutral(), np.array([0.1]), q_d, v_d, a_d)
            assert tau.shape == (1,) and np.isfinite(tau).all(), name
            for engine in engines:
                controller = make_controller(name, robot, dt=1e-3, **kwargs)
                run = simulate(robot, controller, traj, scenario=scenario, engine=engine)
                assert run.status == "completed", (name, engine)
                assert np.abs(run.e[-200:]).max() < 0.05, (name, engine, kwargs)  # [rad or m]
        assert isinstance(controller, cls)


def test_the_command_line_on_a_one_joint_arm(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``rfel-pin inspect`` prints a pendulum's audit (exit 0); ``rfel-pin simulate`` and
    ``compare``, which track the default circle, exit 2 with the reason (nv = 1, a circle
    needs at least 2 joints) and no traceback."""
    from rfel_pin import cli

    path = um.write(tmp_path / "pendulum.urdf", um.pendulum())
    assert cli.main(["inspect", str(path)]) == 0
    out, err = capsys.readouterr()
    assert "swing" in out and "Traceback" not in out + err
    for command in (["simulate", "-q"], ["compare", "--no-plot"]):
        code = cli.main([command[0], str(path), "--duration", "0.1", *command[1:]])
        out, err = capsys.readouterr()
        assert code == 2, command
        assert "nv = 1" in err and "at least 2 joints" in err and "Traceback" not in out + err


def test_computed_torque_gains_are_not_cut_on_a_coupled_chain(tmp_path: Path) -> None:
    """Computed torque's feedback acts through M(q), so its sampled share is K_v dt whatever
    the coupling: its default K_v is min(60, 0.15 / dt) = 60 /s on the 12-joint chain, where
    the torque-level bandwidth kappa is lowered below 3 /s; with it computed torque tracks the
    chain on the nominal plant (0.007 mm measured; 57 mm with the cut gains)."""
    robot = _load(tmp_path, "chain12", um.continuous_chain(12))
    assert robot_scales(robot, 1e-3).kappa < 3.0
    ctrl = ComputedTorque(robot, dt=1e-3)
    np.testing.assert_allclose(ctrl.K_v, 60.0 * np.eye(12))
    np.testing.assert_allclose(ctrl.K_p, 900.0 * np.eye(12))
    result = simulate(robot, ctrl, CircleTrajectory(robot), 4.0, on_divergence="stop")
    assert result.status == "completed"
    assert result.metrics()["rms_cart_last"] < 0.1e-3


def test_twelve_joint_chain_meets_the_robustness_criterion(tmp_path: Path) -> None:
    """Issue 13's criterion under +-20 % parameters and friction: <= 1 mm and <= half of
    computed torque's in the same scenario (0.86 against 2.65 mm measured; 33.5 mm when the
    default K_D stayed diagonal, benchmarks/results/chain_robustness.md)."""
    robot = _load(tmp_path, "chain12", um.continuous_chain(12))
    rms = {}
    for ctrl in (RobustFEL(robot, dt=1e-3), ComputedTorque(robot, dt=1e-3)):
        result = simulate(
            robot, ctrl, CircleTrajectory(robot), 4.0, scenario=robustness_scenario(),
            on_divergence="stop",
        )  # fmt: skip
        rms[type(ctrl).__name__] = result.metrics()["rms_cart_last"]
    assert rms["RobustFEL"] <= 1e-3
    assert rms["RobustFEL"] <= rms["ComputedTorque"] / 2
