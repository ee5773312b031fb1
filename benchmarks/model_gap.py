"""Where RobustFEL's model on the desired trajectory differs from the measured one.

Runs RobustFEL on the synthetic 12-joint continuous chain of ``tests/test_urdf_stress.py``
(nominal plant, exact sensors, the default circle, 4 s) and splits the mismatch
``(Y_SL(q, v, v_r, a_r) - Y_SL(q_d, v_d, v_d, a_d)) theta_hat`` into the change of each
argument in turn, in the ``P^-1`` norm of the robust term [N m] (docs/math.md §9.12, §9.13):

* ``q``: ``q_d`` -> ``q`` (inertia and gravity at the measured pose);
* ``v_r``: ``v_d`` -> ``v_r`` (the reference velocity, ``Lambda e``);
* ``Cv``: ``v_d`` -> ``v`` in the Coriolis term;
* ``M Lambda edot``: ``a_d`` -> ``a_r``;

next to ``||K_D s||``, ``||e||``, ``||edot||`` and ``rho_hat``.

``--parts`` chooses RobustFEL's parts: ``default`` (``DEFAULT_PARTS``: the desired
regressor and the hybrid damping), ``desired`` (``without(DEFAULT_PARTS, HybridDamping)``) or
``measured`` (``without(DEFAULT_PARTS, DesiredRegressor, HybridDamping)``: Y at the measured
state, the paper's).

Usage::

    python benchmarks/model_gap.py                      # the default parts
    python benchmarks/model_gap.py --parts desired      # the desired regressor alone
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import urdf_models as um  # noqa: E402  (the synthetic models of the tests)

from rfel_pin import CircleTrajectory, RobustFEL, load_robot, simulate  # noqa: E402
from rfel_pin.controllers import Signals  # noqa: E402
from rfel_pin.controllers.parts import (  # noqa: E402
    DEFAULT_PARTS,
    DesiredRegressor,
    HybridDamping,
    Part,
    without,
)

TIMES = (0.0, 0.1, 0.5, 1.0, 2.0, 3.0, 3.9)

#: ``--parts``: RobustFEL's parts by name.
PARTS: dict[str, tuple[Part, ...]] = {
    "default": DEFAULT_PARTS,
    "desired": without(DEFAULT_PARTS, HybridDamping),
    "measured": without(DEFAULT_PARTS, DesiredRegressor, HybridDamping),
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", default="default", choices=tuple(PARTS))
    parser.add_argument("--joints", type=int, default=12)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot(um.write(Path(tmp) / "chain.urdf", um.continuous_chain(args.joints)))
    ctrl = RobustFEL(robot, dt=1e-3, parts=PARTS[args.parts])
    p_inv = np.linalg.inv(ctrl.P)
    rows: list[tuple[float, ...]] = []
    update = ctrl.update

    def norm(x: np.ndarray) -> float:
        return math.sqrt(float(x @ p_inv @ x))

    def logged(
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        q_d: np.ndarray,
        v_d: np.ndarray,
        a_d: np.ndarray,
    ) -> Signals:
        theta = ctrl.theta_hat.copy()
        e, e_dot, _, v_r, a_r = ctrl.reference_signals(q, v, q_d, v_d, a_d)

        def model(*x: np.ndarray) -> np.ndarray:
            return ctrl.basis.slotine_li(*x).copy() @ theta

        y = [
            model(q_d, v_d, v_d, a_d),
            model(q, v_d, v_d, a_d),
            model(q, v_d, v_r, a_d),
            model(q, v, v_r, a_d),
            model(q, v, v_r, a_r),
        ]
        sig = update(t, q, v, q_d, v_d, a_d)
        gaps = [norm(y[i + 1] - y[i]) for i in range(4)]
        rows.append(
            (t, *gaps, norm(sig.tau_pd), math.sqrt(e @ e), math.sqrt(e_dot @ e_dot), sig.rho_hat)
        )
        return sig

    ctrl.update = logged  # type: ignore[method-assign]
    result = simulate(robot, ctrl, CircleTrajectory(robot), 4.0, on_divergence="stop")
    print(
        f"{args.joints}-joint chain, parts {args.parts!r}: {result.status}, last-period "
        f"Cartesian RMS {result.metrics()['rms_cart_last'] * 1e3:.3f} mm, "
        f"max rho_hat {result.rho_hat.max():.3g}"
    )
    print("t [s] | q | v_r | Cv | M Lambda edot | ||K_D s|| | ||e|| | ||edot|| | rho_hat")
    table = np.array(rows)
    for t in TIMES:
        i = min(int(np.searchsorted(table[:, 0], t)), len(table) - 1)
        print(" | ".join(f"{x:.3g}" for x in table[i]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
