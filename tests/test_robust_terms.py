"""The bound estimate (15) and the robust term (19) alone, against their formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rfel_pin.controllers.robust_terms import bound_regressor, robust_term


def test_bound_estimate_is_the_quadratic_of_eq_15() -> None:
    """Y_rho^T a_hat = a0 + a1 ||ebar|| + a2 ||ebar||^2 for seeded a_hat and norms (the
    product RobustFEL.update forms, tested on the controller in test_laws.py)."""
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.uniform(0.0, 5.0, 3)
        x = float(rng.uniform(0.0, 3.0))
        rho = float(bound_regressor(x) @ a)
        assert rho == pytest.approx(a[0] + a[1] * x + a[2] * x * x, rel=1e-14)
        np.testing.assert_array_equal(bound_regressor(x), [1.0, x, x * x])


def test_robust_term_outer_case_has_size_rho_along_P_s() -> None:
    """rho ||s||_P > Phi: tau_r = rho P s / ||s||_P, so s^T tau_r = rho ||s||_P (eq. 19)."""
    P = np.diag([1.0, 0.25, 4.0])
    s = np.array([0.3, -0.2, 0.1])
    P_s, s_norm = P @ s, math.sqrt(s @ P @ s)
    rho = 2.0
    tau_r = robust_term(rho, P_s, s_norm, Phi=0.1)
    np.testing.assert_allclose(tau_r, rho * P_s / s_norm, rtol=1e-15)
    assert s @ tau_r == pytest.approx(rho * s_norm, rel=1e-14)


def test_robust_term_inner_case_is_linear_in_s() -> None:
    """rho ||s||_P <= Phi: tau_r = rho^2 P s / Phi, continuous with the outer case at the
    boundary rho ||s||_P = Phi."""
    P = np.eye(2)
    s = np.array([1e-3, -2e-3])
    P_s, s_norm = P @ s, math.sqrt(s @ s)
    rho = 3.0
    np.testing.assert_allclose(robust_term(rho, P_s, s_norm, Phi=1.0), rho**2 * P_s, rtol=1e-15)
    at_boundary = rho * s_norm
    inner = (rho**2 / at_boundary) * P_s
    np.testing.assert_allclose(robust_term(rho, P_s, s_norm, at_boundary), inner, rtol=1e-15)
    np.testing.assert_allclose(inner, rho * P_s / s_norm, rtol=1e-14)


def test_robust_term_is_zero_for_zero_s_even_without_a_layer() -> None:
    """s = 0 with Phi underflowed to 0 gives tau_r = 0, not a division by zero."""
    z = np.zeros(3)
    np.testing.assert_array_equal(robust_term(5.0, z, 0.0, 0.0), z)
    np.testing.assert_array_equal(robust_term(0.0, np.ones(3), 1.0, 0.0), z)
