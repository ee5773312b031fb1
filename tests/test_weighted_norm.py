"""WeightedNorm(P="inertia"): the weight of (19) and (21) is the start pose's inertia, so the
layer's capped gain moves every mode of ``s`` at one rate at ``q0``."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from rfel_pin import Loop, Robot, RobustFEL
from rfel_pin.controllers.parts import DEFAULT_PARTS, LayerCap, WeightedNorm, replace
from rfel_pin.exceptions import InvalidGain
from rfel_pin.trajectories import CircleTrajectory

DT = 1e-3


def _inertia_controller(robot: Robot) -> RobustFEL:
    parts = replace(DEFAULT_PARTS, WeightedNorm(P="inertia"))
    return RobustFEL(robot, dt=DT, loop=Loop.exact(), parts=parts)


def _first_step(ctrl: RobustFEL, robot: Robot) -> np.ndarray:
    q0, v_d, a_d = CircleTrajectory(robot).sample(0.0)
    ctrl.step(0.0, q0, np.zeros(robot.nv), q0, v_d, a_d)
    return np.asarray(q0)


def _mode_rates(P: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Eigenvalues of ``P^1/2 M^-1 P^1/2``, via the generalized problem ``P x = mu M x``."""
    L = np.linalg.cholesky(M)
    Li = np.linalg.inv(L)
    return np.linalg.eigvalsh(Li @ P @ Li.T)  # same spectrum as P^1/2 M^-1 P^1/2


@pytest.mark.parametrize("name", ["xarm7", "panda"])
def test_the_inertia_weight_moves_every_mode_of_the_layer_at_one_rate(
    name: str, cached_robot: Callable[[str], Robot]
) -> None:
    """After the first step ``P = M(q0) / max_i M_ii(q0)`` (the formula, with the inertia from
    Pinocchio's CRBA here); every mode of ``P^1/2 M(q0)^-1 P^1/2`` is then ``1 / max_i
    M_ii(q0)``, where the default diagonal weight spreads them by more than 10x; and the layer
    cap's gain ``P / cap`` puts the fastest mode at the same bandwidth for both weights, so
    the inertia weight's slowest mode is faster by that spread."""
    import pinocchio as pin

    robot = cached_robot(name)
    ctrl = _inertia_controller(robot)
    default = RobustFEL(robot, dt=DT, loop=Loop.exact())
    q0 = _first_step(ctrl, robot)
    _first_step(default, robot)
    data = robot.model.createData()
    M = pin.crba(robot.model, data, q0)
    M = np.triu(M) + np.triu(M, 1).T
    np.testing.assert_allclose(ctrl.P, M / np.diag(M).max(), rtol=1e-12)
    rates = _mode_rates(ctrl.P, M)
    np.testing.assert_allclose(rates, 1.0 / np.diag(M).max(), rtol=1e-9)
    spread = _mode_rates(default.P, M)
    assert spread.max() / spread.min() > 10.0
    cap_i = next(p for p in ctrl.parts if isinstance(p, LayerCap)).cap
    cap_d = next(p for p in default.parts if isinstance(p, LayerCap)).cap
    fastest_i, fastest_d = rates.max() / cap_i, spread.max() / cap_d  # [1/s]
    np.testing.assert_allclose(fastest_i, fastest_d, rtol=1e-9)
    assert rates.min() / cap_i > 10.0 * spread.min() / cap_d


def test_an_assigned_weight_is_kept_and_reset_restores_the_built_one(
    cached_robot: Callable[[str], Robot],
) -> None:
    robot = cached_robot("panda")
    ctrl = _inertia_controller(robot)
    built = ctrl.P.copy()
    _first_step(ctrl, robot)
    assert not np.allclose(ctrl.P, built)  # fitted to M(q0): not diagonal
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.P, built)
    mine = 0.5 * np.eye(robot.nv)
    ctrl.P = mine
    _first_step(ctrl, robot)
    np.testing.assert_array_equal(ctrl.P, mine)
    with pytest.raises(InvalidGain, match="'inertia'"):
        WeightedNorm(P="inertial")
    assert "WeightedNorm(P='inertia')" in repr(_inertia_controller(robot))


def test_the_parts_order_does_not_change_the_law(cached_robot: Callable[[str], Robot]) -> None:
    """With the layer cap listed before the parts that set ``P`` and ``K_D`` at the first step,
    the cap still follows them: the torques are those of the default order."""
    from rfel_pin.controllers.parts import FittedDamping

    robot = cached_robot("panda")
    first = _inertia_controller(robot)
    reordered = [p for p in first.parts if not isinstance(p, LayerCap | FittedDamping)]
    late = RobustFEL(
        robot,
        dt=DT,
        loop=Loop.exact(),
        parts=[LayerCap(), *reordered[:1], FittedDamping(), *reordered[1:]],
    )
    circle = CircleTrajectory(robot)
    q, v = np.asarray(circle.sample(0.0)[0]), np.zeros(robot.nv)
    for k in range(20):
        q_d, v_d, a_d = circle.sample(k * DT)
        np.testing.assert_allclose(
            late.step(k * DT, q, v, q_d, v_d, a_d),
            first.step(k * DT, q, v, q_d, v_d, a_d),
            rtol=1e-12,
            atol=1e-12,
        )
        q = q + DT * v
    caps = [next(p for p in c.parts if isinstance(p, LayerCap)).cap for c in (first, late)]
    assert caps[0] == pytest.approx(caps[1], rel=1e-12)
