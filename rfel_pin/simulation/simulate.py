"""The simulation loop: trajectory -> controller -> plant, recorded into a SimulationResult."""

from __future__ import annotations

import math
import time as _time
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from .. import _validation as check
from .._validation import FloatArray
from ..bases import Basis, ColumnSubset, PinocchioBasis, Table1Basis
from ..controllers.base import Controller
from ..exceptions import InvalidInput, SimulationDiverged
from ..robot import Robot
from ..trajectories.base import Trajectory
from .observer import Observer
from .plant import Plant
from .result import SimulationResult
from .scenario import Scenario, check_seed

#: ``|v|`` [rad/s] or ``|tau|`` [N m] beyond which a run counts as diverged.
DIVERGENCE_LIMIT = 1e4


def simulate(
    robot: Robot,
    controller: Controller,
    trajectory: Any,
    duration: float | None = None,
    *,
    scenario: Scenario | None = None,
    plant: Plant | None = None,
    seed: int = 0,
    q0: Any = None,
    v0: Any = None,
    substeps: int | None = None,
    record_every: int = 1,
    observers: Sequence[Observer] = (),
    on_divergence: str = "raise",
    lyapunov: bool = False,
    progress: Any = None,
) -> SimulationResult:
    """Run ``controller`` on a simulated arm tracking ``trajectory``.

    Each control period ``dt = controller.dt``: sample ``(q_d, v_d, a_d)`` at ``t``, compute
    the torque from the measured ``(q, v)``, clip it at the plant's torque limits (and tell the
    controller, which then freezes its learning), and integrate the plant over ``dt`` with the
    torque held.

    Args:
        robot: the controller's model of the arm (the plant defaults to the same arm).
        controller: any :class:`~rfel_pin.controllers.Controller` built for ``robot``.
        trajectory: has ``sample(t) -> (q_d, v_d, a_d)``; ``cartesian(t)`` and ``period``
            are used when present.
        duration: simulated time [s]; default the scenario's.
        scenario: plant conditions (friction, disturbance, parameter error, payload); ignored
            when ``plant`` is given.  Default: the ideal plant with torque limits.
        plant: an explicit :class:`Plant`.
        seed: seed of everything random in the scenario (parameter errors, noise).
        q0, v0: initial state; default at rest at ``q_d(0)``.
        substeps: RK4 substeps per control period; default from the plant's stiffness.
        record_every: keep every k-th control step.
        observers: live viewers etc. (see :class:`~rfel_pin.simulation.observer.Observer`).
        on_divergence: ``"raise"`` (raise :class:`SimulationDiverged` carrying the partial
            result) or ``"stop"`` (return the partial result with ``status="diverged"``).
        lyapunov: record the controller's Lyapunov function (22)/(32) with the plant's true
            parameters (``RobustFEL`` and ``AdaptiveFEL`` only).
        progress: a callable ``progress(fraction)`` called about 100 times, or ``None``.

    Returns:
        The :class:`SimulationResult`.  On Ctrl-C the run stops, warns, and returns what it
        has with ``status="interrupted"``.
    """
    _check_models(robot, controller, plant, scenario)
    if duration is None:
        if scenario is None:
            raise InvalidInput("give a duration [s] or a scenario that has one")
        duration = scenario.duration
    duration = check.positive("duration", duration)
    dt = controller.dt
    n_steps = int(round(duration / dt))
    if n_steps < 1:
        raise InvalidInput(
            f"duration must be at least one control period dt = {dt:g} s; got {duration:g} s"
        )
    record_every = _count("record_every", record_every)
    if on_divergence not in ON_DIVERGENCE:
        raise InvalidInput(
            f"on_divergence must be one of {', '.join(map(repr, ON_DIVERGENCE))}; "
            f"got {on_divergence!r}"
        )
    seed = check_seed(seed)
    if progress is not None and not callable(progress):
        raise InvalidInput(
            f"progress must be None or a callable progress(fraction); got {progress!r}"
        )
    _check_observers(observers)
    q_d0 = _check_trajectory(trajectory, robot)
    if plant is None:
        plant = (scenario or Scenario()).plant(robot, seed)
    if lyapunov and not hasattr(controller, "lyapunov"):
        raise InvalidInput(
            f"lyapunov=True needs a controller with a Lyapunov function (RobustFEL, "
            f"AdaptiveFEL); {type(controller).__name__} has none"
        )

    q = q_d0.copy() if q0 is None else check.vector("q0", q0, robot.nq).copy()
    v = np.zeros(robot.nv) if v0 is None else check.vector("v0", v0, robot.nv).copy()
    if substeps is None:
        substeps = plant.auto_substeps(q, dt)
    substeps = _count("substeps", substeps)

    rec = _Recorder(robot, n_steps // record_every + 1)
    theta_true = _true_parameters(controller, plant) if lyapunov else None
    reference = _Reference(trajectory, dt)
    cartesian = getattr(trajectory, "cartesian", None)
    meta = {
        "robot": robot.name,
        "controller": type(controller).__name__,
        "controller_repr": repr(controller),
        "scenario": scenario.name if scenario is not None else "custom",
        "plant": repr(plant),
        "dt": dt,
        "duration": duration,
        "substeps": substeps,
        "record_every": record_every,
        "seed": seed,
        "period": getattr(trajectory, "period", None),
        "trajectory": repr(trajectory),
    }
    live = list(observers)

    fk_model, fk_data, fid = robot.model, robot.model.createData(), robot.ee_frame_id
    compute = controller._compute
    advance = plant.advance
    saturate = plant._saturate  # into a buffer: recorded (copied) and used before the next step
    report = controller.report_saturation
    tick = max(1, n_steps // 100)
    status, failure = "completed", None
    k = 0
    try:
        for obs in list(live):
            _notify(live, obs, "on_start", robot, trajectory, duration, dt)
        for k in range(n_steps + 1):
            t = k * dt
            q_d, v_d, a_d = reference.sample(k)
            record = k % record_every == 0
            lyap = math.nan
            if record and theta_true is not None:
                m_true = pin.crba(plant.model, plant.data, q)
                m_true = np.triu(m_true) + np.triu(m_true, 1).T
                lyap = controller.lyapunov(q, v, q_d, v_d, m_true, theta_true)  # type: ignore[attr-defined]
            tau_cmd = compute(t, q, v, q_d, v_d, a_d)
            tau, sat = saturate(tau_cmd)
            report(sat)
            if record:
                pin.forwardKinematics(fk_model, fk_data, q)
                x = pin.updateFramePlacement(fk_model, fk_data, fid).translation
                if cartesian is not None:
                    x_d = reference.cartesian(k)
                else:
                    pin.forwardKinematics(fk_model, fk_data, q_d)
                    x_d = pin.updateFramePlacement(fk_model, fk_data, fid).translation
                rec.add(t, q, v, q_d, v_d, x, x_d, tau, controller, lyap)
                for obs in list(live):
                    _notify(live, obs, "on_step", k, t, q, x, x_d)
            bad = _diverged(q, v, tau, controller, k)
            if bad is not None:
                status, failure = "diverged", (k, t, *bad, {"q": q, "v": v, "tau": tau})
                break
            if k == n_steps:
                break
            q, v = advance(q, v, tau, t, dt, substeps)
            if progress is not None and k % tick == 0:
                progress(k / n_steps)
    except KeyboardInterrupt:  # Ctrl-C, or raised by an observer or the trajectory
        status = "interrupted"
        meta["interrupted"] = f"at step {k} (t = {k * dt:.4f} s)"
        warnings.warn(
            f"simulation interrupted at step {k} (t = {k * dt:.3f} s); returning the partial "
            f"result ({rec.n} samples, status 'interrupted')",
            RuntimeWarning,
            stacklevel=2,
        )
    if progress is not None:
        progress(1.0)
    meta["status_time"] = _time.strftime("%Y-%m-%dT%H:%M:%S")
    result = rec.result(meta, status)
    for obs in list(live):
        _notify(live, obs, "on_end", result)
    if failure is not None:
        step, t_fail, quantity, joint, state = failure
        message, joint = _divergence_message(robot, step, t_fail, quantity, joint, state)
        meta["failure"] = message
        if on_divergence == "raise":
            raise SimulationDiverged(
                message, step=step, time=t_fail, joint=joint, quantity=quantity, result=result
            )
    return result


#: Values of ``simulate(on_divergence=...)``.
ON_DIVERGENCE = ("raise", "stop")

_OBSERVER_METHODS = ("on_start", "on_step", "on_end")


def _count(name: str, value: Any) -> int:
    """``value`` as an integer >= 1, or a typed error naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InvalidInput(f"{name} must be an integer >= 1; got {value!r}")
    return int(value)


def _same_arm(a: Robot, b: Robot) -> bool:
    return a is b or (a.nq == b.nq and a.nv == b.nv and list(a.model.names) == list(b.model.names))


def _check_models(robot: Any, controller: Any, plant: Any, scenario: Any) -> None:
    """The robot, controller, plant and scenario of a run fit together."""
    if not isinstance(robot, Robot):
        raise InvalidInput(f"robot must be an rfel_pin.Robot; got {type(robot).__name__}")
    if not isinstance(controller, Controller):
        raise InvalidInput(
            f"controller must be an rfel_pin Controller (see rfel_pin.controllers); "
            f"got {controller!r}"
        )
    if plant is not None and not isinstance(plant, Plant):
        raise InvalidInput(f"plant must be None or an rfel_pin Plant; got {plant!r}")
    arms = [("controller", controller.robot)] + ([("plant", plant.robot)] if plant else [])
    for owner, other in arms:
        if not _same_arm(other, robot):
            raise InvalidInput(
                f"{owner} was built for robot {other.name!r} (nq={other.nq}, nv={other.nv}, "
                f"joints {other.joint_names}), not for {robot.name!r} (nq={robot.nq}, "
                f"nv={robot.nv}, joints {robot.joint_names}); build it for the simulated robot"
            )
    if scenario is not None and not isinstance(scenario, Scenario):
        raise InvalidInput(f"scenario must be None or an rfel_pin Scenario; got {scenario!r}")


def _check_trajectory(trajectory: Any, robot: Robot) -> FloatArray:
    """``q_d(0)`` after checking that ``trajectory.sample(0.0)`` fits ``robot``."""
    if not callable(getattr(trajectory, "sample", None)):
        raise InvalidInput(
            f"trajectory must have a sample(t) method returning (q_d, v_d, a_d); got {trajectory!r}"
        )
    owner = getattr(trajectory, "robot", None)
    if isinstance(owner, Robot) and not _same_arm(owner, robot):
        raise InvalidInput(
            f"trajectory was built for robot {owner.name!r} (nq={owner.nq}, nv={owner.nv}), "
            f"not for {robot.name!r} (nq={robot.nq}, nv={robot.nv})"
        )
    try:
        q_d, v_d, a_d = trajectory.sample(0.0)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(
            f"trajectory.sample(0.0) must return (q_d, v_d, a_d); it raised {exc!r}"
        ) from exc
    check.vector("trajectory.sample(0.0) q_d", q_d, robot.nq)
    check.vector("trajectory.sample(0.0) v_d", v_d, robot.nv)
    check.vector("trajectory.sample(0.0) a_d", a_d, robot.nv)
    return np.array(q_d, dtype=float)


def _check_observers(observers: Any) -> None:
    if isinstance(observers, (str, bytes)) or not isinstance(observers, Sequence):
        raise InvalidInput(f"observers must be a list of observers; got {observers!r}")
    for obs in observers:
        missing = [m for m in _OBSERVER_METHODS if not callable(getattr(obs, m, None))]
        if missing:
            raise InvalidInput(
                f"observer {obs!r} lacks the method(s) {', '.join(missing)}; an observer "
                f"implements on_start, on_step and on_end (see rfel_pin.simulation.Observer)"
            )


def _diverged(
    q: FloatArray, v: FloatArray, tau: FloatArray, controller: Controller, k: int
) -> tuple[str, int | None] | None:
    """``(quantity, joint)`` when the state, torque or (every 64 steps) an estimate diverged."""
    limit2 = DIVERGENCE_LIMIT * DIVERGENCE_LIMIT
    if not v.dot(v) + tau.dot(tau) + q.dot(q) < limit2:  # one test for all (NaN fails it)
        for name, arr in (("v", v), ("tau", tau), ("q", q)):
            if not arr.dot(arr) < limit2:
                bad = ~np.isfinite(arr) | (np.abs(arr) > DIVERGENCE_LIMIT)
                return name, int(np.flatnonzero(bad)[0]) if bad.any() else None
    if k % 64 == 0 and controller.theta_hat.size:
        w = float(controller.theta_hat.dot(controller.theta_hat))
        if not math.isfinite(w) or not math.isfinite(controller.rho_hat):
            return "estimate", None
    return None


def _divergence_message(
    robot: Robot,
    step: int,
    t: float,
    quantity: str,
    joint: int | None,
    state: dict[str, FloatArray],
) -> tuple[str, int | None]:
    """What diverged, where and when, in words, and the joint (for :class:`SimulationDiverged`)."""
    what = {"q": "configuration q", "v": "velocity v", "tau": "torque tau"}.get(quantity, "")
    if quantity in state:
        arr = state[quantity]
        if joint is None:  # the norm is too large but no single entry is
            joint = int(np.abs(np.nan_to_num(arr, nan=np.inf)).argmax())
        name = _joint_of(robot, joint, configuration=quantity == "q")
        detail = (
            f"{what} on joint {joint} ({name!r}) is {arr[joint]:.4g}, non-finite or beyond "
            f"{DIVERGENCE_LIMIT:g} [rad, rad/s or N m]"
        )
    else:
        detail = "a learned estimate (theta_hat or rho_hat) is non-finite"
    message = (
        f"simulation diverged at step {step} (t = {t:.4f} s): {detail}; the partial result "
        f"up to that step is attached (SimulationDiverged.result, or on_divergence='stop'). "
        f"Lower the gains or the control period dt"
    )
    return message, joint


def _joint_of(robot: Robot, index: int, *, configuration: bool) -> str:
    """Name of the joint owning entry ``index`` of ``q`` (``configuration``) or of ``v``."""
    model = robot.model
    for j in range(1, model.njoints):
        joint = model.joints[j]
        start, size = (joint.idx_q, joint.nq) if configuration else (joint.idx_v, joint.nv)
        if start <= index < start + size:
            return str(model.names[j])
    return "?"


def _notify(live: list[Any], obs: Any, method: str, *args: Any) -> None:
    try:
        getattr(obs, method)(*args)
    except Exception as exc:  # a viewer must never stop a simulation
        warnings.warn(
            f"observer {obs!r} failed in {method} ({exc}); it is detached, the run goes on",
            stacklevel=3,
        )
        if obs in live:
            live.remove(obs)


def _true_parameters(controller: Controller, plant: Plant) -> FloatArray:
    """The plant's true parameters expressed in the controller's basis."""
    basis: Basis | None = getattr(controller, "basis", None)
    if basis is None:
        raise InvalidInput("the controller has no basis")
    return _true_in_basis(basis, plant)


def _true_in_basis(basis: Basis, plant: Plant) -> FloatArray:
    if isinstance(basis, ColumnSubset):
        return _true_in_basis(basis.parent, plant)[basis.keep]
    if isinstance(basis, PinocchioBasis):
        pi = plant.robot.parameters()
        if basis.friction:
            pi = np.concatenate([pi, plant.friction_v, plant.friction_c])
        return pi
    if isinstance(basis, Table1Basis):
        return Table1Basis(plant.robot).nominal()
    return np.asarray(basis.nominal(), dtype=float)


class _Reference:
    """The trajectory's ``(q_d, v_d, a_d)`` and ``x_d`` at the control times ``k dt``.

    An rfel_pin :class:`~rfel_pin.trajectories.Trajectory` is sampled by chunks of steps
    with ``sample_many`` and ``cartesian_many`` (its contract: :meth:`sample` and
    :meth:`cartesian` stacked), which costs a fraction of one call per step; any other
    object with a ``sample(t)`` method is called once per step.
    """

    CHUNK = 256

    def __init__(self, trajectory: Any, dt: float) -> None:
        self.trajectory = trajectory
        self.dt = dt
        self.bulk = isinstance(trajectory, Trajectory)
        self.start = self.stop = 0
        self.rows: tuple[Any, ...] = ()
        self.x_rows: Any = None

    def sample(self, k: int) -> Any:
        """``(q_d, v_d, a_d)`` at step ``k`` (views of a chunk: read, do not keep)."""
        if not self.bulk:
            return self.trajectory.sample(k * self.dt)
        if not self.start <= k < self.stop:
            self._fill(k)
        i = k - self.start
        q_d, v_d, a_d = self.rows
        return q_d[i], v_d[i], a_d[i]

    def cartesian(self, k: int) -> Any:
        """``x_d`` at step ``k`` from the trajectory's ``cartesian`` (which may be ``None``)."""
        if not self.bulk:
            return self.trajectory.cartesian(k * self.dt)
        if not self.start <= k < self.stop:
            self._fill(k)
        return None if self.x_rows is None else self.x_rows[k - self.start]

    def _fill(self, k: int) -> None:
        ts = np.arange(k, k + self.CHUNK) * self.dt  # the floats k * dt of the loop
        self.rows = tuple(self.trajectory.sample_many(ts))
        self.x_rows = self.trajectory.cartesian_many(ts)
        self.start, self.stop = k, k + self.CHUNK


class _Recorder:
    """Preallocated arrays filled one sample at a time.

    The vector signals of a sample go into one row of one array (a single ``concatenate``)
    and the scalars into lists; :meth:`result` splits them into the named arrays.
    """

    _VECTORS = ("q", "v", "q_d", "v_d", "e", "x", "x_d", "tau", "tau_pd", "tau_nn", "tau_r", "s")

    def __init__(self, robot: Robot, capacity: int) -> None:
        nq, nv = robot.nq, robot.nv
        self.model = robot.model
        self.n = 0
        widths = {"q": nq, "q_d": nq, "x": 3, "x_d": 3}
        self._columns: dict[str, slice] = {}
        start = 0
        for name in self._VECTORS:
            width = widths.get(name, nv)
            self._columns[name] = slice(start, start + width)
            start += width
        self._rows = np.zeros((capacity, start))
        self._no_x = np.full(3, np.nan)  # x_d of a trajectory whose cartesian(t) is None
        self._scalars: dict[str, list[float]] = {
            name: [] for name in ("t", "rho_hat", "Phi", "weight_norm", "lyapunov")
        }

    def add(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        x: FloatArray,
        x_d: FloatArray,
        tau: FloatArray,
        c: Controller,
        lyap: float,
    ) -> None:
        i = self.n
        if x_d is None:
            x_d = self._no_x
        vectors = (q, v, q_d, v_d, c.e, x, x_d, tau, c.tau_pd, c.tau_nn, c.tau_r, c.s)
        np.concatenate(vectors, out=self._rows[i])
        sc = self._scalars
        sc["t"].append(t)
        sc["rho_hat"].append(c.rho_hat)
        sc["Phi"].append(getattr(c, "Phi_eff", c.Phi))
        th = c.theta_hat
        sc["weight_norm"].append(math.sqrt(float(th.dot(th))) if th.size else 0.0)
        sc["lyapunov"].append(lyap)
        self.n = i + 1

    def result(self, meta: dict[str, Any], status: str) -> SimulationResult:
        n = self.n
        arrays = {name: self._rows[:n, cols].copy() for name, cols in self._columns.items()}
        for name, values in self._scalars.items():
            arrays[name] = np.array(values[:n], dtype=float)
        return SimulationResult(**arrays, meta=meta, status=status)
