"""Which columns FrictionIdentifier should pull: the friction columns (the part) or every column
of the fit, each within its own error bound (a counterfactual defined here, not a part).

The fit is of the whole model already; the part pulls only the friction columns towards it.
``EveryColumn`` pulls all of them, each to within ``sqrt((A^-1)_jj)`` times the residual's
energy of the fit (the bound of the part's docstring, per column), so a direction the path
does not excite stays with (20).  With every column pulled the coupling ``Gamma Gamma^-1`` is
the identity.

Runs: :func:`~rfel_pin.simulation.robustness_scenario` on the two-link arm and the Panda
(exact sensors, +-20 % inertial parameters, 10 s; the Cartesian RMS error over the last
period [mm]), loops of ``benchmarks/delay_grid.py`` (its loop, the loop declared; joint RMS
over the last 2 s [rad]), and the first 50 draws of ``benchmarks/monte_carlo.py`` on each
arm (the median, interquartile range and largest of the draws' last-period errors [mm]).

Usage::

    python benchmarks/identifier_columns.py --out benchmarks/results/identifier_columns.md
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

from rfel_pin import CircleTrajectory, RobustFEL, load_robot, simulate
from rfel_pin.controllers.parts import DEFAULT_PARTS, FrictionIdentifier
from rfel_pin.simulation.scenario import robustness_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
import delay_grid  # noqa: E402
import monte_carlo  # noqa: E402
from joblib import Parallel, delayed  # noqa: E402


class EveryColumn(FrictionIdentifier):
    """FrictionIdentifier pulling every column of the fit, not only the friction ones."""

    def build(self, ctrl: RobustFEL) -> None:
        super().build(ctrl)
        self.F = np.arange(ctrl.basis.p, dtype=np.intp)


def variants() -> dict[str, Any]:
    return {
        "DEFAULT_PARTS": DEFAULT_PARTS,
        "+ FrictionIdentifier": (*DEFAULT_PARTS, FrictionIdentifier()),
        "+ EveryColumn": (*DEFAULT_PARTS, EveryColumn()),
    }


Cell = tuple[str, float, int, float]

#: Loops of the delay grid: (arm, dt [s], torque delay [periods], filter [Hz]).
LOOPS: tuple[Cell, ...] = (
    ("so101", 0.002, 4, 20.0),
    ("xarm7", 0.002, 4, 20.0),
    ("ur10", 0.002, 0, 20.0),
    ("ur10", 0.001, 0, 200.0),
    ("kinova", 0.001, 0, 200.0),
    ("panda", 0.001, 0, 200.0),
)


def robustness(arm: str, parts: Any) -> float:
    """The robustness scenario's Cartesian RMS over the last period [mm]."""
    robot = load_robot(arm)
    scenario = robustness_scenario()
    ctrl = RobustFEL(robot, dt=scenario.dt, parts=parts)
    circle = CircleTrajectory.paper(robot) if arm == "twolink" else CircleTrajectory(robot)
    return 1e3 * float(simulate(robot, ctrl, circle, scenario=scenario).metrics()["rms_cart_last"])


def loop(cell: Cell, parts: Any, controller: str = "robust_fel") -> float:
    """A delay-grid loop's joint RMS [rad] with these parts."""
    arm, dt, delay, cutoff = cell
    delay_grid.PARTS["columns"] = parts
    return delay_grid.run(arm, dt, delay, cutoff, controller, gains="derived", norm="columns").rms


def draws(arm: str, count: int, added: tuple[Any, ...]) -> list[float]:
    """The Monte-Carlo draws ``0 .. count - 1`` of ``benchmarks/monte_carlo.py`` (6 s), with
    these parts added to the defaults: each draw's last-period Cartesian RMS [mm]."""
    rows = Parallel(n_jobs=2)(
        delayed(monte_carlo.run_one)(arm, seed, "robust_fel", 6.0, added=added)
        for seed in range(count)
    )
    return [row["rms_cart_last_mm"] for row in rows]


def report() -> str:
    names = list(variants())
    rows = ["| run | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for arm in ("twolink", "panda"):
        cells = [f"{robustness(arm, p):.4f}" for p in variants().values()]
        rows.append(f"| robustness, {arm} [mm] | " + " | ".join(cells) + " |")
        print(rows[-1], flush=True)
    for cell in LOOPS:
        ct = loop(cell, DEFAULT_PARTS, "computed_torque")
        values = [loop(cell, p) for p in variants().values()]
        cells = [f"{v:.3e} ({v / ct:.2f}x CT)" for v in values]
        arm, dt, delay, cutoff = cell
        label = f"{arm}, {1e3 * dt:g} ms, {delay} periods, {cutoff:g} Hz [rad]"
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
        print(rows[-1], flush=True)
    for arm, count in (("twolink", 50), ("panda", 50)):
        cells = []
        for parts in variants().values():
            added = tuple(parts[len(DEFAULT_PARTS) :])  # what each variant adds to the defaults
            mm = np.array(draws(arm, count, added))
            q1, q3 = np.percentile(mm, [25, 75])
            cells.append(f"{np.median(mm):.3f} ({q1:.3f}-{q3:.3f}, max {mm.max():.3f})")
        label = f"Monte Carlo, {arm}, draws 0-{count - 1}: median (IQR, max) [mm]"
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
        print(rows[-1], flush=True)
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    text = report()
    if args.out:
        command = "python benchmarks/identifier_columns.py " + " ".join(argv or sys.argv[1:])
        args.out.write_text(f"Made by `{command}`.\n\n{text}\n", encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
