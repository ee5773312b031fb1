"""The Pinocchio plant per control period, on the working tree and on an older commit, in one run.

Timed, per call [us of CPU time]: ``Plant._advance`` (what ``simulate`` calls: one control
period of ``dt = 1 ms`` by the plant's default substeps, inputs already checked),
``Plant.advance`` (the same with the input checks) and ``Plant.saturate`` (a torque with
some joints beyond their limits), on

* ``twolink``: the paper scenario's plant (friction, the paper's sinusoid disturbance);
* ``panda``: the robustness scenario's plant (+-20 % parameters, friction, no disturbance);
* ``panda+d``: the same with the default scenario's sinusoid disturbance (2 % of the effort
  limits), so that ``Sinusoids`` is called at every RK4 stage.

The old commit's ``rfel_pin`` is exported with ``git archive`` into a temporary folder; each
side runs in its own subprocess whose ``PYTHONPATH`` points at its tree, and the sides
alternate block by block (``--blocks`` blocks of ``--rounds`` rounds), so a slow spell of a
shared machine hits both.  A round is the mean of ``--calls`` calls; reported are the median
round, its interquartile range and the ratio of medians (after / before).

Usage::

    PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_plant.py --old 223d820 \
        --out benchmarks/results/plant_readable.md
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
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
CASES = ("twolink", "panda", "panda+d")
TIMED = ("_advance", "advance", "saturate")


def worker(rounds: int, calls: int) -> dict[str, Any]:
    """CPU time per call [us] of each of :data:`TIMED` on each of :data:`CASES`."""
    import rfel_pin
    from rfel_pin.simulation import paper_scenario, robustness_scenario

    out: dict[str, Any] = {"rfel_pin": str(Path(rfel_pin.__file__).parent)}
    robots = {name: rfel_pin.load_robot(name) for name in ("twolink", "panda")}
    scenarios = {
        "twolink": (robots["twolink"], paper_scenario()),
        "panda": (robots["panda"], robustness_scenario()),
        "panda+d": (
            robots["panda"],
            robustness_scenario().with_(disturbance="relative", disturbance_scale=0.02),
        ),
    }
    for case, (robot, scenario) in scenarios.items():
        out[case] = time_case(robot, scenario, rounds, calls)
    return out


def time_case(robot: Any, scenario: Any, rounds: int, calls: int) -> dict[str, Any]:
    """The times of :func:`worker` on the plant of ``scenario`` for ``robot``."""
    import numpy as np

    plant = scenario.plant(robot, 0)
    rng = np.random.default_rng(1)
    q = robot.random_configuration(rng)
    v = 0.3 * rng.standard_normal(robot.nv)
    tau = 0.5 * robot.gravity(q)
    substeps = plant.auto_substeps(q, 1e-3)
    limit = plant.torque_limit
    beyond = np.where(np.arange(robot.nv) % 2 == 0, 1.5 * limit, 0.5 * limit)
    calls_of: dict[str, Callable[[], Any]] = {
        "_advance": lambda: plant._advance(q, v, tau, 0.25, 1e-3, substeps),
        "advance": lambda: plant.advance(q, v, tau, 0.25, 1e-3, substeps),
        "saturate": lambda: plant.saturate(beyond),
    }
    times: dict[str, list[float]] = {name: [] for name in TIMED}
    for fn in calls_of.values():  # warm up (on an older tree's numba kernels: compile or load)
        for _ in range(50):
            fn()
    for _ in range(rounds):
        for name, fn in calls_of.items():  # interleaved round by round
            t0 = time.process_time()
            for _ in range(calls):
                fn()
            times[name].append((time.process_time() - t0) / calls * 1e6)
    return {"times": times, "substeps": substeps}


def run_side(tree: Path, rounds: int, calls: int) -> dict[str, Any]:
    """:func:`worker` in a subprocess that imports ``rfel_pin`` from ``tree``."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker"]
    cmd += ["--rounds", str(rounds), "--calls", str(calls)]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True, cwd=tree)
    data: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
    if Path(data["rfel_pin"]).resolve() != (tree / "rfel_pin").resolve():
        raise RuntimeError(f"the worker imported {data['rfel_pin']}, not the tree {tree}")
    return data


def export(commit: str, folder: Path) -> Path:
    """``rfel_pin`` and ``robots`` of ``commit`` extracted into ``folder`` (``git archive``)."""
    folder.mkdir()
    archive = subprocess.run(
        ["git", "archive", commit, "rfel_pin", "robots"], cwd=REPO, check=True, capture_output=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder


def bench(old: str, *, blocks: int, rounds: int, calls: int) -> dict[str, Any]:
    """Interleaved blocks, old then new: every round's time per case and timed call."""
    times: dict[str, dict[str, list[float]]] = {
        f"{c} {n}": {"old": [], "new": []} for c in CASES for n in TIMED
    }
    substeps: dict[str, dict[str, int]] = {c: {} for c in CASES}
    with tempfile.TemporaryDirectory() as tmp:
        old_tree = export(old, Path(tmp) / "old")
        for _ in range(blocks):
            for side, tree in (("old", old_tree), ("new", REPO)):
                data = run_side(tree, rounds, calls)
                for case in CASES:
                    substeps[case][side] = data[case]["substeps"]
                    for name in TIMED:
                        times[f"{case} {name}"][side] += data[case]["times"][name]
    return {"times": times, "substeps": substeps}


def spread(values: Sequence[float]) -> tuple[float, float, float]:
    """Median and quartiles of ``values``."""
    q1, median, q3 = statistics.quantiles(values, n=4)
    return statistics.median(values), q1, q3


def report(data: dict[str, Any], old: str, head: str, args: argparse.Namespace) -> str:
    """A Markdown table of the medians, IQRs and the ratio of the medians."""
    lines = [
        f"Plant per call, CPU time [us], before ({old}) and after (the tree at {head}); "
        f"{args.blocks} blocks x {args.rounds} rounds of {args.calls} calls per side.",
        "",
        "| case | call | substeps | before: median (IQR) | after: median (IQR) | after/before |",
        "|---|---|---|---|---|---|",
    ]
    for key, series in data["times"].items():
        case, name = key.split()
        (m0, a0, b0), (m1, a1, b1) = spread(series["old"]), spread(series["new"])
        sub = data["substeps"][case]
        lines.append(
            f"| {case} | `{name}` | {sub['old']}/{sub['new']} | {m0:.2f} ({a0:.2f}-{b0:.2f}) | "
            f"{m1:.2f} ({a1:.2f}-{b1:.2f}) | {m1 / m0:.2f}x |"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--old", default="223d820", help="the commit to compare with")
    parser.add_argument("--blocks", type=int, default=3)
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--calls", type=int, default=1000)
    parser.add_argument("--out", type=Path, help="also write the table to this file")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.rounds, args.calls)))
        return 0
    head = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"],
        cwd=REPO,
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    data = bench(args.old, blocks=args.blocks, rounds=args.rounds, calls=args.calls)
    table = report(data, args.old, head, args)
    print(table)
    if args.out:
        command = "PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_plant.py " + " ".join(
            argv if argv is not None else sys.argv[1:]
        )
        args.out.write_text(f"{table}\n\nCommand: `{command}`\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
