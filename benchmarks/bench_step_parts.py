"""Where a control period's time goes, on the working tree: call costs, the compiled RobustFEL
step by part, and ``simulate``'s loop by part (issue 12's profile).

Three tables, each a median over ``--runs`` runs (and its min-max) of the mean over
``--calls`` calls [us]:

* what a call costs besides its arithmetic: numba kernels with empty bodies and 0, 1, 5 or
  26 array arguments or 26 floats (numba unboxes each argument at each call), a small
  ``np.empty``, a row view of a 2-D array;
* the public ``RobustFEL.step`` (input checks included), its ``_compute``, and the parts of
  the compiled step: the kernels ``robust_fel_signals`` and ``robust_fel_step``, the basis's
  regressor, one ``check.vector``;
* ``simulate`` per step, the paper scenario on the two-link arm and the robustness scenario on
  the Panda (RobustFEL, its default circle), by part: each part is timed by a wrapper set
  around it for the run (a wrapper adds about 0.3 us to its part), ``rest`` is the loop
  itself, the devices, saturation and the trajectory's samples.

Usage::

    PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_step_parts.py [--runs 7]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable, Sequence
from typing import Any

import numba
import numpy as np

import rfel_pin
from rfel_pin import _validation as check
from rfel_pin import compiled
from rfel_pin.controllers import RobustFEL
from rfel_pin.simulation import paper_scenario, recording, robustness_scenario, simulate
from rfel_pin.simulation.divergence import DivergenceLimits
from rfel_pin.trajectories import CircleTrajectory

ARMS = ("twolink", "panda")


def per_call(f: Callable[..., Any], args: Sequence[Any], runs: int, calls: int) -> list[float]:
    """Mean wall time [us] of ``f(*args)`` over ``calls`` calls, per run (one warm-up call)."""
    f(*args)
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        for _ in range(calls):
            f(*args)
        times.append((time.perf_counter() - t0) / calls * 1e6)
    return times


def _cell(times: Sequence[float]) -> str:
    return f"{statistics.median(times):.2f} ({min(times):.2f}-{max(times):.2f})"


@numba.njit
def _args0() -> int:
    return 0


@numba.njit
def _args1(a: Any) -> int:
    return 0


@numba.njit
def _args5(a: Any, b: Any, c: Any, d: Any, e: Any) -> int:
    return 0


@numba.njit
def _args26(*args: Any) -> int:
    return 0


def call_costs(runs: int, calls: int) -> list[tuple[str, list[float]]]:
    x, block = np.zeros(7), np.zeros((10, 7))
    return [
        ("numba kernel, no argument", per_call(_args0, (), runs, calls)),
        ("numba kernel, 1 array", per_call(_args1, (x,), runs, calls)),
        ("numba kernel, 5 arrays", per_call(_args5, (x,) * 5, runs, calls)),
        ("numba kernel, 26 arrays", per_call(_args26, (x,) * 26, runs, calls)),
        ("numba kernel, 26 floats", per_call(_args26, (0.5,) * 26, runs, calls)),
        ("np.empty((4, 7))", per_call(np.empty, ((4, 7),), runs, calls)),
        ("a row view block[2]", per_call(block.__getitem__, (2,), runs, calls)),
    ]


def _arm(name: str) -> tuple[Any, Any, Any]:
    robot = rfel_pin.load_robot(name)
    if name == "twolink":
        return robot, paper_scenario(), CircleTrajectory.paper(robot)
    return robot, robustness_scenario(), CircleTrajectory(robot)


def step_parts(name: str, runs: int, calls: int) -> list[tuple[str, list[float]]]:
    robot, _, circle = _arm(name)
    c = RobustFEL(robot, dt=1e-3)
    q_d, v_d, a_d = (x.copy() for x in circle.sample(0.3))
    q, v = q_d + 1e-3, v_d - 1e-3
    c.step(0.3, q, v, q_d, v_d, a_d)
    state = (q, v, q_d, v_d, a_d)
    rows = c._rows.array
    signals = (*state, c._no_rows, c._gains, c._constants, c.s_last, c.noise_power, rows)
    Y = c.basis.slotine_li(q_d, v_d, v_d, a_d).copy()
    theta, a_hat = np.empty_like(c.theta_hat), np.empty(3)
    estimates = (c.theta_hat, c.theta0, c._Gamma_2d, c.a_hat, c.Phi, c.noise_power, c._cap)
    law = (rows, Y, Y, c._gains, c._constants, *estimates, False, theta, a_hat)
    desired = (q_d, v_d, v_d, a_d)  # the default regressor's point
    return [
        ("public RobustFEL.step", per_call(c.step, (0.3, *state), runs, calls)),
        ("_compute (what simulate calls)", per_call(c._compute, (0.3, *state), runs, calls)),
        ("kernel robust_fel_signals", per_call(compiled.robust_fel_signals, signals, runs, calls)),
        ("basis.slotine_li (Pinocchio)", per_call(c.basis.slotine_li, desired, runs, calls)),
        ("kernel robust_fel_step", per_call(compiled.robust_fel_step, law, runs, calls)),
        ("one check.vector", per_call(check.vector, ("q", q, robot.nq), runs, calls)),
    ]


#: The parts timed by a wrapper: the controller's and the plant's methods on their instances,
#: the others on their classes (``simulate`` makes their instances).
PARTS: dict[str, tuple[Any, str] | None] = {
    "controller (_compute)": None,
    "plant (_advance)": None,
    "recorder (Recorder.add)": (recording.Recorder, "add"),
    "end effector (EndEffector.position)": (recording.EndEffector, "position"),
    "divergence test (DivergenceLimits.exceeded)": (DivergenceLimits, "exceeded"),
}
CLASS_PARTS = {part: where for part, where in PARTS.items() if where is not None}


def _timed(part: str, f: Callable[..., Any], spent: dict[str, float]) -> Callable[..., Any]:
    """``f`` with its CPU time added to ``spent[part]``."""
    clock = time.process_time

    def wrapper(*args: Any) -> Any:
        t0 = clock()
        out = f(*args)
        spent[part] += clock() - t0
        return out

    return wrapper


def simulate_parts(name: str, runs: int, duration: float) -> list[tuple[str, list[float]]]:
    """Per part of ``simulate``'s loop, CPU time per step [us], one list entry per run."""
    robot, scenario, circle = _arm(name)
    steps = int(round(duration / 1e-3)) + 1
    clock = time.process_time
    results: dict[str, list[float]] = {part: [] for part in (*PARTS, "rest", "total")}
    for run in range(runs + 1):  # the first run warms up and is not kept
        spent = dict.fromkeys(PARTS, 0.0)
        controller, plant = RobustFEL(robot, dt=1e-3), scenario.plant(robot, 0)
        compute, advance = controller._compute, plant._advance
        controller._compute = _timed("controller (_compute)", compute, spent)  # type: ignore[method-assign]
        plant._advance = _timed("plant (_advance)", advance, spent)
        saved = {part: getattr(owner, name) for part, (owner, name) in CLASS_PARTS.items()}
        try:
            for part, (owner, name) in CLASS_PARTS.items():
                setattr(owner, name, _timed(part, saved[part], spent))
            t0 = clock()
            simulate(robot, controller, circle, duration, plant=plant)
            total = clock() - t0
        finally:
            for part, (owner, name) in CLASS_PARTS.items():
                setattr(owner, name, saved[part])
        if run:
            for part in PARTS:
                results[part].append(spent[part] / steps * 1e6)
            results["rest"].append((total - sum(spent.values())) / steps * 1e6)
            results["total"].append(total / steps * 1e6)
    return list(results.items())


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=7, help="runs per figure")
    parser.add_argument("--calls", type=int, default=5000, help="calls per run")
    parser.add_argument("--duration", type=float, default=1.0, help="simulated s per run")
    parser.add_argument(
        "--only",
        choices=("calls", "step", "simulate"),
        default=None,
        help="one table (simulate: also on trees before the compiled step's buffers)",
    )
    args = parser.parse_args(argv)
    if args.only in (None, "calls"):
        print(f"| call | median [us] (min-max), {args.runs} runs of {args.calls} calls |")
        print("|---|---|")
        for label, times in call_costs(args.runs, args.calls):
            print(f"| {label} | {_cell(times)} |")
    if args.only in (None, "step"):
        _table(
            "part of RobustFEL's compiled step [us]",
            [step_parts(arm, args.runs, args.calls) for arm in ARMS],
        )
    if args.only in (None, "simulate"):
        _table(
            "part of `simulate`, CPU per step [us]",
            [simulate_parts(arm, args.runs, args.duration) for arm in ARMS],
        )
    return 0


def _table(title: str, tables: list[list[tuple[str, list[float]]]]) -> None:
    print(f"\n| {title} | " + " | ".join(ARMS) + " |")
    print("|---|" + "---|" * len(ARMS))
    for i, (label, _) in enumerate(tables[0]):
        print(f"| {label} | " + " | ".join(_cell(t[i][1]) for t in tables) + " |")


if __name__ == "__main__":
    raise SystemExit(main())
