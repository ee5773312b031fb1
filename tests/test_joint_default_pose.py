"""The centre of the default joint sinusoid (``JointTrajectory.sinusoid(robot)``,
``rfel-pin simulate ARM --trajectory joint``): a posture where the arm has no almost
inertia-free mode, so that every registered arm's default joint motion is tracked well.

At the middle of its limits the Kinova Jaco 2 stands straight up with joints 1, 4 and 6 on
one vertical axis (the old centre): RobustFEL tracked the default sinusoid there at 5.7 mrad
after 4 s (91.6 mrad for computed torque), the xArm 7 at 5.2 mrad and the Panda at 2.0 mrad
(benchmarks/joint_default.py).  The oracles here are written in the test: the joint axes
from forward kinematics, and the inertia score from ``M(q)`` at seeded random postures.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest

from rfel_pin import InvalidInput, JointTrajectory, list_robots
from rfel_pin.comparison import default_trajectory, run_controller
from rfel_pin.controllers import make_controller
from rfel_pin.robot import Robot
from rfel_pin.simulation.scenario import default_scenario
from rfel_pin.trajectories._kinematics import middle_configuration

#: The Kinova's old centre, the middle of its limits: continuous joints 1, 4, 6 at 0
#: (cos, sin) = (1, 0); joints 2, 3, 5 at the middle of [0.82, 5.46], [0.33, 5.95],
#: [0.52, 5.76] rad, i.e. pi.
KINOVA_MIDDLE = np.array([1.0, 0.0, math.pi, math.pi, 1.0, 0.0, math.pi, 1.0, 0.0])

#: Last-period joint RMS [rad] RobustFEL must reach on the default sinusoid after 4 s.
TRACKED = 1.5e-3


def joint_axes(robot: Robot, q: np.ndarray) -> np.ndarray:
    """World direction of each joint's axis (the URDF's joints turn about their local z)."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    return np.array([data.oMi[j].rotation[:, 2] for j in range(1, robot.model.njoints)])


def lightest_mode(robot: Robot, q: np.ndarray) -> float:
    """``lambda_min(D^-1/2 M(q) D^-1/2)``, ``D`` the median of ``diag M`` over 32 seeded
    random postures within the limits: how much lighter than usual the arm is at ``q`` in
    its lightest combination of joints (1: as heavy as usual, uncoupled)."""
    rng = np.random.default_rng(7)
    typical = np.median(
        [np.diag(robot.mass_matrix(robot.random_configuration(rng))) for _ in range(32)], axis=0
    )
    scale = 1.0 / np.sqrt(typical)
    return float(np.linalg.eigvalsh(scale[:, None] * robot.mass_matrix(q) * scale[None, :])[0])


@pytest.fixture
def kinova(cached_robot: Callable[[str], Robot]) -> Robot:
    return cached_robot("kinova")


def test_kinova_default_centre_is_not_the_straight_up_middle(kinova: Robot) -> None:
    """The middle of the limits lines up joints 1, 4 and 6 (an almost inertia-free mode, 50
    times lighter than at the default centre); the default centre does not, and ``q0=``
    still gives the old centre."""
    axes = joint_axes(kinova, KINOVA_MIDDLE)
    assert abs(axes[0] @ axes[3]) > 0.999 and abs(axes[0] @ axes[5]) > 0.999
    centre = JointTrajectory.sinusoid(kinova).sample(0.0).q_d
    axes = joint_axes(kinova, centre)
    assert min(abs(axes[0] @ axes[3]), abs(axes[3] @ axes[5])) < 0.9
    assert lightest_mode(kinova, centre) > 10.0 * lightest_mode(kinova, KINOVA_MIDDLE)
    old = JointTrajectory.sinusoid(kinova, q0=KINOVA_MIDDLE)
    np.testing.assert_array_equal(old.sample(0.0).q_d, KINOVA_MIDDLE)


def test_the_default_centre_does_not_depend_on_the_swing_unless_it_is_too_wide(
    kinova: Robot,
) -> None:
    """A smaller swing or another frequency keeps the default centre; a swing of 2 rad, too
    wide about it, is centred at the middle of the limits, where it fits (joint 2 moves over
    pi +- 2 inside [0.82, 5.46]); 2.4 rad fits nowhere and is refused, naming joint 2."""
    centre = JointTrajectory.sinusoid(kinova).sample(0.0).q_d
    for kwargs in ({"amplitude": 0.05}, {"frequency": 0.2}):
        np.testing.assert_array_equal(
            JointTrajectory.sinusoid(kinova, **kwargs).sample(0.0).q_d, centre
        )
    wide = JointTrajectory.sinusoid(kinova, amplitude=2.0).sample(0.0).q_d
    np.testing.assert_allclose(wide, KINOVA_MIDDLE, atol=1e-15)
    with pytest.raises(InvalidInput, match="joint_2"):
        JointTrajectory.sinusoid(kinova, amplitude=2.4)


@pytest.mark.parametrize("name", list_robots())
def test_default_joint_motion_stays_inside_the_limits(
    name: str, cached_robot: Callable[[str], Robot]
) -> None:
    """Over a period every bounded joint stays inside its limits, and the motion is the
    documented swing ``q_d(t) (-) q_d(0) = A sin(pi t)`` with ``|A| <= 0.2`` rad."""
    robot = cached_robot(name)
    traj = default_trajectory(robot, "joint")
    ts = np.linspace(0.0, 2.0, 81)
    q_d = traj.sample_many(ts).q_d
    # every entry of q, the (cos, sin) pairs of continuous joints within their +-1.01 too
    assert (q_d >= robot.lower_limit).all() and (q_d <= robot.upper_limit).all()
    swing = np.array([pin.difference(robot.model, q_d[0], q) for q in q_d])
    amplitude = swing[20]  # t = 0.5 s, sin(pi t) = 1
    assert np.abs(amplitude).max() <= 0.2 + 1e-12
    np.testing.assert_allclose(swing, np.sin(math.pi * ts)[:, None] * amplitude, atol=1e-9)


@pytest.mark.parametrize("name", list_robots())
def test_default_joint_sinusoid_is_tracked_by_robust_fel(
    name: str, cached_robot: Callable[[str], Robot]
) -> None:
    """Under the arm's default scenario (friction), RobustFEL with its default gains tracks
    the default joint sinusoid to under 1.5 mrad RMS over the last period of a 4 s run."""
    robot = cached_robot(name)
    scenario = default_scenario(robot)
    traj = default_trajectory(robot, "joint")
    controller = make_controller("robust_fel", robot, dt=scenario.dt)
    result = run_controller(robot, controller, scenario, trajectory=traj, duration=4.0)
    assert result.status == "completed"
    assert result.metrics()["rms_joint_last"] < TRACKED


def test_kinova_robust_fel_beats_computed_torque_on_the_default_sinusoid(kinova: Robot) -> None:
    """On the Kinova RobustFEL learns the friction computed torque does not model."""
    scenario = default_scenario(kinova)
    traj = default_trajectory(kinova, "joint")
    rms = {}
    for name in ("robust_fel", "computed_torque"):
        controller = make_controller(name, kinova, dt=scenario.dt)
        result = run_controller(kinova, controller, scenario, trajectory=traj, duration=4.0)
        rms[name] = result.metrics()["rms_joint_last"]
    assert rms["robust_fel"] < TRACKED < rms["computed_torque"]


def test_the_kinova_rows_of_the_joint_default_table_are_a_fresh_run(kinova: Robot) -> None:
    """benchmarks/results/joint_default.md (``python benchmarks/joint_default.py``): a fresh
    10 s run of the Kinova's default joint sinusoid gives the table's RobustFEL and computed
    torque cells, before (about the middle of the limits) and after (the default centre)."""
    import re
    from pathlib import Path

    table = (Path(__file__).parents[1] / "benchmarks/results/joint_default.md").read_text()
    middle = JointTrajectory.sinusoid(kinova, q0=middle_configuration(kinova.model))
    for label, name in (("RobustFEL", "robust_fel"), ("ComputedTorque", "computed_torque")):
        row = re.search(rf"^\| kinova \| {label} \| ([0-9.]+) \| ([0-9.]+) \|$", table, re.M)
        assert row is not None, label
        after = JointTrajectory.sinusoid(kinova)
        for cell, trajectory in zip(row.groups(), (middle, after), strict=True):
            scenario = default_scenario(kinova)
            ctrl = make_controller(name, kinova, dt=scenario.dt)
            result = run_controller(kinova, ctrl, scenario, trajectory=trajectory, duration=10.0)
            assert f"{1e3 * result.metrics()['rms_joint_last']:.3f}" == cell, (label, cell)
