"""RobustFEL with ``parts=()`` is Theorem 1 as the paper states it; the parts are what change it.

The reference here is written from the paper alone (eqs. (10), (15), (19)-(21) and
``Phi_dot = -alpha Phi``; docs/math.md §5), with Pinocchio's regressor as the basis and the
controller's gains read once; nothing of the library's law is called.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest

from rfel_pin import PinocchioBasis, Robot, RobustFEL, Scenario, simulate
from rfel_pin.controllers.parts import DEFAULT_PARTS, LayerCap, SaturationFreeze
from rfel_pin.exceptions import InvalidInput, SimulationDiverged
from rfel_pin.trajectories import CircleTrajectory


def _rows(robot: Robot, steps: int, seed: int = 0) -> list[tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(seed)
    q0 = pin.neutral(robot.model) + 0.2
    rows = []
    for _ in range(steps):
        q = q0 + 0.05 * rng.standard_normal(robot.nv)
        q_d = q + 0.02 * rng.standard_normal(robot.nv)
        v, v_d, a_d = (rng.standard_normal(robot.nv) * c for c in (0.3, 0.3, 1.0))
        rows.append((q, v, q_d, v_d, a_d))
    return rows


def _paper_step(state: dict, gains: dict, robot: Robot, row: tuple) -> np.ndarray:
    """One period of Theorem 1 as the paper writes it: (10), (15), (19), (20), (21)."""
    q, v, q_d, v_d, a_d = row
    Lam, K_D, Gamma = gains["Lambda"], gains["K_D"], gains["Gamma"]
    e, e_dot = q_d - q, v_d - v
    s = e_dot + Lam @ e
    v_r, a_r = v_d + Lam @ e, a_d + Lam @ e_dot
    # Y(q, v, v_r, a_r) theta = M(q) a_r + C(q, v) v_r + g(q): columns from rnea's linearity
    Y = robot.slotine_li_regressor(q, v, v_r, a_r)
    n_e = math.sqrt(float(e @ e + e_dot @ e_dot))
    Y_rho = np.array([1.0, n_e, n_e**2])
    rho = float(Y_rho @ state["a"])
    ns = float(np.linalg.norm(s))
    outer = rho * ns > state["Phi"]  # (19): outside the boundary layer
    tau_r = rho * s / ns if outer else rho**2 * s / state["Phi"]
    tau = K_D @ s + Y @ state["theta"] + tau_r
    state["theta"] = state["theta"] + gains["dt"] * Gamma @ (Y.T @ s)  # Gamma: (p, p)
    state["a"] = state["a"] + gains["dt"] * gains["gamma"] * ns * Y_rho
    state["Phi"] = state["Phi"] * math.exp(-gains["alpha"] * gains["dt"])
    return tau


@pytest.mark.parametrize("name", ["twolink", "panda"])
def test_no_parts_is_theorem_1_step_by_step(
    cached_robot: Callable[[str], Robot], name: str
) -> None:
    """The torques of ``RobustFEL(parts=())`` equal the paper's law, step by step, for 200
    steps (the robust term in both its cases: ``Phi`` decays through ``rho ||s||``)."""
    robot = cached_robot(name)
    ctrl = RobustFEL(
        robot, dt=1e-3, parts=(), basis=PinocchioBasis(robot, friction=False),
        a0=(0.5, 2.0, 1.0), Phi0=50.0, alpha=200.0,
    )  # fmt: skip
    gains = {k: getattr(ctrl, k) for k in ("Lambda", "K_D", "Gamma", "gamma", "alpha", "dt")}
    state = {"theta": ctrl.theta_hat.copy(), "a": np.array([0.5, 2.0, 1.0]), "Phi": 50.0}
    cases = set()
    for k, row in enumerate(_rows(robot, 200)):
        sig = ctrl.compute(k * 1e-3, *row)
        expected = _paper_step(state, gains, robot, row)
        np.testing.assert_allclose(sig.tau, expected, rtol=1e-11, atol=1e-11)
        cases.add(sig.rho_hat * np.linalg.norm(sig.s) > sig.Phi_eff)
    np.testing.assert_allclose(ctrl.theta_hat, state["theta"], rtol=1e-11, atol=1e-12)
    assert cases == {True, False}  # both cases of (19) were compared


def test_signals_stay_valid_after_later_steps(cached_robot: Callable[[str], Robot]) -> None:
    """A step's record, and the attributes read after it, keep that step's values after the
    next steps; their arrays are read-only."""
    robot = cached_robot("panda")
    ctrl = RobustFEL(robot, dt=1e-3, a0=(1.0, 0.0, 0.0))
    rows = _rows(robot, 3)
    first = ctrl.compute(0.0, *rows[0])
    kept = {f: np.array(getattr(first, f), copy=True) for f in ("tau", "tau_pd", "s", "e")}
    tau_pd_attr = ctrl.tau_pd
    ctrl.step(1e-3, *rows[1])
    ctrl.step(2e-3, *rows[2])
    for field, value in kept.items():
        np.testing.assert_array_equal(getattr(first, field), value)
    np.testing.assert_array_equal(tau_pd_attr, kept["tau_pd"])
    assert not np.array_equal(ctrl.tau_pd, kept["tau_pd"])  # the steps did move on
    with pytest.raises(ValueError, match="read-only"):
        first.tau[0] = 0.0


def test_repr_prints_the_parts_and_every_gain(cached_robot: Callable[[str], Robot]) -> None:
    ctrl = RobustFEL(cached_robot("twolink"), dt=1e-3)
    text = repr(ctrl)
    for name in ("a0=", "theta0='urdf'", "LayerCap()", "NoiseBand(", "Phi0="):
        assert name in text
    assert "parts=()" in repr(RobustFEL(cached_robot("twolink"), dt=1e-3, parts=()))


def test_parts_are_checked_and_copied(cached_robot: Callable[[str], Robot]) -> None:
    robot = cached_robot("twolink")
    with pytest.raises(InvalidInput, match="Part"):
        RobustFEL(robot, dt=1e-3, parts=("NoiseBand",))  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match="sequence"):
        RobustFEL(robot, dt=1e-3, parts=LayerCap())  # type: ignore[arg-type]
    a, b = RobustFEL(robot, dt=1e-3), RobustFEL(robot, dt=1e-3)
    assert a.parts[2] is not b.parts[2] and a.parts[2] is not DEFAULT_PARTS[2]


def _theorem_run(robot: Robot, parts: tuple, duration: float) -> tuple[str, float]:
    """Theorem 1 sampled at 1 ms from zero weights on the exact rigid basis, ideal plant, the
    default circle: the run's status and the time it ended."""
    ctrl = RobustFEL(
        robot, dt=1e-3, parts=parts, basis=PinocchioBasis(robot, friction=False), theta0="zero"
    )
    circle = CircleTrajectory(robot)
    try:
        result = simulate(robot, ctrl, circle, duration, scenario=Scenario(torque_limit=False))
    except SimulationDiverged as exc:
        return "diverged", exc.time
    return result.status, float(result.t[-1])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["threelink", "panda"])
def test_the_layer_cap_is_what_keeps_the_sampled_theorem_stable(
    cached_robot: Callable[[str], Robot], name: str
) -> None:
    """Theorem 1 as stated, sampled at 1 ms, diverges within 4 s: ``Phi`` decays while
    ``rho_hat`` grows, and the layer's gain ``rho_hat^2 / Phi`` outgrows what the sampled loop
    holds.  The same law with the LayerCap part alone completes the run."""
    robot = cached_robot(name)
    status, t_end = _theorem_run(robot, (), 4.0)
    assert status == "diverged", (status, t_end)
    status, t_end = _theorem_run(robot, (LayerCap(),), 4.0)
    assert status == "completed" and t_end == pytest.approx(4.0)


def test_saturation_freeze_is_the_part_that_freezes_learning(
    cached_robot: Callable[[str], Robot],
) -> None:
    """Reported saturation freezes (20) and (21) with SaturationFreeze; Theorem 1 alone learns
    through it."""
    robot = cached_robot("twolink")
    row = _rows(robot, 1)[0]
    for parts, frozen in (((SaturationFreeze(relax=0.0),), True), ((), False)):
        ctrl = RobustFEL(robot, dt=1e-3, parts=parts, a0=(1.0, 0.0, 0.0))
        ctrl.report_saturation(True)
        theta, a_hat = ctrl.theta_hat.copy(), ctrl.a_hat.copy()
        ctrl.step(0.0, *row)
        assert np.array_equal(ctrl.theta_hat, theta) == frozen
        assert np.array_equal(ctrl.a_hat, a_hat) == frozen


@pytest.mark.slow
def test_v_rises_in_sampled_time_and_halving_dt_at_least_halves_the_rise(
    cached_robot: Callable[[str], Robot],
) -> None:
    """Theorem 1 as stated (``parts=()``) on the ideal two-link plant with the exact rigid
    basis, from zero weights: over 20 s the Lyapunov function (22) is not monotone in sampled
    time (docs/math.md §9.7): its net rise from 10 s to 20 s is positive at 1 ms, and at
    0.5 ms it is at most half of that.  The rises are printed."""
    robot = cached_robot("twolink")
    circle = CircleTrajectory.paper(robot)
    rise = {}
    for dt in (1e-3, 5e-4):
        ctrl = RobustFEL(
            robot, dt=dt, parts=(), basis=PinocchioBasis(robot, friction=False), theta0="zero"
        )
        result = simulate(
            robot, ctrl, circle, 20.0, scenario=Scenario(torque_limit=False), lyapunov=True
        )
        v = result.lyapunov
        assert np.isfinite(v).all()
        ten = int(np.searchsorted(result.t, 10.0))
        rise[dt] = float(v[-1] - v[ten])
        print(f"dt = {dt * 1e3:g} ms: V(10 s) = {v[ten]:.4f}, V(20 s) = {v[-1]:.4f}")
    assert rise[1e-3] > 0.0, rise
    assert rise[5e-4] <= 0.5 * rise[1e-3], rise
