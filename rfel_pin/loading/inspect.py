"""``rfel-pin inspect PATH``: the model audit of a URDF and, on request, a tracking check.

:func:`inspect_main` is the command (``argv`` without the program name; returns the exit
code: 0 loaded, 2 refused with the typed error's message).  :func:`tracking_check` is the
acceptance test of the URDF corpus (``benchmarks/urdf_corpus.py``): on the default circle,

* RobustFEL on the nominal plant: last-period Cartesian RMS at most half a millimetre;
* RobustFEL, computed torque and PD under :func:`~rfel_pin.simulation.scenario.robustness_scenario`
  (+-20 % parameters, friction): RobustFEL <= 1 mm and <= half of computed torque's;
* nothing diverged.

Every plant has the URDF's declared joint damping and friction (the scenarios' default), and
RobustFEL starts its friction estimates there (``theta0="urdf"``).
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ..exceptions import RfelError
from ..robot import Robot

#: Acceptance thresholds of :func:`tracking_check` [m].
NOMINAL_LIMIT = 0.5e-3
ROBUST_LIMIT = 1e-3


@dataclass(frozen=True)
class TrackingCheck:
    """Last-period Cartesian RMS [m] of each run (``nan`` if it diverged) and the verdict.

    Attributes:
        rfel_nominal: RobustFEL, nominal plant.
        rfel, ct, pd: RobustFEL, computed torque and PD under the robustness scenario.
        diverged: the runs that diverged (``"rfel_nominal"``, ``"rfel"``, ...).
    """

    rfel_nominal: float
    rfel: float
    ct: float
    pd: float
    diverged: tuple[str, ...]

    @property
    def passed(self) -> bool:
        """All criteria of the module docstring hold."""
        return (
            not self.diverged
            and self.rfel_nominal <= NOMINAL_LIMIT
            and self.rfel <= ROBUST_LIMIT
            and self.rfel <= 0.5 * self.ct
        )

    def cells(self) -> list[str]:
        """``RFEL nominal / RFEL / CT / PD`` in mm, for tables."""
        return [
            "diverged" if math.isnan(x) else f"{1e3 * x:.3f}"
            for x in (self.rfel_nominal, self.rfel, self.ct, self.pd)
        ]


def tracking_check(robot: Robot, duration: float = 10.0, seed: int = 0) -> TrackingCheck:
    """Run the four simulations of the module docstring on ``robot``'s default circle."""
    from ..controllers import PD, ComputedTorque, RobustFEL
    from ..simulation import Scenario, simulate
    from ..simulation.scenario import robustness_scenario
    from ..trajectories import CircleTrajectory

    traj = CircleTrajectory(robot)
    dt = 1e-3
    runs: dict[str, tuple[Any, Scenario]] = {
        "rfel_nominal": (RobustFEL, Scenario(name="nominal", duration=duration)),
        "rfel": (RobustFEL, robustness_scenario().with_(duration=duration)),
        "ct": (ComputedTorque, robustness_scenario().with_(duration=duration)),
        "pd": (PD, robustness_scenario().with_(duration=duration)),
    }
    errors: dict[str, float] = {}
    diverged = []
    for key, (kind, scenario) in runs.items():
        # the plant has the URDF's damping and friction: RobustFEL's estimates start there
        controller = kind(robot, dt=dt)
        result = simulate(
            robot, controller, traj, scenario=scenario, seed=seed, on_divergence="stop"
        )
        if result.status != "completed":
            errors[key] = math.nan
            diverged.append(key)
        else:
            errors[key] = result.metrics()["rms_cart_last"]
    return TrackingCheck(
        errors["rfel_nominal"], errors["rfel"], errors["ct"], errors["pd"], tuple(diverged)
    )


def add_inspect_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``rfel-pin inspect`` (shared by :func:`inspect_main` and the CLI)."""
    parser.add_argument("robot", help="a robot name or the path of a URDF file")
    parser.add_argument("--ee", default=None, help="end-effector frame")
    parser.add_argument(
        "--keep-joints", action="store_true", help="lock no joint (locked_joints=[])"
    )
    parser.add_argument("--inertia", default="urdf", choices=("urdf", "geometry"))
    parser.add_argument("--density", type=float, default=1000.0, help="[kg/m^3]")
    parser.add_argument("--package-dir", action="append", default=[], help="ROS package folder")
    parser.add_argument("--track", action="store_true", help="also run the tracking check")


def inspect_main(argv: Sequence[str] | None = None) -> int:
    """``rfel-pin inspect PATH [--ee FRAME] [--keep-joints] [--inertia geometry] [--track]``.

    Prints the model audit (and with ``--track`` the tracking check); a URDF that is
    refused prints the typed error's message on stderr and returns 2.
    """
    parser = argparse.ArgumentParser(
        prog="rfel-pin inspect", description="Audit a URDF as rfel_pin loads it."
    )
    add_inspect_arguments(parser)
    return run_inspect(parser.parse_args(list(sys.argv[1:] if argv is None else argv)))


def run_inspect(args: argparse.Namespace) -> int:
    """:func:`inspect_main` on parsed options."""
    from .load import load_robot

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the audit below prints every warning
            robot = load_robot(
                args.robot,
                ee_frame=args.ee,
                locked_joints=[] if args.keep_joints else None,
                inertia=args.inertia,
                density=args.density,
                package_dirs=args.package_dir,
            )
        print(robot.audit())
        if args.track:
            check = tracking_check(robot)
            print(
                "tracking, last-period Cartesian RMS [mm]: RobustFEL nominal {} | "
                "+-20 % and friction: RobustFEL {}, computed torque {}, PD {}".format(
                    *check.cells()
                )
            )
            print("verdict: " + ("tracks" if check.passed else "does NOT meet the criteria"))
    except RfelError as exc:
        print(f"rfel-pin inspect: refused: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2
    return 0
