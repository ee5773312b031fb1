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


def run(
    backend: str, workers: int, *, trials: int, duration: float, repeat: int = 3
) -> dict[str, Any]:
    """Warm the workers, then time the sweep ``repeat`` times on them; returns the best wall
    time, the throughput and the result."""
    kwargs: dict[str, Any] = {
        "trials": trials,
        "monte_carlo": MonteCarlo(),
        "duration": duration,
        "seed": 2024,
        "backend": backend,
    }
    warm = {**kwargs, "trials": 2 * workers, "duration": 0.05}
    cluster = None
    if backend == "dask":
        from dask.distributed import LocalCluster

        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        )
        kwargs["scheduler"] = warm["scheduler"] = cluster.scheduler_address
        # warm every worker, not just those the warm-up tasks happen to land on
        from dask.distributed import Client

        with Client(cluster) as client:
            client.run(_warm_here)
    else:
        kwargs["n_jobs"] = warm["n_jobs"] = workers
    try:
        sweep(ROBOT, CONTROLLER, **warm)
        wall = math.inf
        for _ in range(repeat):
            t0 = time.perf_counter()
            res = sweep(ROBOT, CONTROLLER, **kwargs)
            wall = min(wall, time.perf_counter() - t0)
    finally:
        if cluster is not None:
            cluster.close()
    return {
        "backend": backend,
        "workers": workers,
        "wall_s": wall,
        "trials_per_s": trials / wall,
        "rtf": trials * duration / wall,
        "diverged": res.n_diverged,
        "result": res,
    }


def bench(
    backends: Sequence[str], *, trials: int, duration: float, repeat: int = 3
) -> list[dict[str, Any]]:
    """1 and 2 workers on each backend (best of ``repeat`` sweeps each); the 2-worker rows
    carry the speed-up."""
    rows: list[dict[str, Any]] = []
    reference: SweepResult | None = None
    for backend in backends:
        one = run(backend, 1, trials=trials, duration=duration, repeat=repeat)
        two = run(backend, 2, trials=trials, duration=duration, repeat=repeat)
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
