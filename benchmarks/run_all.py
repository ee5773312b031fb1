"""Run the issue-7 benchmarks in one process and write the results as Markdown.

Method (issue 16, fixed before any run: see ``RUNS`` and ``METHOD``): every figure is
measured in 10 independent runs and reported as the median with its IQR, min-max and the
best run; a target is met only when the median meets it.

Sections: the Slotine–Li regressor against one bare Pinocchio regressor call; every
controller's step against the bare Pinocchio calls it needs; the simulator's step against its
floor and the real-time factor of ``simulate()``; how each grows with the number of DOF
(twolink 2, UR5 6, Panda 7, Baxter 14, Talos 32); a sweep's throughput on 2 workers against 1;
and, with ``--baseline``, the same calls on an older revision.  The targets of issue 7 are
checked at the top, on the medians.

Usage::

    .venv/bin/python benchmarks/run_all.py --out benchmarks/RESULTS.md
    .venv/bin/python benchmarks/run_all.py --out /tmp/quick.md --quick --no-sweep \
        --models twolink,panda --baseline ''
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
import numpy as np

#: (what, model, limit, "<=" or ">=") of issue 7, on this machine.
TARGETS = (
    ("slotine_li_regressor / 1 bare regressor call", "panda", 2.6, "<="),
    ("slotine_li_regressor / 1 bare regressor call", "twolink", 5.0, "<="),
    ("RobustFEL.step / 2 bare regressor calls", "panda", 2.5, "<="),
    ("RobustFEL.step / 2 bare regressor calls", "twolink", 6.0, "<="),
    ("real-time factor of simulate(), RobustFEL", "twolink", 40.0, ">="),
    ("real-time factor of simulate(), RobustFEL", "panda", 15.0, ">="),
    ("sweep throughput, 2 workers / fastest 1 worker", "twolink", 1.8, ">="),
)

#: The method, fixed before any run (issue 16): every figure is measured in RUNS independent
#: runs, a run being one complete measurement of the figure (regressor and step: one call of
#: the bench over ``rounds`` interleaved rounds, the run's figure taken from its *median*
#: round; simulate: one call; sweep: one sweep on each pool).  Reported: the median over the
#: runs, the interquartile range, min-max, and the best run beside them.  A target is met
#: only when the *median* meets it.  No run is repeated, dropped or added after a miss.
RUNS = 10
METHOD = (
    f"Every figure is measured in {RUNS} independent runs (fixed before the run; no run is "
    "repeated, dropped or added after a miss). A run is one complete measurement: the "
    "regressor and step benches each time their calls over interleaved rounds and give the "
    "run's figure from its median round; `simulate()` is one call; the sweep is one sweep on "
    "each pool. Reported: the median over the runs, the interquartile range (IQR), min-max "
    "and the best run. A target is met only when the median over the runs meets it."
)


def _stats(values: Sequence[float]) -> dict[str, float]:
    x = np.asarray([v for v in values if np.isfinite(v)], dtype=float)
    if not x.size:
        nan = float("nan")
        return {"median": nan, "q25": nan, "q75": nan, "min": nan, "max": nan, "n": 0}
    q25, med, q75 = np.percentile(x, [25, 50, 75])
    return {
        "median": float(med),
        "q25": float(q25),
        "q75": float(q75),
        "min": float(x.min()),
        "max": float(x.max()),
        "n": int(x.size),
    }


def _fmt(x: float) -> str:
    return "-" if not np.isfinite(x) else f"{x:.3g}" if abs(x) < 1000 else f"{x:.0f}"


def _targets(measured: dict[tuple[str, str], list[float]], *, quick: bool) -> str:
    rows = []
    for what, model, limit, sense in TARGETS:
        values = measured.get((what, model))
        if not values:
            rows.append([what, model, f"{sense} {limit:g}", "not measured", "-", "-", "-", "-"])
            continue
        st = _stats(values)
        best = st["min"] if sense == "<=" else st["max"]
        med = st["median"]
        ok = med <= limit if sense == "<=" else med >= limit
        met = "not judged (--quick)" if quick else ("yes" if ok else "**no**")
        rows.append(
            [
                what,
                model,
                f"{sense} {limit:g}",
                f"{med:.2f}",
                f"{st['q25']:.2f}-{st['q75']:.2f}",
                f"{st['min']:.2f}-{st['max']:.2f}",
                f"{best:.2f}",
                met,
            ]
        )
    headers = [
        "figure",
        "model",
        "target",
        f"median of {RUNS}",
        "IQR",
        "min-max",
        "best run",
        "met (median)",
    ]
    return common.table(headers, rows)


def _median_rows(runs: Sequence[Sequence[dict[str, Any]]]) -> list[dict[str, Any]]:
    """Entry by entry, the median over the runs of every float of the rows (same row order in
    every run); other values from the first run."""

    def merge(values: Sequence[Any]) -> Any:
        first = values[0]
        if isinstance(first, dict):
            return {k: merge([v[k] for v in values]) for k in first}
        if isinstance(first, float):
            return float(np.median(values))
        return first

    return [merge(list(rows)) for rows in zip(*runs, strict=True)]


def _flatten(section: str, rows: Sequence[dict[str, Any]]) -> dict[str, float]:
    """``{"section | row id | field": value}`` for every float of the rows."""
    out: dict[str, float] = {}

    def walk(key: str, prefix: str, value: Any) -> None:
        if isinstance(value, dict):
            for k, v in value.items():
                walk(key, f"{prefix}.{k}" if prefix else k, v)
        elif isinstance(value, float):
            out[f"{key} | {prefix}"] = value

    for row in rows:
        ident = " ".join(
            str(v)
            for k, v in row.items()
            if isinstance(v, (str, int))
            and not isinstance(v, bool)
            and k not in ("status", "floor_calls")
        )
        for k, v in row.items():
            if k != "result":
                walk(f"{section} | {ident}", k, v)
    return out


def _spread_table(figures: dict[str, list[float]]) -> str:
    rows = []
    for key, values in figures.items():
        st = _stats(values)
        rows.append(
            [
                *key.split(" | "),
                _fmt(st["median"]),
                f"{_fmt(st['q25'])}-{_fmt(st['q75'])}",
                f"{_fmt(st['min'])}-{_fmt(st['max'])}",
                str(st["n"]),
            ]
        )
    return common.table(["section", "row", "figure", "median", "IQR", "min-max", "runs"], rows)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("benchmarks/RESULTS.md"))
    parser.add_argument(
        "--quick", action="store_true", help="small runs (a check of the method; not judged)"
    )
    parser.add_argument("--no-sweep", dest="sweep", action="store_false", help="skip the sweep")
    parser.add_argument(
        "--models",
        default=",".join(common.MODELS),
        help="comma-separated models of the regressor, step and DOF sections",
    )
    parser.add_argument(
        "--baseline",
        default=bench_before_after.DEFAULT_BASELINE,
        help="git revision for the before/after table ('' to skip)",
    )
    parser.add_argument("--sweep-trials", type=int, default=40)
    parser.add_argument("--sweep-duration", type=float, default=5.0)
    args = parser.parse_args(argv)
    models = tuple(m for m in args.models.split(",") if m)

    rounds, number = (5, 100) if args.quick else (30, 200)
    headline_s, dof_s = (1.0, 0.5) if args.quick else (10.0, 2.0)
    info = common.machine()
    started = time.perf_counter()
    measured: dict[tuple[str, str], list[float]] = {}
    figures: dict[str, list[float]] = {}
    sections: list[str] = []

    def say(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    def keep(section: str, rows: Sequence[dict[str, Any]]) -> None:
        for key, value in _flatten(section, rows).items():
            figures.setdefault(key, []).append(value)

    say(f"regressor, {RUNS} runs ...")
    reg_runs = []
    for _ in range(RUNS):
        rows = [bench_regressor.bench_robot(k, repeat=number, rounds=rounds) for k in models]
        reg_runs.append(rows)
        keep("1 regressor", rows)
        for r in rows:
            measured.setdefault(
                ("slotine_li_regressor / 1 bare regressor call", r["robot"]), []
            ).append(r["slotine_li_regressor"]["median_us"] / r["bare"]["median_us"])
    sections.append(
        "## 1. The Slotine–Li regressor against one bare regressor call\n\n"
        "`bare` is `pin.computeJointTorqueRegressor(model, data, q, v, a)`; the Slotine–Li "
        "regressor needs two such calls (docs/math.md, the Slotine–Li identity), so 2x is its "
        "floor. `slotine_li_regressor` is the public method (input checks included); "
        "`PinocchioBasis.slotine_li` is what the controllers call (no friction columns here). "
        f"Each run: {rounds} interleaved rounds of {number} calls. The table shows, entry by "
        f"entry, the median over the {RUNS} runs of each run's best round (the renderer's "
        "`best_us`; the target uses each run's median round); the spread of every entry is "
        "in the last section.\n\n" + bench_regressor.markdown(_median_rows(reg_runs))
    )

    say(f"controller steps, {RUNS} runs ...")
    step_runs = []
    for _ in range(RUNS):
        rows = [r for k in models for r in bench_step.bench_model(k, number=number, rounds=rounds)]
        step_runs.append(rows)
        keep("2 step", rows)
        for r in rows:
            if r["controller"] == "robust_fel" and r["floor_median_us"]:
                measured.setdefault(
                    ("RobustFEL.step / 2 bare regressor calls", r["model"]), []
                ).append(r["step_median_us"] / r["floor_median_us"])
    sections.append(
        "## 2. One controller step against the bare Pinocchio calls it needs\n\n"
        "`step` is the public `Controller.step` (input checks, torque finiteness check and "
        "copy included); `compute` is what the simulator calls (the same checks, the period's "
        "`Signals` record returned), `update` the law on checked inputs. Default gains, "
        f"default basis (Pinocchio regressor with friction columns). Each run: {rounds} "
        f"interleaved rounds of {number} calls. Entries: the median over the {RUNS} runs (the "
        "target uses each run's median step over its median floor).\n\n"
        + bench_step.markdown(_median_rows(step_runs))
    )

    say(f"simulator, {RUNS} runs ...")
    head_runs, dof_runs = [], []
    for _ in range(RUNS):
        head = bench_simulator.headline(repeat=1, duration=headline_s)
        head_runs.append(head)
        keep("3a simulate", head)
        for r in head:
            if r["controller"] == "robust_fel":
                measured.setdefault(
                    ("real-time factor of simulate(), RobustFEL", r["model"]), []
                ).append(r["rtf"])
        dof = bench_simulator.dof_study(models, duration=dof_s, repeat=1)
        dof_runs.append(dof)
        keep("3b DOF", dof)
    sections.append(
        "## 3. The simulator: one step against its floor, and the real-time factor\n\n"
        "RTF = simulated seconds per wall-clock second of the whole `simulate()` call at "
        f"1 kHz (recording every sample); each run is one `simulate()` of {headline_s:g} s "
        f"({dof_s:g} s in the DOF study), the cases interleaved. Entries: the median over the "
        f"{RUNS} runs. The floor of a step is the controller's `compute` plus the "
        "`4 x substeps` `pin.aba` calls of the RK4 plant, each timed alone; the split "
        "(controller / plant / rest) comes from one more run with timers around the "
        "controller and the plant.\n\n"
        "### 3a. The two-link paper scenario and the Panda\n\n"
        "Two-link: `CircleTrajectory.paper`, `paper_scenario()` (friction, disturbance). "
        "Panda: default `CircleTrajectory(robot)`, `robustness_scenario()`.\n\n"
        + bench_simulator.markdown(_median_rows(head_runs))
        + "\n\n### 3b. Growth with the number of DOF\n\n"
        "RobustFEL tracking `JointTrajectory.sinusoid(robot, 0.05, 0.5)` under "
        "`robustness_scenario()`.\n\n" + bench_simulator.markdown(_median_rows(dof_runs))
    )

    if args.sweep:
        say(f"sweep, {RUNS} runs ...")
        sw_trials = 8 if args.quick else args.sweep_trials
        sw_dur = 0.5 if args.quick else args.sweep_duration
        sw_runs = []
        for _ in range(RUNS):
            sw = bench_sweep.bench(["joblib", "dask"], trials=sw_trials, duration=sw_dur, repeat=1)
            sw_runs.append([{k: v for k, v in r.items() if k != "result"} for r in sw])
            keep("4 sweep", sw_runs[-1])
            # against the fastest single worker of either backend in the same run, so that
            # a backend's own overhead on one worker cannot inflate its ratio
            fastest = {w: max(r["trials_per_s"] for r in sw if r["workers"] == w) for w in (1, 2)}
            measured.setdefault(
                ("sweep throughput, 2 workers / fastest 1 worker", "twolink"), []
            ).append(fastest[2] / fastest[1])
        sections.append(
            "## 4. Sweep throughput: 2 workers against 1\n\n"
            f"{sw_trials} seeded Monte-Carlo trials (payload 0-2 kg, friction +-50 %, "
            f"disturbance x0-3, initial offset up to 0.02 rad) of RobustFEL on the paper's "
            f"two-link scenario, {sw_dur:g} s each; workers started and warmed before timing "
            f"(every Dask worker through `client.run`); each run is one sweep on each pool. "
            f"Entries: the median over the {RUNS} runs. The target divides, in each run, the "
            "faster 2-worker throughput by the faster 1-worker throughput.\n\n"
            + bench_sweep.markdown(_median_rows(sw_runs), trials=sw_trials, duration=sw_dur)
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
            "`substeps=1` on both sides. One run (this section has no target).\n\n"
            + bench_before_after.markdown(ba, args.baseline)
        )

    sections.append(
        f"## Every figure: median and spread over the {RUNS} runs\n\n" + _spread_table(figures)
    )
    elapsed = time.perf_counter() - started
    info["load average at end"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    header = [
        "# Benchmarks (issues 7 and 16)",
        "",
        "Generated by `benchmarks/run_all.py`; do not edit by hand.",
        "",
        "## Method",
        "",
        METHOD,
        "",
        "## Machine and run",
        "",
        common.table(["", ""], [[k, v] for k, v in info.items()]),
        "",
        f"Total time of the run: {elapsed:.0f} s{' (--quick)' if args.quick else ''}. The "
        "machine is shared: the load averages above show what else ran.",
        "",
        "Commands:",
        "",
        "```",
        common.command(),
        "```",
        "",
        "## Targets",
        "",
        _targets(measured, quick=args.quick),
        "",
    ]
    text = "\n".join(header) + "\n" + "\n\n".join(sections) + "\n"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_name(f".{args.out.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, args.out)
    say(f"wrote {args.out} in {elapsed:.0f} s")
    print(_targets(measured, quick=args.quick))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
