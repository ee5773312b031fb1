"""RobustFEL's default parts against the same without ``HybridDamping`` (docs/math.md §9.13).

For twolink, Panda and UR5 in the paper scenario, the paper scenario without friction and
the robustness scenario (RobustFEL's other defaults, from rest at ``q_d(0)``, 4 s): the
last-period Cartesian RMS [mm] and the largest bound estimate ``rho_hat`` [N m] of each.
"hybrid" is ``DEFAULT_PARTS`` (the desired regressor plus the URDF's ``k M0 Lambda edot``),
"desired" is ``without(DEFAULT_PARTS, HybridDamping)`` (the desired regressor alone).  The
Panda without friction is the case where the hybrid damping's first form, its damping
through the learned inertia, burst (rho_hat 1.5e5 N m, 2.55 mm).

Usage::

    PYTHONPATH=$PWD .venv/bin/python benchmarks/hybrid_vs_desired.py
"""

from __future__ import annotations

import argparse

import rfel_pin
from rfel_pin.controllers import RobustFEL
from rfel_pin.controllers.parts import DEFAULT_PARTS, HybridDamping, without
from rfel_pin.simulation import paper_scenario, robustness_scenario, simulate
from rfel_pin.trajectories import CircleTrajectory

DURATION = 4.0

#: The compared parts, by column.
VARIANTS = {"hybrid": DEFAULT_PARTS, "desired": without(DEFAULT_PARTS, HybridDamping)}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=DURATION, help="simulated s per run")
    parser.add_argument("--arms", nargs="+", default=["twolink", "panda", "ur5"])
    args = parser.parse_args(argv)
    print("| arm | scenario | hybrid: RMS [mm], max rho_hat | desired: RMS [mm], max rho_hat |")
    print("|---|---|---|---|")
    scenarios = {
        "paper": paper_scenario(),
        "paper without friction": paper_scenario(friction=False),
        "robustness": robustness_scenario(),
    }
    for arm in args.arms:
        robot = rfel_pin.load_robot(arm)
        circle = CircleTrajectory.paper(robot) if arm == "twolink" else CircleTrajectory(robot)
        for label, scenario in scenarios.items():
            cells = []
            for parts in VARIANTS.values():
                ctrl = RobustFEL(robot, dt=1e-3, parts=parts)
                result = simulate(
                    robot, ctrl, circle, args.duration, scenario=scenario, on_divergence="stop"
                )
                rms = 1e3 * result.metrics()["rms_cart_last"]
                cells.append(f"{rms:.3f}, {result.rho_hat.max():.3g}")
            print(f"| {arm} | {label} | {cells[0]} | {cells[1]} |")


if __name__ == "__main__":
    main()
