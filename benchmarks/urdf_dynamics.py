"""The URDF's declared joint damping and friction in the plant: the iiwa, and the registered arms.

1. The iiwa of pybullet_data (``kuka_iiwa/model.urdf``, ``<dynamics damping="0.5">`` on every
   joint) tracking its joint sinusoid (``JointTrajectory.sinusoid``, period 2 s) under
   ``RobustFEL(robot, dt=1e-3, theta0=...)`` for two periods, on both engines: the RMS joint
   error over the second period with the damping in the plant (``Scenario()``, the default)
   and without it (``Scenario(urdf_dynamics=False)``), the controller's friction estimates
   started at the URDF's (``theta0="urdf"``) or at zero (``"nominal"``).
2. Every registered arm whose URDF declares damping or friction: its default scenario
   (``default_scenario``) and default circle for the scenario's 10 s (or ``--periods``)
   under RobustFEL, with the URDF's dynamics in the plant or not, ``theta0="urdf"`` or
   ``"nominal"``: the RMS Cartesian and joint errors over the last period, the plant's RK4
   substeps and the run's wall time.
3. The default run (default scenario, default circle, RobustFEL with its defaults, 10 s) of
   the xArm 7, the Z1, the iiwa and the Panda: the Pinocchio plant's RK4 substeps and wall
   time with the per-joint Coulomb widths (``coulomb_widths``, ``Scenario.plant``'s period)
   and before them (the same plant with ``v_eps`` on every joint: its wall time measured over
   ``--before`` seconds and scaled to the run's duration, where that is shorter).
4. The engines on the same default runs with ``theta0="urdf"`` (xArm 7, iiwa): each engine's
   RMS errors and the RMS and largest ``|q_pin - q_mj|`` over the run.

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

import numpy as np

import rfel_pin
from rfel_pin.controllers import RobustFEL
from rfel_pin.simulation import Plant, Scenario, simulate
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
    result, wall = timed(robot, trajectory, duration, scenario, theta0)
    return result.status, result.metrics(last=trajectory.period), result.meta["substeps"], wall


def timed(
    robot: Any,
    trajectory: Any,
    duration: float,
    scenario: Scenario,
    theta0: str,
    plant: Any = None,
) -> tuple[Any, float]:
    """The result of one RobustFEL run and its wall time [s]."""
    t0 = time.perf_counter()
    result = simulate(
        robot,
        RobustFEL(robot, dt=1e-3, theta0=theta0),
        trajectory,
        duration,
        scenario=scenario,
        plant=plant,
    )
    return result, time.perf_counter() - t0


def load(name: str) -> rfel_pin.Robot:
    """A registered arm, or ``"iiwa"``: pybullet_data's."""
    return iiwa() if name == "iiwa" else rfel_pin.load_robot(name)


def unfloored(plant: Any) -> Plant:
    """``plant`` with ``v_eps`` on every joint (the plant before the per-joint widths)."""
    return Plant(
        plant.robot,
        friction_v=plant.friction_v,
        friction_c=plant.friction_c,
        disturbance=plant.disturbance,
        torque_limit=plant.torque_limit,
    )


SPEED_ARMS = ("xarm7", "z1", "iiwa", "panda")


def speed_table(before: float) -> list[str]:
    lines = [
        "## 3. Default runs (default scenario and circle, RobustFEL defaults, 10 s), Pinocchio "
        "engine: the per-joint Coulomb widths against v_eps on every joint",
        "",
        "| arm | widths v_eps_i [rad/s] | RK4 substeps after | wall after [s] | "
        "rms_cart_last after [mm] | RK4 substeps before | wall before [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for name in SPEED_ARMS:
        robot = load(name)
        scenario = default_scenario(robot)
        circle = CircleTrajectory(robot)
        plant = scenario.plant(robot)
        result, wall = timed(robot, circle, scenario.duration, scenario, "nominal")
        old = unfloored(plant)
        old_steps = old.auto_substeps(circle.q_start, scenario.dt)
        widths: Any = getattr(plant, "v_eps", None)  # the Pinocchio plant's Coulomb widths
        if old_steps == result.meta["substeps"] and np.array_equal(old.v_eps, widths):
            old_wall = "same plant"
        else:
            span = min(before, scenario.duration)
            _, w = timed(robot, circle, span, scenario, "nominal", plant=old)
            scaled = "" if span == scenario.duration else f" ({w:.1f} s over {span:g} s, scaled)"
            old_wall = f"{w * scenario.duration / span:.0f}{scaled}"
        widths = np.round(plant.v_eps, 4).tolist()  # type: ignore[attr-defined]
        lines.append(
            f"| {name} | {widths} | {result.meta['substeps']} | {wall:.1f} | "
            f"{1e3 * result.metrics(last=circle.period)['rms_cart_last']:.4f} | {old_steps} | "
            f"{old_wall} |"
        )
    return lines


def engines_table() -> list[str]:
    lines = [
        '## 4. Both engines on the default runs, theta0="urdf" (10 s)',
        "",
        "| arm | substeps pin / mj | rms_joint_last pin [rad] | rms_joint_last mj [rad] | "
        "rms_cart_last pin [mm] | rms_cart_last mj [mm] | RMS q_pin - q_mj [rad] | "
        "max q_pin - q_mj [rad] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name in ("xarm7", "iiwa"):
        robot = load(name)
        scenario = default_scenario(robot)
        circle = CircleTrajectory(robot)
        pin_r, _ = timed(robot, circle, scenario.duration, scenario, "urdf")
        mj_r, _ = timed(robot, circle, scenario.duration, scenario.with_(engine="mujoco"), "urdf")
        mp, mm = pin_r.metrics(last=circle.period), mj_r.metrics(last=circle.period)
        gap = pin_r.q - mj_r.q
        lines.append(
            f"| {name} | {pin_r.meta['substeps']} / {mj_r.meta['substeps']} | "
            f"{mp['rms_joint_last']:.3e} | {mm['rms_joint_last']:.3e} | "
            f"{1e3 * mp['rms_cart_last']:.4f} | {1e3 * mm['rms_cart_last']:.4f} | "
            f"{float(np.sqrt(np.mean(gap**2))):.2e} | {float(np.abs(gap).max()):.2e} |"
        )
    return lines


def iiwa_table() -> list[str]:
    robot = iiwa()
    trajectory = JointTrajectory.sinusoid(robot)
    assert trajectory.period is not None  # a sinusoid has a period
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


def arms_table(periods: int | None) -> list[str]:
    span = "10 s" if periods is None else f"{periods} periods"
    lines = [
        "## 2. Registered arms whose URDF declares damping or friction: default scenario, "
        f"default circle, {span}, Pinocchio engine",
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
                period = circle.period or base.duration
                duration = base.duration if periods is None else periods * period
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
    parser.add_argument(
        "--periods", type=int, help="circle periods per arm run (default: the scenario's 10 s)"
    )
    parser.add_argument(
        "--before", type=float, default=0.5, help="seconds simulated by a run before the widths"
    )
    args = parser.parse_args(argv)
    lines = ["# The URDF's joint damping and friction in the plant", ""]
    lines += iiwa_table()
    if not args.skip_arms:
        lines += [""] + arms_table(args.periods)
        lines += [""] + speed_table(args.before)
        lines += [""] + engines_table()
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
