"""The default joint sinusoid (``rfel-pin simulate ARM --trajectory joint``) on every
registered arm: tracked from the old centre (the middle of the joint limits) and from the
default centre (:func:`rfel_pin.trajectories.joint.default_centre`).

For each arm, under its default scenario (:func:`~rfel_pin.simulation.default_scenario`,
friction on) for the scenario's 10 s at 1 ms, each of RobustFEL, computed torque and PD with
its default gains tracks ``JointTrajectory.sinusoid(robot)`` (0.5 Hz, at most 0.2 rad per
joint): the table gives the last-period (2 s) joint RMS [mrad], before (``q0=`` the middle
of the limits) and after (the default centre).  A second table gives, at both centres, the
centre's score (the smallest eigenvalue of ``S^-1/2 M(q0) S^-1/2``) and the sampled-loop
number ``dt lambda_max(M(q0)^-1 K_D)`` of RobustFEL's default ``K_D`` (a held feedback
``K_D s`` alone is unstable above 2).

The runs are deterministic (the default scenario has no random part: no parameter error, no
noise), so each cell is one run; ``--check`` reruns the first arm's cells and asserts that
they repeat to the last bit.

Usage::

    PYTHONPATH=$PWD .venv/bin/python benchmarks/joint_default.py --check \
        > benchmarks/results/joint_default.md
    PYTHONPATH=$PWD .venv/bin/python benchmarks/joint_default.py --robots kinova --duration 4
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np
import pinocchio as pin

import rfel_pin
from rfel_pin import JointTrajectory, RobustFEL, list_robots, load_robot
from rfel_pin.comparison import run_controller
from rfel_pin.controllers import make_controller
from rfel_pin.controllers.defaults import sampled_gain
from rfel_pin.robot import Robot
from rfel_pin.simulation.scenario import default_scenario
from rfel_pin.trajectories._kinematics import middle_configuration
from rfel_pin.trajectories.joint import centre_candidates, centre_scores

CONTROLLERS = (("RobustFEL", "robust_fel"), ("ComputedTorque", "computed_torque"), ("PD", "pd"))


def scores(robot: Robot, q_before: np.ndarray, q_after: np.ndarray) -> tuple[float, float]:
    """The centre score of the old and the new centre, ``S`` from the default candidates."""
    postures = centre_candidates(robot)
    before, after = centre_scores(robot, postures, at=[q_before, q_after])
    return float(before), float(after)


def last_rms(robot: Robot, controller: str, trajectory: JointTrajectory, duration: float) -> str:
    scenario = default_scenario(robot)
    ctrl = make_controller(controller, robot, dt=scenario.dt)
    result = run_controller(robot, ctrl, scenario, trajectory=trajectory, duration=duration)
    cell = f"{1e3 * result.metrics()['rms_joint_last']:.3f}"
    return cell if result.status == "completed" else f"{cell} ({result.status})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default=",".join(list_robots()))
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    parser.add_argument("--check", action="store_true", help="rerun the first arm's cells")
    args = parser.parse_args()
    names = args.robots.split(",")
    start = time.perf_counter()
    print("# Default joint sinusoid, old centre (middle of limits) vs default centre\n")
    print(
        f"rfel_pin {rfel_pin.__version__}, pinocchio {pin.__version__}, "
        f"Python {platform.python_version()}; default scenario (friction), "
        f"{args.duration:g} s at 1 ms; last-period (2 s) joint RMS [mrad].\n"
    )
    rows, centres = [], []
    for name in names:
        robot = load_robot(name)
        before = JointTrajectory.sinusoid(robot, q0=middle_configuration(robot.model))
        after = JointTrajectory.sinusoid(robot)
        q_before, q_after = before.sample(0.0).q_d, after.sample(0.0).q_d
        for label, controller in CONTROLLERS:
            cells = [last_rms(robot, controller, t, args.duration) for t in (before, after)]
            if args.check and name == names[0]:
                again = [last_rms(robot, controller, t, args.duration) for t in (before, after)]
                assert again == cells, (name, label, cells, again)
            rows.append(f"| {name} | {label} | {cells[0]} | {cells[1]} |")
        score_before, score_after = scores(robot, q_before, q_after)
        k_d = np.diag(np.asarray(RobustFEL(robot, dt=1e-3).K_D))  # the unfitted default
        loop = [sampled_gain(robot.mass_matrix(q), k_d, 1e-3) for q in (q_before, q_after)]
        moved = "same" if np.allclose(q_before, q_after) else "moved"
        centres.append(
            f"| {name} | {score_before:.3g} | {score_after:.3g}"
            f" | {loop[0]:.2f} | {loop[1]:.2f} | {moved} |"
        )
    print("| robot | controller | before: middle of limits | after: default centre |")
    print("|---|---|---|---|")
    print("\n".join(rows))
    print(
        "\n| robot | score, middle | score, default | dt lmax(M^-1 K_D), middle | default "
        "| centre |"
    )
    print("|---|---|---|---|---|---|")
    print("\n".join(centres))
    print(f"\n({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
