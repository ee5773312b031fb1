"""A Franka Panda draws a circle under robust FEL, with a plant that is not its model.

The circle is the default one of :class:`~rfel_pin.trajectories.CircleTrajectory` (in a
well-conditioned plane of the arm); the plant has inertial parameters +-20 % off, friction
scaled to each joint, and a 0.5 kg payload the controller does not know of.
The run is shown live in Meshcat unless ``--no-viz``; ``--html FILE`` writes a replay.

    python examples/panda_circle.py --no-viz --duration 4 --html panda.html
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from rfel_pin import load_robot
from rfel_pin.controllers import RobustFEL
from rfel_pin.simulation import robustness_scenario, simulate
from rfel_pin.trajectories import CircleTrajectory


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    parser.add_argument("--no-viz", action="store_true", help="no Meshcat live view")
    parser.add_argument("--html", default=None, help="write a self-contained HTML replay")
    args = parser.parse_args(argv)

    robot = load_robot("panda")  # from example-robot-data, fingers locked
    trajectory = CircleTrajectory(robot)
    print(trajectory)
    scenario = robustness_scenario().with_(payload=0.5)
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
    print(f"max |tau|:                          {m['max_tau']:.2f} N m")
    if args.html:
        from rfel_pin.viz import export_html

        print(f"wrote {export_html(result, robot, args.html)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
