"""The same calls timed on an older revision of rfel_pin and on the working tree, side by side.

The package of revision ``--baseline`` (default ``9a8abc4``, the code before the issue-7
optimisations) is extracted with ``git archive`` into a temporary folder and imported as
``rfel_pin_baseline`` next to ``rfel_pin``, so both run in this process, interleaved round by
round.  Each side builds its own robot, controller, plant and trajectory.  Timed:

* ``slotine_li_regressor`` (public, checked) and ``RobustFEL.step`` (public, checked);
* ``Plant.advance`` over one 1 ms period with one RK4 substep (paper scenario on the two-link
  arm, robustness scenario on the Panda);
* ``simulate()`` of 4 s of RobustFEL: the paper's two-link case and the Panda on its default
  circle, both with ``substeps=1`` so that the plants do the same work (the default substep
  rule changed between the revisions).

Behaviour changed in between too (friction learned at ``v_r``, its initial weights), so only
the costs compare, not the trajectories.

Usage::

    .venv/bin/python benchmarks/bench_before_after.py [--baseline 9a8abc4]
"""

from __future__ import annotations

import argparse
import importlib
import io
import subprocess
import sys
import tarfile
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

import common
import numpy as np

import rfel_pin

REPO = Path(__file__).resolve().parent.parent
DEFAULT_BASELINE = "9a8abc4"


def load_baseline(rev: str, folder: Path) -> ModuleType:
    """Extract ``rfel_pin`` and ``robots`` of ``rev`` into ``folder`` as ``rfel_pin_baseline``."""
    data = subprocess.run(
        ["git", "archive", "--format=tar", rev, "rfel_pin", "robots"],
        cwd=REPO,
        capture_output=True,
        check=True,
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(data)) as tar:
        tar.extractall(folder, filter="data")
    (folder / "rfel_pin").rename(folder / "rfel_pin_baseline")
    sys.path.insert(0, str(folder))
    return importlib.import_module("rfel_pin_baseline")


def _sides(pkg: ModuleType, name: str) -> dict[str, Any]:
    """Robot, RobustFEL, plant and circle of package ``pkg`` for arm ``name``."""
    sim = importlib.import_module(f"{pkg.__name__}.simulation")
    ctrls = importlib.import_module(f"{pkg.__name__}.controllers")
    traj = importlib.import_module(f"{pkg.__name__}.trajectories")
    robot = pkg.load_robot(name)
    paper = name == "twolink"
    scenario = sim.paper_scenario() if paper else sim.robustness_scenario()
    circle = traj.CircleTrajectory.paper(robot) if paper else traj.CircleTrajectory(robot)
    return {
        "robot": robot,
        "ctrl": ctrls.make_controller("robust_fel", robot, dt=1e-3),
        "make": lambda: ctrls.make_controller("robust_fel", robot, dt=1e-3),
        "plant": scenario.plant(robot, 0),
        "scenario": scenario,
        "circle": circle,
        "simulate": sim.simulate,
    }


def _calls(side: str, s: dict[str, Any], st: dict[str, Any], tau: Any) -> dict[str, Any]:
    r, c, p = s["robot"], s["ctrl"], s["plant"]
    q, v, q_d, v_d, a_d = st["q"], st["v"], st["q_d"], st["v_d"], st["a_d"]
    v_r, a_r = st["v_r"], st["a_r"]
    return {
        f"slotine_li_regressor {side}": lambda: r.slotine_li_regressor(q, v, v_r, a_r),
        f"RobustFEL.step {side}": lambda: c.step(0.0, q, v, q_d, v_d, a_d),
        f"Plant.advance {side}": lambda: p.advance(q, v, tau, 0.3, 1e-3, 1),
    }


def bench(rev: str, *, number: int, rounds: int, duration: float) -> list[dict[str, Any]]:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        base = load_baseline(rev, Path(tmp))
        for name in ("twolink", "panda"):
            old, new = _sides(base, name), _sides(rfel_pin, name)
            st = common.random_state(new["robot"])
            tau = np.full(new["robot"].nv, 0.5)
            calls = {**_calls("before", old, st, tau), **_calls("after", new, st, tau)}
            t = common.measure(calls, number=number, rounds=rounds)
            for what in ("slotine_li_regressor", "RobustFEL.step", "Plant.advance"):
                b, a = t[f"{what} before"]["best"], t[f"{what} after"]["best"]
                rows.append({"model": name, "what": what, "before_us": b, "after_us": a})
            walls: dict[str, list[float]] = {"before": [], "after": []}
            for _ in range(3):
                for side, s in (("before", old), ("after", new)):
                    ctrl = s["make"]()
                    t0 = time.perf_counter()
                    s["simulate"](
                        s["robot"], ctrl, s["circle"], duration, scenario=s["scenario"], substeps=1
                    )
                    walls[side].append(time.perf_counter() - t0)
            steps = int(round(duration / 1e-3)) + 1
            b, a = min(walls["before"]) / steps * 1e6, min(walls["after"]) / steps * 1e6
            rows.append(
                {"model": name, "what": "simulate() per step", "before_us": b, "after_us": a}
            )
    return rows


def markdown(rows: Sequence[dict[str, Any]], rev: str) -> str:
    headers = ["model", "call", f"before ({rev}) [us]", "after [us]", "speed-up"]
    body = [
        [
            r["model"],
            r["what"],
            common.us(r["before_us"]),
            common.us(r["after_us"]),
            f"{r['before_us'] / r['after_us']:.2f}x",
        ]
        for r in rows
    ]
    return common.table(headers, body)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--baseline", default=DEFAULT_BASELINE, help="git revision to compare")
    parser.add_argument("--number", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=15)
    parser.add_argument("--duration", type=float, default=4.0)
    args = parser.parse_args(argv)
    rows = bench(args.baseline, number=args.number, rounds=args.rounds, duration=args.duration)
    print(markdown(rows, args.baseline))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
