"""Theorems 1 and 2 of the paper as claims, through the public API only (docs/math.md,
Theorem 1 and Theorem 2).

Every run starts from zero weights (``theta0="zero"``, the paper's setting) on the ideal
two-link plant, with the rigid-body Pinocchio basis (``PinocchioBasis(robot,
friction=False)``), so the true parameters are exactly representable.  Theorem 1 is run as
stated: ``RobustFEL(..., parts=())``, no deviation of any kind.
"Learning off" is the same controller with ``Gamma`` times 1e-12.

The Lyapunov functions (22) and (32) are computed here from their definitions: ``M`` from
Pinocchio's CRBA, the true parameters from Pinocchio's inertias, ``e``, ``s`` from the
reference, ``theta_tilde``, ``a_tilde`` and ``Phi`` from the controller's public attributes,
in a loop of our own around ``step`` with the plant integrated by ``Plant.advance``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import rfel_pin as rp
from rfel_pin import AdaptiveFEL, PinocchioBasis, Plant, RobustFEL, Scenario, simulate
from rfel_pin.trajectories import CircleTrajectory

#: Theorem 1 exactly as stated: no floor under the boundary layer, no sigma-modification.
THEOREM1: dict[str, Any] = {"parts": ()}  # Theorem 1 exactly as stated
#: d(t) of the paper's scenario [N m]; ||d(t)|| <= sqrt(2^2 + 1^2) = rho_c of (31).
RHO_C = float(np.sqrt(5.0))


def _disturbance(t: float) -> np.ndarray:
    return np.array([2.0 * np.sin(3.0 * t), np.cos(5.0 * t)])


@pytest.fixture(scope="module")
def twolink() -> rp.Robot:
    return rp.load_robot("twolink")


@pytest.fixture(scope="module")
def circle(twolink: rp.Robot) -> CircleTrajectory:
    return CircleTrajectory.paper(twolink)


def _controller(cls: type, robot: rp.Robot, dt: float, *, learning: bool = True) -> Any:
    """``cls`` from zero weights on the rigid basis; learning off is ``Gamma`` x 1e-12."""
    kw: dict[str, Any] = dict(THEOREM1) if cls is RobustFEL else {}
    ctrl = cls(robot, dt=dt, basis=PinocchioBasis(robot, friction=False), theta0="zero", **kw)
    if learning:
        return ctrl
    gamma = ctrl.Gamma
    return cls(
        robot,
        dt=dt,
        basis=PinocchioBasis(robot, friction=False),
        theta0="zero",
        Gamma=np.asarray(gamma) * 1e-12,
        **kw,
    )


def _joint_rms(res: rp.SimulationResult, end: float, span: float = 2.0) -> float:
    """RMS over samples of ``||e||`` [rad] in the window ``(end - span, end]``."""
    w = (res.t > end - span + 1e-9) & (res.t <= end + 1e-9)
    return float(np.sqrt(np.mean(np.sum(res.e[w] ** 2, axis=1))))


def _true_theta(robot: rp.Robot) -> np.ndarray:
    """The rigid-body parameters of the plant, straight from Pinocchio's inertias."""
    model = robot.model
    return np.concatenate(
        [model.inertias[i].toDynamicParameters() for i in range(1, model.njoints)]
    )


def _mass_matrix(robot: rp.Robot, data: Any, q: np.ndarray) -> np.ndarray:
    """``M(q)`` from Pinocchio's CRBA (upper triangle mirrored)."""
    m = pin.crba(robot.model, data, q)
    return np.triu(m) + np.triu(m, 1).T


def _weight_energy(ctrl: Any, theta_true: np.ndarray) -> float:
    """``1/2 theta_tilde^T Gamma^-1 theta_tilde`` for a scalar or matrix ``Gamma``."""
    tt = theta_true - np.asarray(ctrl.theta_hat)
    gamma = np.asarray(ctrl.Gamma, dtype=float)
    if gamma.ndim == 0:
        return 0.5 * float(tt @ tt) / float(gamma)
    return 0.5 * float(tt @ np.linalg.solve(gamma, tt))


def _own_loop(
    robot: rp.Robot,
    ctrl: Any,
    traj: CircleTrajectory,
    duration: float,
    plant: Plant,
    record: Callable[[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray], dict[str, float]],
) -> dict[str, np.ndarray]:
    """Step ``ctrl`` on ``plant`` (one RK4 step per period, torque held) from rest on
    ``q_d(0)``; ``record(t, q, v, q_d, v_d)`` is called before each step and its values kept."""
    dt = ctrl.dt
    q, v = np.array(traj.sample(0.0)[0], dtype=float), np.zeros(robot.nv)
    rows: list[dict[str, float]] = []
    for k in range(int(round(duration / dt))):
        t = k * dt
        q_d, v_d, a_d = (np.asarray(x, dtype=float) for x in traj.sample(t))
        rows.append(record(t, q, v, q_d, v_d))
        tau = ctrl.step(t, q, v, q_d, v_d, a_d)
        q, v = plant.advance(q, v, np.asarray(tau, dtype=float), t, dt, 1)
    return {key: np.array([r[key] for r in rows]) for key in rows[0]}


# ---------------------------------------------------------------------- Theorem 1: e -> 0
FLOOR_DTS = (1e-3, 5e-4, 2.5e-4)  # control periods of the floor measurement [s]
FLOOR_END = 12.0  # [s]


@pytest.fixture(scope="module")
def floor_runs(twolink: rp.Robot, circle: CircleTrajectory) -> dict[Any, rp.SimulationResult]:
    """Theorem 1 runs, 12 s each: learning on at each of FLOOR_DTS, learning off at the
    smallest (about 8 s in all on a quiet core)."""
    ideal = Scenario(torque_limit=False)
    runs: dict[Any, rp.SimulationResult] = {}
    for dt in FLOOR_DTS:
        ctrl = _controller(RobustFEL, twolink, dt)
        runs[dt] = simulate(twolink, ctrl, circle, FLOOR_END, scenario=ideal)
    dt = FLOOR_DTS[-1]
    ctrl = _controller(RobustFEL, twolink, dt, learning=False)
    runs["off"] = simulate(twolink, ctrl, circle, FLOOR_END, scenario=ideal)
    return runs


def test_theorem1_learning_makes_the_error_several_times_smaller(
    floor_runs: dict[Any, rp.SimulationResult],
) -> None:
    """Theorem 1 as stated, from zero weights, dt = 0.25 ms: the last-2 s joint RMS at 12 s
    is below 3e-5 rad and at most 1/4 of the same controller's with learning off (measured
    1.6e-5 against 9.4e-5 rad).  Fails with learning off: the bound 3e-5 is then exceeded."""
    on = _joint_rms(floor_runs[FLOOR_DTS[-1]], FLOOR_END)
    off = _joint_rms(floor_runs["off"], FLOOR_END)
    print(
        f"Theorem 1, dt = 0.25 ms, last-2 s joint RMS at 12 s: {on:.3g} rad learning, "
        f"{off:.3g} rad learning off ({off / on:.1f}x)"
    )
    assert on < 3e-5
    assert on <= off / 4


def test_theorem1_sampling_floor_shrinks_with_dt_and_the_error_keeps_falling(
    floor_runs: dict[Any, rp.SimulationResult],
) -> None:
    """Theorem 1 converges in continuous time; sampled at dt it leaves a floor.  At 12 s the
    last-2 s joint RMS falls with every halving of dt (1, 0.5, 0.25 ms), and at the smallest
    dt it is still falling (12 s below 0.8 x its 8 s value).  The rates are printed."""
    rms = {
        dt: (_joint_rms(floor_runs[dt], 8.0), _joint_rms(floor_runs[dt], 12.0)) for dt in FLOOR_DTS
    }
    for dt, (r8, r12) in rms.items():
        print(f"dt = {dt * 1e3:g} ms: last-2 s joint RMS {r8:.3g} rad at 8 s, {r12:.3g} at 12 s")
    for coarse, fine in zip(FLOOR_DTS[:-1], FLOOR_DTS[1:], strict=True):
        rate = np.log(rms[coarse][1] / rms[fine][1]) / np.log(coarse / fine)
        print(
            f"  {coarse * 1e3:g} -> {fine * 1e3:g} ms: "
            f"RMS at 12 s x{rms[fine][1] / rms[coarse][1]:.2f}"
            f" (order {rate:.2f} in dt)"
        )
        assert rms[fine][1] < 0.8 * rms[coarse][1]
    r8, r12 = rms[FLOOR_DTS[-1]]
    assert r12 < 0.8 * r8


def test_lyapunov_22_never_increases_and_falls_at_least_as_fast_as_27(
    twolink: rp.Robot, circle: CircleTrajectory
) -> None:
    """V of (22), computed here from its definition with the true parameters (a = 0: the
    ideal plant has eps = 0), at each step of 3 s of Theorem 1 from zero weights (dt = 1 ms):
    it never increases, and each step's drop is at least 0.9 x the integral of
    ``ebar^T Q ebar`` over the step, ``Q = diag(Lambda K_D Lambda, K_D)`` (27) (the 10 %
    allow for the torque held over dt; measured >= 1.08).  With learning off the cross term
    ``s^T Y theta_tilde`` is no longer cancelled and the drop falls short of (27)."""
    data = twolink.model.createData()
    theta = _true_theta(twolink)
    ctrl = _controller(RobustFEL, twolink, 1e-3)
    lam, kd = np.asarray(ctrl.Lambda), np.asarray(ctrl.K_D)
    q_mat = np.block([[lam @ kd @ lam, np.zeros_like(kd)], [np.zeros_like(kd), kd]])

    def record(t: float, q: Any, v: Any, q_d: Any, v_d: Any) -> dict[str, float]:
        e, e_dot = q_d - q, v_d - v
        s = e_dot + lam @ e  # (10)
        a_tilde = np.zeros(3) - np.asarray(ctrl.a_hat)
        m = _mass_matrix(twolink, data, q)
        v22 = (
            0.5 * s @ m @ s
            + e @ lam @ kd @ e
            + _weight_energy(ctrl, theta)
            + 0.5 * float(a_tilde @ a_tilde) / float(ctrl.gamma)
            + float(ctrl.Phi) / float(ctrl.alpha)
        )
        ebar = np.concatenate([e, e_dot])
        return {"V": float(v22), "eQe": float(ebar @ q_mat @ ebar)}

    rec = _own_loop(twolink, ctrl, circle, 3.0, Plant(twolink, torque_limit=False), record)
    v, eqe = rec["V"], rec["eQe"]
    drop = -np.diff(v)
    bound = 1e-3 * 0.5 * (eqe[:-1] + eqe[1:])  # int of ebar^T Q ebar over each step
    print(f"V(22): {v[0]:.4g} -> {v[-1]:.4g}; min drop / (27) = {(drop / bound).min():.3f}")
    assert np.isfinite(v).all()
    assert drop.min() >= -1e-12 * v[0]
    assert (drop >= 0.9 * bound).all()
    assert v[-1] < 0.7 * v[0]


# ---------------------------------------------------------------------- Theorem 2
def _v32_loop(
    robot: rp.Robot, traj: CircleTrajectory, ctrl: Any, plant: Plant, duration: float
) -> dict[str, np.ndarray]:
    """V of (32), ``||s||`` and ``s^T K_D s`` / ``s^T d`` along our own loop."""
    data = robot.model.createData()
    theta = _true_theta(robot)
    lam, kd = np.asarray(ctrl.Lambda), np.asarray(ctrl.K_D)
    d = plant.disturbance

    def record(t: float, q: Any, v: Any, q_d: Any, v_d: Any) -> dict[str, float]:
        s = (v_d - v) + lam @ (q_d - q)
        m = _mass_matrix(robot, data, q)
        v32 = 0.5 * s @ m @ s + _weight_energy(ctrl, theta)
        sd = float(s @ d(t)) if d is not None else 0.0
        return {"V": float(v32), "s": float(np.linalg.norm(s)), "sKs": float(s @ kd @ s), "sd": sd}

    return _own_loop(robot, ctrl, traj, duration, plant, record)


def test_lyapunov_32_ideal_plant_falls_by_the_integral_of_s_kd_s(
    twolink: rp.Robot, circle: CircleTrajectory
) -> None:
    """Theorem 2 (AdaptiveFEL) from zero weights, ideal plant: V of (32), computed here,
    never increases over 3 s (dt = 1 ms), and its total drop is the integral of
    ``s^T K_D s`` (Vdot = -s^T K_D s) to 5 % (about 15 % of V(0) with the default Gamma)."""
    ctrl = _controller(AdaptiveFEL, twolink, 1e-3)
    rec = _v32_loop(twolink, circle, ctrl, Plant(twolink, torque_limit=False), 3.0)
    v = rec["V"]
    drop = -np.diff(v)
    integral = 1e-3 * 0.5 * (rec["sKs"][:-1] + rec["sKs"][1:])
    print(
        f"V(32): {v[0]:.4g} -> {v[-1]:.4g}; drop {v[0] - v[-1]:.4g}, "
        f"int s^T K_D s {integral.sum():.4g}"
    )
    assert drop.min() >= -1e-12 * v[0]
    assert v[0] - v[-1] == pytest.approx(integral.sum(), rel=0.05)


def test_theorem2_v32_falls_outside_the_ball_of_31(
    twolink: rp.Robot, circle: CircleTrajectory
) -> None:
    """Theorem 2 with the disturbance d(t), ``||d|| <= rho_c = sqrt 5``, from zero weights:
    Vdot = -s^T K_D s - s^T d <= -||s|| (k_D ||s|| - rho_c) (the argument of (31)).  Along
    3 s (dt = 1 ms): at every step with ||s|| outside the ball rho_c / k_D V of (32) drops by
    at least 0.9 x the integral of ``||s|| (k_D ||s|| - rho_c)`` over the step, and the total
    change of V is the integral of ``-s^T K_D s - s^T d`` to 5 %.  With learning off V's
    drop falls short of both."""
    plant = Plant(twolink, torque_limit=False, disturbance=_disturbance)
    ctrl = _controller(AdaptiveFEL, twolink, 1e-3)
    k_d = float(np.linalg.eigvalsh(np.asarray(ctrl.K_D)).min())
    rec = _v32_loop(twolink, circle, ctrl, plant, 3.0)
    v, s = rec["V"], rec["s"]
    drop = -np.diff(v)
    outside = s[:-1] > RHO_C / k_d
    margin = s * (k_d * s - RHO_C)
    bound = 1e-3 * 0.5 * (margin[:-1] + margin[1:])
    rate = 1e-3 * 0.5 * ((rec["sKs"] + rec["sd"])[:-1] + (rec["sKs"] + rec["sd"])[1:])
    checked = outside & (bound > 0)  # bound > 0: outside the ball at both ends of the step
    print(
        f"outside the ball {outside.mean():.0%} of the steps; min drop / bound there "
        f"{(drop[checked] / bound[checked]).min():.3f}; V {v[0]:.4g} -> {v[-1]:.4g}"
    )
    assert checked.sum() > 100  # from zero weights the run starts well outside
    assert (drop[checked] >= 0.9 * bound[checked]).all()
    assert v[0] - v[-1] == pytest.approx(rate.sum(), rel=0.05)


def test_theorem2_learning_shrinks_the_filtered_error_towards_the_ball(
    twolink: rp.Robot, circle: CircleTrajectory
) -> None:
    """Theorem 2 from zero weights with d(t): over 2-4 s, max ||s|| is below 2 x rho_c / k_D
    (31) and max ||e|| below 2 x rho_c / (k_D lambda_min(Lambda)) (35), and at most 1/4 of
    learning off's (measured 1.36x and 7.2x the bound).  (31) and (35) are ultimate bounds:
    from zero weights ||s|| still leaves the ball now and then, up to 1.18x over 34-36 s, and
    stays inside over 36-60 s; benchmarks/theorems.py prints the whole record."""
    plant = Plant(twolink, torque_limit=False, disturbance=_disturbance)
    out = {}
    for learning in (True, False):
        ctrl = _controller(AdaptiveFEL, twolink, 1e-3, learning=learning)
        res = simulate(twolink, ctrl, circle, 4.0, plant=plant)
        w = res.window(2.0)
        out[learning] = (
            np.linalg.norm(res.s[w], axis=1).max(),
            np.linalg.norm(res.e[w], axis=1).max(),
        )
    k_d = float(np.linalg.eigvalsh(np.asarray(ctrl.K_D)).min())
    lam = float(np.linalg.eigvalsh(np.asarray(ctrl.Lambda)).min())
    b31, b35 = RHO_C / k_d, RHO_C / (k_d * lam)
    print(
        f"2-4 s: max ||s|| / (31) = {out[True][0] / b31:.3f} learning, "
        f"{out[False][0] / b31:.3f} off; max ||e|| / (35) = {out[True][1] / b35:.3f}"
    )
    assert out[True][0] <= 2.0 * b31
    assert out[True][1] <= 2.0 * b35
    assert out[True][0] <= out[False][0] / 4
