"""How fast RobustFEL learns a plant's viscous friction in the delay grid's loop, measured and
predicted.

The loop, plant and controllers are :mod:`delay_grid`'s (``--gains derived``: the loop
declared).  The plant has ``B = 0.5`` N m s/rad of viscous friction on every joint, which
RobustFEL's model starts without (``theta0="nominal"``); its basis carries a viscous and a
Coulomb column per joint, evaluated at ``v_r``.

Prediction, per joint ``k`` (docs/math.md §10.4): with the friction at ``v_r``, the plant's
``B v`` is ``B v_r - B s``, so the filtered error's loop is ``M sdot = -(K_D + B) s + Y
theta_tilde`` and the adaptation (20) is a loop damped by ``K_D + B``.  When that damping is
far above the adaptation's frequency, ``s`` follows ``theta_tilde`` quasi-statically,
``s = (K_D + B)^-1 Y theta_tilde``, and the viscous weight's error decays at

    r_k = Gamma_kk <v_k^2> [(K_D + B)^-1]_kk          [1/s]

(``Gamma_kk`` its diagonal entry, ``<v_k^2>`` the mean square of the circle's ``v_d``, ``K_D``
at the start).  Without the plant's damping (``B = 0``, the case the default ``Gamma`` is
sized for) the same formula gives ``r0_k`` with ``K_D`` alone: the ratio ``r0_k / r_k`` is what
the plant's damping costs the learning.  Measured: the viscous weight ``theta_hat_k`` after
the run, as a fraction of ``B``; predicted: ``1 - exp(-r_k T)`` at ``T = 6 s``.

The budget's share: the viscous column's own adaptation frequency at its unit-velocity
samples (:func:`~rfel_pin.controllers.defaults.regressor_samples`),
``omega_k = sqrt(Gamma_kk max_j (M_j^-1)_kk)``, over the budget's adaptation frequency
``kappa / 3`` that the fastest sampled mode of all columns together is placed at.

Usage::

    python benchmarks/friction_learning.py [--arm so101] [--loops 0.002:4:20,...] \\
        [--friction-gamma-scale 1] [--norm default|friction] [--out FILE]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import delay_grid as grid
import numpy as np

from rfel_pin import load_robot
from rfel_pin.loop import loop_bandwidths

#: The loops of the declared grid that missed CT/3 on the SO-101: (dt [s], delay [periods],
#: filter cutoff [Hz]).
MISSED = ((0.001, 3, 20.0), (0.001, 4, 20.0), (0.002, 2, 20.0), (0.002, 3, 20.0), (0.002, 4, 20.0))


def friction_columns(ctrl: Any) -> tuple[slice, slice]:
    """The viscous and the Coulomb columns of RobustFEL's basis (the last ``2 nv``)."""
    p, n = ctrl.basis.p, ctrl.basis.n
    return slice(p - 2 * n, p - n), slice(p - n, p)


def predicted_rates(ctrl: Any, robot: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(r, r0)`` of the module docstring, each ``(nv,)`` [1/s]."""
    viscous, _ = friction_columns(ctrl)
    gain = np.diag(ctrl.Gamma)[viscous]
    traj = grid.trajectory(robot)
    speeds = np.array([traj.sample(t)[1] for t in np.linspace(0.0, grid.DURATION, 601)])
    mean_square = (speeds**2).mean(axis=0)
    K_D = np.asarray(ctrl.K_D, dtype=float)  # (nv, nv): the gain is stored as a matrix
    damped = np.diag(np.linalg.inv(K_D + grid.FRICTION_V * np.eye(robot.nv)))
    bare = np.diag(np.linalg.inv(K_D))
    return gain * mean_square * damped, gain * mean_square * bare


def budget_share(ctrl: Any) -> np.ndarray:
    """``omega_k / (kappa / 3)`` of the module docstring, ``(nv,)``."""
    viscous, _ = friction_columns(ctrl)
    gain = np.diag(ctrl.Gamma)[viscous]
    inverse = np.max([np.diag(np.linalg.inv(m)) for m in ctrl.scales.mass_samples], axis=0)
    return np.sqrt(gain * inverse) / loop_bandwidths(ctrl.loop, ctrl.dt).adaptation


def measure(
    arm: str, dt: float, delay: int, cutoff: float, scale: float, norm: str = "default"
) -> dict[str, Any]:
    """One RobustFEL run of the grid's loop: its figures, the friction weights at the end,
    and the predicted rates (with the friction block of ``Gamma`` ``scale`` times its
    default, and the parts ``delay_grid.PARTS[norm]``)."""
    robot = load_robot(arm)
    seen: dict[str, Any] = {}

    def observer(t: float, ctrl: Any) -> None:
        seen["ctrl"] = ctrl

    cell = grid.run(
        arm, dt, delay, cutoff, "robust_fel", gains="derived",
        friction_gamma_scale=scale, observer=observer, norm=norm,
    )  # fmt: skip
    ctrl = seen["ctrl"]
    viscous, coulomb = friction_columns(ctrl)
    r, r0 = predicted_rates(ctrl, robot)
    ct = grid.run(arm, dt, delay, cutoff, "computed_torque", gains="derived")
    return {
        "cell": cell,
        "ct": ct,
        "viscous": np.array(ctrl.theta_hat[viscous]),
        "coulomb": np.array(ctrl.theta_hat[coulomb]),
        "r": r,
        "r0": r0,
        "share": budget_share(ctrl),
    }


def _vector(x: np.ndarray, fmt: str = ".3g") -> str:
    return " ".join(format(float(v), fmt) for v in x)


def report(
    arm: str, loops: list[tuple[float, int, float]], scale: float, norm: str = "default"
) -> str:
    """A markdown table, one row per loop."""
    rows = [
        "| dt [ms] | delay [periods] | filter [Hz] | RobustFEL RMS / CT RMS | viscous "
        "theta_hat / B at 6 s, per joint | predicted 1 - exp(-6 r) | r [1/s] | r0 / r | "
        "omega / (kappa / 3) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for dt, delay, cutoff in loops:
        m = measure(arm, dt, delay, cutoff, scale, norm)
        ratio = m["cell"].rms / m["ct"].rms
        learned = 1.0 - np.exp(-grid.DURATION * m["r"])
        rows.append(
            f"| {dt * 1e3:g} | {delay} | {cutoff:g} | {ratio:.2f} | "
            f"{_vector(m['viscous'] / grid.FRICTION_V, '.3f')} | {_vector(learned, '.3f')} | "
            f"{_vector(m['r'])} | {_vector(m['r0'] / m['r'], '.0f')} | "
            f"{_vector(m['share'], '.3f')} |"
        )
        print(rows[-1], flush=True)
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--arm", default="so101")
    parser.add_argument(
        "--loops",
        default=",".join(f"{dt}:{d}:{f:g}" for dt, d, f in MISSED),
        help="dt:delay:cutoff, comma-separated",
    )
    parser.add_argument("--friction-gamma-scale", type=float, default=1.0)
    parser.add_argument(
        "--norm", choices=tuple(grid.PARTS), default="default", help="delay_grid.PARTS"
    )
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    if not args.friction_gamma_scale > 0:
        parser.error(f"--friction-gamma-scale must be > 0; got {args.friction_gamma_scale}")
    loops = []
    for item in (x for x in args.loops.split(",") if x):
        dt, delay, cutoff = item.split(":")
        loops.append((float(dt), int(delay), float(cutoff)))
    text = report(args.arm, loops, args.friction_gamma_scale, args.norm)
    if args.out:
        command = "python benchmarks/friction_learning.py " + " ".join(argv or sys.argv[1:])
        args.out.write_text(f"Made by `{command}`.\n\n{text}\n", encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
