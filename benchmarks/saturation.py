"""Anti-wind-up: freezing the adaptation while saturated, against learning through it or leaking.

The two-link arm tracks the paper's circle with the paper's friction and disturbance, but its
torques are clipped at ``--limit`` N m and it starts ``--offset`` rad away from ``q_d(0)`` on
both joints (opposite signs), so the first fraction of a second saturates.  Policies, applied
on the step after a clipped torque:

* ``freeze + relax`` (the library's, ``DEFAULT_PARTS``): ``SaturationFreeze()``: the laws are
  not integrated, and ``theta_hat`` and ``a_hat`` relax towards ``theta0`` and ``a0`` at
  ``relax`` = 100 /s;
* ``freeze``: ``SaturationFreeze(relax=0)``: the estimates keep their values;
* ``learn``: without ``SaturationFreeze``: the laws run on as if nothing was clipped (no
  anti-wind-up);
* ``leak <r>``: without ``SaturationFreeze``, with this script's ``SaturationLeak(r)``: the
  laws run on and both estimates also decay at rate ``r`` [1/s] towards ``theta0`` and 0 (a
  sigma-modification switched on by saturation).

Example::

    .venv/bin/python benchmarks/saturation.py
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from typing import Any

import numpy as np

from rfel_pin import load_robot
from rfel_pin.controllers import RobustFEL
from rfel_pin.controllers.parts import DEFAULT_PARTS, Part, SaturationFreeze, replace, without
from rfel_pin.simulation import Plant, paper_disturbance, paper_scenario, simulate
from rfel_pin.trajectories import CircleTrajectory


def freeze_only(robot: Any, dt: float) -> RobustFEL:
    """The library's anti-wind-up without the relaxation: a pure freeze."""
    return RobustFEL(robot, dt=dt, parts=replace(DEFAULT_PARTS, SaturationFreeze(relax=0.0)))


def learn(robot: Any, dt: float) -> RobustFEL:
    """Ignores the saturation reports: adapts through the clipping (no SaturationFreeze)."""
    return RobustFEL(robot, dt=dt, parts=without(DEFAULT_PARTS, SaturationFreeze))


class SaturationLeak(Part):
    """Adapts through saturation, and leaks both estimates at ``rate`` while saturated."""

    def __init__(self, rate: float) -> None:
        self.rate = rate

    def saturation(self, ctrl: RobustFEL, saturated: bool) -> None:
        if saturated:
            k = ctrl.dt * self.rate
            ctrl.theta_hat = ctrl.theta_hat - k * (ctrl.theta_hat - ctrl.theta0)
            ctrl.a_hat = ctrl.a_hat - k * ctrl.a_hat


def leaking(rate: float) -> Callable[[Any, float], RobustFEL]:
    """A RobustFEL that adapts through saturation but leaks both estimates at ``rate``."""

    def build(robot: Any, dt: float) -> RobustFEL:
        parts = (*without(DEFAULT_PARTS, SaturationFreeze), SaturationLeak(rate))
        return RobustFEL(robot, dt=dt, parts=parts)

    return build


def library(robot: Any, dt: float) -> RobustFEL:
    return RobustFEL(robot, dt=dt)


Policy = Callable[[Any, float], RobustFEL]


def policies() -> list[tuple[str, Policy]]:
    """The compared policies, by label."""
    out: list[tuple[str, Policy]] = [
        ("freeze + relax 100/s (library)", library),
        ("freeze", freeze_only),
        ("learn", learn),
    ]
    return out + [(f"leak {r:g}/s", leaking(r)) for r in (1.0, 10.0, 100.0)]


def policy_row(
    label: str, cls: Policy, limit: float, offset: float, duration: float
) -> dict[str, Any]:
    """One policy's run: the figures of the first table, at full precision."""
    robot = load_robot("twolink")
    circle = CircleTrajectory.paper(robot)
    plant = Plant(
        robot,
        friction_v=2.0,
        friction_c=1.5,
        disturbance=paper_disturbance(),
        torque_limit=[limit, limit],
    )
    ctrl = cls(robot, 1e-3)
    q0 = circle.q_start + np.array([offset, -offset])
    res = simulate(robot, ctrl, circle, duration, plant=plant, q0=q0)
    sat = (np.abs(res.tau) >= limit - 1e-9).any(axis=1)
    return {
        "policy": label,
        "saturated_fraction": float(sat.mean()),
        "last_saturated_s": float(res.t[sat].max()) if sat.any() else None,
        "max_weight_norm": float(res.weight_norm.max()),
        "theta0_norm": float(np.linalg.norm(ctrl.theta0)),
        "max_rho_hat": float(res.rho_hat.max()),
        "rms_cart_last_mm": 1e3 * res.metrics()["rms_cart_last"],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--limit", type=float, default=35.0, help="torque limit [N m]")
    parser.add_argument("--offset", type=float, default=0.5, help="initial offset [rad]")
    parser.add_argument("--duration", type=float, default=6.0, help="simulated time [s]")
    parser.add_argument("--json", default=None, help="also write the first table's rows here")
    args = parser.parse_args(argv)

    robot = load_robot("twolink")
    circle = CircleTrajectory.paper(robot)
    print(
        f"twolink, paper friction and disturbance, |tau| <= {args.limit:g} N m, q0 = q_d(0) + "
        f"({args.offset:g}, {-args.offset:g}) rad, {args.duration:g} s\n"
    )
    print(
        "| policy | saturated steps | last saturated [s] | max ||theta_hat|| "
        "(||theta0||) | max rho_hat [N m] | last-period RMS [mm] |"
    )
    print("|---|---|---|---|---|---|")
    rows = []
    for label, cls in policies():
        r = policy_row(label, cls, args.limit, args.offset, args.duration)
        rows.append(r)
        last = "-" if r["last_saturated_s"] is None else f"{r['last_saturated_s']:.3f}"
        print(
            f"| {label} | {100 * r['saturated_fraction']:.1f} % | {last} | "
            f"{r['max_weight_norm']:.3g} ({r['theta0_norm']:.3g}) | {r['max_rho_hat']:.4g} | "
            f"{r['rms_cart_last_mm']:.3g} |"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"args": vars(args), "rows": rows}, fh, indent=1)
    steady_limits(robot, circle, 6.0, 10.0)
    return 0


def steady_limits(robot: Any, circle: CircleTrajectory, reference: float, duration: float) -> None:
    """The cost of relaxing: limits just below what the circle needs.

    The limits are 97 % of each joint's largest torque over the last period of an unlimited
    run of ``reference`` seconds; the limited runs start on the circle and last ``duration``.
    """
    scenario = paper_scenario()
    free = simulate(robot, RobustFEL(robot, dt=1e-3), circle, reference, scenario=scenario)
    limit = 0.97 * np.abs(free.tau[free.window(2.0)]).max(axis=0)
    print(
        f"\nlimits at 97 % of the peak torques over {reference - 2:g}-{reference:g} s of an "
        f"unlimited run ({limit[0]:.3g}, {limit[1]:.3g}) N m, starting on the circle, "
        f"{duration:g} s\n"
    )
    print(
        "| SaturationFreeze relax [1/s] | saturated steps (all / last period) | "
        "last-period RMS [mm] |"
    )
    print("|---|---|---|")
    for relax in (0.0, 20.0, 100.0):
        plant = Plant(
            robot,
            friction_v=2.0,
            friction_c=1.5,
            disturbance=paper_disturbance(),
            torque_limit=limit,
        )
        ctrl = RobustFEL(robot, dt=1e-3, parts=replace(DEFAULT_PARTS, SaturationFreeze(relax)))
        res = simulate(robot, ctrl, circle, duration, plant=plant)
        sat = (np.abs(res.tau) >= limit - 1e-9).any(axis=1)
        last = sat[res.window(2.0)]
        print(
            f"| {relax:g} | {100 * sat.mean():.1f} % / {100 * last.mean():.1f} % | "
            f"{1e3 * res.metrics()['rms_cart_last']:.3g} |"
        )


if __name__ == "__main__":
    sys.exit(main())
