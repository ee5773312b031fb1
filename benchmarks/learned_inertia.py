"""Why HybridDamping damps through the URDF's inertia, not the learned one (docs/math.md §9.13).

Runs RobustFEL's defaults on the Panda from rest on its circle under the paper's disturbance
without friction (the run in which the bound estimate burst when the hybrid damping
``k M Lambda edot`` used the learned inertia), and prints every 20 ms:

* ``||edot||_P`` [rad/s] and the hybrid damping's share ``k`` (:func:`~rfel_pin.controllers.
  parts.damping_share`, the period's ``Signals.extras["share"]``);
* ``rho_hat`` [N m];
* ``min eig M_hat``: the smallest eigenvalue of the symmetric part of the learned inertia
  ``M_hat(q_d)`` [kg m^2], the columns ``Y_SL(q_d, 0, 0, e_i) theta_hat - Y_SL(q_d, 0, 0, 0)
  theta_hat``; the URDF's ``M0(q_d)`` is positive definite;
* the slowest rate of the velocity error's sampled loop with each inertia, ``min Re eig(dt
  M(q)^-1 (K_D + k M_x(q_d) Lambda))`` for ``M_x = M_hat`` and ``M_x = M0``: below 0 the
  damping is negative and ``edot`` grows by about that fraction per step.

Usage::

    PYTHONPATH=$PWD .venv/bin/python benchmarks/learned_inertia.py
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import rfel_pin
from rfel_pin._validation import FloatArray
from rfel_pin.controllers import RobustFEL, Signals
from rfel_pin.simulation import paper_scenario, simulate
from rfel_pin.trajectories import CircleTrajectory

DT = 1e-3


def learned_inertia(ctrl: RobustFEL, q_d: np.ndarray) -> np.ndarray:
    """``M_hat(q_d)`` of the weights ``theta_hat``, (nv, nv), from the basis's regressor."""
    nv = ctrl.robot.nv
    zero = np.zeros(nv)
    bias = ctrl.basis.slotine_li(q_d, zero, zero, zero) @ ctrl.theta_hat
    columns = [
        ctrl.basis.slotine_li(q_d, zero, zero, unit) @ ctrl.theta_hat - bias for unit in np.eye(nv)
    ]
    return np.column_stack(columns)


def slowest_rate(ctrl: RobustFEL, q: np.ndarray, damping: np.ndarray) -> float:
    """``min Re eig(dt M(q)^-1 damping)``: the velocity error's slowest per-step decay."""
    gain = DT * np.linalg.solve(ctrl.robot.mass_matrix(q), damping)
    return float(np.linalg.eigvals(gain).real.min())


class Logged(RobustFEL):
    """RobustFEL's defaults, logging the figures of the module docstring (nothing changed)."""

    rows: list[tuple[float, ...]]

    def update(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        q_d: FloatArray,
        v_d: FloatArray,
        a_d: FloatArray,
    ) -> Signals:
        sig = super().update(t, q, v, q_d, v_d, a_d)
        if self.steps % 20 == 0:
            e_dot = sig.e_dot
            e_dot_norm = math.sqrt(e_dot @ self.P @ e_dot)
            k = sig.extras["share"]  # damping_share(||edot||_P, the noise band)
            m_hat = learned_inertia(self, q_d)
            m0 = self.robot.mass_matrix(q_d)
            self.rows.append(
                (
                    t,
                    e_dot_norm,
                    k,
                    sig.rho_hat,
                    float(np.linalg.eigvalsh(0.5 * (m_hat + m_hat.T)).min()),
                    slowest_rate(self, q, self.K_D + k * m_hat @ self.Lambda),
                    slowest_rate(self, q, self.K_D + k * m0 @ self.Lambda),
                )
            )
        return sig


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=1.0, help="[s]")
    args = parser.parse_args()
    robot = rfel_pin.load_robot("panda")
    ctrl = Logged(robot, dt=DT)
    ctrl.rows = []
    result = simulate(
        robot, ctrl, CircleTrajectory(robot), args.duration,
        scenario=paper_scenario(friction=False), on_divergence="stop",
    )  # fmt: skip
    print(f"status {result.status}, max rho_hat {result.rho_hat.max():.3g} N m")
    print("| t [s] | edot_P | k | rho_hat | min eig M_hat | rate, M_hat | rate, M0 |")
    print("|---|---|---|---|---|---|---|")
    for row in ctrl.rows:
        print("| " + " | ".join(f"{x:.3g}" for x in row) + " |")


if __name__ == "__main__":
    main()
