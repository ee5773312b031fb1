"""Mutation testing of the core maths: break one line on purpose, run the tests that guard it.

Each mutant names a file, one or more regular expressions (tried in order; the first that
matches is replaced, once) and the tests that should catch it.  A mutant is applied to a
fresh copy of the repository in a temporary folder (the working tree is never touched), then
``pytest -x`` runs its tests there; the mutant is *killed* when a test fails, *survived* when
all pass, and *skipped* when none of its patterns occurs any more (the source was rewritten:
the report says so, and the pattern needs updating).  Patterns match the lines that express
the maths (the sign of a law, a gain, a norm), not their surroundings, so most survive a
refactoring of the code around them.

Why not mutmut or cosmic-ray: both generate thousands of syntactic mutants and run the whole
suite (or a coverage-selected part) for each; on a 2-core machine shared by several
developers that is hours, and most of their mutants (string literals, error messages) say
nothing about the paper's equations.  Named mutants with a targeted test subset run in a few
minutes and read as a list of claims.

Usage::

    .venv/bin/python benchmarks/mutation.py                     # all mutants, table on stdout
    .venv/bin/python benchmarks/mutation.py --out benchmarks/results/mutation.md
    .venv/bin/python benchmarks/mutation.py -k robust --list    # which mutants, no run

First, the targeted tests run once on an unmutated copy (``--no-baseline`` skips this): a
test that already fails would "kill" every mutant it guards, so the run stops there.  A
mutated file that no longer parses is reported as an error, not as a kill.  Exit code 0 when
every applied mutant is killed, 1 when one survived or errored, 2 when the baseline failed
(skips are reported but do not fail the run).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
#: What a copy of the repository needs to run the tests.
COPIED = (
    "rfel_pin",
    "tests",
    "robots",
    "examples",
    "docs",
    "benchmarks",
    "pyproject.toml",
    "README.md",
)

TH = "tests/test_theorems.py"
OPT = "tests/test_options.py"
MET = "tests/test_metrics.py"
LAWS = "tests/test_laws.py"
CE = "tests/test_controller_equations.py"
#: the side-by-side step of the equations, default gains (RobustFEL: DEFAULT_PARTS)
CE_RFEL = f"{CE}::test_default_step_equals_the_equations[RobustFEL-twolink]"
CE_AFEL = f"{CE}::test_default_step_equals_the_equations[AdaptiveFEL-twolink]"
CE_GAINS = f"{CE}::test_gains_changed_between_steps_take_effect"
RT = "tests/test_robust_terms.py"
TP = "tests/test_theorem_parts.py"
CTRL = "tests/test_controllers.py"
REL = "tests/test_reliability.py"
DIV = "tests/test_divergence.py"
GAINS = "tests/test_gains.py"
#: tests added for claims this script found unguarded
GUARD = "tests/test_mutation_guards.py"
STRESS = "tests/test_urdf_stress.py"
LOOP_CONTROL = "tests/test_loop_control.py"
FI = "tests/test_friction_identifier.py"
ROBUST = "rfel_pin/controllers/robust.py"
TERMS = "rfel_pin/controllers/robust_terms.py"
LEARNING = "rfel_pin/controllers/learning.py"
ADAPTIVE = "rfel_pin/controllers/adaptive.py"
#: the parts of RobustFEL (rfel_pin/controllers/parts/)
PARTS = "rfel_pin/controllers/parts"
LAYER_CAP = f"{PARTS}/layer_cap.py"
NOISE_BAND = f"{PARTS}/noise_band.py"
HYBRID = f"{PARTS}/hybrid_damping.py"
LEAKS = f"{PARTS}/leaks.py"
FREEZE = f"{PARTS}/saturation.py"
FITTED = f"{PARTS}/fitted_damping.py"
NORM = f"{PARTS}/weighted_norm.py"
DESIRED = f"{PARTS}/desired_regressor.py"
ROBOT = "rfel_pin/robot.py"
FRICTION = "rfel_pin/friction.py"
CLI = "rfel_pin/cli"


@dataclass(frozen=True)
class Mutant:
    """One deliberate bug: in ``path``, the first of ``patterns`` found becomes ``new``."""

    name: str
    path: str
    patterns: tuple[str, ...]
    new: str
    tests: tuple[str, ...]


M = Mutant
MUTANTS: tuple[Mutant, ...] = (
    # ---- learning laws (20), (30): sign and rate
    M(
        "learning law (20) sign flipped (RobustFEL)",
        ROBUST,
        (r"theta = self\.theta_hat \+ self\.dt \* _times\(self\.Gamma, Y\.T @ s\)",),
        "theta = self.theta_hat - self.dt * _times(self.Gamma, Y.T @ s)",
        (f"{TH}::test_lyapunov_22_never_increases_and_falls_at_least_as_fast_as_27",),
    ),
    M(
        "learning switched off (RobustFEL, rate x 1e-12)",
        ROBUST,
        (r"theta = self\.theta_hat \+ self\.dt \* _times\(self\.Gamma, Y\.T @ s\)",),
        "theta = self.theta_hat + 1e-12 * self.dt * _times(self.Gamma, Y.T @ s)",
        (f"{TH}::test_theorem1_learning_makes_the_error_several_times_smaller",),
    ),
    M(
        "learning law (30) sign flipped (AdaptiveFEL)",
        ADAPTIVE,
        (r"self\.theta_hat = self\.theta_hat \+ self\.dt \* rate",),
        "self.theta_hat = self.theta_hat - self.dt * rate",
        (f"{TH}::test_lyapunov_32_ideal_plant_falls_by_the_integral_of_s_kd_s",),
    ),
    M(
        "learning switched off (AdaptiveFEL, rate x 1e-12)",
        ADAPTIVE,
        (r"self\.theta_hat = self\.theta_hat \+ self\.dt \* rate",),
        "self.theta_hat = self.theta_hat + 1e-12 * self.dt * rate",
        (f"{TH}::test_theorem2_v32_falls_outside_the_ball_of_31",),
    ),
    M(
        "AdaptiveFEL's weight leak sigma_theta pushes away from theta0",
        ADAPTIVE,
        (r"gradient = gradient - self\.sigma_theta \* \(self\.theta_hat - self\.theta0\)",),
        "gradient = gradient + self.sigma_theta * (self.theta_hat - self.theta0)",
        (f"{GUARD}::test_adaptive_fel_weight_leak_pulls_towards_theta0",),
    ),
    # ---- the default adaptation gain (docs/math.md §10.4, (L8)) and MatchedLag (§9.19)
    M(
        "default Gamma's scale c twice too large",
        "rfel_pin/controllers/defaults.py",
        (r"gamma = \(kappa / 3\.0\) \*\* 2 / leverage \* shape",),
        "gamma = 2 * (kappa / 3.0) ** 2 / leverage * shape",
        ("tests/test_adaptation_gain.py::test_the_fastest_sampled_mode_is_a_third_of_kappa",),
    ),
    M(
        "default Gamma's ridge all but removed (every moved direction normalized in full)",
        "rfel_pin/controllers/defaults.py",
        (r"ridge = EXCITED \* top",),
        "ridge = 1e-12 * EXCITED * top",
        (
            "tests/test_adaptation_gain.py"
            "::test_no_gain_exceeds_the_least_by_more_than_the_ridge_allows",
        ),
    ),
    M(
        "MatchedLag compares with the desired velocity advanced, not delayed",
        "rfel_pin/controllers/parts/matched_lag.py",
        (r"v_seen = v_d - \(tau_m \+ loop\.velocity_lag\) \* a_d",),
        "v_seen = v_d + (tau_m + loop.velocity_lag) * a_d",
        (
            "tests/test_matched_lag.py::test_the_errors_compare_with_the_desired_point_as_late_as_it_is_seen",
        ),
    ),
    M(
        "MatchedLag matches the assumed loop's guessed lag too",
        "rfel_pin/controllers/parts/matched_lag.py",
        (r"if not ctrl\.loop_declared or ",),
        "if ",
        ("tests/test_matched_lag.py::test_an_exact_or_an_assumed_loop_is_not_matched",),
    ),
    M(
        "FrictionIdentifier pairs each motion with the torque one period too late",
        f"{PARTS}/friction_identifier.py",
        (r"self\.late = 1 \+ late",),
        "self.late = late",
        (f"{FI}::test_fits_the_plants_friction_on_the_exact_loop",),
    ),
    M(
        "FrictionIdentifier's regressor at the period's end instead of its midpoint",
        f"{PARTS}/friction_identifier.py",
        (r"Y = ctrl\.basis\.classic\(q_mid, v_mid, a\)",),
        "Y = ctrl.basis.classic(x.q, x.v, a)",
        (f"{FI}::test_fits_the_plants_friction_on_the_exact_loop",),
    ),
    M(
        "FrictionIdentifier's pull ignores Gamma's coupling to the friction columns",
        f"{PARTS}/friction_identifier.py",
        (r"if self\.pull is None:",),
        "if True:",
        (f"{FI}::test_the_pull_lowers_the_weights_energy_as_the_proof_says",),
    ),
    M(
        "FrictionIdentifier's regression filter at kappa/3, not the reference's frequency",
        f"{PARTS}/friction_identifier.py",
        (r"return min\(math\.sqrt\(self\.accel / self\.speed\), self\.sigma\)",),
        "return self.sigma",
        (f"{FI}::test_the_filter_runs_at_the_references_frequency",),
    ),
    M(
        "FrictionIdentifier's fit without the noise's ridge",
        f"{PARTS}/friction_identifier.py",
        (r"ridge = self\.noise \+ RIDGE \* mean",),
        "ridge = 0.0 * self.noise + RIDGE * mean",
        (f"{FI}::test_it_tracks_the_delay_grid_within_computed_torque_over_3",),
    ),
    M(
        "FrictionIdentifier pulls past the fit's error bound",
        f"{PARTS}/friction_identifier.py",
        (r"gap = np\.sign\(gap\) \* np\.maximum\(np\.abs\(gap\) - self\.spread, 0\.0\)",),
        "gap = gap",
        (f"{FI}::test_the_pull_stops_at_the_fits_error_bound",),
    ),
    M(
        "FrictionIdentifier's error bound assumes a white residual",
        f"{PARTS}/friction_identifier.py",
        (r"self\.spread = np\.sqrt\(left \* variance\)",),
        "self.spread = np.sqrt(2.0 * left / (len(self.u) * 3.0) / self.bandwidth() * variance)",
        (f"{FI}::test_the_error_bound_holds_under_a_constant_disturbance",),
    ),
    M(
        "FrictionIdentifier fits through a saturation",
        f"{PARTS}/friction_identifier.py",
        (r"            self\.skip = self\.late \+ 1 \+ memory",),
        "            pass",
        (f"{FI}::test_a_saturation_leaves_the_next_periods_out_of_the_fit",),
    ),
    # ---- filtered error and reference signals (10)
    M(
        "filtered error s = Lambda e - edot",
        LEARNING,
        (r"s=e_dot \+ lam_e,",),
        "s=-e_dot + lam_e,",
        (CE_RFEL, f"{TH}::test_lyapunov_32_ideal_plant_falls_by_the_integral_of_s_kd_s"),
    ),
    M(
        "reference velocity v_r = v_d - Lambda e",
        LEARNING,
        (r"v_r=v_d \+ lam_e,",),
        "v_r=v_d - lam_e,",
        (CE_AFEL,),
    ),
    M(
        "reference acceleration a_r = a_d - Lambda edot",
        LEARNING,
        (r"a_r=a_d \+ self\.Lambda @ e_dot,",),
        "a_r=a_d - self.Lambda @ e_dot,",
        (CE_AFEL, f"{OPT}::test_theta0_array_is_the_initial_model"),
    ),
    # ---- the Slotine-Li regressor (polarization) and the friction columns
    M(
        "polarized velocity u = (v - v_r) / 2",
        ROBOT,
        (r"u = \(v \+ v_r\) \* 0\.5",),
        "u = (v - v_r) * 0.5",
        (f"{LAWS}::test_slotine_li_regressor_is_m_a_r_plus_c_v_r_plus_g",),
    ),
    M(
        "polarized difference d = u + v_r",
        ROBOT,
        (r"d = u - v_r  #",),
        "d = u + v_r  #",
        (f"{LAWS}::test_slotine_li_regressor_is_m_a_r_plus_c_v_r_plus_g",),
    ),
    M(
        "Slotine-Li second call with gravity (g cancelled)",
        ROBOT,
        (r"y -= _regressor\(self\._model_no_gravity, data, q, d, self\._zero_v\)",),
        "y -= _regressor(self.model, data, q, d, self._zero_v)",
        (f"{LAWS}::test_slotine_li_regressor_is_m_a_r_plus_c_v_r_plus_g",),
    ),
    M(
        "Coulomb friction column unsmoothed (tanh -> identity)",
        FRICTION,
        (r"out\[rows, rows \+ n\] = smooth_sign\(w, v_eps\)",),
        "out[rows, rows + n] = w",
        (CE_RFEL,),
    ),
    M(
        "viscous friction column sign flipped",
        FRICTION,
        (r"out\[rows, rows\] = w  # diag\(w\)",),
        "out[rows, rows] = -w",
        (CE_RFEL,),
    ),
    M(
        "friction columns at the measured v instead of v_r",
        FRICTION,
        (r'if name == "reference":\n        return v_r',),
        'if name == "reference":\n        return v',
        (CE_AFEL,),
    ),
    # ---- robust term (19), P-norm, bound estimate (15), (21)/(28)
    M(
        "robust term (19) sign flipped",
        TERMS,
        (r"return \(rho_hat / s_norm\) \* P_s",),
        "return -(rho_hat / s_norm) * P_s",
        (f"{RT}::test_robust_term_outer_case_has_size_rho_along_P_s",),
    ),
    M(
        "robust term (19) inner case rho / Phi instead of rho^2 / Phi",
        TERMS,
        (r"return \(rho_hat \* rho_hat / Phi\) \* P_s",),
        "return (rho_hat / Phi) * P_s",
        (f"{RT}::test_robust_term_inner_case_is_linear_in_s",),
    ),
    M(
        "robust term (19) outer/inner switch at rho ||s|| > 2 Phi",
        TERMS,
        (r"if rho_hat \* s_norm > Phi:",),
        "if rho_hat * s_norm > 2.0 * Phi:",
        (f"{GUARD}::test_robust_term_switches_cases_exactly_at_rho_s_equal_phi",),
    ),
    M(
        "Euclidean ||s|| instead of the P-norm",
        ROBUST,
        (r"s_norm = math\.sqrt\(s @ P_s\)",),
        "s_norm = math.sqrt(s @ s)",
        (CE_RFEL,),
    ),
    M(
        "bound adaptation (21) sign flipped",
        ROBUST,
        (r"a_dot = self\.gamma \* s_bound \* Y_rho",),
        "a_dot = -self.gamma * s_bound * Y_rho",
        (f"{LAWS}::test_bound_estimate_follows_15_and_21",),
    ),
    M(
        "rho_hat (15) without its quadratic term",
        TERMS,
        (r"return np\.array\(\[1\.0, e_bar_norm, e_bar_norm \* e_bar_norm\]\)",),
        "return np.array([1.0, e_bar_norm, 0.0])",
        (f"{LAWS}::test_bound_estimate_follows_15_and_21",),
    ),
    M(
        "boundary layer never decays (Phi_dot = 0)",
        ROBUST,
        (r"self\._decay = math\.exp\(-self\.alpha \* self\.dt\)",),
        "self._decay = 1.0",
        (f"{LAWS}::test_boundary_layer_decays_at_alpha",),
    ),
    M(
        "(19) evaluated in Phi, the parts' layers ignored",
        ROBUST,
        (r"tau_r = robust_term\(rho_hat, P_s, s_norm, Phi_eff\)",),
        "tau_r = robust_term(rho_hat, P_s, s_norm, self.Phi)",
        (CE_RFEL,),
    ),
    M(
        "(19) along s instead of P s",
        ROBUST,
        (r"P_s = self\.P @ s  # \(nv,\)",),
        "P_s = s  # (nv,)",
        (CE_RFEL,),
    ),
    M(
        "(10) without the damping hooks' torque",
        ROBUST,
        (r"tau_pd = tau_pd \+ tau_h",),
        "pass",
        (f"{CTRL}::test_hybrid_model_adds_the_urdf_inertia_damping_outside_the_noise_band",),
    ),
    M(
        "the law ignores WeightedNorm (P = I)",
        ROBUST,
        (r"self\.P = norm\[-1\]\.norm\(self\) if norm else np\.eye\(robot\.nv\)",),
        "self.P = np.eye(robot.nv)",
        (f"{LAWS}::test_bound_estimate_follows_15_and_21",),
    ),
    M(
        "the law learns while a part says it must not (learns hook ignored)",
        ROBUST,
        (r"if all\(part\.learns\(self\.saturated\) for part in hooks\[\"learns\"\]\):",),
        "if True:",
        (f"{TP}::test_saturation_freeze_is_the_part_that_freezes_learning",),
    ),
    M(
        "(20)'s Y always at the desired point (the paper's measured Y ignored)",
        ROBUST,
        (r"Y = self\.basis\.slotine_li\(q, v, v_r, a_r\)",),
        "Y = self.basis.slotine_li(q_d, v_d, v_d, a_d)",
        (f"{CTRL}::test_learning_law_matches_eq_20",),
    ),
    # ---- the parts of RobustFEL (rfel_pin/controllers/parts/), one or two each
    M(
        "WeightedNorm's default P is I",
        NORM,
        (r"return ctrl\.scales\.P",),
        "return np.eye(ctrl.robot.nv)",
        (f"{GUARD}::test_weighted_norm_default_is_the_joint_inertia_scales",),
    ),
    M(
        "WeightedNorm(P) ignored (the default P)",
        NORM,
        (r"if self\.P is None or self\._inertia\(\):",),
        "if True:",
        (f"{GAINS}::test_changed_gain_equals_a_controller_built_with_it[robust_fel-P]",),
    ),
    M(
        "the derived values do not follow the gains the start hooks set",
        ROBUST,
        (r"self\.started = True\n        self\._derive\(\)",),
        "self.started = True",
        ("tests/test_weighted_norm.py::test_the_parts_order_does_not_change_the_law",),
    ),
    M(
        'WeightedNorm(P="inertia") keeps the diagonal weight',
        NORM,
        (r"ctrl\.P = M_start / float\(np\.diag\(M_start\)\.max\(\)\)",),
        "ctrl.P = ctrl.P",
        (
            "tests/test_weighted_norm.py::"
            "test_the_inertia_weight_moves_every_mode_of_the_layer_at_one_rate[xarm7]",
        ),
    ),
    M(
        "FittedDamping never fits K_D",
        FITTED,
        (r"fitted = start_damping\(ctrl\.scales, ctrl\.K_D, M_start, ctrl\.dt\)",),
        "fitted = ctrl.K_D",
        (f"{STRESS}::test_default_diagonal_damping_is_lowered_to_the_budget_at_the_start_pose",),
    ),
    M(
        "FittedDamping keeps the diagonal's Gamma on a coupled chain",
        FITTED,
        (r"if sc\.coupled and \"Gamma\" in ctrl\.defaulted:",),
        "if False:",
        (f"{STRESS}::test_default_damping_takes_the_inertia_shape_on_a_coupled_chain",),
    ),
    M(
        "FittedDamping holds the inertia's shape at the start pose (not along the path)",
        FITTED,
        (r"        self\.along_path = ctrl\.scales\.coupled",),
        "        self.along_path = False",
        (
            "tests/test_fitted_damping.py::test_a_coupled_arm_is_damped_at_kappa0_all_along_the_path",
        ),
    ),
    M(
        "FittedDamping's path shape at the measured pose q, not the desired q_d",
        ROBUST,
        (r"K_D = part\.damping_gain\(self, q_d\)",),
        "K_D = part.damping_gain(self, q)",
        (
            "tests/test_fitted_damping.py::test_a_coupled_arm_is_damped_at_kappa0_all_along_the_path",
        ),
    ),
    M(
        "FittedDamping forgets its default at reset (a second run left unfitted)",
        FITTED,
        (r"            self\.default = ctrl\.K_D  # the object the gain now holds.*",),
        "            pass",
        ("tests/test_fitted_damping.py::test_reset_forgets_the_path_shape",),
    ),
    M(
        "coupled only where a diagonal would lose half of kappa (A kappa > 2 D)",
        "rfel_pin/controllers/defaults.py",
        (r"return self\.coupling \* self\.bandwidth > self\.damping",),
        "return self.coupling * self.bandwidth > 2.0 * self.damping",
        (f"{STRESS}::test_the_diagonal_gives_way_where_it_would_have_to_be_lowered_below_kappa",),
    ),
    M(
        "LayerCap.layer returns Phi (no cap)",
        LAYER_CAP,
        (r"return max\(Phi, rho_hat \* rho_hat \* self\.cap\)",),
        "return Phi",
        (f"{OPT}::test_boundary_gain_sets_the_sampled_layer",),
    ),
    M(
        "LayerCap rho_hat * cap instead of rho_hat^2 * cap",
        LAYER_CAP,
        (r"return max\(Phi, rho_hat \* rho_hat \* self\.cap\)",),
        "return max(Phi, rho_hat * self.cap)",
        (f"{OPT}::test_boundary_gain_sets_the_sampled_layer",),
    ),
    M(
        "LayerCap ignores the declared loop (the exact loop's budget)",
        LAYER_CAP,
        (r"loop_bandwidths\(ctrl\.loop, dt\)",),
        "loop_bandwidths(type(ctrl.loop)(), dt)",
        (f"{LOOP_CONTROL}::test_the_layer_cap_takes_what_k_d_leaves_of_the_loops_budget",),
    ),
    M(
        "the layer's budget ignores K_D's share",
        "rfel_pin/loop.py",
        (r"rest = self\.budget - kd_bandwidth",),
        "rest = self.budget",
        (f"{GUARD}::test_boundary_cap_leaves_the_layer_what_k_d_leaves_of_the_loop_budget",),
    ),
    M(
        "NoiseBand dead zone removed (the bound adapts on the whole ||s||_P)",
        NOISE_BAND,
        (r"return max\(s_norm - band, 0\.0\)",),
        "return s_norm",
        (CE_RFEL,),
    ),
    M(
        "NoiseBand layer off (the layer ignores the noise level)",
        NOISE_BAND,
        (r"return max\(Phi, rho_hat \* band\)",),
        "return Phi",
        (CE_RFEL,),
    ),
    M(
        "NoiseBand level w = sqrt(nu) instead of sqrt(nu / 2)",
        NOISE_BAND,
        (r"return self\.width \* math\.sqrt\(0\.5 \* self\.power\)",),
        "return self.width * math.sqrt(self.power)",
        (CE_RFEL,),
    ),
    M(
        "DesiredRegressor evaluates Y at the measured state",
        DESIRED,
        (r"return ctrl\.basis\.slotine_li\(x\.q_d, x\.v_d, x\.v_d, x\.a_d\)",),
        "return ctrl.basis.slotine_li(x.q, x.v, x.v_r, x.a_r)",
        (CE_RFEL,),
    ),
    M(
        "HybridDamping share forced to 1 (damps inside the noise band too)",
        HYBRID,
        (r"share = damping_share\(math\.sqrt\(e_dot @ ctrl\.P @ e_dot\), band\)",),
        "share = 1.0",
        (f"{CTRL}::test_hybrid_model_adds_the_urdf_inertia_damping_outside_the_noise_band",),
    ),
    M(
        "HybridDamping with the inertia's sign flipped (a negative damping)",
        HYBRID,
        (r"M0 = ctrl\.robot\.mass_matrix\(q_d\)",),
        "M0 = -ctrl.robot.mass_matrix(q_d)",
        (f"{CTRL}::test_hybrid_model_adds_the_urdf_inertia_damping_outside_the_noise_band",),
    ),
    M(
        "WeightLeak sign flipped (pushes away from theta0)",
        LEAKS,
        (r"return theta - ctrl\.dt \* \(Gamma \* pull",),
        "return theta + ctrl.dt * (Gamma * pull",
        (CE_RFEL,),
    ),
    M(
        "WeightLeak off",
        LEAKS,
        (r"rate = self\.sigma \* \(1\.0 if s_norm <= band else band / s_norm\)",),
        "rate = 0.0",
        (CE_RFEL,),
    ),
    M(
        "BoundLeak off ((21) without the sigma-modification)",
        LEAKS,
        (r"return a_dot - self\.sigma \* a_hat",),
        "return a_dot",
        (f"{LAWS}::test_bound_estimate_follows_15_and_21",),
    ),
    M(
        "BoundLeak (28) sign flipped",
        LEAKS,
        (r"return a_dot - self\.sigma \* a_hat",),
        "return a_dot + self.sigma * a_hat",
        (CE_RFEL,),
    ),
    M(
        "SaturationFreeze never freezes",
        FREEZE,
        (r"return not saturated",),
        "return True",
        (f"{TP}::test_saturation_freeze_is_the_part_that_freezes_learning",),
    ),
    M(
        "SaturationFreeze never relaxes",
        FREEZE,
        (r"if saturated and self\.relax:",),
        "if False:",
        (f"{REL}::test_saturation_report_freezes_and_relaxes_the_estimates",),
    ),
    M(
        "Lyapunov method (22) replaced by Phi / alpha",
        ROBUST,
        (r"return \(\n\s+0\.5 \* float\(s @ M @ s\)",),
        "return self.Phi / self.alpha + 0 * (\n            0.5 * float(s @ M @ s)",
        (f"{LAWS}::test_recorded_lyapunov_is_22_and_32",),
    ),
    M(
        "Lyapunov method (32) without the weight term",
        "rfel_pin/controllers/adaptive.py",
        (r"return 0\.5 \* float\(s @ M @ s\) \+ self\._theta_energy\(theta_true\)",),
        "return 0.5 * float(s @ M @ s)",
        (f"{LAWS}::test_recorded_lyapunov_is_22_and_32",),
    ),
    # ---- gains: a changed gain re-derives what depends on it
    M(
        "Gain.__set__ does not call _derive",
        "rfel_pin/controllers/gains.py",
        (r"if obj\.__dict__\.get\(\"_built\", False\):\n\s+obj\._derive\(\)",),
        'if obj.__dict__.get("_built", False):\n            pass',
        (f"{GAINS}::test_changed_gain_equals_a_controller_built_with_it", CE_GAINS),
    ),
    M(
        "NoiseBand.derive keeps the noise mean's step of the first dt",
        NOISE_BAND,
        (r"self\.keep = 1\.0 - math\.exp\(-ctrl\.dt / self\.window\)",),
        "self.keep = getattr(self, 'keep', None) or 1.0 - math.exp(-ctrl.dt / self.window)",
        (CE_GAINS, f"{GAINS}::test_changed_gain_equals_a_controller_built_with_it"),
    ),
    M(
        "LayerCap.derive keeps K_D's share of the first K_D",
        LAYER_CAP,
        (r"k_D = sampled_gain\(self\.M_start, ctrl\.K_D, dt\) / dt",),
        "k_D = self.__dict__.setdefault('_k_D', sampled_gain(self.M_start, ctrl.K_D, dt) / dt)",
        (
            CE_GAINS,
            f"{GUARD}::test_boundary_cap_leaves_the_layer_what_k_d_leaves_of_the_loop_budget",
        ),
    ),
    # ---- the default K_D of a coupled chain (docs/math.md §9.9)
    M(
        "start_damping keeps the diagonal on a coupled M",
        "rfel_pin/controllers/defaults.py",
        (r"    if scales\.coupled:\n        return scales\.bandwidth",),
        "    if False:\n        return scales.bandwidth",
        (f"{STRESS}::test_default_damping_takes_the_inertia_shape_on_a_coupled_chain",),
    ),
    M(
        "coupled once the fit would cut kappa to a fifth, not at all",
        "rfel_pin/controllers/defaults.py",
        (r"return self\.coupling \* self\.bandwidth > self\.damping",),
        "return self.coupling * self.bandwidth > 5.0 * self.damping",
        (f"{STRESS}::test_the_diagonal_gives_way_where_it_would_have_to_be_lowered_below_kappa",),
    ),
    M(
        "coupling A taken as the share A kappa dt",
        "rfel_pin/controllers/defaults.py",
        (r"coupling = coupled / \(kappa \* dt\)",),
        "coupling = coupled",
        (f"{STRESS}::test_the_diagonal_gives_way_where_it_would_have_to_be_lowered_below_kappa",),
    ),
    # ---- options
    M(
        "ComputedTorque ignores model_robot",
        "rfel_pin/controllers/computed_torque.py",
        (r"self\.model_robot = model_robot or robot",),
        "self.model_robot = robot",
        (f"{OPT}::test_computed_torque_uses_model_robot",),
    ),
    M(
        "FEL ignores phi_on",
        "rfel_pin/controllers/fel.py",
        (r'if self\.phi_on == "desired":',),
        "if True:",
        (f"{OPT}::test_fel_phi_on_chooses_where_the_basis_is_evaluated",),
    ),
    M(
        "theta0 array ignored (zeros)",
        LEARNING,
        (r'return check\.vector\("theta0", theta0, p\)\.copy\(\)',),
        "return np.zeros(p)",
        (f"{OPT}::test_theta0_array_is_the_initial_model",),
    ),
    M(
        "locked joints locked at 0.3 rad off neutral",
        "rfel_pin/loading/load.py",
        (r"q_ref = pin\.neutral\(model\)",),
        "q_ref = pin.neutral(model) + 0.3",
        (f"{OPT}::test_locked_joints_are_locked_at_their_neutral_value",),
    ),
    # ---- metrics
    M(
        "every RMS halved",
        "rfel_pin/simulation/result.py",
        (r"return float\(np\.sqrt\(np\.mean\(x\*\*2\)\)\)",),
        "return 0.5 * float(np.sqrt(np.mean(x**2)))",
        (MET,),
    ),
    M(
        "last-window torque variation over the whole run",
        "rfel_pin/simulation/result.py",
        (r"dtau\[w\.start :\]\.sum\(\)",),
        "dtau.sum()",
        (MET,),
    ),
    M(
        "max_cart_last over the whole run",
        "rfel_pin/simulation/result.py",
        (r'"max_cart_last": float\(ec\[w\]\.max\(\)\)',),
        '"max_cart_last": float(ec.max())',
        (MET,),
    ),
    # ---- plant: saturation, friction; simulator: divergence
    M(
        "simulate does not saturate the torque",
        "rfel_pin/simulation/simulate.py",
        (r"tau, saturated = plant\.saturate\(tau_act\)",),
        "tau, saturated = tau_act, False",
        (f"{LAWS}::test_simulated_torque_never_exceeds_the_effort_limits",),
    ),
    M(
        "Plant.saturate clips at twice the torque limit",
        "rfel_pin/simulation/plant.py",
        (r"clipped = np\.minimum\(np\.maximum\(tau, -limit\), limit\)",),
        "clipped = np.minimum(np.maximum(tau, -2 * limit), 2 * limit)",
        (
            "tests/test_plant_speed.py::test_saturate_is_np_clip_with_a_per_joint_flag",
            f"{LAWS}::test_simulated_torque_never_exceeds_the_effort_limits",
        ),
    ),
    M(
        "plant friction sign flipped",
        "rfel_pin/simulation/plant.py",
        (r"return self\.friction_v \* v \+ self\.friction_c",),
        "return -self.friction_v * v - self.friction_c",
        (f"{LAWS}::test_plant_friction_is_viscous_plus_smoothed_coulomb",),
    ),
    M(
        "divergence never detected (DIVERGENCE_MARGIN infinite)",
        "rfel_pin/simulation/divergence.py",
        (r"margin = DIVERGENCE_MARGIN$",),
        'margin = float("inf")',
        (f"{LAWS}::test_divergence_stops_at_the_first_step_beyond_the_limit",),
    ),
    M(
        "divergence margin 100 -> 1000",
        "rfel_pin/simulation/divergence.py",
        (r"^DIVERGENCE_MARGIN = 100\.0$",),
        "DIVERGENCE_MARGIN = 1000.0",
        (f"{DIV}::test_the_bounds_are_the_documented_scales",),
    ),
    M(
        "divergence torque scale without the inertia term",
        "rfel_pin/simulation/divergence.py",
        (r"inertia \* REFERENCE_ACCELERATION\n",),
        "0.0 * inertia\n",
        (
            f"{DIV}::test_the_bounds_are_the_documented_scales",
            f"{GUARD}::test_divergence_torque_scale_is_the_inertia_term_without_limit_or_gravity",
        ),
    ),
    M(
        "divergence bound doubled where it is tested",
        "rfel_pin/simulation/divergence.py",
        (r"if not abs\(x\) <= bound:  # also for a NaN",),
        "if not abs(x) <= 2.0 * bound:",
        (f"{DIV}::test_a_torque_at_the_bound_passes_and_beyond_it_stops",),
    ),
    # ---- CLI flags
    M(
        "CLI without the sweep subcommand",
        f"{CLI}/commands.py",
        (r"SUBCOMMANDS = \(robots, inspect, simulate, compare, paper, sweep\)",),
        "SUBCOMMANDS = (robots, inspect, simulate, compare, paper)",
        (f"{OPT}::test_cli_sweep_help_lists_its_options_and_an_example",),
    ),
    M(
        "CLI ignores --disturbance",
        f"{CLI}/common.py",
        (r"disturbance=args\.disturbance\)",),
        "disturbance=None)",
        (f"{OPT}::test_cli_friction_and_disturbance_flags_set_the_plant",),
    ),
    M(
        "CLI ignores --friction",
        f"{CLI}/common.py",
        (r"friction = True if args\.friction is None else args\.friction",),
        "friction = True",
        (f"{OPT}::test_cli_friction_and_disturbance_flags_set_the_plant",),
    ),
    M(
        "CLI ignores --seed",
        f"{CLI}/simulate.py",
        (r"seed=args\.seed,",),
        "seed=0,",
        (f"{OPT}::test_cli_seed_draws_the_parameter_errors",),
    ),
    M(
        "CLI reads the ';' matrix syntax as one flat list",
        f"{CLI}/arguments.py",
        (r'for row in text\.split\(";"\)\]',),
        'for row in text.replace(";", ",").split(";")]',
        (f"{OPT}::test_cli_gain_matrix_syntax",),
    ),
    M(
        "CLI --version prints another version",
        f"{CLI}/commands.py",
        (r'version=f"\{PROG\} \{__version__\}"',),
        'version=f"{PROG} 0.0"',
        (f"{OPT}::test_cli_version",),
    ),
    M(
        "compare ignores --no-plot",
        f"{CLI}/compare.py",
        (r"if args\.plot and plotted:",),
        "if plotted:",
        (f"{OPT}::test_cli_no_plot_writes_the_tables_only",),
    ),
    M(
        "paper ignores --jobs",
        f"{CLI}/paper.py",
        (r"n_jobs=args\.jobs, progress=bar",),
        "n_jobs=None, progress=bar",
        (f"{OPT}::test_cli_paper_jobs_reaches_run_paper",),
    ),
    M(
        "sweep ignores --metric",
        f"{CLI}/sweep.py",
        (r"table = result\.summary\(args\.metric\)",),
        "table = result.summary()",
        (f"{OPT}::test_cli_sweep_metric_is_the_summarised_column",),
    ),
    M(
        "sweep ignores --jobs",
        f"{CLI}/sweep.py",
        (r"n_jobs=args\.jobs,",),
        "n_jobs=None,",
        (f"{OPT}::test_cli_sweep_jobs_sets_the_worker_count",),
    ),
    M(
        "sweep ignores --scheduler",
        f"{CLI}/sweep.py",
        (r"scheduler=args\.scheduler,",),
        "scheduler=None,",
        (f"{OPT}::test_cli_sweep_scheduler_is_the_address_connected_to",),
    ),
    M(
        "sweep ignores --no-plot",
        f"{CLI}/sweep.py",
        (r"if args\.plot and keys:",),
        "if keys:",
        (f"{OPT}::test_cli_no_plot_writes_the_tables_only",),
    ),
)


@dataclass
class Outcome:
    mutant: Mutant
    status: str  # "killed", "survived", "skipped", "error"
    detail: str  # the killing test, or why skipped
    seconds: float


def _copy_repo(dest: Path) -> None:
    ignore = shutil.ignore_patterns(
        "__pycache__", "*.pyc", ".pytest_cache", "out", "results", "figures", "*.png"
    )
    for name in COPIED:
        src = REPO / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=ignore)
        elif src.exists():
            shutil.copy2(src, dest / name)


def _apply(root: Path, mutant: Mutant) -> str | None:
    """Apply ``mutant`` in ``root``; returns the pattern used, or None if none matched."""
    path = root / mutant.path
    if not path.exists():
        return None
    text = path.read_text()
    for pattern in mutant.patterns:
        rx = re.compile(pattern, re.MULTILINE)
        if rx.search(text):
            mutated = rx.sub(lambda _m: mutant.new, text, count=1)
            compile(mutated, str(path), "exec")  # a mutant that does not parse kills nothing
            path.write_text(mutated)
            return pattern
    return None


def _pytest(root: Path, python: str, tests: tuple[str, ...], timeout: float) -> Any:
    env = dict(os.environ, PYTHONPATH=str(root), MPLBACKEND="Agg")
    cmd = [python, "-m", "pytest", "-x", "-q", "-rf", "-p", "no:cacheprovider", *tests]
    return subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True, timeout=timeout)


def baseline(mutants: list[Mutant], python: str, timeout: float) -> str | None:
    """Run every targeted test on an unmutated copy; the first failure, or None.  A test that
    already fails would "kill" every mutant it guards."""
    tests = tuple(dict.fromkeys(t for m in mutants for t in m.tests))
    with tempfile.TemporaryDirectory(prefix="rfel-mutant-") as tmp:
        root = Path(tmp)
        _copy_repo(root)
        present = tuple(t for t in tests if (root / t.split("::")[0]).exists())
        proc = _pytest(root, python, present, timeout * 4)
    if proc.returncode == 0:
        return None
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", proc.stdout, re.MULTILINE)
    return failed[0] if failed else (proc.stdout + proc.stderr).strip()[-300:]


def run_mutant(mutant: Mutant, python: str, timeout: float) -> Outcome:
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="rfel-mutant-") as tmp:
        root = Path(tmp)
        _copy_repo(root)
        try:
            applied = _apply(root, mutant)
        except SyntaxError as exc:
            return Outcome(mutant, "error", f"the mutated file does not parse: {exc}", 0.0)
        if applied is None:
            return Outcome(mutant, "skipped", "pattern not found (source rewritten?)", 0.0)
        missing = [t for t in mutant.tests if not (root / t.split("::")[0]).exists()]
        if missing:
            return Outcome(mutant, "skipped", f"test file missing: {missing[0]}", 0.0)
        try:
            proc = _pytest(root, python, mutant.tests, timeout)
        except subprocess.TimeoutExpired:
            return Outcome(mutant, "killed", f"timeout after {timeout:g} s", timeout)
        seconds = time.perf_counter() - start
        if proc.returncode == 0:
            return Outcome(mutant, "survived", "", seconds)
        failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", proc.stdout, re.MULTILINE)
        if proc.returncode in (4, 5) or not failed:  # usage error / nothing collected
            tail = (proc.stdout + proc.stderr).strip().splitlines()[-1:] or ["?"]
            return Outcome(mutant, "error", tail[0][:120], seconds)
        return Outcome(mutant, "killed", failed[0], seconds)


def _short(test: str) -> str:
    return test.replace("tests/", "")


def table(outcomes: list[Outcome]) -> str:
    lines = [
        "| mutant | file | tests run | result | killed by | s |",
        "|---|---|---|---|---|---|",
    ]
    for o in outcomes:
        tests = ", ".join(_short(t) for t in o.mutant.tests)
        lines.append(
            f"| {o.mutant.name} | {o.mutant.path.replace('rfel_pin/', '')} | {tests} | "
            f"{o.status} | {_short(o.detail)} | {o.seconds:.0f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("-k", default=None, help="only mutants whose name contains this")
    parser.add_argument("--list", action="store_true", help="list the mutants and exit")
    parser.add_argument("--out", type=Path, default=None, help="also write the table here")
    parser.add_argument("--timeout", type=float, default=300.0, help="per mutant [s]")
    parser.add_argument(
        "--no-baseline",
        dest="baseline",
        action="store_false",
        help="skip the check that the targeted tests pass on the unmutated tree",
    )
    args = parser.parse_args(argv)
    command = " ".join(["benchmarks/mutation.py", *(sys.argv[1:] if argv is None else argv)])
    started = time.perf_counter()
    chosen = [m for m in MUTANTS if args.k is None or args.k.lower() in m.name.lower()]
    if args.list:
        for m in chosen:
            print(f"{m.name}  [{m.path}]  -> {', '.join(m.tests)}")
        return 0
    if args.baseline:
        print("baseline: the targeted tests on the unmutated tree ...", file=sys.stderr)
        failure = baseline(chosen, sys.executable, args.timeout)
        if failure is not None:
            print(f"baseline failed ({failure}): fix the tests first", file=sys.stderr)
            return 2
    outcomes = []
    for i, m in enumerate(chosen, 1):
        o = run_mutant(m, sys.executable, args.timeout)
        print(f"[{i}/{len(chosen)}] {o.status:8s} {m.name} {o.detail}", file=sys.stderr)
        outcomes.append(o)
    text = table(outcomes)
    counts = {s: sum(o.status == s for o in outcomes) for s in ("killed", "survived", "skipped")}
    summary = (
        f"{len(outcomes)} mutants: {counts['killed']} killed, {counts['survived']} survived, "
        f"{counts['skipped']} skipped (pattern gone), "
        f"{len(outcomes) - sum(counts.values())} errors"
    )
    minutes = (time.perf_counter() - started) / 60.0
    print(text + "\n\n" + summary)
    if args.out is not None:
        args.out.write_text(
            f"# Mutation testing\n\nWritten by `{command}` on "
            f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, in {minutes:.1f} min "
            f"(the baseline included).\n\n{summary}.\n\n{text}\n"
        )
    return 0 if counts["survived"] == 0 and len(outcomes) == sum(counts.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
