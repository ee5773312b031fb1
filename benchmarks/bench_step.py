"""Cost of one controller step next to the bare Pinocchio calls it cannot do without.

For each model of :data:`common.MODELS` and each controller (default gains, default basis:
the Pinocchio regressor with friction columns), at one seeded state, in microseconds per call:

* ``step`` — ``Controller.step(t, q, v, q_d, v_d, a_d)``, the public method: input checks,
  the torque's finiteness check and the copy of the result included;
* ``compute`` — ``Controller.compute``, what :func:`~rfel_pin.simulation.simulate` calls:
  the same checks, returning the period's immutable ``Signals`` (no copy of the torque);
* ``update`` — the controller's law on checked inputs (``Controller.update``, which
  ``compute`` calls), without the input checks, the finiteness check and the freezing of the
  record's arrays;
* ``floor`` — the bare Pinocchio calls of that controller on the same arrays: two
  ``computeJointTorqueRegressor`` for RobustFEL and AdaptiveFEL (the Slotine–Li regressor,
  docs/math.md §8), one for FEL, two ``rnea`` for ComputedTorque, none for PD.

The ratio is ``step / floor``.

Usage::

    .venv/bin/python benchmarks/bench_step.py [--models twolink panda] [--rounds 15]
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from typing import Any

import common
import pinocchio as pin

from rfel_pin.controllers import Controller, make_controller

CONTROLLERS = ("robust_fel", "adaptive_fel", "fel", "computed_torque", "pd")

#: The bare Pinocchio calls of each controller's step: (function name, count).
FLOOR = {
    "robust_fel": ("computeJointTorqueRegressor", 2),
    "adaptive_fel": ("computeJointTorqueRegressor", 2),
    "fel": ("computeJointTorqueRegressor", 1),
    "computed_torque": ("rnea", 2),
    "pd": (None, 0),
}


def _step_calls(ctrl: Controller, st: dict[str, Any]) -> dict[str, Callable[[], Any]]:
    q, v, q_d, v_d, a_d = st["q"], st["v"], st["q_d"], st["v_d"], st["a_d"]
    return {
        "step": lambda: ctrl.step(0.0, q, v, q_d, v_d, a_d),
        "compute": lambda: ctrl.compute(0.0, q, v, q_d, v_d, a_d),
        "update": lambda: ctrl.update(0.0, q, v, q_d, v_d, a_d),
    }


def bench_model(key: str, *, number: int, rounds: int) -> list[dict[str, Any]]:
    """Time every controller's step, compute, update and floor on model ``key``."""
    robot = common.model(key)
    st = common.random_state(robot)
    q, v, a_d = st["q"], st["v"], st["a_d"]
    model, data = robot.model, robot.model.createData()
    reg = lambda: pin.computeJointTorqueRegressor(model, data, q, v, a_d)  # noqa: E731
    rnea = lambda: pin.rnea(model, data, q, v, a_d)  # noqa: E731
    rows = []
    for name in CONTROLLERS:
        ctrl = make_controller(name, robot, dt=1e-3)
        calls: dict[str, Callable[[], Any]] = _step_calls(ctrl, st)
        fn, count = FLOOR[name]
        if fn == "computeJointTorqueRegressor":
            calls["bare"] = reg
        elif fn == "rnea":
            calls["bare"] = rnea
        theta = getattr(ctrl, "theta_hat", None)
        saved = None if theta is None else theta.copy()
        t = common.measure(calls, number=number, rounds=rounds)
        if saved is not None:
            ctrl.theta_hat = saved  # the timing loop learned; keep the state sane
        floor = t["bare"]["best"] * count if count else 0.0
        floor_median = t["bare"]["median"] * count if count else 0.0
        rows.append(
            {
                "model": key,
                "nv": robot.nv,
                "controller": name,
                "step_us": t["step"]["best"],
                "step_median_us": t["step"]["median"],
                "compute_us": t["compute"]["best"],
                "update_us": t["update"]["best"],
                "floor_us": floor,
                "floor_median_us": floor_median,
                "floor_calls": f"{count} x {fn}" if count else "none",
                "ratio": t["step"]["best"] / floor if floor else float("nan"),
            }
        )
    return rows


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    """One line per (model, controller)."""
    headers = [
        "model",
        "nv",
        "controller",
        "`step` [us]",
        "`compute` [us]",
        "`update` [us]",
        "bare Pinocchio floor",
        "floor [us]",
        "step / floor",
    ]
    body = [
        [
            r["model"],
            r["nv"],
            r["controller"],
            common.us(r["step_us"]),
            common.us(r["compute_us"]),
            common.us(r["update_us"]),
            r["floor_calls"],
            common.us(r["floor_us"]) if r["floor_us"] else "-",
            f"{r['ratio']:.2f}x" if r["floor_us"] else "-",
        ]
        for r in rows
    ]
    return common.table(headers, body)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--models", nargs="+", default=list(common.MODELS), choices=common.MODELS)
    parser.add_argument("--number", type=int, default=300, help="calls per round")
    parser.add_argument("--rounds", type=int, default=15, help="rounds (best is reported)")
    args = parser.parse_args(argv)
    rows = [r for k in args.models for r in bench_model(k, number=args.number, rounds=args.rounds)]
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
