"""Named scenarios: the plant conditions of a study in one place (the paper's among them)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .. import _validation as check
from ..robot import Robot
from .disturbance import Noise, Sinusoids, Sum, paper_disturbance
from .plant import Plant


@dataclass(frozen=True)
class Scenario:
    """Conditions of a run, applied to any robot by :meth:`plant`.

    Attributes:
        name: label for tables and files.
        dt: control period [s].
        duration: simulated time [s].
        friction_v: viscous friction ``F_v`` [N m s/rad], scalar or per joint; with
            ``friction_relative`` a fraction of each joint's effort limit per rad/s instead.
        friction_c: Coulomb friction ``F_c`` [N m] (or a fraction of the effort limit).
        friction_relative: interpret the friction values relative to the effort limits
            (so one scenario fits a two-link arm and a Panda wrist alike).
        disturbance: ``"paper"`` (``[2 sin 3t, cos 5t]``), ``"none"``, or ``"relative"``
            (sinusoids of ``disturbance_scale`` times the effort limits at 3 and 5 rad/s).
        disturbance_scale: amplitude multiplier of the disturbance.
        noise_std: std of seeded noise added to the disturbance [N m] (0: none).
        parameter_scale: the plant's inertial parameters are the model's times this factor.
        parameter_error: relative spread of seeded per-body scale errors (0.2 = +-20 %).
        payload: point mass [kg] at the end effector of the plant.
        torque_limit: clip torques at the URDF effort limits.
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

    def with_(self, **changes: Any) -> Scenario:
        """A copy with some fields changed."""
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

    def plant(self, robot: Robot, seed: int = 0) -> Plant:
        """The :class:`Plant` of this scenario for ``robot`` (the controller's model)."""
        n = robot.nv
        effort = np.where(robot.effort_limit > 0, robot.effort_limit, 1.0)
        fv = np.broadcast_to(np.asarray(self.friction_v, float), (n,))
        fc = np.broadcast_to(np.asarray(self.friction_c, float), (n,))
        if self.friction_relative:
            fv, fc = fv * effort, fc * effort
        if self.disturbance == "paper":
            d: Any = paper_disturbance().scaled(self.disturbance_scale)
            if n != 2:
                d = Sinusoids(
                    np.resize(d.amplitude, n), np.resize(d.omega, n), np.resize(d.phase, n)
                )
        elif self.disturbance == "relative":
            amp = self.disturbance_scale * effort
            d = Sinusoids(amp, np.resize([3.0, 5.0], n), np.resize([0.0, np.pi / 2], n))
        elif self.disturbance == "none":
            d = None
        else:
            raise check.InvalidInput(
                f"disturbance must be 'paper', 'relative' or 'none'; got {self.disturbance!r}"
            )
        if self.noise_std > 0:
            noise = Noise(self.noise_std, n, seed=seed, hold=self.dt)
            d = noise if d is None else Sum(d, noise)
        return Plant(
            self.true_robot(robot, seed),
            friction_v=fv,
            friction_c=fc,
            disturbance=d,
            torque_limit=self.torque_limit,
        )


def paper_scenario(*, friction: bool = True, disturbance: bool = True) -> Scenario:
    """Section 4 of the paper with MATH.md's values (the paper gives none).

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
    """Any-arm check: inertial parameters +-20 % off (seeded per body), friction relative to
    the effort limits (``F_v`` 1 %/(rad/s), ``F_c`` 1 % of the limit), 10 s."""
    return Scenario(
        name="robustness",
        parameter_error=0.2,
        friction_v=0.01,
        friction_c=0.01,
        friction_relative=True,
    )
