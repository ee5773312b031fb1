"""Divergence is judged on the robot's own scales, and its message names the likely cause.

A heavy arm (500 kg links, about 1e4 N m of gravity on its shoulder) tracks at rest and
in motion without being called diverged; a torque just inside or just beyond the bound of
the definition (100 times the joint's torque scale) passes or stops the run; the messages
name the signal, its bound and scale, and the cause: a velocity gain too high for the
sampled loop on a light joint, torque limits below the gravity torque, a non-finite
reference, a learned estimate that overflowed.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import rfel_pin
from rfel_pin import Robot
from rfel_pin.controllers import PD, ComputedTorque
from rfel_pin.exceptions import SimulationDiverged
from rfel_pin.simulation import Plant, Scenario, simulate
from rfel_pin.simulation.divergence import DivergenceLimits
from rfel_pin.trajectories import CircleTrajectory, JointTrajectory

DT = 1e-3


def heavy_arm_urdf(mass: float = 500.0, length: float = 1.0) -> str:
    """A 3-joint arm (yaw, pitch, pitch) of two ``length`` m links of ``mass`` kg, lying
    horizontal at ``q = 0``: shoulder gravity ``m g (l/2 + 3 l/2)``, 9810 N m at 500 kg."""

    def link(name: str, m: float, x: float) -> str:
        i_bar = m * length**2 / 12.0 + 1e-2 * m  # a bar along x, and a little about its axis
        return f"""
  <link name="{name}">
    <inertial>
      <origin xyz="{x} 0 0"/>
      <mass value="{m}"/>
      <inertia ixx="{1e-2 * m}" ixy="0" ixz="0" iyy="{i_bar}" iyz="0" izz="{i_bar}"/>
    </inertial>
  </link>"""

    def joint(name: str, parent: str, child: str, axis: str, x: float, effort: float) -> str:
        return f"""
  <joint name="{name}" type="revolute">
    <parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{x} 0 0"/><axis xyz="{axis}"/>
    <limit lower="-3" upper="3" effort="{effort}" velocity="2"/>
  </joint>"""

    return f"""<?xml version="1.0"?>
<robot name="heavy_arm">
  <link name="base"/>{link("turret", 0.2 * mass, 0.0)}{link("upper", mass, length / 2)}
  {link("fore", mass, length / 2)}<link name="tool"/>
  {joint("yaw", "base", "turret", "0 0 1", 0.0, 3e4)}
  {joint("shoulder", "turret", "upper", "0 1 0", 0.0, 3e4)}
  {joint("elbow", "upper", "fore", "0 1 0", length, 1e4)}
  <joint name="flange" type="fixed"><parent link="fore"/><child link="tool"/>
    <origin xyz="{length} 0 0"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def heavy(tmp_path_factory: pytest.TempPathFactory) -> Robot:
    path = tmp_path_factory.mktemp("heavy") / "heavy_arm.urdf"
    path.write_text(heavy_arm_urdf())
    return rfel_pin.load_robot(path)


def test_heavy_arm_is_not_called_diverged(heavy: Robot) -> None:
    """With 1e4 N m of gravity on its shoulder (beyond a fixed 1e4 N m bound at rest),
    computed torque and RobustFEL track a joint sinusoid for 0.3 s: completed, within 10 mrad
    (measured: computed torque 1.9, RobustFEL 7.1 with its model on the desired trajectory,
    2.7 with it on the measured state)."""
    q0 = np.zeros(heavy.nq)
    assert np.abs(heavy.gravity(q0)).max() > 9.8e3
    trajectory = JointTrajectory.sinusoid(heavy, 0.05, 0.5, q0=q0)
    for controller in (ComputedTorque(heavy, dt=DT), rfel_pin.controllers.RobustFEL(heavy, dt=DT)):
        result = simulate(heavy, controller, trajectory, 0.3)
        assert result.status == "completed"
        assert np.abs(result.e).max() < 1e-2


def test_the_bounds_are_the_documented_scales(
    heavy: Robot, cached_robot: Callable[[str], Robot]
) -> None:
    """torque bound = 100 max(effort, |g(q0)|, 10 M_ii), velocity bound = 100 max(velocity
    limit, sqrt(2 tau_scale / M_ii)), on the heavy arm, the two-link arm and the Panda."""
    for robot in (heavy, cached_robot("twolink"), cached_robot("panda")):
        q0 = robot.neutral()
        m = np.diag(robot.mass_matrix(q0))
        scale = np.max([robot.effort_limit, np.abs(robot.gravity(q0)), 10.0 * m], axis=0)
        speed = np.maximum(robot.velocity_limit, np.sqrt(2.0 * scale / m))
        limits = DivergenceLimits.of(robot, q0)
        np.testing.assert_allclose(limits.torque, 100.0 * scale, rtol=1e-12)
        np.testing.assert_allclose(limits.velocity, 100.0 * speed, rtol=1e-12)
    heavy_limits = DivergenceLimits.of(heavy, np.zeros(heavy.nq))
    assert heavy_limits.torque_source[1] == "effort limit"
    assert heavy_limits.torque[1] == pytest.approx(100.0 * 3e4)


def test_exceeded_names_the_first_entry_beyond_its_bound(
    cached_robot: Callable[[str], Robot],
) -> None:
    """``exceeded(v, tau)`` is the first entry of ``[v; tau]`` whose size is above its bound
    or that is not a number, as (quantity, joint), else None: at the bound passes, one ulp
    beyond it, a NaN or an infinity of either sign stops, and of two entries beyond their
    bounds the earlier one is named."""
    robot = cached_robot("panda")
    limits = DivergenceLimits.of(robot, robot.neutral())
    n = robot.nv
    bounds = np.concatenate((limits.velocity, limits.torque))

    def first_beyond(x: Any) -> tuple[str, int] | None:  # the definition, entry by entry
        for i in range(2 * n):
            if np.isnan(x[i]) or abs(x[i]) > bounds[i]:
                return ("v", i) if i < n else ("tau", i - n)
        return None

    assert limits.exceeded(np.zeros(n), np.zeros(n)) is None
    assert limits.exceeded(limits.velocity.copy(), -limits.torque) is None  # at the bounds
    for i in range(2 * n):
        beyond = np.nextafter(bounds[i], np.inf)
        for value in (beyond, -beyond, np.nan, np.inf, -np.inf, bounds[i]):
            x = np.zeros(2 * n)
            x[i] = value
            x[(i + 5) % (2 * n)] = 2.0 * bounds[(i + 5) % (2 * n)]  # a second one, before or after
            expected = first_beyond(x)
            assert limits.exceeded(x[:n].copy(), x[n:].copy()) == expected, (i, value)
    assert limits.exceeded(np.zeros(n), np.where(np.arange(n) == 3, np.nan, 0.0)) == ("tau", 3)


class Constant(PD):
    """A PD whose torque is replaced by a constant from step ``start`` on."""

    def __init__(self, robot: Robot, tau: Any, start: int = 0) -> None:
        super().__init__(robot, dt=DT)
        self.value, self.start, self.count = np.asarray(tau, dtype=float), start, 0

    def update(self, t: float, q: Any, v: Any, q_d: Any, v_d: Any, a_d: Any) -> Any:
        signals = super().update(t, q, v, q_d, v_d, a_d)
        self.count += 1
        return signals._replace(tau=self.value.copy()) if self.count > self.start else signals


@pytest.mark.parametrize("factor, status", [(0.999, "completed"), (1.001, "diverged")])
def test_a_torque_at_the_bound_passes_and_beyond_it_stops(
    heavy: Robot, factor: float, status: str
) -> None:
    """A shoulder torque of 0.999 x its bound passes, 1.001 x stops the run at that step."""
    q0 = np.zeros(heavy.nq)
    bound = DivergenceLimits.of(heavy, q0).torque
    tau = np.zeros(heavy.nv)
    tau[1] = factor * bound[1]
    trajectory = JointTrajectory.sinusoid(heavy, 0.0, 1.0, q0=q0)
    result = simulate(
        heavy,
        Constant(heavy, tau, start=3),
        trajectory,
        0.01,
        plant=Plant(heavy, torque_limit=None),
        q0=q0,
        on_divergence="stop",
    )
    assert result.status == status
    if status == "diverged":
        assert result.n_samples == 4
        message = result.meta["failure"]
        assert "torque tau on joint 1 ('shoulder')" in message
        assert "100 x the joint's scale 3e+04 N m, its effort limit" in message
        assert "Likely cause: the closed loop is unstable" in message


def test_a_light_joint_with_a_high_gain_is_named_as_the_cause(
    cached_robot: Callable[[str], Robot],
) -> None:
    """PD with K_v = 30 on the Panda: the message names a joint where K_v dt / M_jj > 2."""
    panda = cached_robot("panda")
    with pytest.raises(SimulationDiverged) as info:
        simulate(
            panda,
            PD(panda, dt=DT, K_v=30.0),
            CircleTrajectory(panda),
            1.0,
            scenario=Scenario(torque_limit=False),
        )
    message = str(info.value)
    assert "Likely cause: the velocity gain is too high for the control period on joint" in message
    j = int(message.split("control period on joint ")[1].split()[0])
    m_jj = panda.mass_matrix(CircleTrajectory(panda).sample(0.0).q_d)[j, j]
    assert 30.0 * DT / m_jj > 2.0
    assert f"({panda.joint_names[j]!r}): K dt / M_jj = {30.0 * DT / m_jj:.3g} > 2" in message


def test_torque_limits_below_gravity_are_named_as_the_cause(heavy: Robot) -> None:
    """When the limits cannot hold the arm at the start, the cause says so, with both torques."""
    q0 = np.zeros(heavy.nq)
    limits = DivergenceLimits.of(heavy, q0)
    cause = limits.likely_cause(
        heavy, PD(heavy, dt=DT), "v", 1, (q0, q0, q0), np.array([3e4, 5e3, 1e4])
    )
    assert "torque limit of joint 1 ('shoulder'), 5000 N m, is below its gravity torque" in cause
    assert "9810 N m" in cause


def test_a_non_finite_reference_is_named_as_the_cause(cached_robot: Callable[[str], Robot]) -> None:
    """A NaN desired velocity from 0.02 s on: the run stops there, blaming the trajectory."""
    robot = cached_robot("twolink")
    inner = CircleTrajectory.paper(robot)

    class Broken:
        period = inner.period

        def sample(self, t: float) -> Any:
            q_d, v_d, a_d = inner.sample(t)
            return q_d, v_d * (np.nan if t >= 0.02 else 1.0), a_d

    result = simulate(robot, PD(robot, dt=DT), Broken(), 0.1, on_divergence="stop")
    assert result.status == "diverged" and result.n_samples == 21
    assert "Likely cause: the trajectory gave a non-finite reference" in result.meta["failure"]


def test_an_overflowing_estimate_is_named_as_the_cause(
    cached_robot: Callable[[str], Robot],
) -> None:
    """An infinite theta_hat after the first step stops the run as an estimate divergence."""
    robot = cached_robot("twolink")

    class Overflow(rfel_pin.controllers.RobustFEL):
        def update(self, *args: Any) -> Any:
            signals = super().update(*args)
            self.theta_hat = np.full_like(self.theta_hat, np.inf)
            return signals

    with pytest.raises(SimulationDiverged) as info:
        simulate(robot, Overflow(robot, dt=DT), CircleTrajectory.paper(robot), 0.1)
    assert info.value.quantity == "estimate" and info.value.step == 0
    assert "Likely cause: the learning laws diverged" in str(info.value)
