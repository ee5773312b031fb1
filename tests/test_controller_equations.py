"""The Slotine–Li controllers against the equations, written again here.

A reference step, written in this file from docs/math.md (§2, §5, §6: eqs. (15), (19)-(21),
(28), (30)) and the boundary-layer cap computed from its definition, is run side by side
with the controllers on seeded inputs; gains changed between steps must take effect.
"""

from __future__ import annotations

import copy
import math
import pickle
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest

from rfel_pin import Loop, Robot
from rfel_pin.bases import PinocchioBasis
from rfel_pin.controllers import AdaptiveFEL, RobustFEL
from rfel_pin.controllers.parts import (
    DEFAULT_PARTS,
    BoundLeak,
    DesiredRegressor,
    FittedDamping,
    HybridDamping,
    LayerCap,
    NoiseBand,
    WeightedNorm,
    WeightLeak,
    replace,
)
from rfel_pin.friction import smooth_sign


def _inputs(robot: Robot, steps: int, seed: int = 0) -> list[tuple[np.ndarray, ...]]:
    """Seeded ``(q, v, q_d, v_d, a_d)`` near a random configuration."""
    rng = np.random.default_rng(seed)
    q0 = pin.normalize(robot.model, pin.neutral(robot.model) + 0.1)  # a configuration
    rows = []
    for _ in range(steps):
        q = pin.integrate(robot.model, q0, 0.05 * rng.standard_normal(robot.nv))
        q_d = pin.integrate(robot.model, q, 0.02 * rng.standard_normal(robot.nv))
        v, v_d, a_d = (rng.standard_normal(robot.nv) * c for c in (0.3, 0.3, 1.0))
        rows.append((q, v, q_d, v_d, a_d))
    return rows


def _part(ctrl, kind):  # type: ignore[no-untyped-def]
    """The part of class ``kind`` of a RobustFEL, or None."""
    return next((p for p in getattr(ctrl, "parts", ()) if isinstance(p, kind)), None)


class _Reference:
    """Theorem 1 / Theorem 2 controller as the equations read (no buffers, no plan)."""

    def __init__(self, ctrl: AdaptiveFEL | RobustFEL) -> None:
        self.c = ctrl
        self.theta = ctrl.theta_hat.copy()
        self.a_hat = ctrl.a_hat.copy()
        self.Phi = ctrl.Phi
        self.q0: np.ndarray | None = None  # the first step's q (M of the cap)
        self.nu, self.s_last = 0.0, None  # the noise level's mean and last s (RobustFEL)

    def boundary_cap(self, q) -> float:  # type: ignore[no-untyped-def]
        """The cap's definition with M at the first step's q, P's square root diagonal; the
        layer's share is what K_D leaves of 1.5 (dt lambda_max(M^-1 K_D)), within [c/10, c]."""
        c = self.c
        m = c.robot.mass_matrix(q if self.q0 is None else self.q0)
        m_inv = np.linalg.inv(m)
        lam = float(np.linalg.eigvals(m_inv @ c.P).real.max())  # = lambda_max(P^1/2 M^-1 P^1/2)
        kd_share = c.dt * float(np.linalg.eigvals(np.linalg.solve(m, c.K_D)).real.max())
        # the exact loop's budget: the whole feedback's share 2 sin(pi/4), the layer's at most
        # 1/2 (docs/math.md §10)
        gain = 0.5
        c_eff = min(gain, max(2 * math.sin(math.pi / 4) - kd_share, 0.1 * gain))
        return c.dt * lam / c_eff

    def regressor(self, q, v, v_r, a_r):  # type: ignore[no-untyped-def]
        basis = self.c.basis
        y = self.c.robot.slotine_li_regressor(q, v, v_r, a_r)
        if getattr(basis, "friction", False):
            w = v_r if basis.friction_velocity == "reference" else v
            y = np.hstack([y, np.diag(w), np.diag(smooth_sign(w, basis.v_eps))])
        elif not hasattr(basis, "friction"):
            y = basis.slotine_li(q, v, v_r, a_r).copy()
        return y

    def step(self, q, v, q_d, v_d, a_d) -> np.ndarray:  # type: ignore[no-untyped-def]
        c = self.c
        if self.q0 is None:
            self.q0 = q.copy()
        e = np.array(pin.difference(c.model, q, q_d))
        e_dot = v_d - v
        s = e_dot + c.Lambda @ e
        v_r = v_d + c.Lambda @ e
        a_r = a_d + c.Lambda @ e_dot
        band_part = _part(c, NoiseBand)
        width = band_part.width if band_part is not None else 0.0
        w = 0.0
        if band_part is not None:
            # noise level w = sqrt(nu / 2), nu the running mean of ||s_k - s_k-1||_P^2
            if self.s_last is not None:
                ds = s - self.s_last
                self.nu += (1 - math.exp(-c.dt / band_part.window)) * (ds @ c.P @ ds - self.nu)
            self.s_last = s
            w = math.sqrt(self.nu / 2)
        if _part(c, DesiredRegressor) is not None:
            y = self.regressor(q_d, v_d, v_d, a_d)  # the model on the desired trajectory
        else:
            y = self.regressor(q, v, v_r, a_r)
        zero = np.zeros(c.robot.nv)
        if _part(c, FittedDamping) is not None and "K_D" in c.defaulted and c.scales.coupled:
            # a coupled arm's default: kappa0 M0(q_d) s, M0 the URDF's (rnea's acceleration part)
            kd_s = c.scales.bandwidth * (c.robot.rnea(q_d, zero, s) - c.robot.rnea(q_d, zero, zero))
        else:
            kd_s = c.K_D @ s
        tau = kd_s + y @ self.theta
        if _part(c, HybridDamping) is not None:
            # the damping share max(0, 1 - noise_width w / ||edot||_P) of M0(q_d) Lambda
            # edot, M0 the URDF's inertia (rnea's acceleration part); the law keeps y
            ned = math.sqrt(e_dot @ c.P @ e_dot)
            share = max(0.0, 1.0 - width * w / ned) if ned > 0 else 0.0
            m0_lam_edot = c.robot.rnea(q_d, zero, c.Lambda @ e_dot) - c.robot.rnea(q_d, zero, zero)
            tau = tau + share * m0_lam_edot
        gamma = c.Gamma if isinstance(c.Gamma, float) else np.asarray(c.Gamma)
        grad = y.T @ s - getattr(c, "sigma_theta", 0.0) * (self.theta - c.theta0)
        if isinstance(c, RobustFEL):
            eb = math.sqrt(e @ e + e_dot @ e_dot)
            rho = self.a_hat @ np.array([1.0, eb, eb * eb])
            ns = math.sqrt(s @ c.P @ s)
            phi = max(self.Phi, rho * width * w)
            if _part(c, LayerCap) is not None:
                phi = max(phi, rho * rho * self.boundary_cap(q))
            k = rho / ns if rho * ns > phi else rho * rho / phi
            tau = tau + k * (c.P @ s)
            ns_out = max(ns - width * w, 0.0)  # the dead zone of the bound's law
            leak = _part(c, BoundLeak)
            sigma = leak.sigma if leak is not None else 0.0
            a_dot = c.gamma * ns_out * np.array([1.0, eb, eb * eb]) - sigma * self.a_hat
            self.a_hat = self.a_hat + c.dt * a_dot
            self.Phi *= math.exp(-c.alpha * c.dt)
        self.theta = self.theta + c.dt * (gamma * grad if np.ndim(gamma) == 0 else gamma @ grad)
        weight_leak = _part(c, WeightLeak)
        if weight_leak is not None and width * w > 0:
            # the weights' leak inside the noise band: sigma min(1, band / ||s||_P)
            rate = weight_leak.sigma * (min(1.0, width * w / ns) if ns > 0 else 1.0)
            pull = rate * (self.theta - c.theta0)
            self.theta = self.theta - c.dt * (gamma * pull if np.ndim(gamma) == 0 else gamma @ pull)
        return tau


def _run_side_by_side(ctrl, rows, change=None) -> float:  # type: ignore[no-untyped-def]
    """Largest relative torque and weight difference over the rows; ``change(k, ctrl)`` may
    edit the controller's gains before step ``k`` (the reference reads them live)."""
    ref = _Reference(ctrl)
    worst = 0.0
    for k, (q, v, q_d, v_d, a_d) in enumerate(rows):
        if change is not None:
            change(k, ctrl)
        tau = ctrl.step(k * ctrl.dt, q, v, q_d, v_d, a_d)
        tau_ref = ref.step(q, v, q_d, v_d, a_d)
        for a, b in ((tau, tau_ref), (ctrl.theta_hat, ref.theta), (ctrl.a_hat, ref.a_hat)):
            worst = max(worst, float(np.max(np.abs(a - b) / (1.0 + np.abs(b)))))
    return worst


@pytest.mark.parametrize("name", ["twolink", "panda", "kinova"])
@pytest.mark.parametrize("kind", [RobustFEL, AdaptiveFEL])
def test_default_step_equals_the_equations(
    cached_robot: Callable[[str], Robot], name: str, kind: type
) -> None:
    """Default gains and basis (friction at v_r): torque, weights and bound estimates equal
    the plain equations to 1e-10 over 150 steps, continuous joints (kinova) included."""
    robot = cached_robot(name)
    assert _run_side_by_side(kind(robot, dt=1e-3), _inputs(robot, 150)) < 1e-10


def test_full_matrix_gains_equal_the_equations(cached_robot: Callable[[str], Robot]) -> None:
    """Non-diagonal SPD Lambda, K_D, P, a matrix Gamma and measured-velocity friction enter
    as the matrix products they stand for (the layer cap with the full P's lambda_max)."""
    robot = cached_robot("panda")
    n = robot.nv
    rng = np.random.default_rng(3)

    def spd(scale: float, size: int) -> np.ndarray:
        b = rng.standard_normal((size, size)) * 0.1
        return scale * (np.eye(size) + b @ b.T)

    basis = PinocchioBasis(robot, friction=True, friction_velocity="measured")
    probe = RobustFEL(robot, dt=1e-3, basis=basis)
    ctrl = RobustFEL(
        robot,
        dt=1e-3,
        loop=Loop.exact(),
        basis=basis,
        Lambda=spd(20.0, n),
        K_D=spd(5.0, n),
        Gamma=spd(float(np.linalg.eigvalsh(probe.Gamma).max()), basis.p),
        parts=replace(DEFAULT_PARTS, WeightedNorm(spd(1.0, n))),
    )
    assert _run_side_by_side(ctrl, _inputs(robot, 100, seed=1)) < 1e-10


def test_table1_basis_goes_through_its_own_regressor(
    cached_robot: Callable[[str], Robot],
) -> None:
    """A basis other than Pinocchio's is called with the step's v_r and a_r."""
    twolink = cached_robot("twolink")
    ctrl = RobustFEL(twolink, dt=1e-3, basis="table1")
    assert _run_side_by_side(ctrl, _inputs(twolink, 100)) < 1e-10


def test_gains_changed_between_steps_take_effect(cached_robot: Callable[[str], Robot]) -> None:
    """Assigning Lambda, K_D, P, Gamma, dt, alpha or the basis's v_eps between
    steps takes effect: the torques follow the equations with the new values."""
    robot = cached_robot("panda")
    ctrl = RobustFEL(robot, dt=1e-3, loop=Loop.exact())
    lam, kd, gamma = ctrl.Lambda.copy(), ctrl.K_D.copy(), np.array(ctrl.Gamma)
    edits = {
        10: lambda c: setattr(c, "K_D", 2.0 * kd),
        20: lambda c: setattr(c, "Lambda", 0.5 * lam),
        30: lambda c: setattr(c, "P", np.eye(robot.nv)),
        40: lambda c: setattr(c, "Gamma", 3.0 * gamma),
        50: lambda c: setattr(c, "dt", 2e-3),
        70: lambda c: setattr(c, "alpha", 3.0),
        80: lambda c: setattr(c.basis, "v_eps", 0.05),
    }

    def change(k: int, c: RobustFEL) -> None:
        if k in edits:
            edits[k](c)

    assert _run_side_by_side(ctrl, _inputs(robot, 90), change) < 1e-10
    assert ctrl.dt == 2e-3 and ctrl.alpha == 3.0


@pytest.mark.parametrize("name", ["twolink", "panda"])
@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_copies_step_like_the_original(
    cached_robot: Callable[[str], Robot], how: str, name: str
) -> None:
    """A copy made mid-run steps exactly like the original, and stepping it does not move
    the original's signals (it has its own arrays and Pinocchio data)."""
    robot = cached_robot(name)
    rows = _inputs(robot, 60)
    ctrl = RobustFEL(robot, dt=1e-3, loop=Loop.exact())
    for k, row in enumerate(rows[:30]):
        ctrl.step(k * 1e-3, *row)
    twin = copy.deepcopy(ctrl) if how == "deepcopy" else pickle.loads(pickle.dumps(ctrl))
    for k, row in enumerate(rows[30:], start=30):
        tau = ctrl.step(k * 1e-3, *row)
        s_before = ctrl.s.copy()
        tau_twin = twin.step(k * 1e-3, *row)
        np.testing.assert_array_equal(tau, tau_twin)
        np.testing.assert_array_equal(ctrl.s, s_before)
    np.testing.assert_array_equal(ctrl.theta_hat, twin.theta_hat)
    assert not np.shares_memory(twin.theta_hat, ctrl.theta_hat)


def test_signals_are_the_parts_of_the_torque(cached_robot: Callable[[str], Robot]) -> None:
    """tau = tau_pd + tau_nn + tau_r to rounding, tau_pd = K_D s (the diagonal's, given; the
    coupled Panda's default, kappa0 M0(q_d) s), tau_r along P s."""
    robot = cached_robot("panda")
    rows = _inputs(robot, 5)
    q_d, zero = rows[-1][2], np.zeros(robot.nv)
    for K_D in (None, np.diag(np.linspace(5.0, 1.0, robot.nv))):
        ctrl = RobustFEL(robot, dt=1e-3, a0=(5.0, 1.0, 0.0), K_D=K_D)
        for k, row in enumerate(rows):
            tau = ctrl.step(k * 1e-3, *row)
        np.testing.assert_allclose(tau, ctrl.tau_pd + ctrl.tau_nn + ctrl.tau_r, rtol=0, atol=1e-12)
        if K_D is None:
            assert ctrl.scales.coupled  # under the assumed loop
            m0_s = robot.rnea(q_d, zero, ctrl.s) - robot.rnea(q_d, zero, zero)  # M0(q_d) s
            expected = ctrl.scales.bandwidth * m0_s
        else:
            expected = K_D @ ctrl.s
        np.testing.assert_allclose(ctrl.tau_pd, expected, rtol=1e-12, atol=1e-12)
    ps = ctrl.P @ ctrl.s
    cos = ctrl.tau_r @ ps / (np.linalg.norm(ctrl.tau_r) * np.linalg.norm(ps))
    assert cos == pytest.approx(1.0, abs=1e-12)
