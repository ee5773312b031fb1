"""Drive a controller from your own loop: ``tau = ctrl.step(t, q, v, q_d, v_d, a_d)``.

Nothing of :func:`rfel_pin.simulation.simulate` is used: the loop below samples the
trajectory, asks the controller for a torque and integrates the arm itself with semi-implicit
Euler on Pinocchio's forward dynamics (``pinocchio.aba``), adding friction and a disturbance
the controller does not know of.  Replace the plant lines with your simulator or your robot's
driver (read ``q, v``; send ``tau``) and keep the rest.  With a viewer (omit ``--no-viz``) the
arm is drawn in Meshcat 30 times per simulated second.

    python examples/own_loop.py --no-viz --duration 4
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from rfel_pin import load_robot
from rfel_pin.controllers import RobustFEL
from rfel_pin.trajectories import CircleTrajectory


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    parser.add_argument("--no-viz", action="store_true", help="no Meshcat view")
    args = parser.parse_args(argv)

    robot = load_robot("twolink")
    trajectory = CircleTrajectory.paper(robot)
    dt = 1e-3  # control period [s]
    ctrl = RobustFEL(robot, dt=dt)

    # the "real" arm: same rigid body, plus friction and a disturbance torque [N m]
    model, data = robot.model, robot.model.createData()
    F_v, F_c = 2.0, 1.5

    def disturbance(t: float) -> np.ndarray:
        return np.array([2.0 * math.sin(3.0 * t), math.cos(5.0 * t)])

    scene = None
    if not args.no_viz:
        from rfel_pin.viz import MeshcatScene, connect

        scene = MeshcatScene(robot, connect())

    substeps = 4  # plant steps per control period (the torque is held in between)
    h = dt / substeps
    q, v = trajectory.sample(0.0)[0].copy(), np.zeros(robot.nv)  # at rest on q_d(0)
    n_steps = int(round(args.duration / dt))
    errors = np.zeros(n_steps)
    for k in range(n_steps):
        t = k * dt
        q_d, v_d, a_d = trajectory.sample(t)
        tau = ctrl.step(t, q, v, q_d, v_d, a_d)  # the controller learns over dt here
        for i in range(substeps):  # the plant: semi-implicit Euler on M qdd + ... = tau + d
            friction = F_v * v + F_c * np.tanh(v / 0.01)
            a = pin.aba(model, data, q, v, tau - friction + disturbance(t + i * h))
            v = v + h * a
            q = pin.integrate(model, q, h * v)
        x = robot.ee_position(q)
        errors[k] = np.linalg.norm(trajectory.cartesian(t + dt) - x)
        if scene is not None and k % 33 == 0:
            scene.display(q)

    last = errors[-int(round(min(2.0, args.duration) / dt)) :]
    print(f"steps: {n_steps}, last torque: {np.array2string(tau, precision=3)} N m")
    print(f"RMS Cartesian error, whole run: {1e3 * np.sqrt(np.mean(errors**2)):.3f} mm")
    print(f"RMS Cartesian error, last 2 s:  {1e3 * np.sqrt(np.mean(last**2)):.3f} mm")
    print(f"bound estimate rho_hat = {ctrl.rho_hat:.3f}, ||theta_hat|| = {ctrl.weight_norm:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
