"""The capped layer sized at the start pose (benchmarks/results/layer_cap_path.md): the mode
ratios along the circles from the inertia computed here, the inertia weight's burst on the
Panda, and the docs' figures."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from bench_scripts import script

from rfel_pin import CircleTrajectory, RobustFEL, load_robot
from rfel_pin.controllers.parts import DEFAULT_PARTS, WeightedNorm, replace
from rfel_pin.exceptions import LoopWarning
from rfel_pin.simulation import robustness_scenario, simulate

REPO = Path(__file__).resolve().parents[1]
TABLE = REPO / "benchmarks" / "results" / "layer_cap_path_table.md"


def _table() -> tuple[dict[str, tuple[float, float]], dict[str, list[str]]]:
    """The ratio table (arm -> default, inertia) and the Panda runs' rows (weight -> cells)."""
    ratios, runs = {}, {}
    for line in TABLE.read_text(encoding="utf-8").splitlines():
        cols = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cols) == 3 and cols[1].replace(".", "").isdigit():
            ratios[cols[0]] = (float(cols[1]), float(cols[2]))
        elif len(cols) == 7 and cols[0] in ("inertia", "default"):
            runs[cols[0]] = cols
    return ratios, runs


def _fastest(P: np.ndarray, M: np.ndarray) -> float:
    """``lambda_max(P^1/2 M^-1 P^1/2)``, as the largest generalized eigenvalue of ``(P, M)``."""
    return float(np.max(np.linalg.eigvals(np.linalg.solve(M, P)).real))


@pytest.mark.parametrize("arm", ["panda", "xarm7", "twolink"])
def test_the_mode_ratios_are_the_inertias_along_the_circle(arm: str) -> None:
    """The table's largest ratio over 6 s of the circle, recomputed from ``M(q)`` and the
    weights written here (the spectrum of ``M^-1 P``, not the library's ``inverse_inertia``)."""
    robot = load_robot(arm)
    path = CircleTrajectory.paper(robot) if arm == "twolink" else CircleTrajectory(robot)
    q0 = path.sample(0.0)[0]
    M0 = robot.mass_matrix(q0)
    m = RobustFEL(robot, dt=1e-3).scales.m
    weights = (np.diag(m / m.max()), M0 / np.diag(M0).max())
    poses = [path.sample(t)[0] for t in np.linspace(0.0, 6.0, 301)]
    got = [max(_fastest(P, robot.mass_matrix(q)) for q in poses) / _fastest(P, M0) for P in weights]
    assert np.allclose(got, _table()[0][arm], atol=6e-3)


def test_the_inertia_weight_bursts_on_the_panda_where_the_cap_binds() -> None:
    """With the inertia weight the Panda's robustness run warns, its largest torque change
    after 1 s is at a pose where the capped mode is over 3 times its start value and the layer
    above Phi; the default weight's run does not warn.  The table's row is this run's."""
    layer_path = script("layer_path")
    robot = load_robot("panda")
    path = CircleTrajectory(robot)
    rows = _table()[1]
    for weight, warns in (("inertia", True), ("default", False)):
        parts = replace(DEFAULT_PARTS, WeightedNorm(P="inertia")) if weight == "inertia" else None
        ctrl = RobustFEL(robot, dt=1e-3, **({} if parts is None else {"parts": parts}))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = simulate(
                robot, ctrl, path, layer_path.DURATION, scenario=robustness_scenario()
            )
        assert any(issubclass(w.category, LoopWarning) for w in caught) is warns, weight
        change = np.abs(np.diff(result.tau, axis=0)).sum(axis=1)
        change[result.t[1:] < layer_path.SETTLE] = 0.0
        k = int(np.argmax(change)) + 1
        assert f"{result.t[k]:.3f}" == rows[weight][2], weight
        assert f"{change[k - 1]:.3g}" == rows[weight][3], weight
        if warns:
            q0, q = path.sample(0.0)[0], path.sample(result.t[k])[0]
            M0 = robot.mass_matrix(q0)
            P = M0 / np.diag(M0).max()
            assert _fastest(P, robot.mass_matrix(q)) / _fastest(P, M0) > 3.0
            assert result.Phi[k] > 1.5 * ctrl.Phi0 * np.exp(-ctrl.alpha * result.t[k])
            assert change[k - 1] > 10 * max(change[result.t[1:] < 5.0])


def test_the_docs_quote_the_table() -> None:
    """docs/math.md §9.10 and docs/sensing.md §9 quote the largest ratios."""
    ratios, _ = _table()
    math_doc = " ".join((REPO / "docs" / "math.md").read_text(encoding="utf-8").split())
    sensing = " ".join((REPO / "docs" / "sensing.md").read_text(encoding="utf-8").split())
    default = max(r[0] for r in ratios.values())
    inertia = max(r[1] for r in ratios.values())
    assert f"that factor is at most {default:.2f} with the default weight" in math_doc
    assert f"stays below {math.ceil(50 * default) / 100:.2f} (`c_eff ≤ 1/2`)" in math_doc
    assert f"it is up to {inertia:.2f} (the Panda)" in math_doc
    assert max(ratios, key=lambda a: ratios[a][1]) == "panda"
    assert f"reaches {ratios['panda'][1]:.2f} times its start value" in sensing
    assert f"(the default weight's: {ratios['panda'][0]:.2f})" in sensing
