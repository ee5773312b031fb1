"""The simulation loop records what a loop of public calls computes.

``simulate()`` samples the trajectory by chunks and calls the controller's public
``compute``; :func:`plain_run` here is the loop written with the public calls only
(``Trajectory.sample``, ``Controller.step``, ``Plant.saturate``, ``Plant.advance``,
Pinocchio's forward kinematics) and the divergence bound written from its definition
(docs: ``rfel_pin.simulation.divergence``), and the two must agree sample by sample.  The
trajectory is wrapped so that its chunked sampling is its per-step sampling stacked (the
base class's ``sample_many``): both loops then see the same references and any difference
is the loop's.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from rfel_pin import Loop, Robot
from rfel_pin.controllers import PD, RobustFEL
from rfel_pin.exceptions import SimulationDiverged
from rfel_pin.simulation import Plant, Scenario, paper_scenario, robustness_scenario, simulate
from rfel_pin.simulation.result import SERIES
from rfel_pin.trajectories import CircleTrajectory, Trajectory, TrajectorySample

DT = 1e-3
TOL = 1e-12


class PerStep(Trajectory):
    """``inner`` with the base class's ``sample_many``: :meth:`sample` stacked."""

    def __init__(self, inner: CircleTrajectory) -> None:
        super().__init__(inner.robot, inner.period)
        self.inner = inner

    def sample(self, t: float) -> TrajectorySample:
        return self.inner.sample(t)

    def cartesian(self, t: float) -> Any:
        return self.inner.cartesian(t)


def bounds(robot: Robot, q0: Any) -> tuple[np.ndarray, np.ndarray]:
    """The divergence bounds on ``|tau|`` [N m] and ``|v|`` [rad/s], from their definition:
    100 times ``max(effort limit, |g(q0)|, 10 M_ii(q0))`` and 100 times ``max(velocity
    limit, sqrt(2 tau_scale / M_ii))``."""
    m = np.diag(robot.mass_matrix(q0))
    tau = np.max([robot.effort_limit, np.abs(robot.gravity(q0)), 10.0 * m], axis=0)
    v = np.maximum(robot.velocity_limit, np.sqrt(2.0 * tau / m))
    return 100.0 * tau, 100.0 * v


def plain_run(
    robot: Robot,
    controller: Any,
    trajectory: Trajectory,
    duration: float,
    plant: Plant,
    *,
    record_every: int = 1,
    q0: Any = None,
) -> tuple[dict[str, np.ndarray], tuple[int, str, int] | None]:
    """The samples of a run, and ``(step, quantity, joint)`` of its divergence (or ``None``)."""
    n_steps = int(round(duration / DT))
    q = np.array(trajectory.sample(0.0).q_d) if q0 is None else np.array(q0, dtype=float)
    v = np.zeros(robot.nv)
    substeps = plant.auto_substeps(q, DT)
    tau_bound, v_bound = bounds(robot, q)
    model, data = robot.model, robot.model.createData()
    samples: dict[str, list[Any]] = {name: [] for name in SERIES}
    failure = None
    for k in range(n_steps + 1):
        t = k * DT
        q_d, v_d, a_d = trajectory.sample(t)
        tau, saturated = plant.saturate(controller.step(t, q, v, q_d, v_d, a_d))
        controller.report_saturation(saturated)
        if k % record_every == 0:
            pin.forwardKinematics(model, data, q)
            x = pin.updateFramePlacement(model, data, robot.ee_frame_id).translation.copy()
            theta = controller.last.theta_hat  # the step's weights, before any relaxation
            signals = {
                "t": t,
                "q": q,
                "v": v,
                "q_d": q_d,
                "v_d": v_d,
                "e": controller.e,
                "x": x,
                "x_d": trajectory.cartesian(t),
                "tau": tau,
                "tau_pd": controller.tau_pd,
                "tau_nn": controller.tau_nn,
                "tau_r": controller.tau_r,
                "s": controller.s,
                "rho_hat": controller.rho_hat,
                "Phi": getattr(controller, "Phi_eff", controller.Phi),
                "weight_norm": float(np.linalg.norm(theta)) if theta.size else 0.0,
                "lyapunov": np.nan,
            }
            for name, value in signals.items():
                samples[name].append(np.array(value, dtype=float))
        for name, arr, bound in (("v", v, v_bound), ("tau", tau, tau_bound)):
            bad = ~np.isfinite(arr) | (np.abs(arr) > bound)
            if bad.any():
                failure = (k, name, int(np.argmax(bad)))
                break
        if failure is not None or k == n_steps:
            break
        q, v = plant.advance(q, v, tau, t, DT, substeps)
    return {name: np.array(values) for name, values in samples.items()}, failure


def assert_same_samples(result: Any, plain: dict[str, np.ndarray]) -> None:
    for name in SERIES:
        got, want = getattr(result, name), plain[name]
        assert got.shape == want.shape and got.dtype == np.float64, name
        np.testing.assert_allclose(got, want, rtol=TOL, atol=TOL, err_msg=name)


def scenario_case(
    cached_robot: Callable[[str], Robot], case: str
) -> tuple[Robot, Trajectory, Plant, float, Any]:
    """Robot, trajectory, plant, duration and start of one of the compared runs."""
    if case == "twolink":
        robot = cached_robot("twolink")
        return (
            robot,
            PerStep(CircleTrajectory.paper(robot)),
            paper_scenario().plant(robot, 0),
            1.0,
            None,
        )
    if case == "panda":
        robot = cached_robot("panda")
        plant = robustness_scenario().plant(robot, 0)
        return robot, PerStep(CircleTrajectory(robot)), plant, 0.4, None
    if case == "twolink-saturated":  # started 0.5 rad off with 35 N m limits
        robot = cached_robot("twolink")
        trajectory = PerStep(CircleTrajectory.paper(robot))
        q0 = trajectory.sample(0.0).q_d + 0.5
        return robot, trajectory, Plant(robot, torque_limit=35.0), 1.0, q0
    robot = cached_robot("panda")  # limits below the peaks of the circle's torques
    plant = Plant(robot, torque_limit=PANDA_LIMITS)
    return robot, PerStep(CircleTrajectory(robot)), plant, 0.4, None


#: Torque limits [N m] that RobustFEL on the Panda's default circle reaches on every joint but the
#: sixth (its first 0.4 s).
PANDA_LIMITS = [10.0, 8.5, 17.0, 17.0, 2.8, 1.5, 0.19]


@pytest.mark.parametrize("record_every", [1, 5])
@pytest.mark.parametrize("case", ["twolink", "panda", "twolink-saturated", "panda-saturated"])
def test_simulate_records_what_the_plain_loop_computes(
    cached_robot: Callable[[str], Robot],
    case: str,
    record_every: int,
) -> None:
    """simulate() equals the plain loop sample by sample to 1e-12 (RobustFEL, every k-th step)."""
    robot, trajectory, plant, duration, q0 = scenario_case(cached_robot, case)
    plain, failure = plain_run(  # simulate declares its exact devices' loop: so does this one
        robot,
        RobustFEL(robot, dt=DT, loop=Loop.exact()),
        trajectory,
        duration,
        plant,
        record_every=record_every,
        q0=q0,
    )
    assert failure is None
    if case.endswith("saturated"):  # the clipping really is exercised
        at_limit = np.abs(plain["tau"]) == plant.torque_limit
        assert at_limit.any() and not at_limit.all()
    result = simulate(
        robot,
        RobustFEL(robot, dt=DT),
        trajectory,
        duration,
        plant=plant,
        record_every=record_every,
        q0=q0,
    )
    assert result.status == "completed"
    assert_same_samples(result, plain)


@pytest.mark.parametrize("record_every", [1, 5])
def test_divergence_is_reported_at_the_plain_loops_step(
    cached_robot: Callable[[str], Robot], record_every: int
) -> None:
    """An unstable PD on the Panda diverges at the plain loop's step, signal and joint."""
    panda = cached_robot("panda")
    trajectory = PerStep(CircleTrajectory(panda))
    plant = Scenario(torque_limit=False).plant(panda, 0)
    plain, failure = plain_run(
        panda, PD(panda, dt=DT, loop=Loop.exact(), K_v=30.0), trajectory, 1.0, plant,
        record_every=record_every,
    )  # fmt: skip
    assert failure is not None
    step, quantity, joint = failure
    with pytest.raises(SimulationDiverged) as info:
        simulate(
            panda,
            PD(panda, dt=DT, K_v=30.0),
            trajectory,
            1.0,
            plant=plant,
            record_every=record_every,
        )
    err = info.value
    assert (err.step, err.quantity, err.joint) == (step, quantity, joint)
    assert_same_samples(err.result, plain)


def test_divergence_on_an_unrecorded_step_is_caught_there(
    cached_robot: Callable[[str], Robot],
) -> None:
    """A torque beyond the limit on a step that is not recorded stops the run at that step."""
    robot = cached_robot("twolink")
    inner = CircleTrajectory.paper(robot)

    class Kick(PerStep):  # a huge desired velocity from step 33 on
        def sample(self, t: float) -> TrajectorySample:
            q_d, v_d, a_d = inner.sample(t)
            return TrajectorySample(q_d, v_d + (1e6 if t >= 33 * DT else 0.0), a_d)

    trajectory = Kick(inner)
    plant = Plant(robot, torque_limit=None)
    plain, failure = plain_run(
        robot, PD(robot, dt=DT, loop=Loop.exact()), trajectory, 0.1, plant, record_every=5
    )
    assert failure is not None and failure[0] == 33 and failure[1] == "tau"
    result = simulate(
        robot,
        PD(robot, dt=DT),
        trajectory,
        0.1,
        plant=plant,
        record_every=5,
        on_divergence="stop",
    )
    assert result.status == "diverged" and "step 33" in result.meta["failure"]
    assert_same_samples(result, plain)


class Scripted(PD):
    """A PD whose torques are replaced by a script, and which logs its saturation reports."""

    def __init__(self, robot: Robot, script: np.ndarray) -> None:
        super().__init__(robot, dt=DT)
        self.script, self.calls, self.reports = script, 0, []  # type: list[bool]
        self.out = np.zeros(robot.nv)

    def update(self, t: float, q: Any, v: Any, q_d: Any, v_d: Any, a_d: Any) -> Any:
        signals = super().update(t, q, v, q_d, v_d, a_d)
        tau = np.array(self.script[self.calls], dtype=float)
        self.calls += 1
        return signals._replace(tau=tau)

    def report_saturation(self, saturated: bool) -> None:
        self.reports.append(saturated)
        super().report_saturation(saturated)


@pytest.mark.parametrize("name", ["twolink", "panda"])
def test_clipping_is_plant_saturate_and_is_reported(
    cached_robot: Callable[[str], Robot], name: str
) -> None:
    """The applied torque and the reported flag are Plant.saturate's, at and around the limits."""
    robot = cached_robot(name)
    limit = np.linspace(1.0, 2.0, robot.nv)
    ulp = np.spacing(limit)
    script = [
        0.5 * limit,
        limit,
        -limit,
        limit + ulp,
        -limit - ulp,
        limit - ulp,
        np.where(np.arange(robot.nv) == robot.nv - 1, 3.0, 0.0),  # the last joint only
        np.where(np.arange(robot.nv) == 0, -1e9, 0.1),
        -3.0 * limit,
        np.where(np.arange(robot.nv) == 1, np.nan, 0.0),  # clipped (a NaN), then diverged
    ]
    plant = Plant(robot, torque_limit=limit)
    ctrl = Scripted(robot, np.array(script))
    result = simulate(robot, ctrl, CircleTrajectory(robot), 1.0, plant=plant, on_divergence="stop")
    assert result.status == "diverged" and result.n_samples == len(script)
    for k, tau in enumerate(script[:-1]):  # the NaN torque never leaves the controller
        applied, flag = plant.saturate(tau)
        assert np.array_equal(result.tau[k], applied, equal_nan=True), k
        assert ctrl.reports[k] is flag, k


def test_observers_see_every_recorded_step(cached_robot: Callable[[str], Robot]) -> None:
    """on_step gets each recorded step's k, t, q, x and x_d, as fresh arrays for x."""
    robot = cached_robot("twolink")
    seen: list[tuple[Any, ...]] = []

    class Watch:
        def on_start(self, *args: Any) -> None:
            pass

        def on_step(self, k: int, t: float, q: Any, x: Any, x_d: Any) -> None:
            seen.append((k, t, q.copy(), x, np.array(x_d)))

        def on_end(self, result: Any) -> None:
            pass

    result = simulate(
        robot,
        RobustFEL(robot, dt=DT),
        CircleTrajectory.paper(robot),
        0.1,
        scenario=paper_scenario(),
        observers=[Watch()],
        record_every=3,
    )
    assert [s[0] for s in seen] == list(range(0, 101, 3))
    for i, (k, t, q, x, x_d) in enumerate(seen):
        assert t == result.t[i] == k * DT
        assert np.array_equal(q, result.q[i]) and np.array_equal(x, result.x[i])
        assert np.array_equal(x_d, result.x_d[i])
    assert len({id(s[3]) for s in seen}) == len(seen)  # not one reused buffer
