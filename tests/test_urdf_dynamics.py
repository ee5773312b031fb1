"""A URDF's declared joint damping and friction are part of the plant, the same on both engines.

``Scenario.urdf_dynamics`` (default on) adds ``<dynamics damping friction>`` to the plant's
viscous and Coulomb coefficients; the Pinocchio plant integrates them, the MuJoCo plant
holds them as the joint ``damping`` and ``frictionloss`` that MuJoCo's own URDF parser reads
(the oracle here: the same file compiled by MuJoCo alone).  Off, both engines leave them out.
On the iiwa of pybullet_data (0.5 N m s/rad on every joint) the joint sinusoid with that
damping in the plant tracks, with the controller's friction estimates started at the URDF's
(``theta0="urdf"``), within 2x of the undamped arm, on both engines.  The Pinocchio plant's
smoothed Coulomb friction has per-joint widths floored at one control period's time constant
(``coulomb_widths``), so the xArm 7's 1 N m on its light wrist does not make the ODE stiff.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import rfel_pin
from rfel_pin import Robot
from rfel_pin.cli import commands
from rfel_pin.cli.common import scenario_from_args
from rfel_pin.controllers import RobustFEL
from rfel_pin.friction import COULOMB_SMOOTHING, joint_inertias
from rfel_pin.simulation import Plant, Scenario, robustness_scenario, simulate
from rfel_pin.simulation.scenario import default_scenario, paper_scenario
from rfel_pin.trajectories import CircleTrajectory, JointTrajectory

DATA = Path(__file__).parent / "data"

mujoco = pytest.importorskip("mujoco")


def test_the_default_plant_has_the_urdf_damping_and_friction_on_both_engines(
    cached_robot: Callable[[str], Robot],
) -> None:
    """Scenario() adds the URDF's damping and friction: the Pinocchio plant's F_v and F_c and
    the MuJoCo plant's joint damping and frictionloss equal what MuJoCo's parser reads from
    the file; with a scenario friction they add to it; urdf_dynamics=False leaves them out."""
    robot = cached_robot("friction_joints.urdf")
    raw = mujoco.MjModel.from_xml_path(str(DATA / "friction_joints.urdf"))  # MuJoCo alone
    names = [raw.joint(i).name for i in range(raw.njnt)]
    order = [raw.jnt_dofadr[names.index(name)] for name in robot.joint_names]
    damping, friction = raw.dof_damping[order], raw.dof_frictionloss[order]
    assert damping.all() and friction.all()
    assert Scenario().urdf_dynamics
    for engine in ("pinocchio", "mujoco"):
        plant = Scenario().plant(robot, engine=engine)
        np.testing.assert_allclose(plant.friction_v, damping, rtol=1e-12)
        np.testing.assert_allclose(plant.friction_c, friction, rtol=1e-12)
        extra = Scenario(friction_v=0.2, friction_c=0.1).plant(robot, engine=engine)
        np.testing.assert_allclose(extra.friction_v, damping + 0.2, rtol=1e-12)
        np.testing.assert_allclose(extra.friction_c, friction + 0.1, rtol=1e-12)
        off = Scenario(urdf_dynamics=False).plant(robot, engine=engine)
        assert not off.friction_v.any() and not off.friction_c.any()
    mj = Scenario().plant(robot, engine="mujoco").mj_model  # type: ignore[attr-defined]
    np.testing.assert_allclose(mj.dof_damping[order], damping, rtol=1e-12)
    np.testing.assert_allclose(mj.dof_frictionloss[order], friction, rtol=1e-12)
    relative = robustness_scenario()
    scaled = relative.with_(urdf_dynamics=False).plant(robot).friction_v  # type: ignore[attr-defined]
    np.testing.assert_allclose(relative.plant(robot).friction_v, scaled + damping, rtol=1e-12)  # type: ignore[attr-defined]


@pytest.mark.parametrize("command", ["simulate", "compare", "sweep"])
def test_the_cli_switch_turns_the_urdf_dynamics_off(
    cached_robot: Callable[[str], Robot], command: str
) -> None:
    """``--no-urdf-dynamics`` gives a scenario without them (named so); the default has them."""
    robot = cached_robot("friction_joints.urdf")
    parser = commands.build_parser()
    path = str(DATA / "friction_joints.urdf")
    on = scenario_from_args(parser.parse_args([command, path]), robot)
    off = scenario_from_args(parser.parse_args([command, path, "--no-urdf-dynamics"]), robot)
    assert on.urdf_dynamics and not off.urdf_dynamics
    assert "without the URDF's damping and friction" in off.name
    assert off == on.with_(urdf_dynamics=False, name=off.name)
    assert off.plant(robot).friction_v.sum() < on.plant(robot).friction_v.sum()  # type: ignore[attr-defined]


@pytest.fixture(scope="module")
def iiwa() -> Robot:
    pybullet_data = pytest.importorskip("pybullet_data")
    path = Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf"
    with pytest.warns(UserWarning):  # its base link is massless with a non-zero inertia
        return rfel_pin.load_robot(path)


def _last_period_error(robot: Robot, engine: str, damped: bool, theta0: str) -> float:
    """RMS joint error [rad] over the second period of the joint sinusoid under RobustFEL."""
    trajectory = JointTrajectory.sinusoid(robot)
    assert trajectory.period is not None
    result = simulate(
        robot,
        RobustFEL(robot, dt=1e-3, theta0=theta0),
        trajectory,
        2 * trajectory.period,
        scenario=Scenario(urdf_dynamics=damped, engine=engine),
    )
    assert result.status == "completed"
    return result.metrics(last=trajectory.period)["rms_joint_last"]


@pytest.mark.parametrize("engine", ["pinocchio", "mujoco"])
def test_the_iiwa_with_its_damping_tracks_within_twice_the_undamped_arm(
    iiwa: Robot, engine: str
) -> None:
    """With the URDF's 0.5 N m s/rad in the plant and theta0="urdf", the iiwa's joint
    sinusoid tracks over its second period within 2x of the undamped plant (its friction
    estimates at zero, theta0="nominal"); with the damping in the plant but the estimates at
    zero it does not (the damping is there and matters)."""
    assert np.allclose(iiwa.urdf_damping, 0.5)
    undamped = _last_period_error(iiwa, engine, False, "nominal")
    damped = _last_period_error(iiwa, engine, True, "urdf")
    unmodelled = _last_period_error(iiwa, engine, True, "nominal")
    assert damped <= 2.0 * undamped, (damped, undamped)
    assert unmodelled > 2.0 * undamped, (unmodelled, undamped)


def test_the_coulomb_widths_hold_each_joints_friction_time_constant_at_one_period(
    cached_robot: Callable[[str], Robot],
) -> None:
    """On the xArm 7 (1 N m of URDF friction on a 1.4e-4 kg m^2 wrist) the default plant's
    widths are max(v_eps, F_c,i dt / m_i): no joint's smoothed Coulomb loop relaxes faster than
    1 / dt, the wrist's width is hundreds of times v_eps, and the RK4 substeps at the circle's
    start fall from 747 to what the viscous damping needs (under 30).  MuJoCo's frictionloss
    keeps the whole F_c (no width there).  Where F_c is small for the joint (the paper's
    two-link arm), or without a period (a Plant built directly), the width stays v_eps."""
    robot = cached_robot("xarm7")
    scenario = default_scenario(robot)
    plant = scenario.plant(robot)
    assert isinstance(plant, Plant)
    m = 1.0 / np.median(  # the effective inertias, from scratch
        [np.diag(np.linalg.inv(robot.mass_matrix(q))) for q in _samples(robot)], axis=0
    )
    np.testing.assert_allclose(joint_inertias(robot), m, rtol=1e-12)
    expected = np.maximum(COULOMB_SMOOTHING, plant.friction_c * scenario.dt / m)
    np.testing.assert_allclose(plant.v_eps, expected, rtol=1e-12)
    rate = plant.friction_c / (plant.v_eps * m)
    assert (rate <= (1.0 + 1e-9) / scenario.dt).all(), rate
    assert plant.v_eps[-1] > 300 * COULOMB_SMOOTHING
    q0 = CircleTrajectory(robot).q_start
    assert plant.auto_substeps(q0, scenario.dt) < 30
    old = Plant(plant.robot, friction_v=plant.friction_v, friction_c=plant.friction_c)
    assert np.all(old.v_eps == COULOMB_SMOOTHING) and old.auto_substeps(q0, scenario.dt) > 700
    mj = scenario.plant(robot, engine="mujoco")
    np.testing.assert_allclose(mj.mj_model.dof_frictionloss, plant.friction_c, rtol=1e-12)  # type: ignore[attr-defined]
    twolink = cached_robot("twolink")
    assert np.all(paper_scenario().plant(twolink).v_eps == COULOMB_SMOOTHING)  # type: ignore[attr-defined]


def _samples(robot: Robot) -> list[np.ndarray]:
    """The neutral configuration and the eight seeded random ones of robot_scales."""
    rng = np.random.default_rng(0)
    return [robot.neutral()] + [robot.random_configuration(rng) for _ in range(8)]


def test_the_learned_coulomb_columns_have_the_plants_widths(
    cached_robot: Callable[[str], Robot],
) -> None:
    """RobustFEL's default basis smooths its Coulomb columns over the widths the plant gives
    the URDF's friction at the controller's dt: on the xArm 7 with the URDF's dynamics alone in
    the plant, the friction columns at the URDF's [F_v; F_c] are the plant's f(w) on every
    joint; on the two-link arm (no URDF friction) the width stays v_eps."""
    robot = cached_robot("xarm7")
    controller = RobustFEL(robot, dt=1e-3, theta0="urdf")
    plant = Scenario(dt=1e-3).plant(robot)
    assert isinstance(plant, Plant)
    basis = controller.basis
    np.testing.assert_allclose(basis.v_eps, plant.v_eps, rtol=1e-12)  # type: ignore[attr-defined]
    w = np.linspace(-2.0, 2.0, robot.nv)
    columns = basis.slotine_li(robot.neutral(), w, w, np.zeros(robot.nv))[:, -2 * robot.nv :]
    theta = np.concatenate([robot.urdf_damping, robot.urdf_friction])
    np.testing.assert_allclose(columns @ theta, plant.friction(w), rtol=1e-12, atol=1e-12)
    twolink = cached_robot("twolink")
    assert np.all(RobustFEL(twolink, dt=1e-3).basis.v_eps == COULOMB_SMOOTHING)  # type: ignore[attr-defined]
