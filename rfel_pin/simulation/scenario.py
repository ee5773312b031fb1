"""Named scenarios: the plant conditions of a study in one place (the paper's among them)."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from .. import _validation as check
from ..exceptions import InvalidInput, ShapeError, UnknownName
from ..robot import Robot
from .devices import Devices, Engine
from .disturbance import Noise, Sinusoids, Sum, paper_disturbance
from .plant import ENGINES, Plant
from .sensing import as_sensing, sensing_devices


@dataclass(frozen=True)
class Scenario:
    """Conditions of a run, applied to any robot by :meth:`plant`.

    Attributes:
        name: label for tables and files.
        dt: control period [s].
        duration: simulated time [s].
        friction_v: viscous friction ``F_v`` [N m s/rad], scalar or per joint; with
            ``friction_relative`` a rate [1/s] times each joint's inertia scale instead.
        friction_c: Coulomb friction ``F_c`` [N m]; with ``friction_relative`` an
            acceleration [rad/s^2] times each joint's inertia scale.
        friction_relative: scale the friction values by the joint inertia scale ``m_i``
            (median of ``M_ii``, :func:`~rfel_pin.controllers.defaults.robot_scales`), so one
            scenario fits a two-link arm and a Panda wrist alike and stays resolved by RK4.
        disturbance: ``"paper"`` (``[2 sin 3t, cos 5t]``), ``"none"``, or ``"relative"``
            (sinusoids of ``disturbance_scale`` times the effort limits at 3 and 5 rad/s).
        disturbance_scale: amplitude multiplier of the disturbance.
        noise_std: std of seeded noise added to the disturbance [N m] (0: none).
        parameter_scale: the plant's inertial parameters are the model's times this factor.
        parameter_error: relative spread of seeded per-body scale errors (0.2 = +-20 %).
        payload: point mass [kg] at the end effector of the plant.
        torque_limit: clip torques at the URDF effort limits.
        sensing: what stands between the arm and the controller: ``None`` (exact), a preset
            name of :data:`~rfel_pin.simulation.sensing.PRESETS` or a
            :class:`~rfel_pin.simulation.sensing.Sensing` (see
            :func:`~rfel_pin.simulation.sensing.sensing_devices` and docs/sensing.md).
        urdf_dynamics: the URDF's joint ``<dynamics damping>`` [N m s/rad] and
            ``friction`` [N m] (``robot.urdf_damping``, ``robot.urdf_friction``) are part of
            the plant, added to ``friction_v`` and ``friction_c`` (after their
            ``friction_relative`` scaling) on either engine: the Pinocchio plant integrates
            them as ``F_v qd + F_c tanh(qd / v_eps_i)`` (the widths of
            :func:`~rfel_pin.friction.coulomb_widths` at this ``dt``, which
            :meth:`plant` passes as the period), MuJoCo as joint ``damping`` and
            ``frictionloss``, as a URDF loaded into MuJoCo has them.  ``False`` leaves them
            out on both engines (``rfel-pin ... --no-urdf-dynamics``): the plant's friction is
            then ``friction_v`` and ``friction_c`` alone.  The controllers start their
            friction estimates from the same values with ``theta0="urdf"``.
        engine: what integrates the plant: ``"pinocchio"`` (:class:`Plant`, RK4) or
            ``"mujoco"`` (the same URDF in MuJoCo, docs/mujoco.md).
    """

    name: str = "ideal"
    dt: float = 1e-3
    duration: float = 10.0
    friction_v: Any = 0.0
    friction_c: Any = 0.0
    friction_relative: bool = False
    disturbance: str = "none"
    disturbance_scale: float = 1.0
    noise_std: float = 0.0
    parameter_scale: float = 1.0
    parameter_error: float = 0.0
    payload: float = 0.0
    torque_limit: bool = True
    sensing: Any = None
    urdf_dynamics: bool = True
    engine: str = "pinocchio"

    def __post_init__(self) -> None:
        """Check every field at once, so a bad scenario fails where it is written."""
        if self.engine not in ENGINES:
            raise UnknownName("engine", self.engine, ENGINES)
        check.positive("Scenario dt", self.dt)
        check.positive("Scenario duration", self.duration)
        for name in ("friction_v", "friction_c"):
            _non_negative_values(f"Scenario {name}", getattr(self, name))
        if self.disturbance not in DISTURBANCES:
            raise UnknownName("disturbance", self.disturbance, DISTURBANCES)
        check.positive("Scenario disturbance_scale", self.disturbance_scale, allow_zero=True)
        check.positive("Scenario noise_std", self.noise_std, allow_zero=True)
        check.positive("Scenario parameter_scale", self.parameter_scale)
        error = check.positive("Scenario parameter_error", self.parameter_error, allow_zero=True)
        if error >= 1.0:
            raise InvalidInput(
                f"Scenario parameter_error must be in [0, 1) (a relative spread: 0.2 = +-20 %), "
                f"else a body's mass could become <= 0; got {error}"
            )
        check.positive("Scenario payload", self.payload, allow_zero=True)
        as_sensing(self.sensing)  # an unknown preset or a wrong type fails here

    def with_(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (checked like the constructor's)."""
        unknown = sorted(set(changes) - {f.name for f in fields(self)})
        if unknown:
            raise UnknownName("Scenario field", unknown[0], [f.name for f in fields(self)])
        return replace(self, **changes)

    def true_robot(self, robot: Robot, seed: int = 0) -> Robot:
        """The plant's arm: parameters scaled or perturbed (seeded), payload added."""
        true = robot
        if self.parameter_scale != 1.0 or self.parameter_error:
            rng = np.random.default_rng(seed)
            pi = robot.parameters()
            scales = np.full(
                robot.n_bodies, check.positive("parameter_scale", self.parameter_scale)
            )
            if self.parameter_error:
                scales *= 1.0 + self.parameter_error * rng.choice([-1.0, 1.0], robot.n_bodies)
            pi = pi * np.repeat(scales, 10)  # a whole body scaled stays physically consistent
            true = robot.with_parameters(pi, name=robot.name)
        if self.payload:
            true = true.with_payload(self.payload)
        return true

    def plant(self, robot: Robot, seed: int = 0, engine: str | None = None) -> Engine:
        """The engine of this scenario for ``robot`` (the controller's model).

        Args:
            robot: the controller's model; the plant's arm is :meth:`true_robot`.
            seed: seed of the parameter errors and the noise.
            engine: ``"pinocchio"``, a :class:`Plant` (Pinocchio's dynamics, RK4), or
                ``"mujoco"``, a ``MujocoPlant`` of the same URDF (the ``mujoco`` extra);
                default :attr:`engine`.

        Raises:
            UnknownName: ``engine`` is not one of :data:`~rfel_pin.simulation.plant.ENGINES`.
        """
        engine = self.engine if engine is None else engine
        if engine not in ENGINES:
            raise UnknownName("engine", engine, ENGINES)
        if not isinstance(robot, Robot):
            raise InvalidInput(f"robot must be an rfel_pin.Robot; got {type(robot).__name__}")
        seed = check_seed(seed)
        n = robot.nv
        for name in ("friction_v", "friction_c"):
            size = np.size(getattr(self, name))
            if size not in (1, n):
                raise ShapeError(
                    f"Scenario {name} must be a scalar or have {n} entries (one per joint of "
                    f"{robot.name!r}); got {size} entries"
                )
        effort = np.where(robot.effort_limit > 0, robot.effort_limit, 1.0)
        fv = np.broadcast_to(np.asarray(self.friction_v, float), (n,))
        fc = np.broadcast_to(np.asarray(self.friction_c, float), (n,))
        if self.friction_relative:
            from ..controllers.defaults import robot_scales

            m = robot_scales(robot, self.dt).m
            fv, fc = fv * m, fc * m
        if self.urdf_dynamics:  # the URDF's <dynamics damping friction>, on top
            fv, fc = fv + robot.urdf_damping, fc + robot.urdf_friction
        if self.disturbance == "paper":
            d: Any = paper_disturbance().scaled(self.disturbance_scale)
            if n != 2:
                d = Sinusoids(
                    np.resize(d.amplitude, n), np.resize(d.omega, n), np.resize(d.phase, n)
                )
        elif self.disturbance == "relative":
            amp = self.disturbance_scale * effort
            d = Sinusoids(amp, np.resize([3.0, 5.0], n), np.resize([0.0, np.pi / 2], n))
        else:
            d = None
        if self.noise_std > 0:
            noise = Noise(self.noise_std, n, seed=seed, hold=self.dt)
            d = noise if d is None else Sum(d, noise)
        engine_class: Any = Plant
        if engine == "mujoco":
            from .mujoco_plant import MujocoPlant

            engine_class = MujocoPlant
        return engine_class(
            self.true_robot(robot, seed),
            friction_v=fv,
            friction_c=fc,
            disturbance=d,
            torque_limit=self.torque_limit,
            period=self.dt,
        )

    def devices(self, robot: Robot, seed: int = 0) -> Devices:
        """The sensor, estimator and actuator of this scenario for ``robot`` (seeded), from
        :attr:`sensing` (:func:`~rfel_pin.simulation.sensing.sensing_devices`): the ideal
        devices when it is ``None``."""
        if self.sensing is None:
            return Devices.ideal()
        return sensing_devices(self.sensing, robot, self.dt, seed)


#: Values of :attr:`Scenario.disturbance`.
DISTURBANCES = ("none", "paper", "relative")


def check_seed(seed: Any) -> int:
    """``seed`` as an ``int >= 0`` (what :func:`numpy.random.default_rng` accepts)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidInput(f"seed must be an integer >= 0; got {seed!r}")
    return int(seed)


def _non_negative_values(name: str, value: Any) -> None:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(
            f"{name} must be a number or one number per joint; got {value!r}"
        ) from exc
    if arr.ndim > 1:
        raise ShapeError(f"{name} must be a scalar or a per-joint vector; got shape {arr.shape}")
    if not np.isfinite(arr).all() or (arr < 0).any():
        raise InvalidInput(f"{name} must be finite and >= 0 on every joint; got {value!r}")


def paper_scenario(*, friction: bool = True, disturbance: bool = True) -> Scenario:
    """Section 4 of the paper with the values docs/math.md §11 assumes (the paper gives none).

    ``F_v = 2 N m s/rad`` and ``F_c = 1.5 N m`` per joint, ``d(t) = [2 sin 3t, cos 5t] N m``,
    ``dt = 1 ms``, 10 s; runs start at rest at ``q_d(0)``.  ``friction=False`` /
    ``disturbance=False`` give the ideal case of the comparison table.
    """
    name = (
        "paper"
        if friction and disturbance
        else "paper-ideal"
        if not (friction or disturbance)
        else "paper-partial"
    )
    return Scenario(
        name=name,
        dt=1e-3,
        duration=10.0,
        friction_v=2.0 if friction else 0.0,
        friction_c=1.5 if friction else 0.0,
        disturbance="paper" if disturbance else "none",
    )


def robustness_scenario() -> Scenario:
    """Any-arm check: inertial parameters +-20 % off (seeded per body) and friction scaled by
    each joint's inertia ``m_i`` (``F_v = 1.0 m_i``, ``F_c = 0.75 m_i``: on the two-link arm
    about the paper's 2 N m s/rad and 1.5 N m), 10 s."""
    return Scenario(
        name="robustness",
        parameter_error=0.2,
        friction_v=1.0,
        friction_c=0.75,
        friction_relative=True,
    )


# ---------------------------------------------------------------------- the default of an arm
def is_paper_arm(robot: Robot) -> bool:
    """Whether ``robot`` is the paper's two-link arm (by name and size, so also when it was
    loaded from the path of ``robots/twolink.urdf``)."""
    return bool(robot.name == "twolink" and robot.nv == 2)


def default_scenario(
    robot_or_name: Robot | str,
    *,
    friction: bool = True,
    disturbance: bool | None = None,
) -> Scenario:
    """The scenario an arm runs when none is given (``rfel-pin``, sweeps, the paper, compare).

    The paper's two-link arm gets :func:`paper_scenario` (``F_v = 2 N m s/rad``,
    ``F_c = 1.5 N m``, ``d(t) = [2 sin 3t, cos 5t] N m``).  Any other arm gets the friction of
    :func:`robustness_scenario`, scaled to each joint's inertia, without its parameter errors
    (the model is exact unless asked otherwise), and no disturbance unless ``disturbance``:
    then sinusoids of 2 % of the effort limits at 3 and 5 rad/s.  Both run 10 s at 1 ms, and
    both add the URDF's declared joint damping and friction to the plant
    (:attr:`Scenario.urdf_dynamics`; ``friction=False`` leaves those in).

    Args:
        robot_or_name: the arm, or a name of :func:`~rfel_pin.list_robots` or a URDF path
            (loaded to tell the paper's arm from others).
        friction: friction in the plant.
        disturbance: the torque disturbance; ``None``: on for the paper's arm, off otherwise.

    Returns:
        The scenario, named after what it contains (``"paper"``, ``"paper-ideal"``,
        ``"relative friction"``, ``"relative friction + disturbance"``, ``"ideal"``, ...).
    """
    if isinstance(robot_or_name, Robot):
        robot = robot_or_name
    elif isinstance(robot_or_name, str):
        from ..loading import load_robot

        robot = load_robot(robot_or_name)
    else:
        raise InvalidInput(
            f"default_scenario takes a Robot, a robot name or a URDF path; got {robot_or_name!r}"
        )
    paper = is_paper_arm(robot)
    if disturbance is None:
        disturbance = paper
    if paper:
        return paper_scenario(friction=friction, disturbance=disturbance)
    base = robustness_scenario()
    parts = (["relative friction"] if friction else []) + (["disturbance"] if disturbance else [])
    return base.with_(
        name=" + ".join(parts) if parts else "ideal",
        parameter_error=0.0,
        friction_v=base.friction_v if friction else 0.0,
        friction_c=base.friction_c if friction else 0.0,
        disturbance="relative" if disturbance else "none",
        disturbance_scale=0.02,
    )
