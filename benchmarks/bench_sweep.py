"""Throughput of a sweep on 2 workers against 1 worker (joblib and Dask).

The sweep: ``--trials`` seeded Monte-Carlo trials (payload, friction, disturbance, initial
offset; :class:`rfel_pin.sweep.MonteCarlo`) of RobustFEL on the paper's two-link scenario,
``--duration`` simulated seconds each.  For each backend the workers are started and warmed
first (each loads the robot and fits the circle once per process, which a long sweep
amortises), then the same sweep is timed on 1 and on 2 workers; throughput is trials per
wall-clock second, and the rows of every run are checked equal to the first run's.

* ``joblib`` — loky processes (``n_jobs=1`` runs in the calling process, as joblib does);
* ``dask`` — a ``LocalCluster`` of 1 or 2 single-threaded worker processes on 127.0.0.1,
  reached by its scheduler address.

Usage::

    .venv/bin/python benchmarks/bench_sweep.py [--trials 40] [--duration 5] [--backends joblib dask]
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Sequence
from typing import Any

import common

from rfel_pin.sweep import MonteCarlo, SweepResult, sweep

ROBOT, CONTROLLER = "twolink", "robust_fel"


def _same(a: SweepResult, b: SweepResult) -> bool:
    def eq(x: Any, y: Any) -> bool:
        both_nan = isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y)
        return bool(both_nan or x == y)

    return len(a.rows) == len(b.rows) and all(
        ra.keys() == rb.keys() and all(eq(ra[k], rb[k]) for k in ra)
        for ra, rb in zip(a.rows, b.rows, strict=True)
    )


def _warm_here() -> None:
    """Load the robot and fit the circle in this process (what a worker's first trial does)."""
    sweep(ROBOT, CONTROLLER, trials=1, duration=0.01, backend="serial")


class _Workers:
    """``workers`` warm workers of ``backend``, kept alive so that runs can alternate."""

    def __init__(self, backend: str, workers: int, *, trials: int, duration: float) -> None:
        self.backend, self.workers, self.trials, self.duration = backend, workers, trials, duration
        self.kwargs: dict[str, Any] = {
            "trials": trials,
            "monte_carlo": MonteCarlo(),
            "duration": duration,
            "seed": 2024,
            "backend": backend,
        }
        self.cluster: Any = None
        if backend == "dask":
            from dask.distributed import Client, LocalCluster

            self.cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
            )
            self.kwargs["scheduler"] = self.cluster.scheduler_address
            # warm every worker, not just those the warm-up tasks happen to land on
            with Client(self.cluster) as client:
                client.run(_warm_here)
        else:
            self.kwargs["n_jobs"] = workers
        sweep(ROBOT, CONTROLLER, **{**self.kwargs, "trials": 2 * workers, "duration": 0.05})
        self.walls: list[float] = []
        self.result: SweepResult | None = None

    def time_one(self) -> None:
        t0 = time.perf_counter()
        self.result = sweep(ROBOT, CONTROLLER, **self.kwargs)
        self.walls.append(time.perf_counter() - t0)

    def close(self) -> None:
        if self.cluster is not None:
            self.cluster.close()

    def row(self) -> dict[str, Any]:
        assert self.result is not None
        wall = min(self.walls)
        return {
            "backend": self.backend,
            "workers": self.workers,
            "wall_s": wall,
            "trials_per_s": self.trials / wall,
            "rtf": self.trials * self.duration / wall,
            "diverged": self.result.n_diverged,
            "result": self.result,
        }


def run(
    backend: str, workers: int, *, trials: int, duration: float, repeat: int = 3
) -> dict[str, Any]:
    """Warm the workers, then time the sweep ``repeat`` times on them; returns the best wall
    time, the throughput and the result."""
    w = _Workers(backend, workers, trials=trials, duration=duration)
    try:
        for _ in range(repeat):
            w.time_one()
    finally:
        w.close()
    return w.row()


def bench(
    backends: Sequence[str], *, trials: int, duration: float, repeat: int = 3
) -> list[dict[str, Any]]:
    """1 and 2 workers on each backend, both kept warm and timed alternately (best of
    ``repeat`` sweeps each, so that a slow spell of the shared machine hits both alike); the
    2-worker rows carry the speed-up."""
    rows: list[dict[str, Any]] = []
    reference: SweepResult | None = None
    for backend in backends:
        pools = [_Workers(backend, n, trials=trials, duration=duration) for n in (1, 2)]
        try:
            for _ in range(repeat):
                for pool in pools:
                    pool.time_one()
        finally:
            for pool in pools:
                pool.close()
        one, two = (pool.row() for pool in pools)
        reference = reference or one["result"]
        for r in (one, two):
            r["same_rows"] = _same(reference, r["result"])
        two["speedup"] = two["trials_per_s"] / one["trials_per_s"]
        rows += [one, two]
    return rows


def markdown(rows: Sequence[dict[str, Any]], *, trials: int, duration: float) -> str:
    headers = [
        "backend",
        "workers",
        f"wall for {trials} trials [s]",
        "trials / s",
        "simulated s / wall s",
        "2 workers / 1 worker",
        "rows equal to the first run",
    ]
    body = [
        [
            r["backend"],
            r["workers"],
            f"{r['wall_s']:.2f}",
            f"{r['trials_per_s']:.2f}",
            f"{r['rtf']:.1f}",
            f"**{r['speedup']:.2f}x**" if "speedup" in r else "-",
            "yes" if r["same_rows"] else "NO",
        ]
        for r in rows
    ]
    return common.table(headers, body)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=40)
    parser.add_argument("--duration", type=float, default=5.0, help="simulated s per trial")
    parser.add_argument("--backends", nargs="+", default=["joblib", "dask"])
    args = parser.parse_args(argv)
    rows = bench(args.backends, trials=args.trials, duration=args.duration)
    print(markdown(rows, trials=args.trials, duration=args.duration))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
