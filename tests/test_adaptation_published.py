"""The adaptation-rate figures of docs/math.md §10.4 are what benchmarks/results/ holds, and a
fresh run of one arm gives its row (benchmarks/adaptation_rate.py, the exact loop)."""

from __future__ import annotations

from pathlib import Path

import pytest
from bench_scripts import script

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results"


def _rows(path: Path) -> dict[str, tuple[str, bool]]:
    """arm -> (the per-period cell as printed, third period <= 1e-3) of a table of
    adaptation_rate.py (the Γ x 1 rows)."""
    out = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        cols = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cols) == 4 and cols[1] == "1":  # arm | Gamma x | cells | met
            out[cols[0]] = (cols[2], cols[3] == "yes")
        elif len(cols) == 3 and cols[0] not in ("arm", "---"):  # arm | cells | met
            out.setdefault(cols[0], (cols[1], cols[2] == "yes"))
    return out


def test_the_counts_docs_state_are_the_tables() -> None:
    """'on 10 of 10' with the default weight and with the inertia weight, and the largest
    third period, as the two tables give them; and the delay grid's TV misses of the inertia
    weight ('on N of 300 loops')."""
    math_md = (REPO / "docs" / "math.md").read_text(encoding="utf-8")
    prose = " ".join(math_md.split())
    default = _rows(RESULTS / "adaptation_rate.md")
    inertia = _rows(RESULTS / "adaptation_rate_inertia.md")
    assert len(default) == len(inertia) == 10
    met_d = sum(met for _, met in default.values())
    met_i = sum(met for _, met in inertia.values())
    assert f"the default meets 1e-3 rad in the circle's third period on {met_d} of 10" in prose
    assert f"meets it on {met_i} of 10 arms too" in prose
    third = {arm: float(cells.split(", ")[2]) for arm, (cells, _) in default.items()}
    worst = max(third, key=third.__getitem__)
    quoted = f"the xArm 7's, {third[worst]:.1e} rad".replace("e-0", "e-")
    assert worst == "xarm7" and quoted in prose
    grid = script("delay_grid")
    merged = {}
    names = ("a", "b", "inertia_a", "inertia_b")
    for name in names:
        for c in grid.parse((RESULTS / f"delay_grid_declared_{name}.md").read_text("utf-8")):
            merged[(c.arm, c.dt, c.delay, c.cutoff, c.controller)] = c
    table = grid.summary(list(merged.values()))
    total = next(line for line in table.splitlines() if line.startswith("| all |")).split("|")
    loops, tv_misses = int(total[2]), int(total[4])
    assert f"on {tv_misses} of {loops} loops" in math_md.replace("\n  ", " ")
    sensing = (REPO / "docs" / "sensing.md").read_text(encoding="utf-8").replace("\n", " ")
    third = int(total[5])
    assert f"on {tv_misses} of {loops} loops" in sensing
    assert f"misses computed torque's error / 3 on {third}" in sensing


@pytest.mark.parametrize(
    "norm, table", [("default", "adaptation_rate.md"), ("inertia", "adaptation_rate_inertia.md")]
)
def test_a_fresh_run_gives_the_xarm7_row(norm: str, table: str) -> None:
    rate = script("adaptation_rate")
    fresh = rate.per_period("xarm7", 1.0, (), norm)
    cells = ", ".join(f"{r:.2e}" for r in fresh)
    assert cells == _rows(RESULTS / table)["xarm7"][0]


def test_the_spreads_docs_quote() -> None:
    """docs/math.md §9.8's spreads are a fresh ``spread()`` of each arm as rounded there."""
    math_md = " ".join((REPO / "docs" / "math.md").read_text(encoding="utf-8").split())
    rate = script("adaptation_rate")
    quoted = {"twolink": "3.1", "ur3": "7", "ur5": "7", "ur10": "17", "kinova": "17",
              "z1": "26", "panda": "29", "so101": "40", "xarm7": "55"}  # fmt: skip
    for arm, text in quoted.items():
        digits = len(text.split(".")[1]) if "." in text else 0
        assert f"{rate.spread(arm):.{digits}f}" == text, arm
    assert "3.1 on the two-link arm, 7 on the UR3 and UR5, 17 on the UR10 and Kinova" in math_md
