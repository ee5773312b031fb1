"""What FrictionIdentifier changes where the loop is exact: RobustFEL with the default parts and
with the part added, on the paper's scenarios and the robustness scenario, and the step's time.

Runs (``simulate`` with exact sensors, RobustFEL's defaults otherwise):

* ``paper-ideal`` and ``paper``: the two-link arm on the paper's circle, 10 s, without and with
  the paper's friction and disturbance (docs/math.md §11);
* ``robustness``: :func:`~rfel_pin.simulation.robustness_scenario` (+-20 % inertial
  parameters, friction scaled by each joint's inertia, 10 s) on the two-link arm and the
  Panda.

Figures: the Cartesian RMS error over the last period of the circle [mm] and the total torque
variation [N m], as the paper table reports them; and the wall time of ``RobustFEL.step`` [us]:
each run's median over ``--steps`` steps along the circle (exact tracking, after 200 warm-up
steps), ``--runs`` runs with the two variants alternating, reported as the median of the runs
and their range (on a shared machine, compare figures of one run).

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/friction_identifier.py \\
        --out benchmarks/results/friction_identifier.md
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from rfel_pin import CircleTrajectory, RobustFEL, load_robot, simulate
from rfel_pin.controllers.parts import DEFAULT_PARTS, FrictionIdentifier
from rfel_pin.simulation.scenario import default_scenario, robustness_scenario

VARIANTS = {
    "DEFAULT_PARTS": DEFAULT_PARTS,
    "+ FrictionIdentifier": (*DEFAULT_PARTS, FrictionIdentifier()),
}


def _circle(robot: Any) -> CircleTrajectory:
    return CircleTrajectory.paper(robot) if robot.name == "twolink" else CircleTrajectory(robot)


def scenarios() -> list[tuple[str, str, Any]]:
    """(label, arm, scenario) of the module docstring."""
    twolink = load_robot("twolink")
    return [
        ("paper-ideal", "twolink", default_scenario(twolink, friction=False, disturbance=False)),
        ("paper", "twolink", default_scenario(twolink, friction=True, disturbance=True)),
        ("robustness", "twolink", robustness_scenario()),
        ("robustness", "panda", robustness_scenario()),
    ]


def tracking(arm: str, scenario: Any, parts: Any) -> tuple[float, float]:
    """(RMS of the last period [mm], torque variation [N m]) of one run."""
    robot = load_robot(arm)
    ctrl = RobustFEL(robot, dt=scenario.dt, parts=parts)
    m = simulate(robot, ctrl, _circle(robot), scenario=scenario).metrics()
    return 1e3 * float(m["rms_cart_last"]), float(m["torque_tv"])


def step_time(arm: str, parts: Any, steps: int) -> float:
    """Median wall time of one ``RobustFEL.step`` [us] along the circle."""
    robot = load_robot(arm)
    ctrl = RobustFEL(robot, dt=1e-3, parts=parts)
    traj = _circle(robot)
    times = []
    for k in range(200 + steps):
        t = k * 1e-3
        q, v, a = traj.sample(t)
        start = time.perf_counter()
        ctrl.step(t, q, v, q, v, a)
        times.append(time.perf_counter() - start)
    return 1e6 * float(np.median(times[200:]))


def report(steps: int, runs: int) -> str:
    rows = [
        "| scenario | arm | RMS [mm], DEFAULT_PARTS | RMS [mm], + FrictionIdentifier | "
        "torque TV [N m], DEFAULT_PARTS | torque TV [N m], + FrictionIdentifier |",
        "|---|---|---|---|---|---|",
    ]
    for label, arm, scenario in scenarios():
        (r0, tv0), (r1, tv1) = (tracking(arm, scenario, p) for p in VARIANTS.values())
        rows.append(f"| {label} | {arm} | {r0:.4f} | {r1:.4f} | {tv0:.1f} | {tv1:.1f} |")
        print(rows[-1], flush=True)
    rows += [
        "",
        f"| arm | step [us], DEFAULT_PARTS, median (min-max) of {runs} runs | "
        f"step [us], + FrictionIdentifier, median (min-max) of {runs} runs |",
        "|---|---|---|",
    ]
    for arm in ("twolink", "panda"):
        times = [[step_time(arm, p, steps) for p in VARIANTS.values()] for _ in range(runs)]
        cells = [f"{np.median(t):.0f} ({min(t):.0f}-{max(t):.0f})" for t in np.array(times).T]
        rows.append(f"| {arm} | {' | '.join(cells)} |")
        print(rows[-1], flush=True)
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=3000, help="timed steps per figure")
    parser.add_argument("--runs", type=int, default=7, help="timed runs per figure")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    if args.steps <= 0 or args.runs <= 0:
        parser.error(f"--steps and --runs must be > 0; got {args.steps}, {args.runs}")
    text = report(args.steps, args.runs)
    if args.out:
        threads = os.environ.get("OPENBLAS_NUM_THREADS")
        env = f"OPENBLAS_NUM_THREADS={threads} " if threads else ""
        command = f"{env}python benchmarks/friction_identifier.py " + " ".join(argv or sys.argv[1:])
        args.out.write_text(f"Made by `{command}`.\n\n{text}\n", encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
