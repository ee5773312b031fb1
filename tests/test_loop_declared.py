"""An undeclared loop is the conservative assumption; ``simulate`` declares its devices' loop.

A controller built without ``loop=`` sizes its default gains for ``Loop.assumed(dt)`` (two
periods of torque delay, a 50 Hz velocity filter's lag); ``declare_loop`` re-sizes them, before
the first step, exactly as building with ``loop=`` does; ``simulate`` declares the loop its
devices make (``Devices.loop``), so the exact-sensor scenarios run on the exact loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from rfel_pin import PD, ComputedTorque, Loop, Robot, RobustFEL
from rfel_pin.controllers import FEL, AdaptiveFEL, Controller, Signals
from rfel_pin.exceptions import InvalidInput
from rfel_pin.simulation import Scenario, paper_scenario, simulate
from rfel_pin.simulation.sensing import sensing_devices
from rfel_pin.trajectories import CircleTrajectory

DT = 1e-3
CONTROLLERS = (PD, ComputedTorque, FEL, AdaptiveFEL, RobustFEL)


def _gains(ctrl: Controller) -> dict[str, object]:
    return {k: v for k, v in ctrl.gains().items() if k not in ("loop", "parts")}


def _same(a: dict[str, object], b: dict[str, object]) -> bool:
    return a.keys() == b.keys() and all(
        np.array_equal(a[k], b[k]) if isinstance(a[k], np.ndarray) else a[k] == b[k] for k in a
    )


def test_the_undeclared_loop_is_two_periods_of_torque_delay_and_a_50_hz_filter(
    cached_robot: Callable[[str], Robot],
) -> None:
    """Without ``loop=`` the loop is 2 dt of torque delay and 1 / (2 pi 50 Hz) of lag, not
    declared; the gains are those of a controller built with that loop."""
    robot = cached_robot("panda")
    for cls in CONTROLLERS:
        ctrl = cls(robot, dt=DT)
        assert not ctrl.loop_declared
        assert ctrl.loop.torque_delay == pytest.approx(2 * DT)
        assert ctrl.loop.velocity_lag == pytest.approx(1 / (2 * math.pi * 50.0))
        assert ctrl.loop.measurement_delay == 0.0
        built = cls(robot, dt=DT, loop=ctrl.loop)
        assert built.loop_declared
        assert _same(_gains(ctrl), _gains(built)), cls.__name__


@pytest.mark.parametrize("cls", CONTROLLERS, ids=lambda c: c.__name__)
def test_declare_loop_is_building_with_that_loop(
    cached_robot: Callable[[str], Robot], cls: type
) -> None:
    """``declare_loop(L)`` gives the gains of ``cls(robot, dt, loop=L)`` and then the same
    torques step by step; the exact loop's gains differ from the assumed one's somewhere."""
    robot = cached_robot("panda")
    loop = Loop.exact()
    ctrl, built = cls(robot, dt=DT), cls(robot, dt=DT, loop=loop)
    assumed = _gains(ctrl)
    ctrl.declare_loop(loop)
    assert ctrl.loop_declared and ctrl.loop == loop
    assert _same(_gains(ctrl), _gains(built))
    if cls is not FEL:  # FEL's K_p, K_v and rate are fixed numbers
        assert not _same(assumed, _gains(built)) or cls is ComputedTorque
    traj = CircleTrajectory(robot)
    q = traj.q_start + 0.01
    v = np.full(robot.nv, 0.02)
    for k in range(5):
        q_d, v_d, a_d = traj.sample(k * DT)
        np.testing.assert_array_equal(
            ctrl.step(k * DT, q, v, q_d, v_d, a_d), built.step(k * DT, q, v, q_d, v_d, a_d)
        )


def test_declare_loop_keeps_the_gains_assigned_since_construction(
    cached_robot: Callable[[str], Robot],
) -> None:
    """A gain assigned after construction survives ``declare_loop``; the others are re-sized."""
    robot = cached_robot("panda")
    ctrl = RobustFEL(robot, dt=DT)
    ctrl.alpha = 3.0
    ctrl.Lambda = 12.0
    ctrl.declare_loop(Loop.exact())
    built = RobustFEL(robot, dt=DT, loop=Loop.exact())
    assert ctrl.alpha == 3.0 and np.allclose(ctrl.Lambda, 12.0 * np.eye(robot.nv))
    np.testing.assert_array_equal(ctrl.K_D, built.K_D)
    np.testing.assert_array_equal(ctrl.Gamma, built.Gamma)


def test_declare_loop_refuses_a_declared_or_running_controller(
    cached_robot: Callable[[str], Robot],
) -> None:
    """A declared loop is fixed (the same one again is a no-op); a controller that stepped
    keeps its loop until reset(); a non-Loop is a typed error."""
    robot = cached_robot("twolink")
    declared = RobustFEL(robot, dt=DT, loop=Loop.exact())
    declared.declare_loop(Loop.exact())  # no-op
    with pytest.raises(InvalidInput, match="declared loop is fixed"):
        declared.declare_loop(Loop(torque_delay=DT))
    ran = RobustFEL(robot, dt=DT)
    z = np.zeros(robot.nv)
    ran.step(0.0, z, z, z, z, z)
    with pytest.raises(InvalidInput, match="has run 1 steps"):
        ran.declare_loop(Loop.exact())
    ran.reset()
    ran.declare_loop(Loop.exact())
    assert ran.loop_declared
    with pytest.raises(InvalidInput, match="must be an rfel_pin.Loop"):
        RobustFEL(robot, dt=DT).declare_loop(0.002)  # type: ignore[arg-type]


def test_simulate_declares_the_devices_loop(cached_robot: Callable[[str], Robot]) -> None:
    """An undeclared controller run by ``simulate`` gets the loop its devices make: the paper
    scenario's exact loop (then every recorded torque equals that of a controller built with
    ``loop=Loop.exact()``), a sensing preset's delayed loop; a declared one keeps its own."""
    robot = cached_robot("twolink")
    traj = CircleTrajectory.paper(robot)
    ctrl = RobustFEL(robot, dt=DT)
    res = simulate(robot, ctrl, traj, 0.5, scenario=paper_scenario())
    assert ctrl.loop_declared and ctrl.loop == Loop.exact()
    assert res.meta["loop"] == repr(Loop.exact())
    exact = simulate(
        robot, RobustFEL(robot, dt=DT, loop=Loop.exact()), traj, 0.5, scenario=paper_scenario()
    )
    np.testing.assert_array_equal(res.tau, exact.tau)
    preset = Scenario(sensing="encoder16")
    devices_loop = sensing_devices("encoder16", robot, DT, 0).loop(DT)
    assert not devices_loop.is_exact()
    pd = PD(robot, dt=DT)
    simulate(robot, pd, traj, 0.05, scenario=preset)
    assert pd.loop == devices_loop
    mine = Loop(torque_delay=3 * DT)
    kept = PD(robot, dt=DT, loop=mine)
    simulate(robot, kept, traj, 0.05, scenario=preset)
    assert kept.loop == mine


def test_a_constructor_without_loop_gets_the_loop_recorded(
    cached_robot: Callable[[str], Robot],
) -> None:
    """A user's controller whose ``__init__`` takes no ``loop=`` runs in ``simulate``: the
    devices' loop is recorded, nothing is rebuilt."""
    robot = cached_robot("twolink")

    class Hold(Controller):
        def __init__(self, robot: Robot, *, dt: float) -> None:
            super().__init__(robot, dt=dt)
            self._finish_init()

        def update(self, t, q, v, q_d, v_d, a_d):  # type: ignore[no-untyped-def]
            z = self._zeros
            return Signals(t, np.zeros(robot.nv), z, z, z, z, z, z)

    ctrl = Hold(robot, dt=DT)
    simulate(robot, ctrl, CircleTrajectory.paper(robot), 0.01)
    assert ctrl.loop_declared and ctrl.loop == Loop.exact()


def test_pd_is_fitted_to_the_start_pose_on_a_loop_too_slow_for_its_diagonal(
    cached_robot: Callable[[str], Robot],
) -> None:
    """On the Panda in a loop whose damping limit the diagonal default cannot fit without
    starving the heavy joints, PD's default takes the inertia's shape at the first step:
    ``K_v = kappa M(q0)``, ``K_p = (kappa / 4) K_v`` (the rates of ``M(q0)^-1 K_v`` by
    numpy), each mode critically damped at ``kappa / 2``; given gains are kept, and
    ``reset()`` restores the unfitted default unless a gain was assigned since."""
    robot = cached_robot("panda")
    loop = Loop(torque_delay=2 * DT, velocity_lag=1 / (2 * math.pi * 50.0))
    ctrl = PD(robot, dt=DT, loop=loop)
    assert ctrl.scales.coupled
    unfitted = ctrl.K_v.copy()
    q0 = CircleTrajectory(robot).q_start
    z = np.zeros(robot.nv)
    ctrl.step(0.0, q0, z, q0, z, z)
    m0 = robot.mass_matrix(q0)
    kappa = ctrl.scales.bandwidth
    np.testing.assert_allclose(ctrl.K_v, kappa * m0, rtol=1e-10)
    np.testing.assert_allclose(ctrl.K_p, 0.25 * kappa**2 * m0, rtol=1e-10)
    rates = np.linalg.eigvals(np.linalg.solve(m0, ctrl.K_v)).real
    np.testing.assert_allclose(rates, kappa, rtol=1e-8)
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.K_v, unfitted)
    ctrl.step(0.0, q0, z, q0, z, z)  # fitted again; a gain assigned then survives reset()
    ctrl.K_v = 2.0 * unfitted
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.K_v, 2.0 * unfitted)
    given = PD(robot, dt=DT, loop=loop, K_v=unfitted)
    given.step(0.0, q0, z, q0, z, z)
    np.testing.assert_array_equal(given.K_v, unfitted)


def test_a_refused_simulate_leaves_the_controller_undeclared(
    cached_robot: Callable[[str], Robot],
) -> None:
    """``simulate`` declares the loop only once every argument passed its checks: a refused
    run (a bad ``q0``) leaves the controller as it was built."""
    robot = cached_robot("twolink")
    ctrl = RobustFEL(robot, dt=DT)
    with pytest.raises(InvalidInput):
        simulate(robot, ctrl, CircleTrajectory.paper(robot), 0.01, q0=[0.0, math.nan, 1.0])
    assert not ctrl.loop_declared and ctrl.loop == Loop.assumed(DT)
