"""RobustFEL's hybrid model (the default, docs/math.md §9.13) against the desired model alone.

For twolink, Panda and UR5 in the paper scenario, the paper scenario without friction and
the robustness scenario (RobustFEL's other defaults, from rest at ``q_d(0)``, 4 s): the
last-period Cartesian RMS [mm] and the largest bound estimate ``rho_hat`` [N m] of each.
The Panda without friction is the case where the hybrid model's first form, its damping
through the learned inertia, burst (rho_hat 1.5e5 N m, 2.55 mm).

Usage::

    PYTHONPATH=$PWD .venv/bin/python benchmarks/hybrid_vs_desired.py
"""

from __future__ import annotations

import rfel_pin
from rfel_pin.controllers import RobustFEL
from rfel_pin.simulation import paper_scenario, robustness_scenario, simulate
from rfel_pin.trajectories import CircleTrajectory

DURATION = 4.0


def main() -> None:
    print("| arm | scenario | hybrid: RMS [mm], max rho_hat | desired: RMS [mm], max rho_hat |")
    print("|---|---|---|---|")
    scenarios = {
        "paper": paper_scenario(),
        "paper without friction": paper_scenario(friction=False),
        "robustness": robustness_scenario(),
    }
    for arm in ("twolink", "panda", "ur5"):
        robot = rfel_pin.load_robot(arm)
        circle = CircleTrajectory.paper(robot) if arm == "twolink" else CircleTrajectory(robot)
        for label, scenario in scenarios.items():
            cells = []
            for regressor in ("hybrid", "desired"):
                ctrl = RobustFEL(robot, dt=1e-3, regressor=regressor)
                result = simulate(
                    robot, ctrl, circle, DURATION, scenario=scenario, on_divergence="stop"
                )
                rms = 1e3 * result.metrics()["rms_cart_last"]
                cells.append(f"{rms:.3f}, {result.rho_hat.max():.3g}")
            print(f"| {arm} | {label} | {cells[0]} | {cells[1]} |")


if __name__ == "__main__":
    main()
