"""How fast RobustFEL learns on every registered arm: the joint error per period of its circle.

Each arm tracks its default circle for 6 s, or three of its periods where that is longer,
under ``parameter_scale = 1.2`` (every inertial
parameter of the plant +20 % off the model) and viscous friction ``F_v = 1.0 m_i`` (scaled by
each joint's inertia, as ``robustness_scenario`` does), with RobustFEL's defaults.  Reported:
the joint RMS [rad] over each period of the circle, and whether the third period is at most
1e-3 rad.

Usage::

    PYTHONPATH=$PWD .venv/bin/python benchmarks/adaptation_rate.py \\
        --out benchmarks/results/adaptation_rate.md
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path

import numpy as np

from rfel_pin import CircleTrajectory, RobustFEL, Scenario, list_robots, load_robot, simulate
from rfel_pin.exceptions import RfelError

DURATION = 6.0


def per_period(name: str) -> list[float]:
    """Joint RMS [rad] over each whole period of the arm's default circle."""
    robot = load_robot(name)
    circle = CircleTrajectory.paper(robot) if name == "twolink" else CircleTrajectory(robot)
    period = circle.period or 2.0  # a circle always has its period
    duration = max(DURATION, 3 * period)
    scenario = Scenario(
        name="+20 % parameters, viscous friction",
        parameter_scale=1.2,
        friction_v=1.0,
        friction_relative=True,
        duration=duration,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = simulate(robot, RobustFEL(robot, dt=scenario.dt), circle, scenario=scenario)
    out = []
    for k in range(int(round(duration / period))):
        w = (result.t >= k * period) & (result.t < (k + 1) * period)
        out.append(math.sqrt(float(np.mean(np.sum(result.e[w] ** 2, axis=1)))))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=None, help="write the table here")
    parser.add_argument("--robots", default=",".join(list_robots()), help="comma-separated")
    args = parser.parse_args(argv)
    lines = ["| arm | joint RMS per period [rad] | third period <= 1e-3 rad |", "|---|---|---|"]
    for name in args.robots.split(","):
        try:
            rms = per_period(name)
        except RfelError as exc:
            lines.append(f"| {name} | refused: {type(exc).__name__} | |")
            continue
        third = "yes" if len(rms) >= 3 and rms[2] <= 1e-3 else "no"
        lines.append(f"| {name} | {', '.join(f'{r:.2e}' for r in rms)} | {third} |")
        print(lines[-1], flush=True)
    text = "\n".join(lines)
    if args.out:
        args.out.write_text(
            "# RobustFEL's joint error per period of the circle, +20 % parameters and viscous "
            "friction, 6 s or three periods\n\n"
            "`PYTHONPATH=$PWD .venv/bin/python benchmarks/adaptation_rate.py "
            f"--out {args.out}`\n\n{text}\n"
        )
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
