"""RobustFEL with real sensing in a user's own loop (issue 14, items 3 and 4).

The loop is benchmarks/sensing_study.py's (public API only: ``Controller.step`` and
``Plant.advance``, with the devices of a sensing preset).  The full grid (three arms, every
preset, 30 s, and the 600 s runs) is that script's; here the two-link arm under each preset.
"""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _study():  # type: ignore[no-untyped-def]
    path = ROOT / "benchmarks" / "sensing_study.py"
    spec = importlib.util.spec_from_file_location("sensing_study", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["sensing_study"] = module
    spec.loader.exec_module(module)
    return module


study = _study()


@pytest.mark.parametrize(("preset", "duration"), [("encoder16", 10.0), ("franka", 10.0)])
def test_robust_fel_beats_computed_torque_and_stays_smooth(preset: str, duration: float) -> None:
    """Under realistic sensing, RobustFEL with default gains does not diverge, its last-period
    RMS error is at most a third of computed torque's and its torque moves per step at most
    twice as much as PD's, in the same loop."""
    rfel = study.user_loop("twolink", preset, "robust_fel", duration)
    ct = study.user_loop("twolink", preset, "computed_torque", duration)
    pd = study.user_loop("twolink", preset, "pd", duration)
    assert rfel.diverged_at is None
    assert rfel.rms <= ct.rms / 3
    assert rfel.tv <= 2 * pd.tv


def test_the_docs_row_of_the_500_hz_arm_is_a_fresh_run() -> None:
    """The twolink / ur row of docs/sensing.md is what a fresh 30 s run gives: no
    divergence, TV <= 2x PD's, and RMS within computed torque's / 3 (missed by 6 % before
    lambda's default stopped halving at 500 Hz: docs/math.md §10)."""
    names = ("pd", "computed_torque", "robust_fel")  # the cells checked (of study.MAIN)
    runs = {c: study.user_loop("twolink", "ur", c, 30.0) for c in names}
    doc = (ROOT / "docs" / "sensing.md").read_text(encoding="utf-8")
    row = re.search(r"^\| twolink \| ur \|(.*)\|$", doc, re.M)
    assert row is not None, "docs/sensing.md has no twolink / ur row"
    cells = dict(zip(study.MAIN, (c.strip() for c in row.group(1).split("|")), strict=True))
    for c in names:
        assert cells[c] == f"{runs[c].rms:.2e}, {runs[c].tv:.2f}", c
    rfel = runs["robust_fel"]
    assert rfel.diverged_at is None
    assert rfel.rms <= runs["computed_torque"].rms / 3
    assert rfel.tv <= 2 * runs["pd"].tv


def _grid() -> dict[tuple[str, str, str], dict]:
    import json

    runs = json.loads((ROOT / "benchmarks/results/sensing/grid.json").read_text())
    return {(r["arm"], r["preset"], r["controller"]): r for r in runs}


#: The cells of the grid where docs/sensing.md reports RobustFEL's RMS above computed
#: torque's / 3 (with the ratio it states).
RMS_MISSES: dict[tuple[str, str], float] = {}


def test_the_committed_grid_meets_the_issue_targets() -> None:
    """Every arm and preset of the grid behind docs/sensing.md's table
    (benchmarks/results/sensing/grid.json, ``sensing_study.py --write --json``): RobustFEL did
    not diverge and its TV is at most twice PD's; its RMS is at most computed torque's / 3
    everywhere but the cells docs/sensing.md names, which miss by the ratio it states."""
    cell = _grid()
    cases = {(arm, preset) for arm, preset, _ in cell}
    assert len(cases) == len(study.ARMS) * len(study.STUDY_PRESETS)
    doc = (ROOT / "docs" / "sensing.md").read_text(encoding="utf-8")
    for arm, preset in sorted(cases):
        rfel = cell[(arm, preset, "robust_fel")]
        assert rfel["diverged_at"] is None, (arm, preset)
        ratio = rfel["rms"] / (cell[(arm, preset, "computed_torque")]["rms"] / 3)
        if (arm, preset) in RMS_MISSES:
            assert f"{ratio:.2f}" == f"{RMS_MISSES[arm, preset]:.2f}", (arm, preset, ratio)
            assert f"**{ratio:.2f}** of the bound" in doc
        else:
            assert ratio <= 1.0, (arm, preset, ratio)
        assert rfel["tv"] <= 2 * cell[(arm, preset, "pd")]["tv"], (arm, preset)


def test_the_panda_under_the_ur_preset_meets_the_smoothness_target() -> None:
    """A cell of the grid run fresh (30 s, seed 0): the Panda under the ``ur`` preset,
    RobustFEL's torque varies at most twice PD's per step, and its RMS is at most computed
    torque's / 3 (each controller built for the preset's loop)."""
    runs = {c: study.user_loop("panda", "ur", c, 30.0) for c in ("pd", "computed_torque")}
    rfel = study.user_loop("panda", "ur", "robust_fel", 30.0)
    assert rfel.diverged_at is None
    assert rfel.tv <= 2 * runs["pd"].tv
    assert rfel.rms <= runs["computed_torque"].rms / 3


def test_bound_estimate_does_not_drift_with_noise() -> None:
    """With 16-bit encoders the bound estimate ``a_hat`` stops growing: its largest norm over
    the last 6 s of a 24 s run is within 10 % of that over the 6 s before (before the fix it
    grew linearly, as the adaptation integrated the noise in ``||s||``)."""
    run = study.user_loop("twolink", "encoder16", "robust_fel", 24.0, window=6.0)
    a = [w["a"] for w in run.windows]
    assert len(a) == 4
    assert a[3] <= 1.1 * a[2]


@pytest.mark.slow
def test_weights_do_not_drift_with_noise() -> None:
    """With 16-bit encoders the weights settle: the largest ||theta_hat - theta0|| of the
    fourth minute is within 1 % of the third's, and the bound does not burst (its fourth
    minute's largest ||a_hat|| is at most the third's) (docs/sensing.md section 7)."""
    run = study.user_loop("twolink", "encoder16", "robust_fel", 240.0, window=60.0)
    theta = [w["theta"] for w in run.windows]
    a = [w["a"] for w in run.windows]
    assert run.diverged_at is None and len(theta) == 4
    assert theta[3] <= 1.01 * theta[2], theta
    assert a[3] <= a[2], a
