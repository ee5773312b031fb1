"""The loop a controller is declared to run in sizes its gains; a loop slower than declared is
named.  The user's loop here (16-bit encoders, a backward-differenced velocity through a
first-order low-pass, the torque applied some periods late, viscous friction in the plant) is
written in this file with the public API only."""

from __future__ import annotations

import math
import warnings
from collections import deque
from collections.abc import Callable

import numpy as np
import pytest
from bench_scripts import script

from rfel_pin import ComputedTorque, Loop, Plant, Robot, RobustFEL
from rfel_pin.exceptions import InvalidInput, LoopWarning, RfelError
from rfel_pin.trajectories import CircleTrajectory

DT = 1e-3


def _filter_lag(cutoff: float) -> float:
    """Low-frequency lag [s] of a backward difference (dt/2) through a first-order low-pass."""
    return DT / 2 + 1.0 / (2.0 * math.pi * cutoff)


def _user_loop(robot: Robot, ctrl: object, delay: int, cutoff: float, duration: float) -> dict:
    """Joint RMS over the last second [rad], mean torque change per step [N m], divergence."""
    plant = Plant(robot, friction_v=0.5)
    traj = CircleTrajectory(robot)
    q, v = np.array(traj.sample(0.0)[0], dtype=float), np.zeros(robot.nv)
    step = 2.0 * math.pi / 2**16  # a 16-bit encoder [rad]
    beta = 1.0 - math.exp(-2.0 * math.pi * cutoff * DT)
    line: deque[np.ndarray] = deque()
    q_prev, v_hat, prev = None, np.zeros(robot.nv), None
    sq, n_sq, tv, n = 0.0, 0, 0.0, int(round(duration / DT))
    for k in range(n):
        t = k * DT
        q_d, v_d, a_d = traj.sample(t)
        if t >= duration - 1.0:
            sq, n_sq = sq + float((q_d - q) @ (q_d - q)), n_sq + 1
        q_m = np.round(q / step) * step
        v_hat = v_hat + beta * ((v_hat if q_prev is None else (q_m - q_prev) / DT) - v_hat)
        q_prev = q_m
        try:
            tau = ctrl.step(t, q_m, v_hat, q_d, v_d, a_d)  # type: ignore[attr-defined]
        except RfelError:
            return {"diverged": True}
        tv += 0.0 if prev is None else float(np.abs(tau - prev).sum())
        prev = tau
        line.append(tau)
        applied, clipped = plant.saturate(line.popleft() if len(line) > delay else 0 * tau)
        ctrl.report_saturation(clipped)  # type: ignore[attr-defined]
        q, v = plant.advance(q, v, applied, t, DT, 1)
        if not np.isfinite(v).all() or np.abs(v).max() > 1e3:
            return {"diverged": True}
    return {"diverged": False, "rms": math.sqrt(sq / n_sq), "tv": tv / (n - 1)}


@pytest.mark.slow
def test_a_declared_delay_holds_where_the_exact_loop_chatters_and_is_named(
    cached_robot: Callable[[str], Robot],
) -> None:
    """The Panda with its torque four periods late and a 100 Hz velocity filter: RobustFEL
    sized for the exact loop chatters (its torque moves over ten times as much per step) and
    warns, naming the delay and ``loop=``; declared, it warns not, tracks at or below computed
    torque's error / 3 (computed torque on the same loop) and moves its torque less; so does
    it undeclared, on the conservative ``Loop.assumed(dt)``."""
    robot = cached_robot("panda")
    loop = Loop(torque_delay=4 * DT, velocity_lag=_filter_lag(100.0))
    with pytest.warns(LoopWarning, match=r"torque delay.*loop=") as caught:
        exact = _user_loop(robot, RobustFEL(robot, dt=DT, loop=Loop.exact()), 4, 100.0, 2.0)
    assert caught
    with warnings.catch_warnings():
        warnings.simplefilter("error", LoopWarning)
        declared = _user_loop(robot, RobustFEL(robot, dt=DT, loop=loop), 4, 100.0, 2.0)
        undeclared = _user_loop(robot, RobustFEL(robot, dt=DT), 4, 100.0, 2.0)  # assumed
    ct = _user_loop(robot, ComputedTorque(robot, dt=DT, loop=loop), 4, 100.0, 2.0)
    assert not exact["diverged"] and not declared["diverged"] and not ct["diverged"]
    assert declared["rms"] <= ct["rms"] / 3, (declared, ct)
    assert exact["tv"] > 5 * declared["tv"], (exact, declared)
    assert not undeclared["diverged"] and undeclared["rms"] <= ct["rms"] / 3, (undeclared, ct)
    assert exact["tv"] > 5 * undeclared["tv"], (exact, undeclared)


def test_the_loop_sets_the_bandwidths(cached_robot: Callable[[str], Robot]) -> None:
    """Computed torque's K_v is the budget's kappa: min(60, 0.15/dt) and the damping limit
    (2/dt) sin((pi/2 - pi/3) / (2 delta + 1)) of the delayed loop, written here; RobustFEL on a
    loop too slow for the Panda's diagonal K_D takes the inertia's shape at the first step."""
    robot = cached_robot("panda")
    loop = Loop(torque_delay=4 * DT, velocity_lag=_filter_lag(20.0))
    delta = loop.delay / DT
    damping = 2.0 / DT * math.sin((math.pi / 2 - math.pi / 3) / (2 * delta + 1))
    kappa = min(60.0, 0.15 / DT, damping)
    assert kappa < 60.0  # the delay lowers it
    assert ComputedTorque(robot, dt=DT, loop=loop).K_v[0, 0] == pytest.approx(kappa, rel=1e-12)
    assert ComputedTorque(robot, dt=DT).K_v[0, 0] == pytest.approx(60.0)
    ctrl = RobustFEL(robot, dt=DT, loop=loop)
    q0 = CircleTrajectory(robot).q_start
    ctrl.step(0.0, q0, np.zeros(robot.nv), q0, np.zeros(robot.nv), np.zeros(robot.nv))
    m0 = robot.mass_matrix(q0)
    np.testing.assert_allclose(ctrl.K_D, kappa * m0, rtol=1e-10, atol=1e-12)
    assert "loop=Loop(" in repr(ctrl)


def test_a_bad_loop_is_refused(cached_robot: Callable[[str], Robot]) -> None:
    robot = cached_robot("twolink")
    with pytest.raises(InvalidInput, match="Loop"):
        RobustFEL(robot, dt=DT, loop=0.002)  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match="torque_delay"):
        Loop(torque_delay=-1e-3)


def test_the_layer_cap_takes_what_k_d_leaves_of_the_loops_budget(
    cached_robot: Callable[[str], Robot],
) -> None:
    """LayerCap's cap, written here: ``lambda_max(M0^-1 P) / layer`` with ``layer = min(1 / (2
    (delay + dt)), max(B - k_D, min(1 / (2 (delay + dt)), B) / 10))``, ``B = (2 / dt) sin((pi/2
    - pi/4) / (2 delta + 1))`` and ``k_D = lambda_max(M0^-1 K_D)``, on a delayed loop and on
    the exact one."""
    from rfel_pin.controllers.parts import LayerCap

    robot = cached_robot("twolink")
    q0 = CircleTrajectory.paper(robot).q_start
    zero = np.zeros(robot.nv)
    m0 = robot.mass_matrix(q0)
    for loop in (Loop(), Loop(torque_delay=3 * DT, velocity_lag=_filter_lag(50.0))):
        ctrl = RobustFEL(robot, dt=DT, loop=loop, parts=(LayerCap(),))
        ctrl.step(0.0, q0, zero, q0, zero, zero)
        delta = loop.delay / DT
        budget = 2.0 / DT * math.sin((math.pi / 2 - math.pi / 4) / (2 * delta + 1))
        limit = 0.5 / (loop.delay + DT)
        k_d = float(np.linalg.eigvals(np.linalg.solve(m0, ctrl.K_D)).real.max())
        layer = min(limit, max(budget - k_d, 0.1 * min(limit, budget)))
        expected = float(np.linalg.eigvals(np.linalg.solve(m0, ctrl.P)).real.max()) / layer
        assert ctrl.parts[0].cap == pytest.approx(expected, rel=1e-9), loop


def test_the_declared_delay_grid_is_what_docs_say_and_a_fresh_run_gives_its_row() -> None:
    """docs/sensing.md's delay-grid block is the summary of the two tables in
    benchmarks/results/, and a fresh run of one loop of them (the two-link arm at 500 Hz,
    4 periods of torque delay, a 100 Hz filter) gives that row's figures to their printed
    digits."""
    grid = script("delay_grid")
    doc = grid.SENSING_DOC.read_text(encoding="utf-8")
    assert grid.write_block(doc, grid.render_block()) == doc, (
        "docs/sensing.md's delay-grid block is stale: python benchmarks/delay_grid.py "
        "--summary --write"
    )
    cells = [c for path in grid.DECLARED for c in grid.parse(path.read_text(encoding="utf-8"))]
    total = next(x for x in grid.summary(cells).splitlines() if x.startswith("| all |"))
    loops, diverged, tv, third = (int(x) for x in total.split("|")[2:6])
    prose = " ".join(doc.split())
    assert f"RobustFEL diverges on none of the {loops} loops" in prose and diverged == 0
    assert f"at most 2x PD's on {loops - tv} of them" in prose
    assert f"at most computed torque's / 3 on {loops - third} loops" in prose
    published = {
        c.controller: c
        for c in grid.parse(grid.DECLARED[0].read_text(encoding="utf-8"))
        if (c.arm, c.dt, c.delay, c.cutoff) == ("twolink", 2e-3, 4, 100.0)
    }
    assert set(published) == set(grid.CONTROLLERS)
    for name, cell in published.items():
        fresh = grid.run("twolink", 2e-3, 4, 100.0, name, "derived")
        assert fresh.diverged is None
        assert grid.fmt(fresh) == grid.fmt(cell), (name, fresh, cell)


def test_the_delay_grid_misses_docs_name_are_the_tables() -> None:
    """docs/sensing.md §9's list of misses (loops above computed torque's error / 3, per
    arm, with their range of ratios; no torque-motion miss; the median ratio), the Panda's
    four 500 Hz loops with 3-4 periods of delay it names, and the margin check of
    benchmarks/results/fitted_damping_path.md (RobustFEL built for 1.5x the delays) are what
    the committed tables give."""
    grid = script("delay_grid")
    doc = " ".join(grid.SENSING_DOC.read_text(encoding="utf-8").split())
    cells = [c for path in grid.DECLARED for c in grid.parse(path.read_text(encoding="utf-8"))]
    by_loop: dict[tuple, dict] = {}
    for c in cells:
        by_loop.setdefault((c.arm, c.dt, c.delay, c.cutoff), {})[c.controller] = c
    ratios = {k: v["robust_fel"].rms / v["computed_torque"].rms for k, v in by_loop.items()}
    median = sorted(ratios.values())[len(ratios) // 2]
    assert f"on {sum(r <= 1 / 3 for r in ratios.values())} loops (median ratio {median:.2f})" in doc
    misses = sorted(r for k, r in ratios.items() if k[0] == "so101" and r > 1 / 3)
    assert f"({len(misses)} loops, {misses[0]:.2f}x to {misses[-1]:.2f}x" in doc
    others = [k for k, r in ratios.items() if r > 1 / 3 and k[0] != "so101"]
    assert others == []
    assert not [k for k, v in by_loop.items() if v["robust_fel"].tv > 2 * v["pd"].tv]
    fixed = [r for k, r in ratios.items() if k[0] == "panda" and k[1:3] in ((2e-3, 3), (2e-3, 4))
             and k[3] in (100.0, 200.0)]  # fmt: skip
    assert len(fixed) == 4
    assert f"it now tracks those loops at {min(fixed):.2f}x to {max(fixed):.2f}x" in doc
    path_doc = grid.DECLARED[0].parent / "fitted_damping_path.md"
    text = " ".join(path_doc.read_text(encoding="utf-8").split())
    assert f"the 4 loops track at {min(fixed):.2f}–{max(fixed):.2f}x CT's error" in text
    margin_table = grid.DECLARED[0].parent / "delay_grid_panda_margin.md"
    margin = grid.parse(margin_table.read_text(encoding="utf-8"))
    scaled = [c.rms for c in margin if c.controller == "robust_fel"]
    stated = f"at {min(scaled):.1e} to {max(scaled):.1e} rad".replace("e-03", "e-3")
    assert stated in text
