"""Gains take effect: a gain changed between steps gives the controller built with it.

Every public gain of every controller is changed mid-run; the torques that follow must equal,
to 1e-12, those of a fresh controller built with the new value (and every other gain as the
changed controller has it) and given the same learned estimates and the same start pose,
which the boundary-layer cap of RobustFEL depends on.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from rfel_pin import Robot
from rfel_pin.controllers import CONTROLLERS, Controller
from rfel_pin.controllers.gains import Gain
from rfel_pin.controllers.parts import (
    DEFAULT_PARTS,
    FittedDamping,
    NoiseBand,
    WeightedNorm,
    replace,
)
from rfel_pin.exceptions import InvalidGain

STEPS_BEFORE, STEPS_AFTER = 15, 15


def _rows(robot: Robot, steps: int, seed: int = 0) -> list[tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(seed)
    q0 = pin.neutral(robot.model) + 0.1
    rows = []
    for _ in range(steps):
        q = pin.integrate(robot.model, q0, 0.05 * rng.standard_normal(robot.nv))
        q_d = pin.integrate(robot.model, q, 0.05 * rng.standard_normal(robot.nv))
        v, v_d, a_d = (rng.standard_normal(robot.nv) * c for c in (0.3, 0.3, 1.0))
        rows.append((q, v, q_d, v_d, a_d))
    return rows


def _gains_of(ctrl: Controller) -> dict[str, Any]:
    """The values of every :class:`Gain` attribute of ``ctrl``, by name."""
    names = {n for cls in type(ctrl).__mro__ for n, a in vars(cls).items() if isinstance(a, Gain)}
    return {n: getattr(ctrl, n) for n in names if n != "Phi0"}


def _new_value(ctrl: Controller, gain: str) -> Any:
    """A different valid value for ``gain`` (a full SPD matrix for matrix gains)."""
    old = getattr(ctrl, gain)
    if gain == "P":
        return np.eye(ctrl.robot.nv)  # the example: the Euclidean norm
    if isinstance(old, np.ndarray):
        n = old.shape[0]
        b = np.random.default_rng(1).standard_normal((n, n)) * 0.1
        return 1.7 * old + float(np.diag(old).mean()) * (b @ b.T)
    if gain == "sigma_theta":
        return 0.3
    return 1.9 * old


#: (controller, gain, constructor options besides the gain).
CASES = [
    ("pd", "K_p", {}),
    ("pd", "K_v", {}),
    ("computed_torque", "K_p", {}),
    ("computed_torque", "K_v", {}),
    ("fel", "K_p", {}),
    ("fel", "K_v", {}),
    ("fel", "eta", {}),
    ("adaptive_fel", "Lambda", {}),
    ("adaptive_fel", "K_D", {}),
    ("adaptive_fel", "Gamma", {}),
    ("adaptive_fel", "sigma_theta", {}),
    ("adaptive_fel", "dt", {}),
    ("robust_fel", "Lambda", {}),
    ("robust_fel", "K_D", {}),
    ("robust_fel", "Gamma", {}),
    ("robust_fel", "gamma", {}),
    ("robust_fel", "alpha", {}),
    ("robust_fel", "P", {}),
    ("robust_fel", "dt", {}),
]


@pytest.mark.parametrize(("name", "gain", "options"), CASES, ids=[f"{c}-{g}" for c, g, _ in CASES])
def test_changed_gain_equals_a_controller_built_with_it(
    cached_robot: Callable[[str], Robot], name: str, gain: str, options: dict[str, Any]
) -> None:
    """After ``ctrl.<gain> = value`` the torques equal a fresh controller's with that value."""
    robot = cached_robot("panda")
    rows = _rows(robot, STEPS_BEFORE + STEPS_AFTER)
    # a0 > 0 so that RobustFEL's robust term (and its boundary layer and cap) acts
    if name == "robust_fel":
        options = {"a0": (2.0, 5.0, 1.0), **options}
    ctrl = CONTROLLERS[name](robot, dt=1e-3, **options)
    for k, row in enumerate(rows[:STEPS_BEFORE]):
        ctrl.step(k * 1e-3, *row)
    value = _new_value(ctrl, gain)
    setattr(ctrl, gain, value)

    # every gain as the changed controller now has it (defaults derived from dt or K_v at
    # construction stay what they were), the changed one new
    built = {**options, **_gains_of(ctrl), gain: value}
    if name == "robust_fel":  # P, the norm's weight, is built from the WeightedNorm part
        built["parts"] = replace(DEFAULT_PARTS, WeightedNorm(built.pop("P")))
        fitted = next(p for p in ctrl.parts if isinstance(p, FittedDamping))
        if gain != "K_D" and fitted.along_path:  # K_D follows q_d: the default, not a constant
            del built["K_D"]
    fresh = CONTROLLERS[name](robot, **built)
    fresh.step(0.0, *rows[0])  # the same start pose (RobustFEL's cap takes M there)
    fresh.theta_hat = ctrl.theta_hat.copy()
    fresh.a_hat = ctrl.a_hat.copy()
    fresh.Phi = ctrl.Phi
    if name == "robust_fel":  # the noise level's state (the NoiseBand part's)
        band, fresh_band = (
            next(p for p in c.parts if isinstance(p, NoiseBand)) for c in (ctrl, fresh)
        )
        fresh_band.power, fresh_band.s_last = band.power, band.s_last
    for k, row in enumerate(rows[STEPS_BEFORE:], start=STEPS_BEFORE):
        t = k * ctrl.dt
        tau, tau_fresh = ctrl.step(t, *row), fresh.step(t, *row)
        scale = 1.0 + np.abs(tau_fresh).max()
        assert np.abs(tau - tau_fresh).max() <= 1e-12 * scale, (gain, k)
    np.testing.assert_allclose(ctrl.theta_hat, fresh.theta_hat, rtol=1e-12, atol=1e-12)


def test_robust_term_acts_in_the_gain_cases(cached_robot: Callable[[str], Robot]) -> None:
    """The RobustFEL cases above exercise the robust term: tau_r is not zero there, and the
    boundary-layer cap is what sets the layer (so a stale cap would show in the torque)."""
    robot = cached_robot("panda")
    ctrl = CONTROLLERS["robust_fel"](robot, dt=1e-3, a0=(2.0, 5.0, 1.0))
    for k, row in enumerate(_rows(robot, STEPS_BEFORE)):
        ctrl.step(k * 1e-3, *row)
    assert np.abs(ctrl.tau_r).max() > 1e-3
    assert ctrl.Phi_eff > ctrl.Phi  # the cap widened the layer


def test_matrix_gains_are_read_only_and_checked(cached_robot: Callable[[str], Robot]) -> None:
    """An in-place edit of a gain matrix raises (no setter would see it); an invalid value
    assigned later raises InvalidGain naming the gain, like the constructor."""
    robot = cached_robot("twolink")
    ctrl = CONTROLLERS["robust_fel"](robot, dt=1e-3)
    with pytest.raises(ValueError, match="read-only"):
        ctrl.K_D[0, 0] = 5.0
    with pytest.raises(InvalidGain, match="P"):
        ctrl.P = -np.eye(2)
    with pytest.raises(InvalidGain, match="alpha"):
        ctrl.alpha = 0.0
    with pytest.raises(InvalidGain, match="Gamma"):
        ctrl.Gamma = np.ones((3, 3))
