"""Claims that benchmarks/mutation.py found unguarded: each test here fails under a named
mutant of that script (said in its docstring) and passes on the real code."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from rfel_pin import Loop, Robot, load_robot
from rfel_pin.controllers import RobustFEL
from rfel_pin.controllers.parts import LayerCap
from rfel_pin.controllers.robust_terms import robust_term
from rfel_pin.simulation.divergence import DivergenceLimits


def test_robust_term_switches_cases_exactly_at_rho_s_equal_phi() -> None:
    """(19) is in its outer case as soon as ``rho ||s||_P > Phi`` (here 1.5 Phi: ``tau_r = rho
    P s / ||s||_P``) and in the inner case below (0.5 Phi: ``rho^2 P s / Phi``).
    Mutant: "robust term (19) outer/inner switch at rho ||s|| > 2 Phi"."""
    P = np.diag([1.0, 4.0])
    s = np.array([0.3, -0.2])
    P_s, s_norm = P @ s, math.sqrt(s @ P @ s)
    rho = 2.0
    for ratio, expected in ((1.5, rho * P_s / s_norm), (0.5, None)):
        Phi = rho * s_norm / ratio
        want = rho * rho * P_s / Phi if expected is None else expected
        np.testing.assert_allclose(robust_term(rho, P_s, s_norm, Phi), want, rtol=1e-14)


def _mass(robot: Robot, q: np.ndarray) -> np.ndarray:
    m = pin.crba(robot.model, robot.model.createData(), q)
    return np.triu(m) + np.triu(m, 1).T


@pytest.mark.parametrize("when", ["built", "assigned"])
def test_boundary_cap_leaves_the_layer_what_k_d_leaves_of_the_loop_budget(
    cached_robot: Callable[[str], Robot], when: str
) -> None:
    """With ``K_D = (1.2 / dt) M(q0)`` (``K_D``'s share ``dt lambda_max(M^-1 K_D) = 1.2``) the
    layer's share is what the exact loop's budget ``2 sin(pi/4)`` leaves, ``1.414 - 1.2 < 0.5``:
    the cap is ``dt lambda_max(M^-1) / (2 sin(pi/4) - 1.2)``
    (P = I, M from CRBA at the first step's q), whether ``K_D`` was given to the constructor
    or assigned after the first step.  Mutants: "the budget ignores K_D" (built) and
    "LayerCap.derive keeps K_D's share of the first K_D" (assigned)."""
    robot = cached_robot("twolink")
    dt = 1e-3
    q0 = pin.neutral(robot.model) + 0.3
    m = _mass(robot, q0)
    k_d = (1.2 / dt) * m
    ctrl = RobustFEL(
        robot, dt=dt, loop=Loop.exact(), parts=(LayerCap(),), K_D=k_d if when == "built" else None
    )
    zero = np.zeros(robot.nv)
    ctrl.step(0.0, q0, zero, q0, zero, zero)
    if when == "assigned":
        ctrl.K_D = k_d
    share = 2 * np.sin(np.pi / 4) - 1.2
    expected = dt * float(np.linalg.eigvalsh(np.linalg.inv(m)).max()) / share
    assert ctrl.parts[0].cap == pytest.approx(expected, rel=1e-9)


YAW_URDF = """<robot name="yaw">
  <link name="base"/>
  <link name="arm">
    <inertial><origin xyz="0.5 0 0"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="yaw" type="continuous">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
  </joint>
</robot>
"""


def test_divergence_torque_scale_is_the_inertia_term_without_limit_or_gravity(
    tmp_path: Path,
) -> None:
    """A vertical-axis joint with no effort limit and no gravity torque gets the torque scale
    ``M_ii a_ref = (m r^2 + I_zz) 10 = (2 0.5^2 + 0.01) 10 = 5.1`` N m, bound 100 x that.
    Mutant: "divergence torque scale without the inertia term"."""
    path = tmp_path / "yaw.urdf"
    path.write_text(YAW_URDF)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the audit warns that the joint has no <limit>
        robot = load_robot(path)
    limits = DivergenceLimits.of(robot, robot.neutral())
    assert limits.torque_scale[0] == pytest.approx(5.1, rel=1e-12)
    assert limits.torque[0] == pytest.approx(510.0, rel=1e-12)


def test_adaptive_fel_weight_leak_pulls_towards_theta0(
    cached_robot: Callable[[str], Robot],
) -> None:
    """AdaptiveFEL with ``sigma_theta > 0``: one step moves the weights by ``dt Gamma (Y^T s -
    sigma_theta (theta_hat - theta0))``, ``Y = Y_SL(q, v, v_r, a_r)``, from weights off
    ``theta0``.  Mutant: "AdaptiveFEL's weight leak sigma_theta pushes away from theta0"."""
    from rfel_pin.controllers import AdaptiveFEL

    robot = cached_robot("twolink")
    ctrl = AdaptiveFEL(robot, dt=1e-3, sigma_theta=0.5)
    offset = np.linspace(-1.0, 1.0, ctrl.theta_hat.size)
    ctrl.theta_hat = ctrl.theta0 + offset
    q = pin.neutral(robot.model) + 0.3
    q_d, v, v_d, a_d = q + 0.02, np.array([0.1, -0.2]), np.array([0.3, 0.1]), np.array([1.0, 0.5])
    e, e_dot, s, v_r, a_r = ctrl.reference_signals(q, v, q_d, v_d, a_d)
    Y = ctrl.basis.slotine_li(q, v, v_r, a_r)
    expected = ctrl.theta_hat + 1e-3 * ctrl.Gamma @ (Y.T @ s - 0.5 * offset)
    ctrl.step(0.0, q, v, q_d, v_d, a_d)
    np.testing.assert_allclose(ctrl.theta_hat, expected, rtol=1e-12, atol=1e-14)


def test_weighted_norm_default_is_the_joint_inertia_scales(
    cached_robot: Callable[[str], Robot],
) -> None:
    """The default parts' norm weight is ``P = diag(m) / max(m)``, ``m`` the joints' inertia
    scales (``robot_scales(robot, dt).m``); without WeightedNorm it is ``I``.  Mutants:
    "WeightedNorm's default P is I" and "the law ignores WeightedNorm (P = I)"."""
    from rfel_pin.controllers.defaults import robot_scales
    from rfel_pin.controllers.parts import DEFAULT_PARTS, WeightedNorm, without

    robot = cached_robot("panda")
    m = robot_scales(robot, 1e-3).m
    np.testing.assert_allclose(RobustFEL(robot, dt=1e-3).P, np.diag(m / m.max()), rtol=1e-12)
    bare = RobustFEL(robot, dt=1e-3, parts=without(DEFAULT_PARTS, WeightedNorm))
    np.testing.assert_array_equal(bare.P, np.eye(robot.nv))
