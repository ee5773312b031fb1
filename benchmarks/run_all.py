"""Run the issue-7 benchmarks in one process and write the results as Markdown.

Sections: the Slotine–Li regressor against one bare Pinocchio regressor call; every
controller's step against the bare Pinocchio calls it needs; the simulator's step against its
floor and the real-time factor of ``simulate()``; how each grows with the number of DOF
(twolink 2, UR5 6, Panda 7, Baxter 14, Talos 32); a sweep's throughput on 2 workers against 1;
and, with ``--baseline``, the same calls on an older revision.  The targets of issue 7 are
checked at the top.

Usage::

    .venv/bin/python benchmarks/run_all.py --out benchmarks/RESULTS.md
    .venv/bin/python benchmarks/run_all.py --out /tmp/quick.md --quick --no-sweep
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import bench_before_after
import bench_regressor
import bench_simulator
import bench_step
import bench_sweep
import common

#: (what, model, limit, "<=" or ">=") of issue 7, on this machine, ratios from one run.
TARGETS = (
    ("slotine_li_regressor / 1 bare regressor call", "panda", 2.6, "<="),
    ("slotine_li_regressor / 1 bare regressor call", "twolink", 5.0, "<="),
    ("RobustFEL.step / 2 bare regressor calls", "panda", 2.5, "<="),
    ("RobustFEL.step / 2 bare regressor calls", "twolink", 6.0, "<="),
    ("real-time factor of simulate(), RobustFEL", "twolink", 40.0, ">="),
    ("real-time factor of simulate(), RobustFEL", "panda", 15.0, ">="),
    ("sweep throughput, 2 workers / fastest 1 worker", "twolink", 1.8, ">="),
)


def _targets(measured: dict[tuple[str, str], float]) -> str:
    rows = []
    for what, model, limit, sense in TARGETS:
        value = measured.get((what, model))
        if value is None:
            rows.append([what, model, f"{sense} {limit:g}", "not measured", "-"])
            continue
        ok = value <= limit if sense == "<=" else value >= limit
        rows.append([what, model, f"{sense} {limit:g}", f"{value:.2f}", "yes" if ok else "**no**"])
    return common.table(["figure", "model", "target", "measured", "met"], rows)


def _best_regressor_row(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One robot's regressor timings, each case at its best over the passes."""
    best = dict(rows[0])
    for case in bench_regressor.CASES:
        best[case] = min((r[case] for r in rows), key=lambda c: c["best_us"])
    return best


def _best_step_row(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One controller's step timings at their best over the passes; ratio of the bests."""
    best = dict(rows[0])
    for key in ("step_us", "step_median_us", "compute_us", "floor_us"):
        best[key] = min(r[key] for r in rows)
    best["ratio"] = best["step_us"] / best["floor_us"] if best["floor_us"] else float("nan")
    return best


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("benchmarks/RESULTS.md"))
    parser.add_argument("--quick", action="store_true", help="few rounds, short runs (a check)")
    parser.add_argument("--no-sweep", dest="sweep", action="store_false", help="skip the sweep")
    parser.add_argument(
        "--baseline",
        default=bench_before_after.DEFAULT_BASELINE,
        help="git revision for the before/after table ('' to skip)",
    )
    parser.add_argument("--sweep-trials", type=int, default=40)
    parser.add_argument("--sweep-duration", type=float, default=5.0)
    args = parser.parse_args(argv)

    rounds, number = (5, 100) if args.quick else (60, 200)
    passes = 1 if args.quick else 3
    # runs of simulate() per case and sweeps per pool, best reported: slow spells of this
    # shared machine last tens of seconds, so the short runs (a 10 s two-link run takes
    # 0.25 s) are repeated more often, interleaved, to sample more moments
    repeat, headline_repeat, sweep_repeat = (1, 1, 1) if args.quick else (5, 15, 7)
    headline_s, dof_s = (2.0, 1.0) if args.quick else (10.0, 2.0)
    info = common.machine()
    started = time.perf_counter()
    measured: dict[tuple[str, str], float] = {}
    sections: list[str] = []

    def say(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    say("regressor ...")
    # `passes` passes over all models, best of each entry over the passes: a slow spell of
    # the shared machine then has to cover every pass to move a figure
    reg_passes = [
        [bench_regressor.bench_robot(k, repeat=number, rounds=rounds) for k in common.MODELS]
        for _ in range(passes)
    ]
    reg = [_best_regressor_row(rows) for rows in zip(*reg_passes, strict=True)]
    for r in reg:
        measured[("slotine_li_regressor / 1 bare regressor call", r["robot"])] = (
            r["slotine_li_regressor"]["best_us"] / r["bare"]["best_us"]
        )
    sections.append(
        "## 1. The Slotine–Li regressor against one bare regressor call\n\n"
        "`bare` is `pin.computeJointTorqueRegressor(model, data, q, v, a)`; the Slotine–Li "
        "regressor needs two such calls (MATH.md section 2), so 2x is its floor. "
        "`slotine_li_regressor` is the public method (input checks included); "
        "`PinocchioBasis.slotine_li` is what the controllers call (no friction columns here). "
        f"Best of {rounds} interleaved rounds of {number} calls [us] in each of {passes} "
        "passes over the models, best over the passes; ratio to `bare`.\n\n"
        + bench_regressor.markdown(reg)
    )

    say("controller steps ...")
    step_passes = [
        [r for k in common.MODELS for r in bench_step.bench_model(k, number=number, rounds=rounds)]
        for _ in range(passes)
    ]
    steps = [_best_step_row(rows) for rows in zip(*step_passes, strict=True)]
    for r in steps:
        if r["controller"] == "robust_fel":
            measured[("RobustFEL.step / 2 bare regressor calls", r["model"])] = r["ratio"]
    sections.append(
        "## 2. One controller step against the bare Pinocchio calls it needs\n\n"
        "`step` is the public `Controller.step` (input checks, torque finiteness check and "
        "copy included); `_compute` is the unchecked step the simulator calls. Default gains, "
        "default basis (Pinocchio regressor with friction columns). "
        f"Best of {rounds} interleaved rounds of {number} calls in each of {passes} passes "
        "over the models, best over the passes (step, `_compute` and floor each; the ratio "
        "is of the two best).\n\n" + bench_step.markdown(steps)
    )

    say("simulator ...")
    head = bench_simulator.headline(repeat=headline_repeat, duration=headline_s)
    for r in head:
        if r["controller"] == "robust_fel":
            measured[("real-time factor of simulate(), RobustFEL", r["model"])] = r["rtf"]
    dof = bench_simulator.dof_study(common.MODELS, duration=dof_s, repeat=repeat)
    sections.append(
        "## 3. The simulator: one step against its floor, and the real-time factor\n\n"
        "RTF = simulated seconds per wall-clock second of the whole `simulate()` call at "
        f"1 kHz (recording every sample), best of {headline_repeat} runs of {headline_s:g} s "
        f"({repeat} in the DOF study; one run of "
        "every case per round, so that a burst of load elsewhere on the machine hits one "
        "run of several cases, not every run of one). The floor "
        "of a step is the controller's `_compute` plus the `4 x substeps` `pin.aba` calls of "
        "the RK4 plant, each timed alone; the split (controller / plant / rest) comes from "
        "one more run with timers around the controller and the plant.\n\n"
        "### 3a. The two-link paper scenario and the Panda\n\n"
        "Two-link: `CircleTrajectory.paper`, `paper_scenario()` (friction, disturbance). "
        "Panda: default `CircleTrajectory(robot)`, `robustness_scenario()`.\n\n"
        + bench_simulator.markdown(head)
        + "\n\n### 3b. Growth with the number of DOF\n\n"
        f"RobustFEL tracking `JointTrajectory.sinusoid(robot, 0.05, 0.5)` under "
        f"`robustness_scenario()`, {dof_s:g} s runs.\n\n" + bench_simulator.markdown(dof)
    )

    if args.sweep:
        say("sweep ...")
        sw_trials = 8 if args.quick else args.sweep_trials
        sw_dur = 1.0 if args.quick else args.sweep_duration
        sw = bench_sweep.bench(
            ["joblib", "dask"], trials=sw_trials, duration=sw_dur, repeat=sweep_repeat
        )
        # against the fastest single worker of either backend, so that a backend's own
        # overhead on one worker cannot inflate its ratio
        fastest = {w: max(r["trials_per_s"] for r in sw if r["workers"] == w) for w in (1, 2)}
        measured[("sweep throughput, 2 workers / fastest 1 worker", "twolink")] = (
            fastest[2] / fastest[1]
        )
        sections.append(
            "## 4. Sweep throughput: 2 workers against 1\n\n"
            f"{sw_trials} seeded Monte-Carlo trials (payload 0-2 kg, friction +-50 %, "
            f"disturbance x0-3, initial offset up to 0.02 rad) of RobustFEL on the paper's "
            f"two-link scenario, {sw_dur:g} s each; workers started and warmed before timing "
            f"(every Dask worker through `client.run`), best of {sweep_repeat} sweeps. The rows of "
            "every run equal the first run's (seeds from `SeedSequence`). The target row divides "
            "the faster 2-worker throughput by the faster 1-worker throughput (joblib's one "
            "worker runs in the calling process; Dask's pays its scheduler round trips).\n\n"
            + bench_sweep.markdown(sw, trials=sw_trials, duration=sw_dur)
        )

    if args.baseline:
        say("before / after ...")
        ba = bench_before_after.bench(
            args.baseline, number=number, rounds=rounds, duration=2.0 if args.quick else 4.0
        )
        sections.append(
            f"## 5. Before and after: revision {args.baseline} against the working tree\n\n"
            "Both packages imported in this process (the old one extracted with `git archive` "
            "as `rfel_pin_baseline`), interleaved. `simulate()` runs 4 s of RobustFEL with "
            "`substeps=1` on both sides.\n\n" + bench_before_after.markdown(ba, args.baseline)
        )

    elapsed = time.perf_counter() - started
    info["load average at end"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    header = [
        "# Benchmarks (issue 7)",
        "",
        "Generated by `benchmarks/run_all.py`; do not edit by hand.",
        "",
        "## Machine and run",
        "",
        common.table(["", ""], [[k, v] for k, v in info.items()]),
        "",
        f"Total time of the run: {elapsed:.0f} s. The machine is shared: the load averages "
        "above show what else ran; every comparison is timed interleaved in one process, so "
        "the ratios are less affected than the absolute times.",
        "",
        "Commands:",
        "",
        "```",
        common.command(),
        ".venv/bin/python benchmarks/bench_regressor.py",
        ".venv/bin/python benchmarks/bench_step.py",
        ".venv/bin/python benchmarks/bench_simulator.py",
        ".venv/bin/python benchmarks/bench_sweep.py --trials 40 --duration 5",
        f".venv/bin/python benchmarks/bench_before_after.py --baseline {args.baseline}",
        "```",
        "",
        "## Targets",
        "",
        _targets(measured),
        "",
    ]
    text = "\n".join(header) + "\n" + "\n\n".join(sections) + "\n"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_name(f".{args.out.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, args.out)
    say(f"wrote {args.out} in {elapsed:.0f} s")
    print(_targets(measured))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
