"""Long runs of RobustFEL: are the estimates, the error and the memory bounded over 600 s?

Two cases, each with the library's default gains and parts, with the sigma-modification (28)
at a chosen ``--sigma`` (``BoundLeak(sigma)``; 0: without ``BoundLeak``) and, with
``--sigma-theta``, a constant leak of the weights towards ``theta0`` (:class:`WeightDecay`, a
part of this script; the library's own ``WeightLeak`` leaks only inside the noise band and is
kept as in ``DEFAULT_PARTS``):

* ``twolink``: the paper's scenario (friction, ``d(t) = [2 sin 3t, cos 5t]``) on the paper's
  circle (:func:`~rfel_pin.simulation.paper_scenario`);
* ``panda``: :func:`~rfel_pin.simulation.robustness_scenario` (parameters +-20 %, friction)
  plus a persistent disturbance, ``disturbance="relative", disturbance_scale=0.02`` (2 % of
  each joint's effort limit at 3 and 5 rad/s), on the default circle.

Every ``--report-every`` simulated seconds an observer prints the largest ``||theta_hat||``
so far, ``a_hat``, ``rho_hat``, the Cartesian RMS error over the last trajectory period, the
fraction of saturated steps, and the memory: peak RSS (``getrusage``), current RSS, the bytes
of the result recorder filled so far (it is preallocated and the OS commits its pages as they
are written, so RSS grows by that much by design) and, with ``--tracemalloc``, the Python heap.

Examples::

    .venv/bin/python benchmarks/long_run.py --robot twolink --sigma 0.01
    .venv/bin/python benchmarks/long_run.py --robot panda --sigma 0 --json panda_sigma0.json
    .venv/bin/python benchmarks/long_run.py --robot twolink --sigma 0.01 --sigma-theta 0.01

A run of 600 s takes minutes (twolink) to tens of minutes (panda): start it with ``nohup``.
Ctrl-C stops it cleanly: :func:`~rfel_pin.simulation.simulate` returns the partial result and
the summary is printed for what was run.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import sys
import time
import tracemalloc
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np

from rfel_pin import Robot, load_robot
from rfel_pin._validation import FloatArray
from rfel_pin.controllers import RobustFEL
from rfel_pin.controllers.parts import DEFAULT_PARTS, BoundLeak, Part, replace, without
from rfel_pin.simulation import (
    Scenario,
    SimulationResult,
    paper_scenario,
    robustness_scenario,
    simulate,
)
from rfel_pin.simulation.result import SERIES
from rfel_pin.trajectories import CircleTrajectory


def case(name: str) -> tuple[Robot, CircleTrajectory, Scenario]:
    """The robot, trajectory and scenario of a named case."""
    robot = load_robot(name)
    if name == "twolink":
        return robot, CircleTrajectory.paper(robot), paper_scenario()
    scenario = robustness_scenario().with_(
        name="robustness+disturbance", disturbance="relative", disturbance_scale=0.02
    )
    return robot, CircleTrajectory(robot), scenario


def rss_mib() -> float:
    """Current resident set size [MiB] (Linux ``/proc``; NaN elsewhere)."""
    try:
        with open("/proc/self/statm") as fh:
            pages = int(fh.read().split()[1])
    except OSError:
        return math.nan
    return pages * resource.getpagesize() / 2**20


def peak_rss_mib() -> float:
    """Peak resident set size of this process so far [MiB] (``ru_maxrss`` is in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


class Monitor:
    """Observer printing the state of the estimates, the error and the memory periodically.

    Args:
        controller: the RobustFEL being run (read, never modified).
        period: trajectory period [s]: the window of the "last-period" RMS.
        report_every: simulated seconds between reports.
        row_bytes: bytes of one recorded sample (the recorder's growth per sample).
        effort: the plant's torque limits, to count saturated samples.
        record_every: the simulation's ``record_every`` (``on_step`` comes that often).
    """

    def __init__(
        self,
        controller: RobustFEL,
        period: float,
        report_every: float,
        row_bytes: int,
        effort: np.ndarray,
        record_every: int,
    ) -> None:
        self.c = controller
        self.period = period
        self.window = max(1, int(round(period / (controller.dt * record_every))))
        self.report_every = report_every
        self.row_bytes = row_bytes
        self.effort = effort
        self.rows: list[dict[str, Any]] = []
        self.max_theta = 0.0
        self.max_a = np.zeros(3)
        self.max_rho = 0.0
        self.samples = 0
        self.saturated = 0
        self._err2: deque[float] = deque()
        #: heap snapshots at the first and the last report (``--tracemalloc``): what grew
        self.first_snapshot: tracemalloc.Snapshot | None = None
        self.last_snapshot: tracemalloc.Snapshot | None = None
        self._next = report_every
        self._wall0 = time.perf_counter()

    def on_start(self, robot: Any, trajectory: Any, duration: float, dt: float) -> None:
        self._wall0 = time.perf_counter()

    def on_step(self, k: int, t: float, q: Any, x: Any, x_d: Any) -> None:
        c = self.c
        self.samples += 1
        self.max_theta = max(self.max_theta, c.weight_norm)
        np.maximum(self.max_a, c.a_hat, out=self.max_a)
        self.max_rho = max(self.max_rho, c.rho_hat)
        if (np.abs(c.tau) > self.effort).any():
            self.saturated += 1
        d = x_d - x
        self._err2.append(float(d @ d))
        if len(self._err2) > self.window:
            self._err2.popleft()
        if t + 1e-9 >= self._next:
            self._next += self.report_every
            self.report(t)

    def report(self, t: float) -> None:
        c = self.c
        traced = tracemalloc.get_traced_memory() if tracemalloc.is_tracing() else (0, 0)
        row = {
            "t": round(t, 6),
            "wall_s": round(time.perf_counter() - self._wall0, 1),
            "max_theta_norm": self.max_theta,
            "theta_norm": c.weight_norm,
            "a_hat": c.a_hat.tolist(),
            "max_a_hat": self.max_a.tolist(),
            "rho_hat": c.rho_hat,
            "max_rho_hat": self.max_rho,
            "rms_last_period_mm": 1e3 * math.sqrt(sum(self._err2) / len(self._err2)),
            "saturated_fraction": self.saturated / self.samples,
            "peak_rss_mib": peak_rss_mib(),
            "rss_mib": rss_mib(),
            "recorder_mib": self.samples * self.row_bytes / 2**20,
            "heap_mib": traced[0] / 2**20,
            "heap_peak_mib": traced[1] / 2**20,
        }
        self.rows.append(row)
        if tracemalloc.is_tracing():
            snap = tracemalloc.take_snapshot()
            self.first_snapshot = self.first_snapshot or snap
            self.last_snapshot = snap
        a = ", ".join(f"{v:.3g}" for v in row["a_hat"])
        print(
            f"t = {t:6.0f} s  wall {row['wall_s']:7.1f} s  max|theta| {self.max_theta:8.4g}  "
            f"|theta| {row['theta_norm']:8.4g}  a_hat [{a}]  rho {row['rho_hat']:7.3g}  "
            f"rms(last {self.period:g} s) {row['rms_last_period_mm']:8.4f} mm  "
            f"sat {row['saturated_fraction']:.3f}  RSS {row['rss_mib']:6.1f} MiB "
            f"(peak {row['peak_rss_mib']:6.1f}, recorder {row['recorder_mib']:5.1f}"
            + (f", heap {row['heap_mib']:5.1f}/{row['heap_peak_mib']:5.1f}" if traced[1] else "")
            + ")",
            flush=True,
        )

    def on_end(self, result: SimulationResult) -> None:
        """A last report if the run ended between two report times (interrupted, diverged)."""
        if self.samples and (not self.rows or self.rows[-1]["t"] < result.t[-1] - 1e-9):
            self.report(float(result.t[-1]))


def row_bytes(robot: Robot) -> int:
    """Bytes of one recorded sample: every per-step series of a SimulationResult."""
    widths = {"q": robot.nq, "q_d": robot.nq, "x": 3, "x_d": 3}
    scalars = {"t", "rho_hat", "Phi", "weight_norm", "lyapunov"}
    return 8 * sum(1 if n in scalars else widths.get(n, robot.nv) for n in SERIES)


def heap_growth(
    before: tracemalloc.Snapshot, after: tracemalloc.Snapshot, top: int = 6
) -> list[str]:
    """Where the Python heap grew from ``before`` to ``after``: the largest sites."""
    keep = [tracemalloc.Filter(False, tracemalloc.__file__)]
    stats = after.filter_traces(keep).compare_to(before.filter_traces(keep), "traceback")
    lines = []
    for stat in stats[:top]:
        frames = " <- ".join(
            f"{f.filename.rsplit('/', 1)[-1]}:{f.lineno}" for f in reversed(stat.traceback)
        )
        lines.append(
            f"{stat.size_diff / 2**20:+.2f} MiB in {stat.count_diff:+d} blocks at {frames}"
        )
    total = sum(s.size_diff for s in stats) / 2**20
    lines.append(f"{total:+.2f} MiB in all")
    return lines


class WeightDecay(Part):
    """A constant leak of the weights towards ``theta0`` after (20)'s Euler step, everywhere
    (not only inside the noise band): ``theta_hat_dot = Gamma (Y^T s - sigma (theta_hat -
    theta0))``, the sigma-modification (28) applied to the weights (before the parts API,
    RobustFEL's ``sigma_theta``; ``AdaptiveFEL`` keeps it as ``sigma_theta``)."""

    def __init__(self, sigma: float) -> None:
        self.sigma = sigma

    def weights(self, ctrl: RobustFEL, theta: FloatArray, s_norm: float, band: float) -> FloatArray:
        pull = self.sigma * (ctrl.theta_hat - ctrl.theta0)  # at the weights before the step
        Gamma = ctrl.Gamma
        return theta - ctrl.dt * (Gamma * pull if isinstance(Gamma, float) else Gamma @ pull)

    def options(self) -> dict[str, Any]:
        return {"sigma": self.sigma}


def leaks(sigma: float, sigma_theta: float) -> tuple[Part, ...]:
    """``DEFAULT_PARTS`` with ``BoundLeak(sigma)`` (none for 0) and, for ``sigma_theta > 0``,
    :class:`WeightDecay`."""
    parts = replace(DEFAULT_PARTS, BoundLeak(sigma)) if sigma else without(DEFAULT_PARTS, BoundLeak)
    return (*parts, WeightDecay(sigma_theta)) if sigma_theta else parts


#: The runs of docs/robustness.md's table: (label, JSON file in benchmarks/results/, rows).
TABLE_RUNS = (
    ("two-link, σ = 0.01", "long_run_twolink_sigma0.01.json", ("rms", "theta", "a0")),
    ("two-link, σ = 0", "long_run_twolink_sigma0.json", ("a0",)),
    (
        "two-link, σ = 0.01, σ_θ = 0.01",
        "long_run_twolink_sigma0.01_leak0.01.json",
        ("rms", "theta"),
    ),
    ("Panda, σ = 0.01", "long_run_panda_sigma0.01.json", ("rms", "theta", "a0")),
    ("Panda, σ = 0", "long_run_panda_sigma0.json", ("a0",)),
)


def render_table(results: Path) -> str:
    """docs/robustness.md's table of the long runs, from their JSON files in ``results``:
    per report, the last period's Cartesian RMS [mm], ``||theta_hat||`` and ``a_hat``'s
    constant term ``a0`` [N m]."""
    head = "| case | t [s] | " + " | ".join(f"{60 * k}" for k in range(1, 11)) + " |"
    lines = [head, "|" + "---|" * 12]
    names = {"rms": "RMS [mm]", "theta": "‖θ̂‖", "a0": "a0 [N m]"}
    for label, name, rows in TABLE_RUNS:
        reports = json.loads((results / name).read_text())["reports"]
        values = {
            "rms": [f"{r['rms_last_period_mm']:.3f}" for r in reports],
            "theta": [f"{r['theta_norm']:.3g}" for r in reports],
            "a0": [f"{r['a_hat'][0]:.3g}" for r in reports],
        }
        for i, row in enumerate(rows):
            lines.append(
                f"| {label if i == 0 else ''} | {names[row]} | " + " | ".join(values[row]) + " |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--table", action="store_true", help="print docs/robustness.md's table from the JSON files"
    )
    parser.add_argument("--robot", choices=("twolink", "panda"), default="twolink")
    parser.add_argument(
        "--sigma", type=float, default=0.01, help="BoundLeak's sigma [1/s] (0: without it)"
    )
    parser.add_argument(
        "--sigma-theta",
        type=float,
        default=0.0,
        help="a constant leak of the weights to theta0 [1/s] (WeightDecay; 0: none)",
    )
    parser.add_argument("--duration", type=float, default=600.0, help="simulated time [s]")
    parser.add_argument("--report-every", type=float, default=60.0, help="[s] between reports")
    parser.add_argument("--record-every", type=int, default=10, help="keep every k-th step")
    parser.add_argument("--tracemalloc", action="store_true", help="also trace the heap")
    parser.add_argument("--json", help="write the reports and the summary to this file")
    args = parser.parse_args(argv)
    if args.table:
        print(render_table(Path(__file__).resolve().parent / "results"))
        return 0

    robot, trajectory, scenario = case(args.robot)
    ctrl = RobustFEL(robot, dt=scenario.dt, parts=leaks(args.sigma, args.sigma_theta))
    plant = scenario.plant(robot, seed=0)
    limit = plant.torque_limit if plant.torque_limit is not None else np.full(robot.nv, np.inf)
    period = float(trajectory.period or 2.0)
    monitor = Monitor(ctrl, period, args.report_every, row_bytes(robot), limit, args.record_every)
    expected = (args.duration / scenario.dt / args.record_every + 1) * row_bytes(robot) / 2**20
    print(f"{args.robot}: {scenario.name}, {ctrl!r}", flush=True)
    print(
        f"{args.duration:g} s at dt = {scenario.dt:g} s, record_every = {args.record_every} "
        f"(recorder {expected:.1f} MiB at the end); RSS before: {rss_mib():.1f} MiB",
        flush=True,
    )
    if args.tracemalloc:
        tracemalloc.start(2)
    wall = time.perf_counter()
    result = simulate(
        robot,
        ctrl,
        trajectory,
        args.duration,
        plant=plant,
        scenario=scenario,
        record_every=args.record_every,
        observers=[monitor],
        on_divergence="stop",
    )
    wall = time.perf_counter() - wall
    rows = monitor.rows
    first = rows[0] if rows else {}
    last = rows[-1] if rows else {}
    a_t = np.array([r["a_hat"] for r in rows]) if rows else np.zeros((0, 3))
    drift = (
        ((a_t[-1] - a_t[0]) / (rows[-1]["t"] - rows[0]["t"])).tolist() if len(rows) > 1 else None
    )
    summary = {
        "robot": args.robot,
        "scenario": scenario.name,
        "sigma": args.sigma,
        "sigma_theta": args.sigma_theta,
        "duration": args.duration,
        "status": result.status,
        "wall_s": round(wall, 1),
        "steps_per_s": round(args.duration / scenario.dt / wall, 1),
        "max_theta_norm": monitor.max_theta,
        "theta0_norm": float(np.linalg.norm(ctrl.theta0)),
        "max_a_hat": monitor.max_a.tolist(),
        "max_rho_hat": monitor.max_rho,
        "rms_last_period_mm_first": first.get("rms_last_period_mm"),
        "rms_last_period_mm_last": last.get("rms_last_period_mm"),
        "max_rms_last_period_mm": max((r["rms_last_period_mm"] for r in rows), default=None),
        "a_hat_drift_per_s": drift,
        "peak_rss_mib_first_report": first.get("peak_rss_mib"),
        "peak_rss_mib_last_report": last.get("peak_rss_mib"),
        "rss_minus_recorder_mib_first": (first["rss_mib"] - first["recorder_mib"])
        if rows
        else None,
        "rss_minus_recorder_mib_last": (last["rss_mib"] - last["recorder_mib"]) if rows else None,
        "heap_mib_first": first.get("heap_mib"),
        "heap_mib_last": last.get("heap_mib"),
        "saturated_fraction": last.get("saturated_fraction"),
    }
    if monitor.first_snapshot is not None and monitor.last_snapshot is not None:
        summary["heap_growth_top_sites"] = heap_growth(
            monitor.first_snapshot, monitor.last_snapshot
        )
    print(json.dumps(summary, indent=1), flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"summary": summary, "reports": rows}, fh, indent=1)
    return 0 if result.status == "completed" else 1


if __name__ == "__main__":
    sys.exit(main())
