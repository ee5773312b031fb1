"""Bring your own URDF: load it by path, pick the tool frame, and run robust FEL on it.

Any fixed-base arm works: revolute, prismatic and continuous joints; joints to keep still
(grippers) are locked with ``locked_joints``.  The default file is the repo's planar
three-link arm; pass ``--urdf path/to/arm.urdf --ee-frame tool0`` for yours.

    python examples/own_urdf.py --no-viz --duration 2
    python examples/own_urdf.py --urdf tests/data/mixed_joints.urdf --ee-frame tool
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from rfel_pin import load_robot
from rfel_pin.controllers import RobustFEL
from rfel_pin.simulation import robustness_scenario, simulate
from rfel_pin.trajectories import CircleTrajectory

REPO = Path(__file__).resolve().parent.parent


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--urdf", default=str(REPO / "robots" / "threelink.urdf"))
    parser.add_argument("--ee-frame", default="tip", help="end-effector frame of the URDF")
    parser.add_argument("--lock", nargs="*", default=[], help="joints to lock at neutral")
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    parser.add_argument("--no-viz", action="store_true", help="no Meshcat live view")
    args = parser.parse_args(argv)

    robot = load_robot(args.urdf, ee_frame=args.ee_frame, locked_joints=args.lock)
    print(robot)
    print("joints:", ", ".join(robot.joint_names))
    trajectory = CircleTrajectory(robot)  # a circle where this arm is well conditioned
    print(trajectory)
    scenario = robustness_scenario()  # parameters +-20 % off, friction scaled to each joint
    controller = RobustFEL(robot, dt=scenario.dt)

    observers = []
    if not args.no_viz:
        from rfel_pin.viz import LiveViewer

        observers.append(LiveViewer())
    result = simulate(
        robot, controller, trajectory, args.duration, scenario=scenario, observers=observers
    )
    m = result.metrics()
    print(f"RMS Cartesian error, whole run:     {1e3 * m['rms_cart']:.3f} mm")
    print(f"RMS Cartesian error, last period:   {1e3 * m['rms_cart_last']:.3f} mm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
