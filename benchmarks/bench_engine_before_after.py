"""``simulate()`` per control step, on the working tree and on an older commit, in one run.

The limit of issue 12: ``simulate`` per step at most 1.5x the old median.  The old commit is
checked out with ``git worktree add`` into a temporary folder; each side is timed in its own
subprocess whose ``PYTHONPATH`` points at that side's tree, so both import an unmodified
``rfel_pin``.  The sides alternate block by block (``--blocks`` blocks of ``--runs`` runs
each), so a slow spell of a shared machine hits both.  Timed: RobustFEL with default gains
tracking

* ``twolink``: the paper's circle in the paper scenario (friction and disturbance);
* ``panda``: its default circle in the robustness scenario (+-20 % parameters, friction),

each run ``--duration`` simulated seconds at ``dt = 1 ms``, default substeps.  Reported per
step [us], by the wall clock and by the process's CPU time (less sensitive to other
processes on the machine): the median over all runs, the spread (min-max and the
interquartile range), and the ratio of medians (after / before); then the CPU time per step
of the controller's period, the plant's ``advance`` and the rest of the loop (median of one
timed run per block).  The controller's period is the method ``simulate`` calls on that side,
which the worker finds in the ``rfel_pin`` it imported (:func:`controller_api`): the unchecked
``Controller._compute`` on trees before the parts API (the compiled twins' trees among them),
the public ``Controller.compute`` (input checks, the law's ``update``, the ``Signals`` record)
on trees that have it.

Last, the public ``RobustFEL.step`` alone (input checks included), CPU time per call at a
fixed point of the circle, median and spread over the same number of runs per side.

Both sides run in this interpreter.  An old tree whose speed came from numba (223d820 and
the trees before issue 24) runs its compiled twins only where numba is installed
(``pip install numba``, for the comparison only: today's tree does not use it); without it,
it times its pure-Python fallback.

Usage::

    PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_engine_before_after.py --old 4a8855e
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
#: The last tree before the parts API (``Controller._compute``, the compiled twins, numba).
DEFAULT_OLD = "223d820"
ARMS = ("twolink", "panda")


def worker(arms: Sequence[str], runs: int, duration: float) -> dict[str, Any]:
    """Per-step wall times [us] of ``runs`` simulate() calls per arm, in this process."""
    import rfel_pin
    from rfel_pin.controllers import RobustFEL
    from rfel_pin.simulation import paper_scenario, robustness_scenario, simulate
    from rfel_pin.trajectories import CircleTrajectory

    out: dict[str, Any] = {
        "rfel_pin": str(Path(rfel_pin.__file__).parent),
        "api": controller_api(RobustFEL),
    }
    for name in arms:
        robot = rfel_pin.load_robot(name)
        if name == "twolink":
            scenario, circle = paper_scenario(), CircleTrajectory.paper(robot)
        else:
            scenario, circle = robustness_scenario(), CircleTrajectory(robot)
        steps = int(round(duration / 1e-3)) + 1
        walls, cpus = [], []
        for k in range(runs + 1):  # the first run warms caches up and is not kept
            ctrl = RobustFEL(robot, dt=1e-3)
            t0, c0 = time.perf_counter(), time.process_time()
            result = simulate(robot, ctrl, circle, duration, scenario=scenario)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            if k:
                walls.append(wall / steps * 1e6)
                cpus.append(cpu / steps * 1e6)
        out[name] = {"wall": walls, "cpu": cpus, "substeps": result.meta["substeps"]}
        out[name]["split"] = split(robot, scenario, circle, duration, simulate, RobustFEL)
        out[name]["step"] = step_times(robot, circle, RobustFEL, runs)
    return out


def step_times(robot: Any, circle: Any, ctrl: Any, runs: int, calls: int = 1000) -> list[float]:
    """CPU time [us] of one public ``RobustFEL.step`` (input checks included), per run the
    mean over ``calls`` calls at a point of the circle 1 mrad off the reference."""
    controller = ctrl(robot, dt=1e-3)
    q_d, v_d, a_d = (x.copy() for x in circle.sample(0.3))
    q, v = q_d + 1e-3, v_d - 1e-3
    times = []
    for k in range(runs + 1):  # the first run warms up and is not kept
        controller.reset()
        t0 = time.process_time()
        for _ in range(calls):
            controller.step(0.3, q, v, q_d, v_d, a_d)
        if k:
            times.append((time.process_time() - t0) / calls * 1e6)
    return times


def controller_api(cls: type) -> str:
    """The name of the controller's method that ``simulate`` calls each period in the imported
    ``rfel_pin``: ``"compute"`` on a tree whose controllers implement ``update`` (the parts API:
    ``compute`` checks the inputs, calls ``update`` and returns a ``Signals`` record),
    ``"_compute"`` on an older tree (its unchecked step, returning the torque)."""
    if hasattr(cls, "update") and not hasattr(cls, "_compute"):
        return "compute"
    if hasattr(cls, "_compute"):
        return "_compute"
    raise RuntimeError(f"{cls.__name__} has neither update/compute nor _compute")


def split(robot: Any, scenario: Any, circle: Any, duration: float, simulate: Any, ctrl: Any) -> Any:
    """CPU time per step [us] of the controller's period (:func:`controller_api`), the plant's
    ``advance`` and the rest, in one more run with timers around the first two (instance
    attributes that shadow them)."""
    clock = time.process_time
    controller, plant = ctrl(robot, dt=1e-3), scenario.plant(robot, 0)
    if hasattr(controller, "declare_loop"):  # declared here, so simulate keeps the timers below
        from rfel_pin.loop import Loop

        controller.declare_loop(Loop.exact())  # the exact sensors' loop, as simulate declares it
    spent = {"controller": 0.0, "plant": 0.0}
    # simulate calls an engine's unchecked _advance when it has one (today's tree)
    method = "_advance" if hasattr(plant, "_advance") else "advance"
    api = controller_api(ctrl)
    compute, advance = getattr(controller, api), getattr(plant, method)

    def timed_compute(*args: Any) -> Any:
        t0 = clock()
        tau = compute(*args)
        spent["controller"] += clock() - t0
        return tau

    def timed_advance(*args: Any) -> Any:
        t0 = clock()
        state = advance(*args)
        spent["plant"] += clock() - t0
        return state

    setattr(controller, api, timed_compute)
    setattr(plant, method, timed_advance)
    t0 = clock()
    simulate(robot, controller, circle, duration, plant=plant)
    steps = int(round(duration / 1e-3)) + 1
    total = (clock() - t0) / steps * 1e6
    parts = {name: value / steps * 1e6 for name, value in spent.items()}
    return {**parts, "rest": total - sum(parts.values())}


def run_side(tree: Path, arms: Sequence[str], runs: int, duration: float) -> dict[str, Any]:
    """:func:`worker` in a subprocess that imports ``rfel_pin`` from ``tree``."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    cmd = [sys.executable, __file__, "--worker", "--runs", str(runs)]
    cmd += ["--duration", str(duration), "--arms", *arms]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True, cwd=tree)
    data: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
    if Path(data["rfel_pin"]).resolve() != (tree / "rfel_pin").resolve():
        raise RuntimeError(f"the worker imported {data['rfel_pin']}, not the tree {tree}")
    return data


def spread(values: Sequence[float]) -> dict[str, float]:
    """Median, min, max and quartiles of ``values``."""
    q1, _, q3 = statistics.quantiles(values, n=4)
    return {
        "median": statistics.median(values),
        "min": min(values),
        "max": max(values),
        "q1": q1,
        "q3": q3,
    }


def bench(old: str, *, blocks: int, runs: int, duration: float) -> dict[str, Any]:
    """Interleaved blocks of runs, old then new, per arm."""
    times: dict[str, dict[str, list[float]]] = {
        f"{a} {clock}": {"old": [], "new": []} for a in ARMS for clock in ("wall", "cpu")
    }
    steps: dict[str, dict[str, list[float]]] = {a: {"old": [], "new": []} for a in ARMS}
    substeps: dict[str, dict[str, int]] = {a: {} for a in ARMS}
    splits: dict[str, dict[str, list[Any]]] = {a: {"old": [], "new": []} for a in ARMS}
    apis: dict[str, str] = {}  # side -> the controller method simulate calls there
    with tempfile.TemporaryDirectory() as tmp:
        old_tree = Path(tmp) / "old"
        subprocess.run(
            ["git", "worktree", "add", "--detach", str(old_tree), old],
            cwd=REPO,
            check=True,
            capture_output=True,
        )
        try:
            for _ in range(blocks):
                for side, tree in (("old", old_tree), ("new", REPO)):
                    data = run_side(tree, ARMS, runs, duration)
                    apis[side] = data["api"]
                    for arm in ARMS:
                        for clock in ("wall", "cpu"):
                            times[f"{arm} {clock}"][side] += data[arm][clock]
                        substeps[arm][side] = data[arm]["substeps"]
                        steps[arm][side] += data[arm]["step"]
                        splits[arm][side].append(data[arm]["split"])
        finally:
            subprocess.run(
                ["git", "worktree", "remove", "--force", str(old_tree)], cwd=REPO, check=False
            )
    return {"times": times, "substeps": substeps, "splits": splits, "steps": steps, "apis": apis}


def report(data: dict[str, Any], old: str, duration: float) -> str:
    """A Markdown table of the per-step times and the ratio of the medians."""
    head = (
        "| arm | clock | side | substeps | runs | median [us/step] | min-max | IQR | after/before |"
    )
    lines = [head, "|---|---|---|---|---|---|---|---|---|"]
    for key, series in data["times"].items():
        arm, clock = key.split()
        sides = {s: spread(series[s]) for s in ("old", "new")}
        ratio = sides["new"]["median"] / sides["old"]["median"]
        for side, label in (("old", f"before ({old})"), ("new", "after (tree)")):
            s = sides[side]
            lines.append(
                f"| {arm} | {clock} | {label} | {data['substeps'][arm][side]} | "
                f"{len(series[side])} | {s['median']:.1f} | "
                f"{s['min']:.1f}-{s['max']:.1f} | {s['q1']:.1f}-{s['q3']:.1f} | "
                + (f"{ratio:.2f}x |" if side == "new" else "|")
            )
    lines += [
        "",
        "| arm | side | controller [us/step] (the method simulate calls) | plant | "
        "rest (loop, devices, recording) |",
        "|---|---|---|---|---|",
    ]
    for arm in ARMS:
        for side in ("old", "new"):
            runs = data["splits"][arm][side]
            med = {
                k: statistics.median(r[k] for r in runs) for k in ("controller", "plant", "rest")
            }
            lines.append(
                f"| {arm} | {side} | {med['controller']:.1f} (`{data['apis'][side]}`) | "
                f"{med['plant']:.1f} | "
                f"{med['rest']:.1f} |"
            )
    lines += [
        "",
        "| arm | public `RobustFEL.step`, CPU [us] | side | runs | median | min-max | "
        "IQR | after/before |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for arm in ARMS:
        sides = {s: spread(data["steps"][arm][s]) for s in ("old", "new")}
        ratio = sides["new"]["median"] / sides["old"]["median"]
        for side in ("old", "new"):
            s = sides[side]
            lines.append(
                f"| {arm} | | {side} | {len(data['steps'][arm][side])} | {s['median']:.1f} | "
                f"{s['min']:.1f}-{s['max']:.1f} | {s['q1']:.1f}-{s['q3']:.1f} | "
                + (f"{ratio:.2f}x |" if side == "new" else "|")
            )
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    lines.append("")
    lines.append(
        f"RobustFEL, {duration:g} s per run at dt = 1 ms; load average at the end {load} "
        f"(a shared machine: the numbers are noisy, compare the medians of one run only)."
    )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--old", default=DEFAULT_OLD, help="the commit to compare with")
    parser.add_argument("--blocks", type=int, default=2, help="alternations old/new")
    parser.add_argument("--runs", type=int, default=6, help="runs per block and side")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated s per run")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--arms", nargs="*", default=list(ARMS), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.arms, args.runs, args.duration)))
        return 0
    if args.blocks * args.runs < 10:
        parser.error("at least 10 runs per side (--blocks x --runs)")
    data = bench(args.old, blocks=args.blocks, runs=args.runs, duration=args.duration)
    print(report(data, args.old, args.duration))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
