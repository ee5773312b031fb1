"""Real-time factor of ``simulate()`` and the cost of one simulator step next to its floor.

Two studies, RobustFEL and the other controllers with their default gains, ``dt = 1 ms``:

* **headline** — the paper's two-link scenario (``CircleTrajectory.paper``,
  ``paper_scenario()``: friction, disturbance) and the Panda (default ``CircleTrajectory``,
  ``robustness_scenario()``), 10 s each; the real-time factor is simulated seconds per
  wall-clock second of the whole ``simulate()`` call (recording, divergence checks and
  forward kinematics of every sample included), best of ``--repeat`` runs, the runs of
  all cases interleaved;
* **DOF** — every model of :data:`common.MODELS` tracking a joint-space sinusoid
  (``JointTrajectory.sinusoid``, 0.05 rad at 0.5 Hz around its default centre; the published
  DOF rows ran about the middle of the limits, the default centre then) under
  ``robustness_scenario()``, for ``--dof-duration`` seconds.

The **floor** of a step is what no simulator can skip: the ``4 x substeps`` forward-dynamics
calls (``pin.aba``) of the RK4 plant plus the controller's period (``Controller.compute``,
what ``simulate`` calls), each timed alone at the run's start state.  The step split
(controller / plant / the rest: trajectory, saturation, recording, divergence check, forward
kinematics) comes from a second run with timers around the controller and the plant.

Usage::

    .venv/bin/python benchmarks/bench_simulator.py [--repeat 3] [--models twolink panda]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from typing import Any, cast

import common
import numpy as np
import pinocchio as pin

from rfel_pin import Robot
from rfel_pin.controllers import make_controller
from rfel_pin.simulation import Plant, Scenario, paper_scenario, robustness_scenario, simulate
from rfel_pin.trajectories import CircleTrajectory, JointTrajectory

CONTROLLERS = ("robust_fel", "adaptive_fel", "fel", "computed_torque", "pd")


Case = tuple[Robot, str, Any, Scenario]  # robot, controller name, trajectory, scenario


def run_cases(cases: Sequence[Case], duration: float, *, repeat: int) -> list[dict[str, Any]]:
    """Time ``simulate`` for every case, best of ``repeat`` runs, then split one more run of
    each and time its floor.

    The runs are interleaved, one run of every case per round: a burst of load from the
    rest of this shared machine then slows one run of several cases instead of every run of
    one case, and the best of each case's runs comes from ``repeat`` different moments.
    """
    walls: list[list[float]] = [[] for _ in cases]
    results: list[Any] = [None] * len(cases)
    for _ in range(repeat):
        for i, (robot, controller, trajectory, scenario) in enumerate(cases):
            ctrl = make_controller(controller, robot, dt=scenario.dt)
            t0 = time.perf_counter()
            results[i] = simulate(
                robot, ctrl, trajectory, duration, scenario=scenario, on_divergence="stop"
            )
            walls[i].append(time.perf_counter() - t0)
    rows = []
    for (robot, controller, trajectory, scenario), case_walls, res in zip(
        cases, walls, results, strict=True
    ):
        steps = res.n_samples
        substeps = int(res.meta["substeps"])
        split = _split(robot, controller, trajectory, scenario, duration)
        floor_ctrl, floor_aba = _floor(robot, controller, trajectory, scenario)
        wall = min(case_walls)
        rows.append(
            {
                "model": robot.name,
                "nv": robot.nv,
                "controller": controller,
                "scenario": scenario.name,
                "status": res.status,
                "steps": steps,
                "substeps": substeps,
                "wall_s": wall,
                "wall_median_s": float(np.median(case_walls)),
                "rtf": res.duration / wall if wall else float("nan"),
                "step_us": wall / steps * 1e6,
                "floor_us": floor_ctrl + 4 * substeps * floor_aba,
                "floor_compute_us": floor_ctrl,
                "aba_us": floor_aba,
                **split,
            }
        )
    return rows


def _split(
    robot: Robot, controller: str, trajectory: Any, scenario: Scenario, duration: float
) -> dict[str, float]:
    """Per-step wall time of the controller, the plant and the rest (timers around them)."""
    ctrl = make_controller(controller, robot, dt=scenario.dt)
    plant = scenario.plant(robot, 0)
    clock = time.perf_counter
    spent = {"controller": 0.0, "plant": 0.0}
    # simulate calls an engine's unchecked _advance when it has one (today's tree)
    method = "_advance" if hasattr(plant, "_advance") else "advance"
    compute, advance = ctrl.compute, getattr(plant, method)

    def timed_compute(*args: Any) -> Any:
        t0 = clock()
        out = compute(*args)
        spent["controller"] += clock() - t0
        return out

    def timed_advance(*args: Any) -> Any:
        t0 = clock()
        out = advance(*args)
        spent["plant"] += clock() - t0
        return out

    ctrl.compute = timed_compute  # type: ignore[method-assign,assignment]
    setattr(plant, method, timed_advance)
    t0 = clock()
    res = simulate(robot, ctrl, trajectory, duration, plant=plant, on_divergence="stop")
    wall = clock() - t0
    n = res.n_samples
    return {
        "controller_us": spent["controller"] / n * 1e6,
        "plant_us": spent["plant"] / n * 1e6,
        "rest_us": (wall - spent["controller"] - spent["plant"]) / n * 1e6,
    }


def _floor(
    robot: Robot, controller: str, trajectory: Any, scenario: Scenario
) -> tuple[float, float]:
    """Best times [us] of the controller's ``compute`` and of one ``pin.aba`` of the plant."""
    plant = cast(Plant, scenario.plant(robot, 0))
    ctrl = make_controller(controller, robot, dt=scenario.dt)
    q_d, v_d, a_d = trajectory.sample(0.5)
    q, v = np.array(q_d), np.array(v_d) * 0.9
    tau = np.zeros(robot.nv)
    model, data = plant.model, plant.data
    t = common.measure(
        {
            "compute": lambda: ctrl.compute(0.5, q, v, q_d, v_d, a_d),
            "aba": lambda: pin.aba(model, data, q, v, tau),
        },
        number=200,
        rounds=15,
    )
    return t["compute"]["best"], t["aba"]["best"]


def headline(*, repeat: int, duration: float = 10.0) -> list[dict[str, Any]]:
    """The two-link paper scenario and the Panda robustness scenario, every controller."""
    twolink, panda = common.model("twolink"), common.model("panda")
    settings = [
        (twolink, CircleTrajectory.paper(twolink), paper_scenario()),
        (panda, CircleTrajectory(panda), robustness_scenario()),
    ]
    cases = [(robot, name, traj, sc) for robot, traj, sc in settings for name in CONTROLLERS]
    return run_cases(cases, duration, repeat=repeat)


def dof_study(models: Sequence[str], *, duration: float, repeat: int) -> list[dict[str, Any]]:
    """RobustFEL on every model, joint-space sinusoid, robustness scenario."""
    sc = robustness_scenario()
    robots = [common.model(key) for key in models]
    cases = [(r, "robust_fel", JointTrajectory.sinusoid(r, 0.05, 0.5), sc) for r in robots]
    rows = run_cases(cases, duration, repeat=repeat)
    for key, row in zip(models, rows, strict=True):
        row["model"] = key
    return rows


HEADERS = [
    "model",
    "nv",
    "controller",
    "scenario",
    "substeps",
    "step [us]",
    "floor [us] (ctrl + 4 x substeps x aba)",
    "step / floor",
    "controller / plant / rest [us]",
    "RTF",
    "status",
]


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    """One line per run."""
    body = [
        [
            r["model"],
            r["nv"],
            r["controller"],
            r["scenario"],
            r["substeps"],
            common.us(r["step_us"]),
            f"{common.us(r['floor_us'])} ({common.us(r['floor_compute_us'])} + "
            f"{4 * r['substeps']} x {common.us(r['aba_us'])})",
            f"{r['step_us'] / r['floor_us']:.2f}x",
            f"{common.us(r['controller_us'])} / {common.us(r['plant_us'])} / "
            f"{common.us(r['rest_us'])}",
            f"**{r['rtf']:.1f}x**" if r["controller"] == "robust_fel" else f"{r['rtf']:.1f}x",
            r["status"],
        ]
        for r in rows
    ]
    return common.table(HEADERS, body)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per case (best is reported)")
    parser.add_argument("--duration", type=float, default=10.0, help="headline runs [s]")
    parser.add_argument("--dof-duration", type=float, default=2.0, help="DOF-study runs [s]")
    parser.add_argument("--models", nargs="+", default=list(common.MODELS), choices=common.MODELS)
    args = parser.parse_args(argv)
    print(markdown(headline(repeat=args.repeat, duration=args.duration)))
    print()
    print(markdown(dof_study(args.models, duration=args.dof_duration, repeat=args.repeat)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
