"""What the undeclared loop's assumption costs where the loop is exact.

A controller built without ``loop=`` is sized for ``Loop.assumed(dt)`` (two periods of torque
delay, a 50 Hz filter's lag; docs/math.md §10.1).  Here the same exact-sensor runs are made
with RobustFEL declared on ``Loop.exact()`` and on ``Loop.assumed(dt)`` (``simulate`` keeps a
declared loop):

* the paper scenario on the two-link arm (10 s, the paper table's figure: the end effector's
  Cartesian RMS over the last period [mm]);
* the robustness scenario (+-20 % parameters, friction) on the two-link arm and the Panda,
  seeds 1 to ``--seeds`` (the defaults were sized on seed 0): median and range of the last
  period's joint RMS [mrad].

Usage::

    PYTHONPATH=$PWD .venv/bin/python benchmarks/assumed_loop.py --out \
        benchmarks/results/assumed_loop.md
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from rfel_pin import CircleTrajectory, Loop, RobustFEL, load_robot
from rfel_pin.simulation import paper_scenario, robustness_scenario, simulate

DT = 1e-3
LOOPS = {"exact": Loop.exact(), "assumed": Loop.assumed(DT)}


def paper_row() -> dict[str, float]:
    """The paper scenario's Cartesian RMS over the last period [mm] per loop."""
    robot = load_robot("twolink")
    out = {}
    for name, loop in LOOPS.items():
        ctrl = RobustFEL(robot, dt=DT, loop=loop)
        res = simulate(robot, ctrl, CircleTrajectory.paper(robot), scenario=paper_scenario())
        out[name] = 1e3 * res.metrics()["rms_cart_last"]
    return out


def robustness_rows(arm: str, seeds: int) -> dict[str, list[float]]:
    """The robustness scenario's last-period joint RMS [mrad] per loop and seed."""
    robot = load_robot(arm)
    traj = CircleTrajectory.paper(robot) if arm == "twolink" else CircleTrajectory(robot)
    out: dict[str, list[float]] = {name: [] for name in LOOPS}
    for seed in range(1, seeds + 1):
        for name, loop in LOOPS.items():
            ctrl = RobustFEL(robot, dt=DT, loop=loop)
            res = simulate(robot, ctrl, traj, scenario=robustness_scenario(), seed=seed)
            out[name].append(1e3 * res.metrics()["rms_joint_last"])
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    start = time.perf_counter()
    paper = paper_row()
    lines = [
        "# The undeclared loop's assumption on exact sensors",
        "",
        f"Made by `python benchmarks/assumed_loop.py --seeds {args.seeds}"
        f"{' --out ' + str(args.out) if args.out else ''}` (RUNTIME). RobustFEL, default gains, "
        "declared on `Loop.exact()` or on `Loop.assumed(1 ms)` (2 ms of torque delay, "
        "3.18 ms of filter lag), exact sensors, 1 kHz.",
        "",
        "| run | Loop.exact() | Loop.assumed(dt) | ratio |",
        "|---|---|---|---|",
        f"| paper scenario, two-link, Cartesian RMS last period [mm] | {paper['exact']:.4f} | "
        f"{paper['assumed']:.4f} | {paper['assumed'] / paper['exact']:.2f} |",
    ]
    for arm in ("twolink", "panda"):
        rows = robustness_rows(arm, args.seeds)
        med = {k: statistics.median(v) for k, v in rows.items()}
        rng = {k: f"{min(v):.4g}-{max(v):.4g}" for k, v in rows.items()}
        lines.append(
            f"| robustness scenario, {arm}, joint RMS last period [mrad], median (range) over "
            f"seeds 1-{args.seeds} | {med['exact']:.4g} ({rng['exact']}) | "
            f"{med['assumed']:.4g} ({rng['assumed']}) | {med['assumed'] / med['exact']:.2f} |"
        )
    text = "\n".join(lines) + "\n"
    text = text.replace("RUNTIME", f"{time.perf_counter() - start:.0f} s")
    print(text)
    if args.out:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
