"""The measurements behind tests/test_theorems.py, over longer horizons than a test affords.

1. Theorem 1 exactly as stated (``RobustFEL(..., parts=())``: none of the parts), zero
   weights, rigid Pinocchio basis, ideal two-link plant: the last-2 s joint RMS error at
   4, 8, 12 and 16 s for dt = 1, 0.5, 0.25 ms, with learning and with learning off
   (``Gamma`` x 1e-12), and the order in dt of the floor at the last time.
2. Theorem 2 (AdaptiveFEL) from zero weights with ``d(t) = [2 sin 3t, cos 5t]`` N m
   (``||d|| <= rho_c = sqrt 5``): max ``||s||`` over each 2 s window against the ultimate
   bound ``rho_c / k_D`` (31), and max ``||e||`` against ``rho_c / (k_D lambda_min(Lambda))``
   (35), over 60 s.

Usage::

    .venv/bin/python benchmarks/theorems.py              # both (about 1 min on a quiet core)
    .venv/bin/python benchmarks/theorems.py --only 2 --duration 60
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

import numpy as np

from rfel_pin import AdaptiveFEL, PinocchioBasis, Plant, RobustFEL, Scenario, load_robot, simulate
from rfel_pin.trajectories import CircleTrajectory

THEOREM1: dict[str, Any] = {"parts": ()}  # Theorem 1 exactly as stated


def _controller(cls: type, robot: Any, dt: float, learning: bool) -> Any:
    kw: dict[str, Any] = dict(THEOREM1) if cls is RobustFEL else {}
    basis = PinocchioBasis(robot, friction=False)
    ctrl = cls(robot, dt=dt, basis=basis, theta0="zero", **kw)
    if learning:
        return ctrl
    gamma = np.asarray(ctrl.Gamma) * 1e-12
    return cls(robot, dt=dt, basis=basis, theta0="zero", Gamma=gamma, **kw)


def _rms(res: Any, end: float) -> float:
    w = (res.t > end - 2.0 + 1e-9) & (res.t <= end + 1e-9)
    return float(np.sqrt(np.mean(np.sum(res.e[w] ** 2, axis=1))))


def theorem1(robot: Any, traj: Any, ends: tuple[float, ...]) -> None:
    dts = (1e-3, 5e-4, 2.5e-4)
    print("## Theorem 1, zero weights, ideal plant: last-2 s joint RMS [rad]\n")
    print("| dt [ms] | learning | " + " | ".join(f"{e:g} s" for e in ends) + " |")
    print("|---|---|" + "---|" * len(ends))
    last = {}
    for dt in dts:
        for learning in (True, False):
            ctrl = _controller(RobustFEL, robot, dt, learning)
            res = simulate(robot, ctrl, traj, ends[-1], scenario=Scenario(torque_limit=False))
            rms = [_rms(res, e) for e in ends]
            if learning:
                last[dt] = rms[-1]
            cells = " | ".join(f"{x:.3g}" for x in rms)
            print(f"| {1e3 * dt:g} | {'on' if learning else 'off'} | {cells} |", flush=True)
    print()
    for a, b in zip(dts[:-1], dts[1:], strict=True):
        order = math.log(last[a] / last[b]) / math.log(a / b)
        print(
            f"{1e3 * a:g} -> {1e3 * b:g} ms: floor at {ends[-1]:g} s x{last[b] / last[a]:.2f}, "
            f"order {order:.2f} in dt"
        )
    print()


def theorem2(robot: Any, traj: Any, duration: float) -> None:
    def d(t: float) -> np.ndarray:
        return np.array([2.0 * np.sin(3.0 * t), np.cos(5.0 * t)])

    rho_c = math.sqrt(5.0)
    ctrl = _controller(AdaptiveFEL, robot, 1e-3, True)
    k_d = float(np.linalg.eigvalsh(np.asarray(ctrl.K_D)).min())
    lam = float(np.linalg.eigvalsh(np.asarray(ctrl.Lambda)).min())
    res = simulate(
        robot, ctrl, traj, duration, plant=Plant(robot, disturbance=d, torque_limit=False)
    )
    s = np.linalg.norm(res.s, axis=1)
    e = np.linalg.norm(res.e, axis=1)
    print("## Theorem 2, zero weights, d(t): max over (t - 2 s, t] against (31) and (35)\n")
    print(
        f"rho_c / k_D = {rho_c / k_d:.4g} rad/s, rho_c / (k_D lambda) = {rho_c / k_d / lam:.4g} "
        "rad\n"
    )
    print("| t [s] | max ||s|| / (31) | max ||e|| / (35) | time outside (31) |")
    print("|---|---|---|---|")
    for end in np.arange(2.0, duration + 1e-9, 2.0):
        w = (res.t > end - 2.0 + 1e-9) & (res.t <= end + 1e-9)
        print(
            f"| {end:g} | {s[w].max() / (rho_c / k_d):.3f} | "
            f"{e[w].max() / (rho_c / k_d / lam):.3f} | {(s[w] > rho_c / k_d).mean():.0%} |"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", choices=("1", "2"), default=None)
    parser.add_argument("--duration", type=float, default=60.0, help="Theorem 2 run [s]")
    args = parser.parse_args(argv)
    robot = load_robot("twolink")
    traj = CircleTrajectory.paper(robot)
    if args.only in (None, "1"):
        theorem1(robot, traj, (4.0, 8.0, 12.0, 16.0))
    if args.only in (None, "2"):
        theorem2(robot, traj, args.duration)
    return 0


if __name__ == "__main__":
    sys.exit(main())
