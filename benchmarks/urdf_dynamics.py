"""The URDF's declared joint damping and friction in the plant: the iiwa, and the registered arms.

1. The iiwa of pybullet_data (``kuka_iiwa/model.urdf``, ``<dynamics damping="0.5">`` on every
   joint) tracking its joint sinusoid (``JointTrajectory.sinusoid``, period 2 s) under
   ``RobustFEL(robot, dt=1e-3, theta0=...)`` for two periods, on both engines: the RMS joint
   error over the second period with the damping in the plant (``Scenario()``, the default)
   and without it (``Scenario(urdf_dynamics=False)``), the controller's friction estimates
   started at the URDF's (``theta0="urdf"``) or at zero (``"nominal"``).
2. Every registered arm whose URDF declares damping or friction: its default scenario
   (``default_scenario``) and default circle for two periods (``--periods``; the default
   scenario runs 10 s, shortened here because the Pinocchio plant's RK4 substeps grow with
   the URDF's Coulomb friction on a light joint) under RobustFEL, with the URDF's dynamics
   in the plant or not, ``theta0="urdf"`` or ``"nominal"``: the RMS Cartesian and joint
   errors over the last period, the plant's RK4 substeps and the run's wall time.

Usage::

    PYTHONPATH=$PWD .venv/bin/python benchmarks/urdf_dynamics.py \
        --out benchmarks/results/urdf_dynamics.md
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import rfel_pin
from rfel_pin.controllers import RobustFEL
from rfel_pin.simulation import Scenario, simulate
from rfel_pin.simulation.scenario import default_scenario
from rfel_pin.trajectories import CircleTrajectory, JointTrajectory

THETA0 = ("urdf", "nominal")


def iiwa() -> rfel_pin.Robot:
    """The iiwa of pybullet_data."""
    import pybullet_data

    path = Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # its massless base link with a non-zero inertia
        return rfel_pin.load_robot(path)


def run(robot: Any, trajectory: Any, duration: float, scenario: Scenario, theta0: str) -> Any:
    """Status, metrics over the last period, RK4 substeps and wall time [s] of one run."""
    t0 = time.perf_counter()
    result = simulate(
        robot, RobustFEL(robot, dt=1e-3, theta0=theta0), trajectory, duration, scenario=scenario
    )
    wall = time.perf_counter() - t0
    return result.status, result.metrics(last=trajectory.period), result.meta["substeps"], wall


def iiwa_table() -> list[str]:
    robot = iiwa()
    trajectory = JointTrajectory.sinusoid(robot)
    duration = 2 * trajectory.period
    lines = [
        f"## 1. iiwa joint sinusoid, RMS joint error over the second period [rad] "
        f"(damping {robot.urdf_damping.tolist()} N m s/rad, friction "
        f"{robot.urdf_friction.tolist()} N m; {duration:g} s)",
        "",
        "| engine | plant | theta0 | status | rms_joint_last [rad] | / undamped, nominal |",
        "|---|---|---|---|---|---|",
    ]
    for engine in ("pinocchio", "mujoco"):
        rows = {}
        for damped in (True, False):
            for theta0 in THETA0:
                scenario = Scenario(urdf_dynamics=damped, engine=engine)
                rows[damped, theta0] = run(robot, trajectory, duration, scenario, theta0)
        base = rows[False, "nominal"][1]["rms_joint_last"]
        for (damped, theta0), (status, m, _, _) in rows.items():
            plant = "URDF damping (default)" if damped else "urdf_dynamics=False"
            lines.append(
                f"| {engine} | {plant} | {theta0} | {status} | {m['rms_joint_last']:.3e} | "
                f"{m['rms_joint_last'] / base:.2f} |"
            )
    return lines


def arms_table(periods: int) -> list[str]:
    lines = [
        "## 2. Registered arms whose URDF declares damping or friction: default scenario, "
        f"default circle, {periods} periods, Pinocchio engine",
        "",
        "| arm | URDF damping [N m s/rad] | URDF friction [N m] | scenario | plant | theta0 | "
        "status | rms_cart_last [mm] | rms_joint_last [rad] | RK4 substeps | wall [s] |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in rfel_pin.list_robots():
        robot = rfel_pin.load_robot(name)
        if not (robot.urdf_damping.any() or robot.urdf_friction.any()):
            continue
        base = default_scenario(robot)
        circle = CircleTrajectory(robot)
        for damped in (True, False):
            for theta0 in THETA0:
                scenario = base.with_(urdf_dynamics=damped)
                duration = periods * circle.period
                status, m, substeps, wall = run(robot, circle, duration, scenario, theta0)
                plant = "with URDF dynamics (new default)" if damped else "without (old default)"
                lines.append(
                    f"| {name} | {robot.urdf_damping.tolist()} | {robot.urdf_friction.tolist()} "
                    f"| {base.name} | {plant} | {theta0} | {status} | "
                    f"{1e3 * m['rms_cart_last']:.4f} | {m['rms_joint_last']:.3e} | {substeps} | "
                    f"{wall:.1f} |"
                )
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="also write the tables to this file")
    parser.add_argument("--skip-arms", action="store_true", help="only the iiwa table")
    parser.add_argument("--periods", type=int, default=2, help="circle periods per arm run")
    args = parser.parse_args(argv)
    lines = ["# The URDF's joint damping and friction in the plant", ""]
    lines += iiwa_table()
    if not args.skip_arms:
        lines += [""] + arms_table(args.periods)
    command = "PYTHONPATH=$PWD .venv/bin/python benchmarks/urdf_dynamics.py " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    lines += ["", f"Command: `{command}`"]
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
