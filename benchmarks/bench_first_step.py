"""How long a new controller takes before and during its first steps, cold and warm.

Each run is a fresh Python process (so nothing an earlier run loaded or byte-compiled is
reused): its ``PYTHONPYCACHEPREFIX`` is a new empty folder, so no ``__pycache__`` of an
earlier process is found.  (The library has no run-time compilation; on a tree from before
the parts API, with numba kernels, point ``NUMBA_CACHE_DIR`` at an empty folder as well: the
child is given one.)  In it, for one arm:

* ``import rfel_pin``, ``load_robot(arm)`` and ``CircleTrajectory(robot)``, each timed;
* cold: ``RobustFEL(load_robot(arm), dt=1e-3)`` (``construct``), its first ``step``
  (``first``), and the first 500 steps one by one (``p50``, ``p99``, ``p99.9``, ``max``; the
  first step included), and how many of them took over 1 ms;
* warm: the same with a second ``RobustFEL`` built in the same process.

The steps follow the arm's default ``CircleTrajectory`` (sampled before the timing) with the
measured state on the desired one: ``step(t, q_d, v_d, q_d, v_d, a_d)``.  Times are wall
clock (``time.perf_counter_ns``); a percentile ``p`` is the smallest step time that at least
``p`` % of the steps do not exceed.  The table gives, over the runs, the median and the
smallest and largest value of each figure.

Usage::

    PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_first_step.py [--arms twolink panda]
        [--runs 5] [--steps 500] [--out benchmarks/results/first_step.md]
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

REPO = Path(__file__).resolve().parents[1]
DT = 1e-3

#: What a run does before its controllers, in the table's order; in ms.
SETUP = ("import", "load", "circle")

#: Figures of one phase (cold or warm), in the table's order: times in ms, then the number of
#: steps slower than 1 ms.
FIGURES = ("construct", "first", "p50", "p99", "p99.9", "max", "over_1ms")


def _ms(ns: float) -> float:
    return ns * 1e-6


def _phase(robot: Any, samples: list[Any]) -> dict[str, float]:
    """Build a RobustFEL for ``robot`` and step it along ``samples``, timing each call [ms]."""
    import numpy as np

    from rfel_pin import RobustFEL

    clock = time.perf_counter_ns
    t0 = clock()
    controller = RobustFEL(robot, dt=DT)
    construct = clock() - t0
    times = np.empty(len(samples))
    for k, (q_d, v_d, a_d) in enumerate(samples):
        t0 = clock()
        controller.step(k * DT, q_d, v_d, q_d, v_d, a_d)
        times[k] = clock() - t0
    p50, p99, p999 = np.percentile(times, [50.0, 99.0, 99.9], method="inverted_cdf")
    return {
        "construct": _ms(construct),
        "first": _ms(times[0]),
        "p50": _ms(p50),
        "p99": _ms(p99),
        "p99.9": _ms(p999),
        "max": _ms(times.max()),
        "over_1ms": float(np.sum(times > 1e6)),
    }


def child(arm: str, steps: int) -> dict[str, Any]:
    """One fresh process's figures for ``arm`` (see the module docstring)."""
    clock = time.perf_counter_ns
    t0 = clock()
    import rfel_pin

    imported = clock() - t0
    from rfel_pin import CircleTrajectory, load_robot

    t0 = clock()
    robot = load_robot(arm)
    loaded = clock() - t0
    t0 = clock()
    trajectory = CircleTrajectory(robot)
    built = clock() - t0
    samples = [tuple(trajectory.sample(k * DT)) for k in range(steps)]
    return {
        "setup": {"import": _ms(imported), "load": _ms(loaded), "circle": _ms(built)},
        "cold": _phase(robot, samples),
        "warm": _phase(robot, samples),
        "rfel_pin": rfel_pin.__file__,
    }


def run_fresh(arm: str, steps: int) -> dict[str, Any]:
    """:func:`child` in a new interpreter with an empty bytecode cache (and an empty numba
    cache, which only a tree from before the parts API reads)."""
    with tempfile.TemporaryDirectory(prefix="first-step-") as tmp:
        env = {
            **os.environ,
            "NUMBA_CACHE_DIR": str(Path(tmp) / "numba"),
            "PYTHONPYCACHEPREFIX": str(Path(tmp) / "pycache"),
            "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
        }
        out = subprocess.run(
            [sys.executable, __file__, "--child", arm, "--steps", str(steps)],
            env=env,
            capture_output=True,
            text=True,
            check=False,
        )
    if out.returncode != 0:
        raise RuntimeError(f"the run on {arm} failed:\n{out.stderr}")
    result: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


def _num(x: float) -> str:
    """3 significant figures, without an exponent from 100 up."""
    return f"{x:.0f}" if x >= 100 else f"{x:.3g}"


def _spread(values: Sequence[float]) -> str:
    """``median (smallest-largest)``."""
    return f"{_num(statistics.median(values))} ({_num(min(values))}-{_num(max(values))})"


def report(results: dict[str, list[dict[str, Any]]], steps: int, info: dict[str, str]) -> str:
    """The Markdown results file."""

    import common  # imports rfel_pin: only here, in the parent, never before a child's timing

    setup = [
        [arm, *[_spread([r["setup"][f] for r in runs]) for f in SETUP]]
        for arm, runs in results.items()
    ]
    rows = []
    for arm, runs in results.items():
        for phase in ("cold", "warm"):
            cells = [_spread([r[phase][f] for r in runs]) for f in FIGURES]
            rows.append([arm, phase, *cells])
    n_runs = {len(r) for r in results.values()}
    headers = ["arm", "phase", "construct", "first step", "p50", "p99", "p99.9", "max"]
    headers.append(f"steps > 1 ms (of {steps})")
    machine = "; ".join(f"{k}: {v}" for k, v in info.items())
    source = {r["rfel_pin"] for runs in results.values() for r in runs}
    return "\n".join(
        [
            "# A new RobustFEL: construction, first step, first steps; cold and warm",
            "",
            f"Command: `PYTHONPATH=$PWD {common.command()}`",
            "",
            f"Machine: {machine}. rfel_pin from: {', '.join(sorted(source))}.",
            "",
            f"Each run is a fresh process with an empty `PYTHONPYCACHEPREFIX` folder "
            f"({', '.join(str(n) for n in sorted(n_runs))} runs per arm, one after the "
            f"other). Cold: `RobustFEL(robot, dt=1e-3)`, "
            f"its first `step`, and percentiles over its first {steps} steps (the first "
            f"included); warm: a second `RobustFEL` in the same process. Steps follow the default "
            f"`CircleTrajectory` with the state on the reference. Wall clock, in ms (the last "
            f"column a count): median over the runs (smallest-largest). `import rfel_pin` "
            f"includes its dependencies, each module compiled to bytecode (the bytecode cache "
            f"is empty).",
            "",
            common.table(headers, rows),
            "",
            "Before that, in each run:",
            "",
            common.table(["arm", "import rfel_pin", "load_robot(arm)", "CircleTrajectory"], setup),
            "",
        ]
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arms", nargs="+", default=["twolink", "panda"])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--out", type=Path, default=None, help="write the Markdown here")
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child is not None:
        print(json.dumps(child(args.child, args.steps)))
        return 0
    import common

    info = common.machine()
    results: dict[str, list[dict[str, Any]]] = {arm: [] for arm in args.arms}
    for run in range(args.runs):
        for arm in args.arms:
            results[arm].append(run_fresh(arm, args.steps))
            cold = results[arm][-1]["cold"]
            print(
                f"run {run + 1}/{args.runs} {arm}: construct {cold['construct']:.4g} ms, "
                f"first step {cold['first']:.4g} ms",
                file=sys.stderr,
            )
    text = report(results, args.steps, info)
    print(text)
    if args.out is not None:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
