"""The FrictionIdentifier part: its fit against the plant's own friction, the alignment with
the declared torque delay, the proof's decrease of the weights' energy written here, the
periods a saturation leaves out, the delay grid's loops it closes, and the documents' figures."""

from __future__ import annotations

import json
import math
import warnings
from collections import deque
from pathlib import Path

import numpy as np
import pytest
from bench_scripts import script

from rfel_pin import CircleTrajectory, Plant, RobustFEL, load_robot
from rfel_pin.controllers.parts import DEFAULT_PARTS, FrictionIdentifier
from rfel_pin.exceptions import InvalidInput
from rfel_pin.loop import Loop, loop_bandwidths

B = 0.5  # the plant's viscous friction [N m s/rad], every joint
DT = 0.001


def _controller(robot, torque_periods: int = 0) -> RobustFEL:
    loop = Loop(torque_delay=torque_periods * DT)
    parts = (*DEFAULT_PARTS, FrictionIdentifier())
    return RobustFEL(robot, dt=DT, loop=loop, theta0="nominal", parts=parts)


def _identifier(ctrl: RobustFEL) -> FrictionIdentifier:
    (part,) = [p for p in ctrl.parts if isinstance(p, FrictionIdentifier)]
    return part


def _track(
    ctrl: RobustFEL, duration: float, delay: int = 0, saturate_at: int = -1, disturbance=None
) -> None:
    """The paper's circle in a loop of exact sensors whose torque is applied ``delay`` periods
    late; at step ``saturate_at`` the controller is told the torque clipped."""
    robot = ctrl.robot
    plant = Plant(robot, friction_v=B, disturbance=disturbance)
    traj = CircleTrajectory.paper(robot)
    q, _, _ = traj.sample(0.0)
    q, v = np.array(q, dtype=float), np.zeros(robot.nv)
    line: deque[np.ndarray] = deque()
    substeps = plant.auto_substeps(q, DT)
    for k in range(int(round(duration / DT))):
        t = k * DT
        q_d, v_d, a_d = traj.sample(t)
        line.append(np.array(ctrl.step(t, q, v, q_d, v_d, a_d)))
        u = line.popleft() if len(line) > delay else np.zeros(robot.nv)
        u, clipped = plant.saturate(u)
        ctrl.report_saturation(clipped or k == saturate_at)
        q, v = plant.advance(q, v, u, t, DT, substeps)


@pytest.fixture(scope="module")
def twolink():
    return load_robot("twolink")


def test_fits_the_plants_friction_on_the_exact_loop(twolink) -> None:
    ctrl = _controller(twolink)
    _track(ctrl, 3.0)
    part = _identifier(ctrl)
    friction = part.fit[part.F]  # the fit's viscous, then Coulomb, weights
    viscous, coulomb = friction[: twolink.nv], friction[twolink.nv :]
    np.testing.assert_allclose(viscous, B, rtol=5e-3)
    assert np.abs(coulomb).max() < 1e-3  # [N m]: the plant has none
    # the weights' friction columns have followed the fit
    np.testing.assert_allclose(ctrl.theta_hat[part.F][: twolink.nv], B, rtol=0.01)


def test_the_declared_torque_delay_aligns_the_fit(twolink) -> None:
    declared = _controller(twolink, torque_periods=3)
    _track(declared, 3.0, delay=3)
    part = _identifier(declared)
    np.testing.assert_allclose(part.fit[part.F][: twolink.nv], B, rtol=5e-3)
    aligned = np.abs(part.fit[part.F][: twolink.nv] - B).max()
    # the same loop declared without its delay pairs each torque with the wrong motion
    undeclared = _controller(twolink, torque_periods=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the loop may also be told it is worse than declared
        _track(undeclared, 3.0, delay=3)
    part = _identifier(undeclared)
    assert np.abs(part.fit[part.F][: twolink.nv] - B).max() > 10.0 * aligned


def test_the_error_bound_holds_under_a_constant_disturbance(twolink) -> None:
    """A constant torque outside the basis, correlated over the whole run, biases the fit;
    the bias stays within ``e_F``, the bound of Cauchy-Schwarz (a white-noise standard error,
    ``sqrt(2 / (lam_f nv T))`` times smaller here, does not hold it)."""
    ctrl = _controller(twolink)
    _track(ctrl, 3.0, disturbance=lambda t: np.array([0.5, 0.5]))  # [N m]
    part = _identifier(ctrl)
    error = np.abs(part.fit[part.F] - np.r_[np.full(twolink.nv, B), np.zeros(twolink.nv)])
    assert error.max() > 1e-3  # the disturbance does bias the fit
    assert (error <= part.spread).all(), (error, part.spread)


def test_the_filter_runs_at_the_references_frequency(twolink) -> None:
    """``lam_f = sqrt(sum ||a_d||^2 / sum ||v_d||^2)`` over the samples fitted so far."""
    ctrl = _controller(twolink)
    _track(ctrl, 1.0)
    part = _identifier(ctrl)
    traj = CircleTrajectory.paper(twolink)
    samples = [traj.sample(k * DT) for k in range(1, 1000)]  # the first has no velocity pair
    omega = math.sqrt(sum(a @ a for _, _, a in samples) / sum(v @ v for _, v, _ in samples))
    assert omega < 0.5 * part.sigma  # the budget's bound does not bind here
    assert part.bandwidth() == pytest.approx(omega, rel=1e-9)


@pytest.mark.parametrize("coupled", [True, False])
def test_the_pull_lowers_the_weights_energy_as_the_proof_says(twolink, coupled: bool) -> None:
    """With the fit exact, one pull step changes ``E = 1/2 theta_tilde^T Gamma^-1
    theta_tilde`` by ``-(h - h^2/2) theta_tilde_F^T Gamma_FF^-1 theta_tilde_F``, ``h = dt
    sigma``, for any SPD ``Gamma`` (written here from the docstring's pull)."""
    ctrl = _controller(twolink)
    rng = np.random.default_rng(3)
    p = ctrl.basis.p
    if coupled:
        A = rng.normal(size=(p, p))
        ctrl.Gamma = A @ A.T / p + 0.1 * np.eye(p)  # SPD, friction block coupled to the rest
    else:
        ctrl.Gamma = 0.7
    _track(ctrl, 0.002)  # started: the part's rates derived
    part = _identifier(ctrl)
    theta_true = rng.normal(size=p)
    part.fit = theta_true.copy()
    part.spread = np.zeros(len(part.F))  # the fit exact and certain
    theta = theta_true + rng.normal(size=p)
    after = part.weights(ctrl, theta, 0.0, 0.0)
    Gamma = np.eye(p) * ctrl.Gamma if np.isscalar(ctrl.Gamma) else ctrl.Gamma

    def energy(th: np.ndarray) -> float:
        tt = theta_true - th
        return 0.5 * float(tt @ np.linalg.solve(Gamma, tt))

    tt_F = (theta_true - theta)[part.F]
    h = DT * loop_bandwidths(ctrl.loop, DT).adaptation
    Gamma_FF = Gamma[np.ix_(part.F, part.F)]
    expected = -(h - 0.5 * h * h) * float(tt_F @ np.linalg.solve(Gamma_FF, tt_F))
    assert expected < 0.0
    assert energy(after) - energy(theta) == pytest.approx(expected, rel=1e-9)


def test_the_pull_stops_at_the_fits_error_bound(twolink) -> None:
    """A gap within ``e_F`` of the fit is left alone; a larger one is pulled towards the
    interval's edge, ``theta_F -= dt sigma sign(g) (|g| - e_F)`` for a scalar ``Gamma``."""
    ctrl = _controller(twolink)
    ctrl.Gamma = 0.5
    _track(ctrl, 0.002)
    part = _identifier(ctrl)
    k = len(part.F)
    part.fit = np.zeros(ctrl.basis.p)
    part.spread = np.full(k, 0.1)
    theta = np.zeros(ctrl.basis.p)
    gaps = np.linspace(-0.3, 0.3, k)
    theta[part.F] = gaps
    after = part.weights(ctrl, theta, 0.0, 0.0)
    h = DT * loop_bandwidths(ctrl.loop, DT).adaptation
    beyond = np.where(np.abs(gaps) > 0.1, np.sign(gaps) * (np.abs(gaps) - 0.1), 0.0)
    np.testing.assert_allclose(after[part.F], gaps - h * beyond, rtol=1e-12, atol=1e-15)
    rest = np.setdiff1d(np.arange(ctrl.basis.p), part.F)
    np.testing.assert_array_equal(after[rest], theta[rest])


def test_a_saturation_leaves_the_next_periods_out_of_the_fit(twolink) -> None:
    """After a clipped period, the fit skips the clipped torque's age (2 periods on the exact
    loop) and the filter's memory, 3 time constants of the reference's frequency."""
    ctrl = _controller(twolink)
    part = _identifier(ctrl)
    _track(ctrl, 0.5, saturate_at=499)  # the last period's torque reported clipped
    held = part.info.copy()
    traj = CircleTrajectory.paper(twolink)
    seen = [traj.sample(k * DT) for k in range(2, 500)]  # what the fit has summed
    omega = math.sqrt(sum(a @ a for _, _, a in seen) / sum(v @ v for _, v, _ in seen))
    omega = min(omega, loop_bandwidths(ctrl.loop, DT).adaptation)
    left_out = 2 + math.ceil(3.0 / (omega * DT))
    q, v = traj.sample(0.5)[0], np.full(twolink.nv, 0.1)
    for k in range(left_out + 3):
        t = 0.5 + k * DT
        ctrl.step(t, q, v + 1e-3 * k, *traj.sample(t))
        ctrl.report_saturation(False)
        if k < left_out - 3:
            np.testing.assert_array_equal(part.info, held)
    assert not np.array_equal(part.info, held)


def test_reset_forgets_the_fit(twolink) -> None:
    ctrl = _controller(twolink)
    _track(ctrl, 0.3)
    part = _identifier(ctrl)
    assert np.abs(part.info).max() > 0
    ctrl.reset()
    part = _identifier(ctrl)
    np.testing.assert_array_equal(part.fit, ctrl.theta0)
    assert not part.info.any() and not part.torques


def test_a_basis_without_friction_columns_is_a_typed_error(twolink) -> None:
    with pytest.raises(InvalidInput, match="friction columns"):
        RobustFEL(twolink, dt=DT, basis="pinocchio-rigid", parts=(FrictionIdentifier(),))


@pytest.mark.parametrize(
    "arm, loop",
    [
        ("so101", (0.002, 4, 20.0)),  # the defaults' worst loop: friction-dominated, slow
        ("kinova", (0.001, 0, 200.0)),  # a wide filter: the velocity's noise in the regressor
        ("ur10", (0.001, 0, 200.0)),  # the same noise: without its ridge the fit follows it
        ("ur10", (0.002, 0, 20.0)),  # a friction the path does not separate from the rest
    ],
)
def test_it_tracks_the_delay_grid_within_computed_torque_over_3(arm: str, loop: tuple) -> None:
    """Four loops of the delay grid (dt [s], torque delay [periods], filter [Hz]): RobustFEL
    with the part added tracks below computed torque's error / 3, its torque moving at most
    2x PD's per step.  On the SO-101 the defaults miss; behind the 200 Hz filter the
    velocity's noise enters the regressor, and on the UR10 a fit without the noise's ridge
    follows it past that bound."""
    grid = script("delay_grid")
    ct = grid.run(arm, *loop, "computed_torque", gains="derived")
    pd = grid.run(arm, *loop, "pd", gains="derived")
    rfel = grid.run(arm, *loop, "robust_fel", gains="derived", norm="friction")
    assert rfel.diverged is None
    assert rfel.rms <= ct.rms / 3.0
    assert rfel.tv <= 2.0 * pd.tv


REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results"


def _grid_loops() -> dict[tuple, dict]:
    """The declared grid with the part added, by loop: {controller: cell}."""
    grid = script("delay_grid")
    by_loop: dict[tuple, dict] = {}
    for half in "ab":
        text = (RESULTS / f"delay_grid_friction_identifier_{half}.md").read_text(encoding="utf-8")
        for c in grid.parse(text):
            by_loop.setdefault((c.arm, c.dt, c.delay, c.cutoff), {})[c.controller] = c
    return by_loop


def test_the_sensing_prose_is_the_grid_with_the_part() -> None:
    """docs/sensing.md §9 quotes the grid files of ``--norm friction`` and the friction
    table of the SO-101's five loops."""
    doc = " ".join((REPO / "docs" / "sensing.md").read_text(encoding="utf-8").split())
    loops = _grid_loops()
    assert len(loops) == 300
    ratios = [c["robust_fel"].rms / c["computed_torque"].rms for c in loops.values()]
    motion = [c["robust_fel"].tv / c["pd"].tv for c in loops.values()]
    diverged = sum(c["robust_fel"].diverged is not None for c in loops.values())
    within = sum(r <= 1 / 3 for r in ratios)
    assert (
        f"diverges on {diverged} of the 300 loops, tracks {within} within computed torque's "
        f"error / 3 (median ratio {np.median(ratios):.2f}, 90th percentile "
        f"{np.percentile(ratios, 90):.2f}, largest {max(ratios):.2f}) and moves its torque at "
        f"most {max(motion):.2f} times PD's per step"
    ) in doc
    rows = [
        [c.strip() for c in line.strip().strip("|").split("|")]
        for line in (RESULTS / "friction_learning_identifier.md").read_text().splitlines()
        if line.startswith("| 1 ") or line.startswith("| 2 ")
    ]
    assert len(rows) == 5
    ratio = [float(r[3]) for r in rows]
    learned = [100 * float(x) for r in rows for x in r[4].split()[:4]]
    assert (
        f"at {min(ratio):.2f}x to {max(ratio):.2f}x computed torque's error, having learned "
        f"{min(learned):.0f} to {max(learned):.0f} % of the viscous friction"
    ) in doc
    # against the defaults' grid: how often, and by how much, the part does worse
    grid = script("delay_grid")
    default = {}
    for half in "ab":
        text = (RESULTS / f"delay_grid_declared_{half}.md").read_text(encoding="utf-8")
        for c in grid.parse(text):
            default.setdefault((c.arm, c.dt, c.delay, c.cutoff), {})[c.controller] = c
    assert default.keys() == loops.keys()
    versus = {k: loops[k]["robust_fel"].rms / default[k]["robust_fel"].rms for k in loops}
    worse = [k for k, r in versus.items() if r > 1.0]
    worst = max(worse, key=versus.__getitem__)
    assert worst[0] == "twolink" and worst[3] == 20.0
    # the README's sentence: every loop with the part, the defaults' misses counted
    missed = sum(c["robust_fel"].rms > c["computed_torque"].rms / 3 for c in default.values())
    readme = " ".join((REPO / "README.md").read_text(encoding="utf-8").split())
    names = {5: "five"}
    assert within == 300 and missed in names
    assert (
        f"holds computed torque's error / 3 on every loop of the delay grid, where the "
        f"defaults miss {names[missed]}"
    ) in readme
    assert (
        f"its error is above theirs on {len(worse)} of the 300 loops, by at most "
        f"{versus[worst]:.2f}x (the two-link arm behind the 20 Hz filter)"
    ) in doc
    # the held-out Monte-Carlo draws of docs/robustness.md §6, the same seeds either way
    median, seeds = {}, {}
    for name in ("twolink_heldout", "panda_heldout", "twolink_friction_identifier",
                 "panda_friction_identifier"):  # fmt: skip
        data = json.loads((RESULTS / f"monte_carlo_{name}.json").read_text(encoding="utf-8"))
        (row,) = [r for r in data["summary"] if r["controller"] == "robust_fel"]
        median[name] = row["median_mm"]
        seeds[name] = (data["args"]["robot"], data["args"]["first_seed"], data["args"]["draws"])
        assert data["args"].get("identify_friction", False) == name.endswith("identifier")
    for arm in ("twolink", "panda"):
        assert seeds[f"{arm}_heldout"] == seeds[f"{arm}_friction_identifier"]

    def change(arm: str) -> str:
        before, after = median[f"{arm}_heldout"], median[f"{arm}_friction_identifier"]
        return f"from {before:.3f} to {after:.3f} mm"

    assert (
        f"the two-link arm's median error goes {change('twolink')} and the Panda's "
        f"{change('panda')}"
    ) in doc


def test_a_fresh_run_gives_the_exact_loop_table() -> None:
    """benchmarks/results/friction_identifier.md's first row (the paper's ideal scenario,
    both variants) from a fresh run, and the step times docs/math.md §9.20 quotes."""
    bench = script("friction_identifier")
    text = (RESULTS / "friction_identifier.md").read_text(encoding="utf-8")
    row = next(line for line in text.splitlines() if line.startswith("| paper-ideal |"))
    cols = [c.strip() for c in row.strip("|").split("|")]
    label, arm, scenario = bench.scenarios()[0]
    assert (label, arm) == (cols[0], cols[1])
    for parts, rms in zip(bench.VARIANTS.values(), (cols[2], cols[3]), strict=True):
        assert f"{bench.tracking(arm, scenario, parts)[0]:.4f}" == rms
    steps = {
        line.split("|")[1].strip(): [c.split()[0] for c in line.strip("|").split("|")[1:]]
        for line in text.splitlines()
        if line.startswith("| twolink | ") or line.startswith("| panda | ")
    }
    doc = " ".join((REPO / "docs" / "math.md").read_text(encoding="utf-8").split())
    assert (
        f"the step goes from {steps['twolink'][0]} to {steps['twolink'][1]} µs on the two-link "
        f"arm and from {steps['panda'][0]} to {steps['panda'][1]} µs on the Panda"
    ) in doc
    readme = " ".join((REPO / "README.md").read_text(encoding="utf-8").split())
    assert "for two to four times the step's time" in readme
    for before, after in steps.values():
        assert 2.0 <= float(after) / float(before) <= 4.0
