"""Monte-Carlo robustness: seeded random plants, three controllers, error distributions.

Each draw ``i`` (seed ``i``) perturbs the case's base scenario:

* payload: ``U(0, 2)`` kg at the end effector;
* friction: ``F_v`` and ``F_c`` times ``U(0.5, 1.5)`` (one factor per draw) around the base;
* disturbance amplitude: times ``U(0, 3)``;
* initial state: at rest at ``q_d(0)`` plus ``U(-a, a)`` rad on every joint, ``a`` =
  ``--max-offset`` (0.1 rad by default);
* panda only: the base scenario's +-20 % per-body parameter errors, seeded by ``i``.

Base scenarios: ``twolink`` is the paper's (``F_v = 2``, ``F_c = 1.5``, ``d = [2 sin 3t, cos 5t]``)
on the paper's circle; ``panda`` is :func:`~rfel_pin.simulation.robustness_scenario` with the
persistent disturbance of the long runs (``"relative"``, 2 % of the effort limits), on the
default circle.  Every draw runs RobustFEL, PD and classic FEL with the library's default gains
(``make_controller(name, robot, dt=dt)``) for ``--duration`` seconds with
``on_divergence="stop"``.  The figure of merit is the Cartesian RMS error over the last
trajectory period (``rms_cart_last``); a run *fails* when it diverged or that error is above
``--threshold`` (10 mm by default).

Examples::

    .venv/bin/python benchmarks/monte_carlo.py --robot twolink --draws 200 --json mc_twolink.json
    .venv/bin/python benchmarks/monte_carlo.py --robot panda --draws 50 --json mc_panda.json

Runs go to ``--jobs`` processes (joblib); each process loads the robot and builds the circle
once.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import asdict, dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from joblib import Parallel, delayed

from rfel_pin import Robot, load_robot
from rfel_pin.controllers import make_controller
from rfel_pin.controllers.parts import DEFAULT_PARTS, FrictionIdentifier, SaturationFreeze, replace
from rfel_pin.simulation import Scenario, paper_scenario, robustness_scenario, simulate
from rfel_pin.trajectories import CircleTrajectory

CONTROLLERS = ("robust_fel", "pd", "fel")

#: Persistent disturbance of the Panda case: this fraction of each effort limit.
PANDA_DISTURBANCE = 0.02


@dataclass(frozen=True)
class Draw:
    """The random conditions of one draw."""

    seed: int
    payload: float  # [kg]
    friction_factor: float
    disturbance_factor: float
    offset: tuple[float, ...]  # [rad], added to q_d(0)


def draw(seed: int, nv: int, max_offset: float = 0.1) -> Draw:
    """The seeded conditions of draw ``seed`` (the offsets scale with ``max_offset``)."""
    rng = np.random.default_rng(seed)
    return Draw(
        seed=seed,
        payload=float(rng.uniform(0.0, 2.0)),
        friction_factor=float(rng.uniform(0.5, 1.5)),
        disturbance_factor=float(rng.uniform(0.0, 3.0)),
        offset=tuple(max_offset * float(x) for x in rng.uniform(-1.0, 1.0, nv)),
    )


def base_scenario(robot_name: str) -> Scenario:
    """The scenario the draws perturb."""
    if robot_name == "twolink":
        return paper_scenario()
    return robustness_scenario().with_(disturbance="relative", disturbance_scale=PANDA_DISTURBANCE)


def scenario_of(robot_name: str, d: Draw, duration: float) -> Scenario:
    """The base scenario with the draw's payload, friction and disturbance."""
    base = base_scenario(robot_name)
    f = d.friction_factor
    return base.with_(
        name=f"{robot_name}-mc-{d.seed}",
        duration=duration,
        payload=d.payload,
        friction_v=np.asarray(base.friction_v, dtype=float) * f,
        friction_c=np.asarray(base.friction_c, dtype=float) * f,
        disturbance_scale=base.disturbance_scale * d.disturbance_factor,
    )


@cache
def _setup(robot_name: str) -> tuple[Robot, CircleTrajectory]:
    """Robot and trajectory, once per worker process."""
    robot = load_robot(robot_name)
    if robot_name == "twolink":
        return robot, CircleTrajectory.paper(robot)
    return robot, CircleTrajectory(robot)


def run_one(
    robot_name: str,
    seed: int,
    controller: str,
    duration: float,
    max_offset: float = 0.1,
    saturation_relax: float | None = None,
    identify_friction: bool = False,
    added: tuple[Any, ...] = (),
) -> dict[str, Any]:
    """One simulation of one draw with one controller (RobustFEL with ``FrictionIdentifier``
    added to its parts when ``identify_friction``, and the parts ``added``); a plain dict for
    the JSON file."""
    robot, trajectory = _setup(robot_name)
    d = draw(seed, robot.nv, max_offset)
    scenario = scenario_of(robot_name, d, duration)
    options: dict[str, Any] = {}
    if controller == "robust_fel":
        parts = DEFAULT_PARTS
        if saturation_relax is not None:
            parts = replace(parts, SaturationFreeze(relax=saturation_relax))
        if identify_friction:
            parts = (*parts, FrictionIdentifier())
        options["parts"] = (*parts, *added)
    ctrl = make_controller(controller, robot, dt=scenario.dt, **options)
    if saturation_relax is not None and controller != "robust_fel":
        ctrl.saturation_relax = saturation_relax
    q0 = robot.integrate(trajectory.q_start, np.array(d.offset))
    wall = time.perf_counter()
    result = simulate(
        robot,
        ctrl,
        trajectory,
        duration,
        scenario=scenario,
        seed=seed,
        q0=q0,
        record_every=5,
        on_divergence="stop",
    )
    wall = time.perf_counter() - wall
    row: dict[str, Any] = {"robot": robot_name, "controller": controller, **asdict(d)}
    row["status"] = result.status
    row["wall_s"] = round(wall, 2)
    if result.status == "completed":
        m = result.metrics()
        row["rms_cart_last_mm"] = 1e3 * m["rms_cart_last"]
        row["max_cart_last_mm"] = 1e3 * m["max_cart_last"]
        row["max_tau"] = m["max_tau"]
    else:
        row["rms_cart_last_mm"] = math.inf
        row["failure"] = result.meta.get("failure", result.status)
    return row


def summarize(rows: list[dict[str, Any]], threshold_mm: float) -> list[dict[str, Any]]:
    """Per (robot, controller): count, divergences, failures and the error distribution."""
    out = []
    keys = sorted({(r["robot"], r["controller"]) for r in rows}, key=lambda k: (k[0], k[1]))
    for robot, controller in keys:
        sel = [r for r in rows if r["robot"] == robot and r["controller"] == controller]
        err = np.array([r["rms_cart_last_mm"] for r in sel])
        finite = err[np.isfinite(err)]
        diverged = sum(r["status"] != "completed" for r in sel)
        failed = int(np.sum(~(err <= threshold_mm)))
        out.append(
            {
                "robot": robot,
                "controller": controller,
                "runs": len(sel),
                "diverged": diverged,
                "failed": failed,
                "failure_rate": failed / len(sel),
                "median_mm": float(np.median(finite)) if finite.size else math.nan,
                "p90_mm": float(np.percentile(finite, 90)) if finite.size else math.nan,
                "max_mm": float(finite.max()) if finite.size else math.nan,
                "worst_seed": int(sel[int(np.argmax(np.nan_to_num(err, posinf=1e300)))]["seed"]),
            }
        )
    return out


def table(summary: list[dict[str, Any]], threshold_mm: float) -> str:
    """A Markdown table of the summary."""
    lines = [
        "| robot | controller | runs | diverged | failed (diverged or > "
        f"{threshold_mm:g} mm) | median [mm] | 90th pct [mm] | max [mm] | worst seed |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summary:
        lines.append(
            f"| {s['robot']} | {s['controller']} | {s['runs']} | {s['diverged']} | "
            f"{s['failed']} ({100 * s['failure_rate']:.1f} %) | {s['median_mm']:.3f} | "
            f"{s['p90_mm']:.3f} | {s['max_mm']:.3f} | {s['worst_seed']} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", choices=("twolink", "panda"), default="twolink")
    parser.add_argument("--draws", type=int, default=200, help="number of seeded draws")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=6.0, help="simulated time [s]")
    parser.add_argument("--threshold", type=float, default=10.0, help="failure above [mm]")
    parser.add_argument(
        "--max-offset", type=float, default=0.1, help="largest initial offset per joint [rad]"
    )
    parser.add_argument("--controllers", default=",".join(CONTROLLERS))
    parser.add_argument(
        "--saturation-relax",
        type=float,
        default=None,
        help="the relaxation rate under saturation [1/s]: RobustFEL's SaturationFreeze(relax=...), "
        "the other learning controllers' saturation_relax (default: the library's; 0: pure "
        "freeze)",
    )
    parser.add_argument(
        "--identify-friction",
        action="store_true",
        help="RobustFEL with FrictionIdentifier added to its default parts (not a default)",
    )
    parser.add_argument("--jobs", type=int, default=2, help="worker processes")
    parser.add_argument("--json", help="write every run and the summary to this file")
    args = parser.parse_args(argv)

    controllers = [c for c in args.controllers.split(",") if c]
    seeds = range(args.first_seed, args.first_seed + args.draws)
    tasks = [
        (
            args.robot,
            s,
            c,
            args.duration,
            args.max_offset,
            args.saturation_relax,
            args.identify_friction,
        )  # fmt: skip
        for s in seeds
        for c in controllers
    ]
    print(
        f"{args.robot}: {args.draws} draws x {len(controllers)} controllers = {len(tasks)} runs "
        f"of {args.duration:g} s on {args.jobs} processes; base {base_scenario(args.robot)}",
        flush=True,
    )
    wall = time.perf_counter()
    rows = Parallel(n_jobs=args.jobs, verbose=5)(delayed(run_one)(*t) for t in tasks)
    wall = time.perf_counter() - wall
    summary = summarize(rows, args.threshold)
    print(table(summary, args.threshold))
    print(f"wall time {wall:.0f} s", flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(
                {
                    "args": vars(args),
                    "wall_s": round(wall, 1),
                    "summary": summary,
                    "runs": rows,
                },
                fh,
                indent=1,
                default=float,
            )
    robust_diverged = sum(s["diverged"] for s in summary if s["controller"] == "robust_fel")
    return 1 if robust_diverged else 0


if __name__ == "__main__":
    # Import this file as a module so that joblib's workers find run_one (and its cached
    # setup) by name instead of unpickling copies of functions defined in __main__.
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import monte_carlo

    sys.exit(monte_carlo.main())
