"""Sweeps: a grid of gains or scenario parameters times seeded Monte-Carlo trials, in parallel.

::

    from rfel_pin.sweep import MonteCarlo, sweep

    res = sweep("twolink", "robust_fel", grid={"gamma": [10, 50, 200]}, trials=8,
                monte_carlo=MonteCarlo(), duration=4.0)
    res.to_csv("out/sweep.csv")
    res.figure("gamma", path="out/sweep.png")

Each trial is a small picklable :class:`Trial` (robot name or URDF path, controller name and
arguments, scenario, duration, seeds, initial offset) run by :func:`run_trial`: the worker
loads the robot (once per process), builds the circle, simulates with
``on_divergence="stop"`` and returns one row of metrics with the run's status.

**Reproducibility.**  Every random number of trial ``j`` comes from
``numpy.random.SeedSequence(seed, spawn_key=(j,))``: the Monte-Carlo draws are made when the
trials are built, and the simulation's own seed (seeded parameter errors, noise) is drawn
from the same sequence.  A trial is a pure function of its :class:`Trial`, so the rows do not
depend on the backend, the number of workers or the order in which trials finish.  The
``j``-th trial of every grid point sees the same draws (common random numbers), so gains are
compared under the same payloads, frictions and disturbances.

Backends: ``"serial"``, ``"joblib"`` (default; ``n_jobs`` worker processes, default one per
core) and ``"dask"`` (``scheduler="tcp://host:port"`` or a ``dask.distributed.Client``; without
one, a local cluster of ``n_jobs`` single-threaded processes on 127.0.0.1 is started and
stopped).  Dask is optional: ``pip install 'rfel-pin[dask]'``.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import os
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from . import _validation as check
from ._atomic import atomic_write
from .exceptions import InvalidInput, MissingDependency, RfelError, UnknownName
from .robot import Robot
from .simulation import Scenario, paper_scenario, robustness_scenario, simulate
from .simulation.scenario import check_seed

#: Values of ``sweep(backend=...)``.
BACKENDS = ("serial", "joblib", "dask")

#: Metric columns of a row (:meth:`~rfel_pin.simulation.SimulationResult.metrics`), NaN when a
#: run has fewer than two samples.
METRICS = (
    "rms_joint",
    "rms_joint_last",
    "rms_cart",
    "rms_cart_last",
    "max_joint",
    "max_cart",
    "max_cart_last",
    "torque_tv",
    "torque_tv_last",
    "tau_r_tv_per_step",
    "max_tau",
)

_SCENARIO_FIELDS = frozenset(f.name for f in fields(Scenario))


@dataclass(frozen=True)
class MonteCarlo:
    """Ranges of the seeded perturbations of each trial, drawn uniformly.

    Attributes:
        payload: point mass at the end effector of the plant [kg], ``(low, high)``.
        friction_scale: factor on the scenario's friction ``F_v`` and ``F_c`` (``(0.5, 1.5)``
            is +-50 %).
        disturbance_scale: factor on the scenario's disturbance amplitude.
        initial_offset: largest offset of each joint of ``q(0)`` from ``q_d(0)`` [rad or m]
            (each drawn in ``[-initial_offset, initial_offset]``).
    """

    payload: tuple[float, float] = (0.0, 2.0)
    friction_scale: tuple[float, float] = (0.5, 1.5)
    disturbance_scale: tuple[float, float] = (0.0, 3.0)
    initial_offset: float = 0.02

    def __post_init__(self) -> None:
        for name in ("payload", "friction_scale", "disturbance_scale"):
            low, high = _range(name, getattr(self, name))
            object.__setattr__(self, name, (low, high))
        check.positive("initial_offset", self.initial_offset, allow_zero=True)


@dataclass(frozen=True)
class Trial:
    """One simulation of a sweep: everything a worker needs, and nothing it must look up.

    Attributes:
        index: position in the sweep (rows come back in this order).
        point: index of the grid point.
        trial: index of the Monte-Carlo trial within its grid point (the seed's key).
        robot: registry name or URDF path, loaded by the worker.
        controller: short name of :data:`~rfel_pin.controllers.CONTROLLERS`.
        controller_kwargs: arguments of the controller (gains), besides ``dt``.
        scenario: the plant's conditions, Monte-Carlo draws applied.
        duration: simulated time [s].
        seed: seed of :func:`~rfel_pin.simulation.simulate` (parameter errors, noise).
        q_offset: offset of ``q(0)`` from ``q_d(0)`` in the tangent space (``nv`` values).
        params: the grid point's values, by name (table columns).
        draws: the Monte-Carlo values, by name (table columns).
    """

    index: int
    point: int
    trial: int
    robot: str
    controller: str
    controller_kwargs: Mapping[str, Any]
    scenario: Scenario
    duration: float
    seed: int
    q_offset: tuple[float, ...] = ()
    params: Mapping[str, Any] = field(default_factory=dict)
    draws: Mapping[str, float] = field(default_factory=dict)


# ---------------------------------------------------------------------- the worker
_ROBOTS: dict[str, Robot] = {}
_TRAJECTORIES: dict[str, Any] = {}


def _robot(spec: str) -> Robot:
    """``load_robot(spec)`` once per process (meshes make loading take up to seconds)."""
    if spec not in _ROBOTS:
        from .loading import load_robot

        _ROBOTS[spec] = load_robot(spec)
    return _ROBOTS[spec]


def _trajectory(spec: str, robot: Robot) -> Any:
    """The paper's circle for the two-link arm, the default circle otherwise (cached)."""
    if spec not in _TRAJECTORIES:
        from .trajectories import CircleTrajectory

        paper = robot.name == "twolink" and robot.nv == 2
        _TRAJECTORIES[spec] = CircleTrajectory.paper(robot) if paper else CircleTrajectory(robot)
    return _TRAJECTORIES[spec]


def run_trial(trial: Trial) -> dict[str, Any]:
    """Run one :class:`Trial`; returns its row: the trial's values, ``status`` and metrics.

    ``status`` is ``"completed"``, ``"diverged"`` (the run stopped early: the metrics cover
    what was simulated) or ``"error"`` (an :class:`~rfel_pin.exceptions.RfelError`, e.g. bad
    gains; ``message`` says which, the metrics are NaN).
    """
    from .controllers import make_controller

    row: dict[str, Any] = {"index": trial.index, "point": trial.point, "trial": trial.trial}
    row.update(trial.params)
    row.update(trial.draws)
    row["seed"] = trial.seed
    metrics = dict.fromkeys(METRICS, math.nan)
    try:
        robot = _robot(trial.robot)
        traj = _trajectory(trial.robot, robot)
        ctrl = make_controller(
            trial.controller, robot, dt=trial.scenario.dt, **dict(trial.controller_kwargs)
        )
        q0 = traj.q_start
        if trial.q_offset:
            q0 = robot.integrate(q0, np.asarray(trial.q_offset, dtype=float))
        res = simulate(
            robot,
            ctrl,
            traj,
            trial.duration,
            scenario=trial.scenario,
            seed=trial.seed,
            q0=q0,
            on_divergence="stop",
        )
    except RfelError as exc:
        row.update(status="error", diverged=False, samples=0, message=str(exc), **metrics)
        return row
    if res.n_samples >= 2:
        metrics.update(res.metrics())
    row.update(
        status=res.status,
        diverged=res.status == "diverged",
        samples=res.n_samples,
        message=str(res.meta.get("failure", "")),
        **metrics,
    )
    return row


# ---------------------------------------------------------------------- building a sweep
def default_scenario(robot: Robot) -> Scenario:
    """The paper's scenario for the two-link arm; for any other arm the robustness scenario
    (parameters +-20 %, friction relative to the effort limits) with a disturbance of 2 % of
    the effort limits (the CLI's)."""
    if robot.name == "twolink" and robot.nv == 2:
        return paper_scenario()
    return robustness_scenario().with_(disturbance="relative", disturbance_scale=0.02)


def trial_seeds(seed: int, trial: int) -> tuple[np.random.Generator, int]:
    """The draw generator and the simulation seed of Monte-Carlo trial ``trial``.

    Both come from ``SeedSequence(seed, spawn_key=(trial,))`` (its two children), so they
    depend on nothing but ``seed`` and ``trial``.
    """
    draws, sim = np.random.SeedSequence(seed, spawn_key=(trial,)).spawn(2)
    return np.random.default_rng(draws), int(sim.generate_state(1, dtype=np.uint32)[0])


def build_trials(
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
) -> list[Trial]:
    """The trials of :func:`sweep` (same arguments), grid points in order, trials within.

    A grid key that is a :class:`~rfel_pin.simulation.Scenario` field (``payload``,
    ``disturbance_scale``, ``parameter_error``, ...) sets the scenario; any other key is a
    controller argument (``gamma``, ``K_D``, ``Lambda``, ...).
    """
    from .controllers import CONTROLLERS

    if controller not in CONTROLLERS:
        raise UnknownName("controller", controller, CONTROLLERS)
    spec = os.fspath(robot)
    loaded = _robot(spec)
    base = default_scenario(loaded) if scenario is None else scenario
    if not isinstance(base, Scenario):
        raise InvalidInput(f"scenario must be a Scenario or None; got {base!r}")
    duration = base.duration if duration is None else check.positive("duration", duration)
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise InvalidInput(f"trials must be an integer >= 1; got {trials!r}")
    if monte_carlo is not None and not isinstance(monte_carlo, MonteCarlo):
        raise InvalidInput(f"monte_carlo must be a MonteCarlo or None; got {monte_carlo!r}")
    seed = check_seed(seed)
    keys, points = _grid_points(grid)
    fixed = dict(controller_kwargs or {})

    draws_of = [_draws(monte_carlo, seed, j, loaded.nv) for j in range(trials)]
    out: list[Trial] = []
    for p, values in enumerate(points):
        params = dict(zip(keys, values, strict=True))
        sc_changes = {k: v for k, v in params.items() if k in _SCENARIO_FIELDS}
        kwargs = {**fixed, **{k: v for k, v in params.items() if k not in _SCENARIO_FIELDS}}
        point_scenario = base.with_(**sc_changes) if sc_changes else base
        for j, (sim_seed, offset, draws) in enumerate(draws_of):
            out.append(
                Trial(
                    index=len(out),
                    point=p,
                    trial=j,
                    robot=spec,
                    controller=controller,
                    controller_kwargs=kwargs,
                    scenario=_perturbed(point_scenario, draws),
                    duration=duration,
                    seed=sim_seed,
                    q_offset=offset,
                    params=params,
                    draws=draws,
                )
            )
    return out


def _range(name: str, value: Any) -> tuple[float, float]:
    try:
        low, high = (float(x) for x in value)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(f"{name} must be a (low, high) pair of numbers; got {value!r}") from exc
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low <= high):
        raise InvalidInput(f"{name} must satisfy 0 <= low <= high (finite); got {value!r}")
    return low, high


def _grid_points(
    grid: Mapping[str, Sequence[Any]] | None,
) -> tuple[list[str], list[tuple[Any, ...]]]:
    if not grid:
        return [], [()]
    if not isinstance(grid, Mapping):
        raise InvalidInput(f"grid must be a mapping name -> list of values; got {grid!r}")
    keys = [str(k) for k in grid]
    values = []
    for key in keys:
        vals = grid[key]
        if isinstance(vals, (str, bytes)) or not isinstance(vals, Iterable):
            raise InvalidInput(f"grid[{key!r}] must be a list of values; got {vals!r}")
        vals = list(vals)
        if not vals:
            raise InvalidInput(f"grid[{key!r}] is empty")
        values.append(vals)
    return keys, list(itertools.product(*values))


def _draws(
    mc: MonteCarlo | None, seed: int, trial: int, nv: int
) -> tuple[int, tuple[float, ...], dict[str, float]]:
    rng, sim_seed = trial_seeds(seed, trial)
    if mc is None:
        return sim_seed, (), {}
    draws = {
        "payload": float(rng.uniform(*mc.payload)),
        "friction_scale": float(rng.uniform(*mc.friction_scale)),
        "disturbance_scale": float(rng.uniform(*mc.disturbance_scale)),
    }
    offset = rng.uniform(-mc.initial_offset, mc.initial_offset, nv)
    draws["initial_offset"] = float(np.abs(offset).max()) if nv else 0.0
    return sim_seed, tuple(float(x) for x in offset), draws


def _perturbed(sc: Scenario, draws: Mapping[str, float]) -> Scenario:
    if not draws:
        return sc
    f = draws["friction_scale"]
    return sc.with_(
        payload=sc.payload + draws["payload"],
        friction_v=_scaled(sc.friction_v, f),
        friction_c=_scaled(sc.friction_c, f),
        disturbance_scale=sc.disturbance_scale * draws["disturbance_scale"],
    )


def _scaled(value: Any, factor: float) -> Any:
    """A scalar or per-joint friction value times ``factor`` (a float, or a tuple)."""
    arr = np.asarray(value, dtype=float) * factor
    return float(arr) if arr.ndim == 0 else tuple(arr.tolist())


# ---------------------------------------------------------------------- running a sweep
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
    backend: str = "joblib",
    n_jobs: int | None = None,
    scheduler: Any = None,
    progress: Callable[[int, int], None] | None = None,
) -> SweepResult:
    """Simulate ``controller`` on ``robot`` over a grid and seeded Monte-Carlo trials.

    Args:
        robot: registry name or URDF path (each worker loads it once).
        controller: short name of :data:`~rfel_pin.controllers.CONTROLLERS`.
        grid: values to sweep, ``{name: [v1, v2, ...]}``; the cartesian product is run.
            Scenario fields go to the scenario, other names to the controller.
        trials: Monte-Carlo trials per grid point.
        monte_carlo: ranges of the random payload, friction, disturbance and initial offset
            (:class:`MonteCarlo`); ``None`` perturbs nothing (trials then differ by the
            simulation seed only).
        scenario: the base scenario (default :func:`default_scenario`).
        duration: simulated time of each trial [s] (default: the scenario's).
        seed: base seed (see the module docstring).
        controller_kwargs: controller arguments common to every trial.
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
    )
    jobs = n_jobs or os.cpu_count() or 1
    t0 = time.perf_counter()
    runner = {"serial": _run_serial, "joblib": _run_joblib, "dask": _run_dask}[backend]
    rows = runner(todo, jobs, scheduler, progress or _no_progress)
    wall = time.perf_counter() - t0
    meta = {
        "robot": os.fspath(robot),
        "controller": controller,
        "grid": list(grid or {}),
        "trials": trials,
        "seed": seed,
        "backend": backend,
        "n_jobs": 1 if backend == "serial" else jobs,
        "wall_s": wall,
        "simulated_s": sum(t.duration for t in todo),
    }
    return SweepResult(sorted(rows, key=lambda r: r["index"]), meta)


def _no_progress(done: int, total: int) -> None:
    pass


def _run_serial(
    trials: Sequence[Trial], jobs: int, scheduler: Any, progress: Callable[[int, int], None]
) -> list[dict[str, Any]]:
    rows = []
    for t in trials:
        rows.append(run_trial(t))
        progress(len(rows), len(trials))
    return rows


def _run_joblib(
    trials: Sequence[Trial], jobs: int, scheduler: Any, progress: Callable[[int, int], None]
) -> list[dict[str, Any]]:
    from joblib import Parallel, delayed

    rows = []
    # One trial per task: a trial takes 0.1 s or more, so dispatching each costs little, and
    # joblib's automatic batching groups trials shorter than its ideal batch (about 0.2 s),
    # which leaves a worker idle while the last batch runs.
    parallel = Parallel(n_jobs=jobs, backend="loky", return_as="generator", batch_size=1)
    for row in parallel(delayed(run_trial)(t) for t in trials):
        rows.append(row)
        progress(len(rows), len(trials))
    return rows


def _run_dask(
    trials: Sequence[Trial], jobs: int, scheduler: Any, progress: Callable[[int, int], None]
) -> list[dict[str, Any]]:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError as exc:
        raise MissingDependency("dask", "sweeps on a Dask cluster", "dask") from exc
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=jobs,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        )
        client = Client(cluster)
    elif isinstance(scheduler, str):
        client = Client(scheduler)
    else:
        client = scheduler  # an existing Client: the caller owns it
    try:
        futures = client.map(run_trial, list(trials), pure=False)
        rows = []
        for future in as_completed(futures):
            rows.append(future.result())
            progress(len(rows), len(trials))
        return rows
    finally:
        if client is not scheduler:
            client.close()
        if cluster is not None:
            cluster.close()


# ---------------------------------------------------------------------- results
class SweepResult:
    """The rows of a sweep (one dict per trial, in trial order) and how it was run.

    Attributes:
        rows: ``index``, ``point``, ``trial``, the grid values, the Monte-Carlo draws,
            ``seed``, ``status``, ``diverged``, ``samples``, ``message`` and :data:`METRICS`.
        meta: robot, controller, grid keys, trials, seed, backend, ``n_jobs``, ``wall_s``
            (wall-clock time of the runs) and ``simulated_s`` (total simulated time).
    """

    def __init__(self, rows: list[dict[str, Any]], meta: dict[str, Any]) -> None:
        self.rows = rows
        self.meta = meta

    def __len__(self) -> int:
        return len(self.rows)

    @property
    def columns(self) -> list[str]:
        """Column names, in the order of the first row (all rows have the same keys)."""
        return list(self.rows[0]) if self.rows else []

    def column(self, name: str) -> np.ndarray:
        """The values of column ``name`` over the rows (a float array where numeric)."""
        if name not in self.columns:
            raise UnknownName("column", name, self.columns)
        values = [r[name] for r in self.rows]
        try:
            return np.array(values, dtype=float)
        except (TypeError, ValueError):
            return np.array(values, dtype=object)

    @property
    def n_diverged(self) -> int:
        """Number of trials that diverged."""
        return sum(1 for r in self.rows if r["diverged"])

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write the rows as CSV (atomically: a reader never sees half a file); returns
        the path.  Array-valued cells (per-joint gains) are written as JSON-like lists."""
        path = Path(path)
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        cols = self.columns
        writer.writerow(cols)
        for r in self.rows:
            writer.writerow([_cell(r[c]) for c in cols])
        atomic_write(path, buf.getvalue().encode())
        return path

    def summary(self, metric: str = "rms_cart_last") -> str:
        """A Markdown table: per grid point, the median / min / max of ``metric`` over its
        completed trials, and how many trials diverged."""
        keys = self.meta.get("grid", [])
        head = "| " + " | ".join([*keys, "trials", "diverged", f"median {metric}", "min", "max"])
        lines = [head + " |", "|" + "---|" * (len(keys) + 5)]
        for _, rows in itertools.groupby(self.rows, key=lambda r: r["point"]):
            group = list(rows)
            vals = np.array([r[metric] for r in group if not r["diverged"]], dtype=float)
            vals = vals[np.isfinite(vals)]
            stats = (
                [f"{np.median(vals):.4g}", f"{vals.min():.4g}", f"{vals.max():.4g}"]
                if vals.size
                else ["-", "-", "-"]
            )
            cells = [str(_cell(group[0][k])) for k in keys]
            diverged = sum(1 for r in group if r["diverged"])
            lines.append("| " + " | ".join([*cells, str(len(group)), str(diverged), *stats]) + " |")
        return "\n".join(lines)

    def figure(
        self,
        x: str | None = None,
        y: str = "rms_cart_last",
        *,
        path: str | os.PathLike[str] | None = None,
    ) -> Any:
        """``y`` (default the last-period Cartesian RMS error) against the swept ``x``.

        Each completed trial is a dot, the median over trials a line (one per combination of
        the other grid values); diverged trials are crosses along the top.  Uses matplotlib's
        Agg canvas (no display needed, imported only here).  With ``path`` the figure is also
        written (format from the suffix, e.g. ``.png`` or ``.svg``), atomically.

        Returns:
            The ``matplotlib.figure.Figure``.
        """
        try:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure
        except ImportError as exc:
            raise MissingDependency("matplotlib", "sweep figures", "viz") from exc
        keys = list(self.meta.get("grid", []))
        if x is None:
            if not keys:
                raise InvalidInput("this sweep has no grid: give x, a column to plot against")
            x = keys[0]
        xs, ys = self.column(x), self.column(y)
        if xs.dtype == object or ys.dtype == object:
            raise InvalidInput(f"figure needs numeric columns; {x!r} or {y!r} is not")
        others = [k for k in keys if k != x]
        diverged = np.array([bool(r["diverged"]) for r in self.rows])
        fig = Figure(figsize=(6.4, 4.0), layout="constrained")
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        groups: dict[tuple[str, ...], list[int]] = {}
        for i, r in enumerate(self.rows):
            groups.setdefault(tuple(_cell(r[k]) for k in others), []).append(i)
        ok_all = ys[~diverged & np.isfinite(ys)]
        top = float(ok_all.max()) * 2.0 if ok_all.size else 1.0
        for g, (label, idx) in enumerate(groups.items()):
            color = f"C{g % 10}"
            ii = np.array(idx)
            ok = ii[~diverged[ii] & np.isfinite(ys[ii])]
            name = ", ".join(f"{k}={v}" for k, v in zip(others, label, strict=True)) or "median"
            ax.scatter(xs[ok], ys[ok], s=12, alpha=0.5, color=color)
            ux = np.unique(xs[ok])
            med = [np.median(ys[ok][xs[ok] == u]) for u in ux]
            ax.plot(ux, med, "-o", color=color, label=name)
            bad = ii[diverged[ii]]
            if bad.size:
                ax.scatter(xs[bad], np.full(bad.size, top), marker="x", color="k")
        if diverged.any():
            ax.scatter([], [], marker="x", color="k", label="diverged")
        if ok_all.size and ok_all.min() > 0:
            ax.set_yscale("log")
        finite_x = xs[np.isfinite(xs)]
        if finite_x.size and finite_x.min() > 0 and finite_x.max() / finite_x.min() >= 20:
            ax.set_xscale("log")
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.set_title(
            f"{self.meta.get('controller')} on {Path(str(self.meta.get('robot'))).stem}: "
            f"{len(self.rows)} trials"
        )
        ax.legend(fontsize="small")
        ax.grid(True, alpha=0.3)
        if path is not None:
            out = Path(path)
            buf = io.BytesIO()
            fig.savefig(buf, format=out.suffix.lstrip(".") or "png", dpi=120)
            atomic_write(out, buf.getvalue())
        return fig

    def __repr__(self) -> str:
        m = self.meta
        return (
            f"SweepResult({m.get('controller')!r} on {m.get('robot')!r}: {len(self)} trials, "
            f"{self.n_diverged} diverged, backend={m.get('backend')!r})"
        )


def _cell(value: Any) -> Any:
    """A CSV / table cell: numbers and strings as they are, arrays as nested lists."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value
