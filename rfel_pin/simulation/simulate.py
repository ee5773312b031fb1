"""The simulation loop: trajectory -> controller -> plant, recorded into a SimulationResult."""

from __future__ import annotations

import math
import operator
import time as _time
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from .. import _validation as check
from .._fast_numpy import concatenate as concatenate_ndarrays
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


#: Up to this many joints :func:`simulate` tests the torque against its limits on Python
#: floats before clipping it with numpy, which it skips when no joint is beyond its limit
#: (the test costs about what the clipping does at ~25 joints).
_FLOAT_CLIP_MAX_DOF = 16


def _state_limit2() -> float:
    """Squared norm of ``(tau, q, v)`` below which :func:`simulate` skips :func:`_diverged`'s
    test of each signal: the divergence test is ``|x|^2 < DIVERGENCE_LIMIT^2`` on ``v``,
    ``tau`` and ``q`` separately, and their sum of squares, taken in one dot product, bounds
    each of them.  A hair below the limit, so that the rounding of that one longer sum cannot
    let a signal at the limit through: a step passes the quick test only if it passes the
    precise one.  Read from :data:`DIVERGENCE_LIMIT` at the start of each run."""
    return DIVERGENCE_LIMIT * DIVERGENCE_LIMIT * (1.0 - 1e-9)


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

    rec = _Recorder(robot, n_steps // record_every + 1, record_every)
    theta_true = _true_parameters(controller, plant) if lyapunov else None
    reference = _Reference(trajectory, dt, robot)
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

    # The loop runs 1000 times per simulated second at dt = 1 ms and, besides the controller
    # and the plant, does a few dozen small operations per step; a Python call or an
    # attribute lookup costs about what one of them does, so everything is bound to a local
    # name here and the loop is written inline (see _Reference and _Recorder for the layout).
    c = controller
    compute, report, advance = c._compute, c.report_saturation, plant.advance
    fk_model, fk_data, fid = robot.model, robot.model.createData(), robot.ee_frame_id
    forward_kinematics, frame_placement = pin.forwardKinematics, pin.updateFramePlacement
    x_live = _live_translation(fk_model, fk_data, fid, q)
    minimum, maximum, le = np.minimum, np.maximum, operator.le
    # Plant.saturate, done here with -limit computed once per run; for a few joints, a test
    # on Python floats first, |tau_i| <= limit_i (which a NaN fails), lets the usual unclipped
    # torque through without the clipping's numpy calls.
    limit = plant.torque_limit
    low: Any = None
    clipped: Any = None
    highs: Any = None
    if limit is not None:
        low, clipped = np.negative(limit), np.zeros(robot.nv)
        if robot.nv <= _FLOAT_CLIP_MAX_DOF:
            highs = limit.tolist()
    concatenate = concatenate_ndarrays
    state_limit2 = _state_limit2()
    tails, states, desired_rows = rec.tails, rec.states, rec.desired_rows
    scratch_tqv = states[rec.scratch]  # tau, q, v of the steps not recorded
    add_t, add_rho, add_phi, add_weight, add_lyap = (rec.scalars[s].append for s in rec.SCALARS)
    sqrt, nan = math.sqrt, math.nan
    bulk = reference.bulk
    ref_start = ref_size = 0
    q_ds: Any = ()
    v_ds: Any = ()
    a_ds: Any = ()
    x_ds: Any = None
    x_d: Any = None
    tick = max(1, n_steps // 100)
    n = 0  # samples recorded
    status, failure = "completed", None
    k = 0
    try:
        for obs in list(live):
            _notify(live, obs, "on_start", robot, trajectory, duration, dt)
        for k in range(n_steps + 1):
            t = k * dt
            i = k - ref_start
            if i >= ref_size:
                ref_start, ref_size, q_ds, v_ds, a_ds, x_ds = reference.chunk(k)
                if bulk:
                    rec.put_desired(k, q_ds, v_ds, x_ds)
                i = 0
            q_d, v_d, a_d = q_ds[i], v_ds[i], a_ds[i]
            record = k % record_every == 0
            lyap = nan
            if record and theta_true is not None:
                m_true = pin.crba(plant.model, plant.data, q)
                m_true = np.triu(m_true) + np.triu(m_true, 1).T
                lyap = controller.lyapunov(q, v, q_d, v_d, m_true, theta_true)  # type: ignore[attr-defined]
            # tau: the controller's buffer (valid until its next step), or `clipped`
            tau = compute(t, q, v, q_d, v_d, a_d)
            saturated = False
            if limit is not None and not (
                highs is not None and all(map(le, map(abs, tau.tolist()), highs))
            ):  # == np.clip(tau, -limit, limit), a NaN kept (and counted as clipped)
                minimum(tau, limit, out=clipped)
                maximum(clipped, low, out=clipped)
                saturated = clipped.tolist() != tau.tolist()
                tau = clipped
            report(saturated)
            if record:
                forward_kinematics(fk_model, fk_data, q)
                placement = frame_placement(fk_model, fk_data, fid)
                x = placement.translation if x_live is None else x_live
                if not bulk:
                    x_d = reference.desired(k, q_d, v_d, desired_rows[n])
                concatenate((tau, q, v, x, c.e, c.tau_pd, c.tau_nn, c.tau_r, c.s), out=tails[n])
                add_t(t)
                add_rho(c.rho_hat)
                add_phi(getattr(c, "Phi_eff", c.Phi))
                th = c.theta_hat
                add_weight(sqrt(th.dot(th)) if th.size else 0.0)  # the float64 is a float
                add_lyap(lyap)
                tqv = states[n]
                n += 1
                rec.n = n
                if live:
                    if bulk:
                        x_d = None if x_ds is None else x_ds[i]
                    x = x.copy()  # a fresh array, as the observers always had
                    for obs in list(live):
                        _notify(live, obs, "on_step", k, t, q, x, x_d)
            else:
                concatenate((tau, q, v), out=scratch_tqv)
                tqv = scratch_tqv
            state_ok = tqv.dot(tqv) < state_limit2  # one sum of squares of tau, q and v
            if not state_ok or k % 64 == 0:
                bad = _diverged(q, v, tau, controller, k, state_ok)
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
    q: FloatArray,
    v: FloatArray,
    tau: FloatArray,
    controller: Controller,
    k: int,
    state_ok: bool = False,
) -> tuple[str, int | None] | None:
    """``(quantity, joint)`` when the state, torque or (every 64 steps) an estimate diverged.

    ``state_ok``: the caller knows ``|v|, |tau|, |q| < DIVERGENCE_LIMIT`` (it checked the sum
    of squares against ``_state_limit2()``) and wants the estimate test only.
    """
    limit2 = DIVERGENCE_LIMIT * DIVERGENCE_LIMIT
    if not state_ok and not v.dot(v) + tau.dot(tau) + q.dot(q) < limit2:  # NaN fails it
        for name, arr in (("v", v), ("tau", tau), ("q", q)):
            if not arr.dot(arr) < limit2:
                bad = ~np.isfinite(arr) | (np.abs(arr) > DIVERGENCE_LIMIT)
                return name, int(np.flatnonzero(bad)[0]) if bad.any() else None
    if k % 64 == 0 and controller.theta_hat.size:
        w = float(controller.theta_hat.dot(controller.theta_hat))
        if not math.isfinite(w) or not math.isfinite(controller.rho_hat):
            return "estimate", None
    return None


def _live_translation(model: pin.Model, data: pin.Data, fid: int, q: FloatArray) -> Any:
    """``data.oMf[fid].translation`` as an array over ``data``'s memory, or ``None``.

    Pinocchio's bindings hand out the placements of ``data`` by reference, so this array
    follows every ``pin.updateFramePlacement(model, data, fid)``, and the simulation loop
    saves the copy that ``.translation`` makes at each recorded step (a third of the cost of
    the end-effector position).  Checked rather than assumed: after the kinematics at ``q``
    the array must hold the frame's (non-zero) translation, else the loop copies it per step.
    """
    live = data.oMf[fid].translation
    pin.forwardKinematics(model, data, q)
    fresh = pin.updateFramePlacement(model, data, fid).translation
    return live if fresh.any() and np.array_equal(live, fresh) else None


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
    :meth:`cartesian` stacked), which costs a fraction of one call per step; the loop indexes
    the stacked arrays, and :meth:`_Recorder.put_desired` copies a chunk's ``q_d``, ``v_d``
    and ``x_d`` into the recorded rows at once.  Any other object with a ``sample(t)``
    method is called once per step, its arrays passed on untouched, and :meth:`desired`
    writes them into the recorded row.
    """

    CHUNK = 256

    def __init__(self, trajectory: Any, dt: float, robot: Robot) -> None:
        self.trajectory = trajectory
        self.dt = dt
        self.bulk = isinstance(trajectory, Trajectory)
        self.cartesian = getattr(trajectory, "cartesian", None)
        # kinematics data of its own: the loop's holds the measured x (see _live_translation)
        self.fk_model, self.fk_data = robot.model, robot.model.createData()
        self.fid = robot.ee_frame_id

    def chunk(self, k: int) -> tuple[int, int, Any, Any, Any, Any]:
        """``(start, size, q_d, v_d, a_d, x_d)`` for the ``size`` steps from ``start = k``,
        each indexed by ``step - start`` (``x_d``: ``None`` where the trajectory has no
        ``cartesian_many``, and for a per-step trajectory, which :meth:`desired` serves)."""
        if not self.bulk:
            q_d, v_d, a_d = self.trajectory.sample(k * self.dt)
            return k, 1, (q_d,), (v_d,), (a_d,), None
        ts = np.arange(k, k + self.CHUNK) * self.dt  # the floats k * dt of the loop
        q_d, v_d, a_d = self.trajectory.sample_many(ts)
        return k, self.CHUNK, q_d, v_d, a_d, self.trajectory.cartesian_many(ts)

    def desired(self, k: int, q_d: Any, v_d: Any, out: FloatArray) -> Any:
        """Write ``[q_d | v_d | x_d]`` of a per-step trajectory at step ``k`` into ``out``;
        return ``x_d`` as the trajectory gave it (for observers).

        ``x_d`` is ``cartesian(t)`` when the trajectory has that method (``None``, recorded as
        NaN, where it returns ``None``), else the forward kinematics of ``q_d``.
        """
        cartesian = self.cartesian
        if cartesian is not None:
            x_d = cartesian(k * self.dt)
        else:
            pin.forwardKinematics(self.fk_model, self.fk_data, q_d)
            x_d = pin.updateFramePlacement(self.fk_model, self.fk_data, self.fid).translation
        np.concatenate((q_d, v_d, _NO_X_D if x_d is None else x_d), out=out)
        return x_d


#: The recorded ``x_d`` of a trajectory without Cartesian targets.
_NO_X_D = np.full(3, np.nan)


class _Recorder:
    """Preallocated rows, one per sample, and lists for the scalars.

    The vector signals of a sample share one row, ordered for the simulation loop::

        q_d | v_d | x_d | tau | q | v | x | e | tau_pd | tau_nn | tau_r | s
        <- desired_rows ->|<------------------------ tails ----------------------->
                          |<-- states -->|

    The desired part comes a chunk of steps at a time from :meth:`put_desired` (or per step
    from :meth:`_Reference.desired`); the rest is one ``concatenate`` per sample, into
    :attr:`tails`; the divergence test is one dot product over :attr:`states`, ``tau | q |
    v`` (never ``x_d``, which may be NaN).  The extra last row, :attr:`scratch`, takes the
    ``tau | q | v`` of the steps that are not recorded.  :meth:`result` splits the rows into
    the named arrays.
    """

    _LAYOUT = ("q_d", "v_d", "x_d", "tau", "q", "v", "x", "e", "tau_pd", "tau_nn", "tau_r", "s")
    SCALARS = ("t", "rho_hat", "Phi", "weight_norm", "lyapunov")

    def __init__(self, robot: Robot, capacity: int, every: int) -> None:
        nq, nv = robot.nq, robot.nv
        self.n = 0
        self.capacity, self.every = capacity, every
        widths = {"q": nq, "q_d": nq, "x": 3, "x_d": 3}
        self.columns: dict[str, slice] = {}
        start = 0
        for name in self._LAYOUT:
            width = widths.get(name, nv)
            self.columns[name] = slice(start, start + width)
            start += width
        self.rows = np.zeros((capacity + 1, start))
        self.scratch = capacity
        tail = self.columns["tau"].start
        self.desired_rows = self.rows[:, :tail]
        self.tails = self.rows[:, tail:]
        self.states = self.rows[:, tail : self.columns["v"].stop]
        self.scalars: dict[str, list[float]] = {name: [] for name in self.SCALARS}

    def put_desired(self, k: int, q_d: Any, v_d: Any, x_d: Any) -> None:
        """Write ``q_d``, ``v_d`` and ``x_d`` (NaN if ``None``) of the recorded steps among
        ``k, k + 1, ...`` (one row of the arrays per step) into their samples' rows."""
        every = self.every
        first = -k % every  # index of the chunk's first recorded step
        n = (k + first) // every  # its sample
        rows = self.rows[n : self.capacity]
        count = min(len(rows), len(range(first, len(q_d), every)))
        rows = rows[:count]
        cols = self.columns
        rows[:, cols["q_d"]] = q_d[first::every][:count]
        rows[:, cols["v_d"]] = v_d[first::every][:count]
        rows[:, cols["x_d"]] = np.nan if x_d is None else x_d[first::every][:count]

    def result(self, meta: dict[str, Any], status: str) -> SimulationResult:
        n = self.n
        arrays = {name: self.rows[:n, cols].copy() for name, cols in self.columns.items()}
        for name, values in self.scalars.items():
            arrays[name] = np.array(values[:n], dtype=float)
        return SimulationResult(**arrays, meta=meta, status=status)
