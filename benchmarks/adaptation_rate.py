"""How fast RobustFEL learns on every registered arm: the joint error per period of its circle.

Each arm tracks its default circle for 6 s, or three of its periods where that is longer,
under ``parameter_scale = 1.2`` (every inertial
parameter of the plant +20 % off the model) and viscous friction ``F_v = 1.0 m_i`` (scaled by
each joint's inertia, as ``robustness_scenario`` does), with RobustFEL's defaults.  Reported:
the joint RMS [rad] over each period of the circle, and whether the third period is at most
1e-3 rad.  ``--gamma-scale a,b`` repeats each run with ``Gamma`` that many times its default
(the default's adaptation loop oscillates near ``kappa / 3``; ``x`` times it, near
``sqrt(x) kappa / 3``), one row per arm and scale; ``--without LayerCap`` runs each without
the named default parts (``rfel_pin.controllers.parts.without``); ``--norm inertia`` with
``WeightedNorm(P="inertia")`` in place of the default weight.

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
from typing import Any

import numpy as np

from rfel_pin import (
    CircleTrajectory,
    Loop,
    RobustFEL,
    Scenario,
    list_robots,
    load_robot,
    simulate,
)
from rfel_pin.controllers import parts
from rfel_pin.exceptions import RfelError

DURATION = 6.0


def _circle(robot: Any) -> CircleTrajectory:
    """The paper's circle on the two-link arm, the arm's default circle elsewhere."""
    return CircleTrajectory.paper(robot) if robot.name == "twolink" else CircleTrajectory(robot)


def per_period(
    name: str, gamma_scale: float = 1.0, without: tuple[str, ...] = (), norm: str = "default"
) -> list[float]:
    """Joint RMS [rad] over each whole period of the arm's default circle, with ``Gamma``
    ``gamma_scale`` times RobustFEL's default for the scenario's (exact) loop and the default
    parts less those named in ``without``, and ``WeightedNorm(P=norm)`` unless ``norm`` is
    ``"default"``."""
    robot = load_robot(name)
    circle = _circle(robot)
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
        kinds = tuple(getattr(parts, n) for n in without)
        chosen = parts.DEFAULT_PARTS
        if norm != "default":
            chosen = parts.replace(chosen, parts.WeightedNorm(P=norm))
        ctrl = RobustFEL(
            robot,
            dt=scenario.dt,
            loop=Loop.exact(),  # the scenario's loop
            parts=parts.without(chosen, *kinds),
        )
        if gamma_scale != 1.0:
            ctrl.Gamma = gamma_scale * ctrl.Gamma
        result = simulate(robot, ctrl, circle, scenario=scenario)
    out = []
    for k in range(int(round(duration / period))):
        w = (result.t >= k * period) & (result.t < (k + 1) * period)
        out.append(math.sqrt(float(np.mean(np.sum(result.e[w] ** 2, axis=1)))))
    return out


def spread(name: str) -> float:
    """``mu_max / mu_min`` of ``P^1/2 M(q0)^-1 P^1/2`` for RobustFEL's default weight ``P`` on
    the exact loop, ``q0`` the circle's start: how much slower the capped layer moves the
    slowest mode of ``s`` than the fastest (docs/math.md §9.8)."""
    robot = load_robot(name)
    circle = _circle(robot)
    M = robot.mass_matrix(circle.sample(0.0)[0])
    P = RobustFEL(robot, dt=1e-3, loop=Loop.exact()).P
    L_inv = np.linalg.inv(np.linalg.cholesky(M))
    mu = np.linalg.eigvalsh(L_inv @ P @ L_inv.T)  # the spectrum of P^1/2 M^-1 P^1/2
    return float(mu.max() / mu.min())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=None, help="write the table here")
    parser.add_argument("--robots", default=",".join(list_robots()), help="comma-separated")
    parser.add_argument("--gamma-scale", default="1", help="comma-separated Gamma factors")
    parser.add_argument("--without", default="", help="comma-separated default parts to drop")
    parser.add_argument("--norm", choices=("default", "inertia"), default="default")
    parser.add_argument("--spread", action="store_true", help="only the layer's mode spread")
    args = parser.parse_args(argv)
    if args.spread:
        print("| arm | spread mu_max / mu_min at q0 |\n|---|---|")
        for name in args.robots.split(","):
            print(f"| {name} | {spread(name):.1f} |")
        return 0
    scales = [float(x) for x in args.gamma_scale.split(",")]
    without = tuple(n for n in args.without.split(",") if n)
    unknown = [n for n in without if not isinstance(getattr(parts, n, None), type)]
    if unknown:
        parser.error(f"--without: no part named {', '.join(unknown)} in rfel_pin.controllers.parts")
    lines = [
        "| arm | Gamma x | joint RMS per period [rad] | third period <= 1e-3 rad |",
        "|---|---|---|---|",
    ]
    for name in args.robots.split(","):
        for scale in scales:
            try:
                rms = per_period(name, scale, without, args.norm)
            except RfelError as exc:
                lines.append(f"| {name} | {scale:g} | refused: {type(exc).__name__} | |")
                continue
            third = "yes" if len(rms) >= 3 and rms[2] <= 1e-3 else "no"
            cells = ", ".join(f"{r:.2e}" for r in rms)
            lines.append(f"| {name} | {scale:g} | {cells} | {third} |")
            print(lines[-1], flush=True)
    text = "\n".join(lines)
    if args.out:
        args.out.write_text(
            "# RobustFEL's joint error per period of the circle, +20 % parameters and viscous "
            "friction, 6 s or three periods\n\n"
            "`PYTHONPATH=$PWD .venv/bin/python benchmarks/adaptation_rate.py "
            f"{' '.join(argv if argv is not None else sys.argv[1:])}`\n\n{text}\n"
        )
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
