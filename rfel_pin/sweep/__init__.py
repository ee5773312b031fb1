"""Sweeps: a grid of gains or scenario parameters times seeded Monte-Carlo trials, in parallel.

::

    from rfel_pin.sweep import MonteCarlo, sweep

    res = sweep("twolink", "robust_fel", grid={"gamma": [10, 50, 200]}, trials=8,
                monte_carlo=MonteCarlo(), duration=4.0)
    res.to_csv("out/sweep.csv")
    res.figure("gamma", path="out/sweep.png")

    # the sensing study of docs/sensing.md: controllers x sensing presets
    res = sweep("twolink", grid={"controller": ["robust_fel", "computed_torque", "pd"],
                                 "sensing": ["exact", "encoder16", "franka", "ur"]},
                scenario=Scenario(friction_v=0.5, duration=30.0))
    print(res.summary(["rms_joint_true_last", "command_tv_per_step"]))

The package in three parts: :mod:`~rfel_pin.sweep.trials` (what one trial is, how the
trials of a sweep and their seeded draws are built, and the worker that runs one),
:mod:`~rfel_pin.sweep.backends` (serial, joblib, Dask) and :mod:`~rfel_pin.sweep.result`
(:class:`SweepResult`: CSV, summary; its figure is drawn by :mod:`rfel_pin.viz.sweep_plots`).
The command ``rfel-pin sweep`` is :mod:`rfel_pin.cli.sweep`.

Backends: ``"serial"``, ``"joblib"`` (default; ``n_jobs`` worker processes, default one per
core) and ``"dask"`` (``scheduler="tcp://host:port"`` or a ``dask.distributed.Client``; without
one, a local cluster of ``n_jobs`` single-threaded processes on 127.0.0.1 is started and
stopped).  Dask is optional: ``pip install 'rfel-pin[dask]'``.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from ..exceptions import InvalidInput, UnknownName
from ..simulation import Scenario
from .backends import BACKENDS, run_trials
from .result import SweepResult
from .trials import METRICS, MonteCarlo, Trial, build_trials, run_trial, trial_seeds


def sweep(
    robot: str | os.PathLike[str],
    controller: str = "robust_fel",
    *,
    grid: Mapping[str, Sequence[Any]] | None = None,
    trials: int = 1,
    monte_carlo: MonteCarlo | None = None,
    scenario: Scenario | None = None,
    duration: float | None = None,
    seed: int = 0,
    controller_kwargs: Mapping[str, Any] | None = None,
    trajectory: str = "circle",
    backend: str = "joblib",
    n_jobs: int | None = None,
    scheduler: Any = None,
    progress: Callable[[int, int], None] | None = None,
) -> SweepResult:
    """Simulate ``controller`` on ``robot`` over a grid and seeded Monte-Carlo trials.

    Args:
        robot: registry name or URDF path (each worker loads it once).
        controller: short (or class) name of :data:`~rfel_pin.controllers.CONTROLLERS`.
        grid: values to sweep, ``{name: [v1, v2, ...]}``; the cartesian product is run.
            Scenario fields go to the scenario (``sensing``: presets of docs/sensing.md,
            each at its own control period), ``controller`` compares controllers (it then
            replaces the ``controller`` argument; the other controller arguments go to each
            of them), other names to the controller.
        trials: Monte-Carlo trials per grid point.
        monte_carlo: ranges of the random payload, friction, disturbance and initial offset
            (:class:`MonteCarlo`); ``None`` perturbs nothing (trials then differ by the
            simulation seed only).
        scenario: the base scenario (default
            :func:`~rfel_pin.simulation.scenario.default_scenario` of the arm, the one
            ``rfel-pin`` uses).
        duration: simulated time of each trial [s] (default: the scenario's).
        seed: base seed (see :mod:`rfel_pin.sweep.trials`).
        controller_kwargs: controller arguments common to every trial.
        trajectory: what the arm tracks: ``"circle"`` (its default circle) or ``"joint"``
            (a sinusoid of every joint, for any arm), as
            :func:`~rfel_pin.comparison.default_trajectory` builds them.
        backend: ``"serial"``, ``"joblib"`` or ``"dask"``.
        n_jobs: worker processes of ``joblib`` and of a local Dask cluster (default: the
            number of cores).
        scheduler: ``dask`` only: a scheduler address ``"tcp://host:port"`` or a
            ``dask.distributed.Client``; default a local cluster started for this sweep.
        progress: ``progress(done, total)`` called as trials finish, or ``None``.

    Returns:
        The :class:`SweepResult`, one row per trial in trial order.

    Raises:
        InvalidInput / UnknownName: a bad argument (named in the message).
        MissingDependency: ``backend="dask"`` without Dask installed.
    """
    if backend not in BACKENDS:
        raise UnknownName("backend", backend, BACKENDS)
    if n_jobs is not None and (
        isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or n_jobs < 1
    ):
        raise InvalidInput(f"n_jobs must be an integer >= 1 or None; got {n_jobs!r}")
    if scheduler is not None and backend != "dask":
        raise InvalidInput(f"scheduler is for backend='dask'; got backend={backend!r}")
    if progress is not None and not callable(progress):
        raise InvalidInput(f"progress must be None or a callable; got {progress!r}")
    todo = build_trials(
        robot,
        controller,
        grid=grid,
        trials=trials,
        monte_carlo=monte_carlo,
        scenario=scenario,
        duration=duration,
        seed=seed,
        controller_kwargs=controller_kwargs,
        trajectory=trajectory,
    )
    jobs = n_jobs or os.cpu_count() or 1
    compared = (grid or {}).get("controller")
    t0 = time.perf_counter()
    rows = run_trials(todo, backend, jobs, scheduler, progress or _no_progress)
    wall = time.perf_counter() - t0
    meta = {
        "robot": os.fspath(robot),
        "controller": list(compared) if compared is not None else controller,
        "grid": list(grid or {}),
        "trials": trials,
        "seed": seed,
        "backend": backend,
        "n_jobs": 1 if backend == "serial" else jobs,
        "wall_s": wall,
        "simulated_s": sum(t.duration for t in todo),
        "trajectory": trajectory,
    }
    return SweepResult(sorted(rows, key=lambda r: r["index"]), meta)


def _no_progress(done: int, total: int) -> None:
    pass


__all__ = [
    "BACKENDS",
    "METRICS",
    "MonteCarlo",
    "SweepResult",
    "Trial",
    "build_trials",
    "run_trial",
    "sweep",
    "trial_seeds",
]
