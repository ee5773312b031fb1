"""The friction-learning diagnosis of the SO-101's misses (benchmarks/results/friction_learning.md):
a fresh run gives its table's row, the quasi-static rate written here predicts the learned
weight, and docs/sensing.md quotes the tables."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from bench_scripts import script

from rfel_pin import load_robot
from rfel_pin.loop import loop_bandwidths

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results"
LOOP = (0.001, 3, 20.0)  # dt [s], torque delay [periods], filter cutoff [Hz]: the table's row 1


def _rows(name: str) -> list[dict[str, Any]]:
    """The rows of a table written by benchmarks/friction_learning.py."""
    rows = []
    for line in (RESULTS / name).read_text(encoding="utf-8").splitlines():
        cols = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cols) != 9 or not cols[0].replace(".", "").isdigit():
            continue
        vec = [np.array([float(x) for x in c.split()]) for c in cols[4:]]
        rows.append({
            "loop": (float(cols[0]) * 1e-3, int(cols[1]), float(cols[2])),
            "ratio": float(cols[3]),
            "learned": vec[0], "predicted": vec[1], "r": vec[2], "slowdown": vec[3],
            "share": vec[4],
        })  # fmt: skip
    return rows


@pytest.fixture(scope="module")
def fresh() -> dict[str, Any]:
    """One RobustFEL run of the grid's loop ``LOOP`` on the SO-101: its cell and controller."""
    grid = script("delay_grid")
    seen: dict[str, Any] = {}

    def observer(t: float, ctrl: Any) -> None:
        seen["ctrl"] = ctrl

    cell = grid.run("so101", *LOOP, "robust_fel", gains="derived", observer=observer)
    return {"cell": cell, "ctrl": seen["ctrl"], "grid": grid}


def test_a_fresh_run_gives_the_tables_row(fresh: dict[str, Any]) -> None:
    """The viscous weights after 6 s, as a fraction of B, are the committed row's."""
    row = next(r for r in _rows("friction_learning_default.md") if r["loop"] == LOOP)
    ctrl, n = fresh["ctrl"], 5
    viscous = np.asarray(ctrl.theta_hat)[ctrl.basis.p - 2 * n : ctrl.basis.p - n]
    assert np.allclose(viscous / fresh["grid"].FRICTION_V, row["learned"], atol=6e-4)


def test_the_quasi_static_rate_predicts_the_learned_friction(fresh: dict[str, Any]) -> None:
    """``r_k = Gamma_kk <v_k^2> [(K_D + B)^-1]_kk``, written here from the controller's gains
    and the circle's speeds: on the two heaviest joints the learned fraction is within a factor
    2 of ``1 - exp(-r T)`` (the large errors' ``Lambda e`` in ``v_r`` excite the columns a
    little more than ``v_d`` alone); and on every joint that moves, the same rate without the
    plant's damping (``B = 0``) is further from the learned fraction than this one."""
    ctrl, grid = fresh["ctrl"], fresh["grid"]
    robot = load_robot("so101")
    n, p, B = robot.nv, ctrl.basis.p, grid.FRICTION_V
    traj = grid.trajectory(robot)
    v = np.array([traj.sample(t)[1] for t in np.linspace(0.0, 6.0, 1201)])
    gamma = np.diag(ctrl.Gamma)[p - 2 * n : p - n]
    K_D = np.asarray(ctrl.K_D)
    rate = gamma * (v**2).mean(axis=0) * np.diag(np.linalg.inv(K_D + B * np.eye(n)))
    bare = gamma * (v**2).mean(axis=0) * np.diag(np.linalg.inv(K_D))
    learned = np.asarray(ctrl.theta_hat)[p - 2 * n : p - n] / B
    predicted, undamped = 1.0 - np.exp(-6.0 * rate), 1.0 - np.exp(-6.0 * bare)
    for k in (0, 1):
        assert 0.5 * predicted[k] < learned[k] < 2.0 * predicted[k], k
    for k in range(4):  # the wrist's roll (joint 5) barely moves on the circle
        miss, miss_undamped = (
            abs(np.log(learned[k] / predicted[k])),
            abs(np.log(learned[k] / undamped[k])),
        )
        assert miss < miss_undamped, k


def test_the_friction_columns_sampled_frequency_is_within_the_budget() -> None:
    """The results file's reading: at the unit-velocity samples the viscous columns'
    frequency ``sqrt(Gamma_kk max_j (M_j^-1)_kk)`` is at most ``kappa / 3`` by default, and
    above it with the friction block times 9."""
    for name, low, high in (
        ("friction_learning_default.md", 0.2, 1.0),
        ("friction_learning_gamma9.md", 0.8, 1.5),
    ):
        for row in _rows(name):
            assert (low <= row["share"]).all() and (row["share"] <= high).all(), name
    grid = script("delay_grid")
    robot = load_robot("so101")
    ctrl = grid.derived_controller("robust_fel", robot, *LOOP)
    p, n = ctrl.basis.p, robot.nv
    inverse = np.max([np.diag(np.linalg.inv(m)) for m in ctrl.scales.mass_samples], axis=0)
    omega = np.sqrt(np.diag(ctrl.Gamma)[p - 2 * n : p - n] * inverse)
    row = next(r for r in _rows("friction_learning_default.md") if r["loop"] == LOOP)
    # the table's controller had run; Gamma and the mass samples are set at construction, so
    # this unstarted one has the same
    assert np.allclose(omega / loop_bandwidths(ctrl.loop, LOOP[0]).adaptation, row["share"],
                       atol=6e-4)  # fmt: skip


def test_the_sensing_prose_is_the_friction_tables() -> None:
    """docs/sensing.md §9's SO-101 bullet: the learned fraction, the damping's slowdown, and
    the grid with the friction block of Gamma times 9."""
    doc = " ".join((REPO / "docs" / "sensing.md").read_text(encoding="utf-8").split())
    rows = _rows("friction_learning_default.md")
    learned = [100 * x for r in rows for x in r["learned"][:2]]
    assert f"It learns {min(learned):.0f} to {max(learned):.0f} % of it" in doc
    slow = [x for r in rows for x in r["slowdown"]]
    assert f"slows its rate {min(slow):.0f} to {max(slow):.0f} times" in doc
    grid = script("delay_grid")
    cells = []
    for half in "ab":
        path = RESULTS / f"delay_grid_friction_gamma9_{half}.md"
        cells += grid.parse(path.read_text(encoding="utf-8"))
    by_loop: dict[tuple, dict] = {}
    for c in cells:
        by_loop.setdefault((c.arm, c.dt, c.delay, c.cutoff), {})[c.controller] = c
    ratios = [v["robust_fel"].rms / v["computed_torque"].rms for v in by_loop.values()]
    assert len(ratios) == 300 and max(ratios) <= 1 / 3
    assert f"tracks all {len(ratios)} loops within computed torque's / 3" in doc
    assert f"(median ratio {np.median(ratios):.2f})" in doc
