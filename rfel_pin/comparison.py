"""Running several controllers on one arm, one trajectory and one scenario.

``rfel-pin compare``, the paper's table (:mod:`rfel_pin.paper`) and the comparison figure
(:func:`rfel_pin.viz.figures.comparison_runs`) all go through :func:`run_controllers`, so
they build and simulate the controllers the same way::

    from rfel_pin import load_robot
    from rfel_pin.comparison import every_controller, run_controllers
    from rfel_pin.simulation.scenario import default_scenario

    robot = load_robot("twolink")
    results = run_controllers(robot, default_scenario(robot), every_controller(), duration=4.0)
    print({label: r.metrics()["rms_cart_last"] for label, r in results.items()})
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .controllers import CONTROLLERS, Controller, make_controller
from .exceptions import InvalidInput, UnknownName
from .robot import Robot
from .simulation import Scenario, SimulationResult, simulate
from .simulation.scenario import is_paper_arm
from .trajectories import CircleTrajectory, JointTrajectory, Trajectory


@dataclass(frozen=True)
class ControllerRun:
    """One controller of a comparison.

    Attributes:
        label: its name in tables and legends (unique within a comparison).
        controller: short name of :data:`~rfel_pin.controllers.CONTROLLERS`.
        kwargs: constructor arguments besides ``dt``, as ``(name, value)`` pairs.
        lyapunov: record the Lyapunov function V (22) (learning controllers only).
    """

    label: str
    controller: str
    kwargs: tuple[tuple[str, Any], ...] = ()
    lyapunov: bool = False

    def build(self, robot: Robot, dt: float) -> Controller:
        """The controller for ``robot`` at control period ``dt`` [s]."""
        return make_controller(self.controller, robot, dt=dt, **dict(self.kwargs))


def every_controller(**kwargs_of: Mapping[str, Any]) -> list[ControllerRun]:
    """One :class:`ControllerRun` per controller of
    :data:`~rfel_pin.controllers.CONTROLLERS`, labelled by its short name, default gains.

    Args:
        **kwargs_of: constructor arguments of some controllers, by short name
            (``robust_fel={"basis": "table1"}``).
    """
    for name in kwargs_of:
        if name not in CONTROLLERS:
            raise UnknownName("controller", name, CONTROLLERS)
    return [
        ControllerRun(name, name, tuple(dict(kwargs_of.get(name, {})).items()))
        for name in CONTROLLERS
    ]


#: The trajectories of :func:`default_trajectory` (``rfel-pin ... --trajectory``).
TRAJECTORIES = ("circle", "joint")


def default_trajectory(robot: Robot, kind: str = "circle") -> Trajectory:
    """The trajectory an arm tracks when none is given (``rfel-pin``, sweeps, compare).

    Args:
        robot: the arm.
        kind: ``"circle"``: the paper's circle (36) for the paper's two-link arm, otherwise a
            default circle where the arm is well conditioned
            (:class:`~rfel_pin.trajectories.CircleTrajectory`; an arm whose end effector
            cannot follow a circle, e.g. one joint, raises
            :class:`~rfel_pin.exceptions.UnreachableTrajectory`).  ``"joint"``: every joint
            swings about a well-conditioned posture, where the run starts: the middle of the
            limits unless the arm is almost inertia-free there in some direction
            (:meth:`JointTrajectory.sinusoid <rfel_pin.trajectories.JointTrajectory.sinusoid>`
            with its defaults: 0.5 Hz, at most 0.2 rad), for any arm.

    Raises:
        UnknownName: ``kind`` is not one of :data:`TRAJECTORIES`.
    """
    if kind == "joint":
        return JointTrajectory.sinusoid(robot)
    if kind != "circle":
        raise UnknownName("trajectory", kind, TRAJECTORIES)
    return CircleTrajectory.paper(robot) if is_paper_arm(robot) else CircleTrajectory(robot)


def run_controller(
    robot: Robot,
    controller: Controller,
    scenario: Scenario,
    *,
    trajectory: Any = None,
    duration: float | None = None,
    seed: int = 0,
    lyapunov: bool = False,
    progress: Callable[[float], None] | None = None,
    **simulate_kwargs: Any,
) -> SimulationResult:
    """:func:`~rfel_pin.simulation.simulate` for a table: a run that diverges or is
    interrupted (Ctrl-C) returns its samples so far with ``status`` ``"diverged"`` or
    ``"interrupted"`` instead of raising or warning.

    Args:
        robot: the controller's model (the plant is the scenario's).
        controller: a controller built for ``robot`` at ``scenario.dt``.
        scenario: the plant's conditions.
        trajectory: default :func:`default_trajectory`.
        duration: simulated time [s]; default the scenario's.
        seed: seed of the scenario's random parts (parameter errors, noise).
        lyapunov: record the Lyapunov function V (22).
        progress: called with the fraction of the run done.
        **simulate_kwargs: more arguments of :func:`~rfel_pin.simulation.simulate`
            (``observers``, ``record_every``, ...).
    """
    traj = default_trajectory(robot) if trajectory is None else trajectory
    with warnings.catch_warnings():  # an interruption shows in the result's status
        warnings.filterwarnings("ignore", message="simulation interrupted")
        return simulate(
            robot,
            controller,
            traj,
            duration,
            scenario=scenario,
            seed=seed,
            lyapunov=lyapunov,
            on_divergence="stop",
            progress=progress,
            **simulate_kwargs,
        )


def run_controllers(
    robot: Robot,
    scenario: Scenario,
    runs: Sequence[ControllerRun],
    *,
    trajectory: Any = None,
    duration: float | None = None,
    seed: int = 0,
    n_jobs: int = 1,
    progress: Callable[[float], None] | None = None,
) -> dict[str, SimulationResult]:
    """Simulate each of ``runs`` on ``robot`` under ``scenario``, same trajectory and seed.

    Every controller is built before the first run starts, so a bad argument fails before
    any time is spent.  Each run goes through :func:`run_controller`: it stops early instead
    of raising when it diverges; serially (``n_jobs=1``), after a run interrupted by Ctrl-C
    no further run starts.

    Args:
        robot: the arm (the controllers' model; the plant is the scenario's).
        scenario: plant conditions and control period ``dt``.
        runs: the controllers, in order (labels unique).
        trajectory: default :func:`default_trajectory`.
        duration: simulated time [s]; default the scenario's.
        seed: seed of the scenario's random parts (parameter errors, noise).
        n_jobs: worker processes (joblib; each builds its controller again); 1 runs here,
            in order.
        progress: called with the fraction done (within runs when serial).

    Returns:
        ``{label: result}`` in the order of ``runs`` (serially, only the runs started).
    """
    labels = [r.label for r in runs]
    if len(set(labels)) != len(labels):
        raise InvalidInput(f"run labels must be unique; got {labels}")
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or n_jobs < 1:
        raise InvalidInput(f"n_jobs must be an integer >= 1; got {n_jobs!r}")
    controllers = [r.build(robot, scenario.dt) for r in runs]
    setting = _Setting(
        robot,
        scenario,
        default_trajectory(robot) if trajectory is None else trajectory,
        duration,
        seed,
    )
    done = progress or _no_progress
    results: dict[str, SimulationResult] = {}
    if n_jobs == 1 or len(runs) <= 1:
        for i, (run, controller) in enumerate(zip(runs, controllers, strict=True)):
            result = setting.run(run, controller, progress=_part(done, i, len(runs)))
            results[run.label] = result
            done((i + 1) / len(runs))
            if result.status == "interrupted":
                break
        return results
    from joblib import Parallel, delayed

    parallel = Parallel(n_jobs=n_jobs, return_as="generator")
    tasks = (delayed(setting.run)(run) for run in runs)
    for run, result in zip(runs, parallel(tasks), strict=True):
        results[run.label] = result
        done(len(results) / len(runs))
    return results


@dataclass(frozen=True)
class _Setting:
    """What the runs of one :func:`run_controllers` call share (pickled to its workers)."""

    robot: Robot
    scenario: Scenario
    trajectory: Any
    duration: float | None
    seed: int

    def run(
        self,
        run: ControllerRun,
        controller: Controller | None = None,
        progress: Callable[[float], None] | None = None,
    ) -> SimulationResult:
        """Simulate ``run`` (``controller``: already built for it, else built here)."""
        return run_controller(
            self.robot,
            run.build(self.robot, self.scenario.dt) if controller is None else controller,
            self.scenario,
            trajectory=self.trajectory,
            duration=self.duration,
            seed=self.seed,
            lyapunov=run.lyapunov,
            progress=progress,
        )


def _part(progress: Callable[[float], None], i: int, n: int) -> Callable[[float], None]:
    """``progress`` of run ``i`` of ``n``: its fraction mapped into ``[i / n, (i + 1) / n]``."""
    return lambda fraction: progress((i + fraction) / n)


def _no_progress(fraction: float) -> None:
    pass


__all__ = [
    "TRAJECTORIES",
    "ControllerRun",
    "default_trajectory",
    "every_controller",
    "run_controller",
    "run_controllers",
]
