"""The trials of a sweep: a grid of gains or scenario values times seeded Monte-Carlo draws.

Each trial is a small picklable :class:`Trial` (robot name or URDF path, controller name and
arguments, scenario, duration, seeds, initial offset) run by :func:`run_trial`: the worker
loads the robot (once per process), builds the default trajectory of the arm, simulates it
with :func:`~rfel_pin.comparison.run_controller` (a diverged run stops and keeps its samples),
watching the learned estimates with :class:`EstimateMaxima`, and returns one row of metrics
with the run's status.

**Reproducibility.**  Every random number of trial ``j`` comes from
``numpy.random.SeedSequence(seed, spawn_key=(j,))``: the Monte-Carlo draws are made when the
trials are built, and the simulation's own seed (seeded parameter errors, noise) is drawn
from the same sequence.  A trial is a pure function of its :class:`Trial`, so the rows do not
depend on the backend, the number of workers or the order in which trials finish.  The
``j``-th trial of every grid point sees the same draws (common random numbers), so gains are
compared under the same payloads, frictions and disturbances.
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from .. import _validation as check
from ..comparison import default_trajectory, run_controller
from ..exceptions import InvalidInput, RfelError, UnknownName
from ..robot import Robot
from ..simulation import Scenario
from ..simulation.scenario import check_seed, default_scenario
from ..simulation.sensing import as_sensing

#: Metric columns of a row (:meth:`~rfel_pin.simulation.SimulationResult.metrics` and
#: :meth:`~rfel_pin.simulation.SimulationResult.sensing_metrics`, then the largest
#: ``||theta_hat - theta0||`` and ``||a_hat||`` over the run, NaN for a controller that learns
#: no such estimate), NaN when a run has fewer than two samples.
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
    "rms_joint_true_last",
    "torque_tv_per_step",
    "command_tv_per_step",
    "max_theta_drift",
    "max_a_hat",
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
        trajectory: what the arm tracks, a kind of
            :func:`~rfel_pin.comparison.default_trajectory` (``"circle"`` or ``"joint"``).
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
    trajectory: str = "circle"


# ---------------------------------------------------------------------- the worker
_ROBOTS: dict[str, Robot] = {}
_TRAJECTORIES: dict[tuple[str, str], Any] = {}


def _robot(spec: str) -> Robot:
    """``load_robot(spec)`` once per process (meshes make loading take up to seconds)."""
    if spec not in _ROBOTS:
        from ..loading import load_robot

        _ROBOTS[spec] = load_robot(spec)
    return _ROBOTS[spec]


def _trajectory(spec: str, robot: Robot, kind: str) -> Any:
    """The arm's default trajectory of ``kind`` (:func:`~rfel_pin.comparison.default_trajectory`),
    once per process."""
    if (spec, kind) not in _TRAJECTORIES:
        _TRAJECTORIES[spec, kind] = default_trajectory(robot, kind)
    return _TRAJECTORIES[spec, kind]


class EstimateMaxima:
    """An observer of one run: the largest ``||theta_hat - theta0||`` and ``||a_hat||`` over
    its steps (NaN for a controller without ``theta0`` / ``a0``), read after each step."""

    def __init__(self, controller: Any) -> None:
        self.controller = controller
        self.theta0 = getattr(controller, "theta0", None)
        self.a0 = getattr(controller, "a0", None)
        self.theta = math.nan if self.theta0 is None else 0.0
        self.a = math.nan if self.a0 is None else 0.0

    def on_start(self, robot: Robot, trajectory: Any, duration: float, dt: float) -> None:
        pass

    def on_step(self, k: int, t: float, q: Any, x: Any, x_d: Any) -> None:
        c = self.controller
        if self.theta0 is not None:
            d = c.theta_hat - self.theta0
            self.theta = max(self.theta, math.sqrt(d @ d))
        if self.a0 is not None:
            self.a = max(self.a, math.sqrt(c.a_hat @ c.a_hat))

    def on_end(self, result: Any) -> None:
        pass

    def values(self) -> dict[str, float]:
        """``max_theta_drift`` and ``max_a_hat``."""
        return {"max_theta_drift": self.theta, "max_a_hat": self.a}


def run_trial(trial: Trial) -> dict[str, Any]:
    """Run one :class:`Trial`; returns its row: the trial's values, ``status`` and metrics.

    ``status`` is ``"completed"``, ``"diverged"`` (the run stopped early: the metrics cover
    what was simulated) or ``"error"`` (an :class:`~rfel_pin.exceptions.RfelError`, e.g. bad
    gains; ``message`` says which, the metrics are NaN).
    """
    from ..controllers import make_controller

    row: dict[str, Any] = {"index": trial.index, "point": trial.point, "trial": trial.trial}
    row.update(trial.params)
    row.update(trial.draws)
    row["seed"] = trial.seed
    row["dt"] = trial.scenario.dt
    metrics = dict.fromkeys(METRICS, math.nan)
    try:
        robot = _robot(trial.robot)
        traj = _trajectory(trial.robot, robot, trial.trajectory)
        ctrl = make_controller(
            trial.controller, robot, dt=trial.scenario.dt, **dict(trial.controller_kwargs)
        )
        q0 = traj.q_start
        if trial.q_offset:
            q0 = robot.integrate(q0, np.asarray(trial.q_offset, dtype=float))
        estimates = EstimateMaxima(ctrl)
        res = run_controller(
            robot,
            ctrl,
            trial.scenario,
            trajectory=traj,
            duration=trial.duration,
            seed=trial.seed,
            q0=q0,
            observers=[estimates],
        )
    except RfelError as exc:
        row.update(status="error", diverged=False, samples=0, message=str(exc), **metrics)
        return row
    if res.n_samples >= 2:
        metrics.update(res.metrics(), **res.sensing_metrics(), **estimates.values())
    row.update(
        status=res.status,
        diverged=res.status == "diverged",
        samples=res.n_samples,
        message=str(res.meta.get("failure", "")),
        **metrics,
    )
    return row


# ---------------------------------------------------------------------- building a sweep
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
    trajectory: str = "circle",
) -> list[Trial]:
    """The trials of :func:`~rfel_pin.sweep.sweep` (same arguments), grid points in order,
    trials within; the scenario defaults to
    :func:`~rfel_pin.simulation.scenario.default_scenario` of the arm.

    A grid key that is a :class:`~rfel_pin.simulation.Scenario` field (``payload``,
    ``disturbance_scale``, ``parameter_error``, ``sensing``, ...) sets the scenario; the key
    ``controller`` (short or class names) sets the controller of each point instead of
    ``controller``; any other key is a controller argument (``gamma``, ``K_D``, ...).  A
    ``sensing`` value of the grid whose preset states a control period (``"ur"``: 2 ms)
    runs at that period unless the grid sets ``dt`` too, as the presets' delays count
    periods of it.  The trajectory is built here once, so an unknown kind or a circle the
    arm cannot follow fails before any trial runs.
    """
    controller = _controller_name(controller)
    spec = os.fspath(robot)
    loaded = _robot(spec)
    _trajectory(spec, loaded, trajectory)  # UnknownName, UnreachableTrajectory: here, once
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
        if "sensing" in sc_changes and "dt" not in sc_changes:
            preset_dt = as_sensing(sc_changes["sensing"]).dt
            if preset_dt is not None:
                sc_changes["dt"] = preset_dt
        point_controller = _controller_name(params.get("controller", controller))
        mine = _SCENARIO_FIELDS | {"controller"}
        kwargs = {**fixed, **{k: v for k, v in params.items() if k not in mine}}
        point_scenario = base.with_(**sc_changes) if sc_changes else base
        for j, (sim_seed, offset, draws) in enumerate(draws_of):
            out.append(
                Trial(
                    index=len(out),
                    point=p,
                    trial=j,
                    robot=spec,
                    controller=point_controller,
                    controller_kwargs=kwargs,
                    scenario=_perturbed(point_scenario, draws),
                    duration=duration,
                    seed=sim_seed,
                    q_offset=offset,
                    params=params,
                    draws=draws,
                    trajectory=trajectory,
                )
            )
    return out


def _controller_name(name: Any) -> str:
    """A controller's short name, from its short or class name (``"RobustFEL"``)."""
    from ..controllers import CONTROLLERS

    if isinstance(name, str):
        if name in CONTROLLERS:
            return name
        for short, cls in CONTROLLERS.items():
            if name == cls.__name__:
                return short
    raise UnknownName("controller", name, CONTROLLERS)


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
