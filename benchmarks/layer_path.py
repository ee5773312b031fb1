"""How far the capped layer's fastest mode moves along each registered arm's circle, and the
burst it makes with the inertia weight on the Panda.

:class:`~rfel_pin.controllers.parts.LayerCap` sizes the layer at the start pose:
``cap = lambda_max(P^1/2 M(q0)^-1 P^1/2) / layer``, so once the cap binds the inner case's
gain ``P s / cap`` moves ``s``'s fastest mode at the layer's limit at ``q0``.  At a pose ``q``
of the path that mode is ``lambda_max(P^1/2 M(q)^-1 P^1/2) / lambda_max(P^1/2 M(q0)^-1
P^1/2)`` times as fast.  Per arm, the largest of that ratio over 6 s of its default circle (the
paper's on the two-link arm), for the default weight ``P = diag(m) / max(m)`` and for
``WeightedNorm(P="inertia")`` (``P = M(q0) / max_i M_ii(q0)``).

Then the Panda in the robustness scenario (exact sensors, +-20 % parameters, friction), 6 s,
with the inertia weight and with the default: whether the run raised a ``LoopWarning``, and
at the period of its largest torque change per step after the first ``SETTLE`` s (the start's
transient excluded): the time, that change [N m], the
ratio above at ``q_d``, the layer the robust term used (``Phi_eff``) and ``Phi`` itself.

Usage::

    python benchmarks/layer_path.py [--out FILE]
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from rfel_pin import CircleTrajectory, RobustFEL, list_robots, load_robot
from rfel_pin.controllers.parts import DEFAULT_PARTS, WeightedNorm, replace
from rfel_pin.controllers.parts.layer_cap import inverse_inertia
from rfel_pin.exceptions import LoopWarning
from rfel_pin.simulation import robustness_scenario, simulate

DURATION = 6.0  # [s]
SETTLE = 1.0  # [s]


def circle(robot: Any) -> CircleTrajectory:
    """The paper's circle on the two-link arm, the default circle elsewhere."""
    return CircleTrajectory.paper(robot) if robot.name == "twolink" else CircleTrajectory(robot)


def weights(robot: Any, q0: np.ndarray) -> dict[str, np.ndarray]:
    """The default weight and the inertia weight at ``q0``."""
    M0 = robot.mass_matrix(q0)
    return {
        "default": RobustFEL(robot, dt=1e-3).scales.P,
        "inertia": M0 / float(np.diag(M0).max()),
    }


def mode_ratio(robot: Any, P: np.ndarray, q0: np.ndarray, q: np.ndarray) -> float:
    """``lambda_max(P^1/2 M(q)^-1 P^1/2) / lambda_max(P^1/2 M(q0)^-1 P^1/2)``."""
    return inverse_inertia(P, robot.mass_matrix(q)) / inverse_inertia(P, robot.mass_matrix(q0))


def largest_ratios(arm: str, samples: int = 301) -> dict[str, float]:
    """The largest mode ratio over ``DURATION`` of ``arm``'s circle, per weight."""
    robot = load_robot(arm)
    path = circle(robot)
    q0 = path.sample(0.0)[0]
    poses = [path.sample(t)[0] for t in np.linspace(0.0, DURATION, samples)]
    return {
        name: max(mode_ratio(robot, P, q0, q) for q in poses)
        for name, P in weights(robot, q0).items()
    }


def panda_run(weight: str) -> dict[str, Any]:
    """The Panda's robustness run with ``weight``'s norm, and its figures (module docstring)."""
    robot = load_robot("panda")
    path = circle(robot)
    parts = replace(DEFAULT_PARTS, WeightedNorm(P="inertia")) if weight == "inertia" else None
    ctrl = RobustFEL(robot, dt=1e-3) if parts is None else RobustFEL(robot, dt=1e-3, parts=parts)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = simulate(robot, ctrl, path, DURATION, scenario=robustness_scenario())
    change = np.abs(np.diff(result.tau, axis=0)).sum(axis=1)  # [N m], change[k - 1] into k
    change[result.t[1:] < SETTLE] = 0.0
    k = int(np.argmax(change)) + 1
    t = float(result.t[k])
    q0 = path.sample(0.0)[0]
    P = weights(robot, q0)[weight]
    return {
        "warned": any(issubclass(w.category, LoopWarning) for w in caught),
        "t": t,
        "change": float(change[k - 1]),
        "ratio": mode_ratio(robot, P, q0, path.sample(t)[0]),
        "Phi_eff": float(result.Phi[k]),
        "Phi": float(ctrl.Phi0 * math.exp(-ctrl.alpha * t)),
    }


def report() -> str:
    """Both tables, as markdown."""
    lines = [
        "| arm | default P: largest ratio | inertia P: largest ratio |",
        "|---|---|---|",
    ]
    for arm in list_robots():
        r = largest_ratios(arm)
        lines.append(f"| {arm} | {r['default']:.2f} | {r['inertia']:.2f} |")
        print(lines[-1], flush=True)
    lines += [
        "",
        "| Panda, weight | LoopWarning | t [s] | largest torque change [N m] | ratio at q_d(t) "
        "| Phi_eff | Phi |",
        "|---|---|---|---|---|---|---|",
    ]
    for weight in ("inertia", "default"):
        r = panda_run(weight)
        lines.append(
            f"| {weight} | {'yes' if r['warned'] else 'no'} | {r['t']:.3f} | {r['change']:.3g} "
            f"| {r['ratio']:.2f} | {r['Phi_eff']:.3g} | {r['Phi']:.3g} |"
        )
        print(lines[-1], flush=True)
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    text = report()
    if args.out:
        command = "python benchmarks/layer_path.py " + " ".join(argv or sys.argv[1:])
        args.out.write_text(f"Made by `{command}`.\n\n{text}\n", encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
