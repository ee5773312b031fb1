"""Where a control period's time goes, on the working tree: RobustFEL's step by part and by
hook, what each part costs, and ``simulate``'s loop by part.

Every figure is wall time per control period [us] (``time.perf_counter``: on a shared machine,
compare figures of one run), the median over ``--runs`` runs (and its min-max), each run one
``simulate`` of ``--duration`` s on

* ``twolink``: the paper scenario (friction, disturbance) on the paper's circle;
* ``panda``: the robustness scenario (+-20 % parameters, friction) on its default circle;

RobustFEL at ``dt = 1 ms``.  A part of the loop is timed by a wrapper set around it for the
run (an instance attribute, or a class or module attribute restored afterwards); the first line
gives what a wrapper itself costs, which each timed part includes (and a stage includes the
wrappers of the stages timed inside it).  Three tables:

* **the step by hook** (default parts): ``Controller.compute`` (what ``simulate`` calls), its
  input checks and the rest around :meth:`~rfel_pin.controllers.RobustFEL.update`, and inside
  ``update`` the law's own calls (``reference_signals``, the bound regressor (15), the robust
  term (19)), every hook of every part it calls (``NoiseBand.band``,
  ``DesiredRegressor.regressor``, ``HybridDamping.damping`` (its ``crba``), ...) and the
  rest of ``update`` (the products of (10), (20), (21), the ``Signals`` record); then
  ``report_saturation``, which ``simulate`` calls after ``compute``, and in it
  ``SaturationFreeze.saturation``;
* **each part's cost**: the controller's time per period (``compute``) with
  ``DEFAULT_PARTS``, with ``parts=()`` (Theorem 1 as stated) and with the default less one
  part: a part's cost includes what it changes elsewhere (without ``NoiseBand`` the band is 0,
  so ``HybridDamping`` runs its ``crba`` at every period instead of only outside the band);
  Theorem 1 as stated may diverge before the run's end on the Panda, the figure is then over
  the periods it ran;
* **simulate's loop by part**: the controller, the plant's ``_advance``, the recorder, the
  end effector's kinematics, the divergence test and the rest (the loop itself, the
  trajectory's samples, the devices, saturation, the estimates' finiteness test).

Usage::

    PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_step_parts.py [--runs 5] [--duration 1]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import rfel_pin
from rfel_pin.controllers import RobustFEL
from rfel_pin.controllers import robust as robust_module
from rfel_pin.controllers.parts import (
    DEFAULT_PARTS,
    HOOKS,
    FrictionIdentifier,
    Part,
    implements,
    without,
)
from rfel_pin.simulation import paper_scenario, recording, robustness_scenario, simulate
from rfel_pin.simulation.divergence import DivergenceLimits
from rfel_pin.trajectories import CircleTrajectory

ARMS = ("twolink", "panda")
DT = 1e-3
#: The clock: the wall clock's ``perf_counter`` (the process's CPU clock costs a system call,
#: about 1.5 us, too much beside a hook of a few us).
CLOCK = time.perf_counter

#: The hooks ``update`` calls at every period (``build``, ``reset``, ``start``, ``derive`` and
#: ``norm`` run at construction, at the first step or when a gain changes).
STEP_HOOKS = tuple(
    h for h in HOOKS if h not in ("build", "reset", "start", "derive", "norm", "saturation")
)

Rows = list[tuple[str, list[float]]]


def _arm(name: str) -> tuple[Any, Any, Any]:
    robot = rfel_pin.load_robot(name)
    if name == "twolink":
        return robot, paper_scenario(), CircleTrajectory.paper(robot)
    return robot, robustness_scenario(), CircleTrajectory(robot)


def _timed(key: str, f: Callable[..., Any], spent: dict[str, float]) -> Callable[..., Any]:
    """``f`` with its CPU time added to ``spent[key]``."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = CLOCK()
        out = f(*args, **kwargs)
        spent[key] += CLOCK() - t0
        return out

    return wrapper


def _cell(times: Sequence[float]) -> str:
    return f"{statistics.median(times):.2f} ({min(times):.2f}-{max(times):.2f})"


def wrapper_cost(runs: int, calls: int = 20000) -> list[float]:
    """The time [us] a timing wrapper adds to a call, per run (wrapped minus bare no-op)."""

    def noop() -> None:
        return None

    spent = {"noop": 0.0}
    wrapped = _timed("noop", noop, spent)
    out = []
    for _ in range(runs):
        t0 = CLOCK()
        for _ in range(calls):
            noop()
        bare = CLOCK() - t0
        t0 = CLOCK()
        for _ in range(calls):
            wrapped()
        out.append((CLOCK() - t0 - bare) / calls * 1e6)
    return out


def _hook_labels(parts: Iterable[Part]) -> list[tuple[Part, str, str]]:
    """``(part, hook, label)`` for every per-period hook the parts implement, in the law's
    order."""
    parts = tuple(parts)
    return [
        (part, hook, f"{type(part).__name__}.{hook}")
        for hook in STEP_HOOKS
        for part in parts
        if implements(part, hook)
    ]


def step_by_hook(name: str, runs: int, duration: float) -> Rows:
    """RobustFEL's period by stage, in ``simulate`` (see the module docstring)."""
    robot, scenario, circle = _arm(name)
    probe = RobustFEL(robot, dt=DT).parts
    labels = [label for _, _, label in _hook_labels(probe)]
    told = [f"{type(p).__name__}.saturation" for p in probe if implements(p, "saturation")]
    law = ("reference_signals", "bound_regressor (15)", "robust_term (19)")
    keys = ("compute", "update", *law, *labels, "report_saturation", *told)
    results: dict[str, list[float]] = {
        k: []
        for k in (
            "compute (what simulate calls)",
            "  checks and record (compute - update)",
            "  update",
            *(f"    {k}" for k in (*law, *labels)),
            "    rest of update",
            "report_saturation",
            *(f"  {k}" for k in told),
        )
    }
    saved = {f: getattr(robust_module, f) for f in ("bound_regressor", "robust_term")}
    for run in range(runs + 1):  # the first run warms up and is not kept
        spent = dict.fromkeys(keys, 0.0)
        calls = {"n": 0}
        ctrl = RobustFEL(robot, dt=DT)
        compute = ctrl.compute

        def counted(
            *args: Any, _compute: Callable[..., Any] = compute, _calls: dict[str, int] = calls
        ) -> Any:
            _calls["n"] += 1
            return _compute(*args)

        ctrl.compute = _timed("compute", counted, spent)  # type: ignore[method-assign]
        ctrl.update = _timed("update", ctrl.update, spent)  # type: ignore[method-assign]
        ctrl.reference_signals = _timed(  # type: ignore[method-assign]
            "reference_signals", ctrl.reference_signals, spent
        )
        ctrl.report_saturation = _timed(  # type: ignore[method-assign]
            "report_saturation", ctrl.report_saturation, spent
        )
        for part, hook, label in _hook_labels(ctrl.parts):
            setattr(part, hook, _timed(label, getattr(part, hook), spent))
        for part in ctrl.parts:
            if implements(part, "saturation"):
                label = f"{type(part).__name__}.saturation"
                part.saturation = _timed(label, part.saturation, spent)  # type: ignore[method-assign]
        try:
            robust_module.bound_regressor = _timed(
                "bound_regressor (15)", saved["bound_regressor"], spent
            )
            robust_module.robust_term = _timed("robust_term (19)", saved["robust_term"], spent)
            simulate(robot, ctrl, circle, duration, scenario=scenario, on_divergence="stop")
        finally:
            for f, value in saved.items():
                setattr(robust_module, f, value)
        if not run:
            continue
        us = {k: v / max(calls["n"], 1) * 1e6 for k, v in spent.items()}
        inside = sum(us[k] for k in (*law, *labels))
        results["compute (what simulate calls)"].append(us["compute"])
        results["  checks and record (compute - update)"].append(us["compute"] - us["update"])
        results["  update"].append(us["update"])
        for k in (*law, *labels):
            results[f"    {k}"].append(us[k])
        results["    rest of update"].append(us["update"] - inside)
        results["report_saturation"].append(us["report_saturation"])
        for k in told:
            results[f"  {k}"].append(us[k])
    return list(results.items())


def variants() -> list[tuple[str, tuple[Part, ...]]]:
    """The parts compared by :func:`part_costs`, by label."""
    out = [
        ("DEFAULT_PARTS", DEFAULT_PARTS),
        ("parts=() (Theorem 1 as stated)", ()),
        ("with FrictionIdentifier (not a default)", (*DEFAULT_PARTS, FrictionIdentifier())),
    ]
    return out + [
        (f"without {type(p).__name__}", without(DEFAULT_PARTS, type(p))) for p in DEFAULT_PARTS
    ]


def part_costs(name: str, runs: int, duration: float) -> Rows:
    """The controller's time per period [us] for each of :func:`variants`, in ``simulate``;
    the variants interleaved run by run."""
    robot, scenario, circle = _arm(name)
    results: dict[str, list[float]] = {label: [] for label, _ in variants()}
    for run in range(runs + 1):  # the first run warms up and is not kept
        for label, parts in variants():
            spent = {"compute": 0.0}
            calls = {"n": 0}
            ctrl = RobustFEL(robot, dt=DT, parts=parts)
            compute = ctrl.compute

            def counted(
                *args: Any, _compute: Callable[..., Any] = compute, _calls: dict[str, int] = calls
            ) -> Any:
                _calls["n"] += 1
                return _compute(*args)

            ctrl.compute = _timed("compute", counted, spent)  # type: ignore[method-assign]
            simulate(robot, ctrl, circle, duration, scenario=scenario, on_divergence="stop")
            if run:
                results[label].append(spent["compute"] / max(calls["n"], 1) * 1e6)
    return list(results.items())


#: The parts of simulate's loop timed on their classes (``simulate`` makes their instances).
CLASS_PARTS: dict[str, tuple[Any, str]] = {
    "recorder (Recorder.add)": (recording.Recorder, "add"),
    "end effector (EndEffector.position)": (recording.EndEffector, "position"),
    "divergence test (DivergenceLimits.exceeded)": (DivergenceLimits, "exceeded"),
}


def simulate_parts(name: str, runs: int, duration: float) -> Rows:
    """Per part of ``simulate``'s loop, the time per step [us], one list entry per run."""
    robot, scenario, circle = _arm(name)
    steps = int(round(duration / DT)) + 1
    timed = ("controller (compute, report_saturation)", "plant (_advance)", *CLASS_PARTS)
    results: dict[str, list[float]] = {part: [] for part in (*timed, "rest", "total")}
    for run in range(runs + 1):  # the first run warms up and is not kept
        spent = dict.fromkeys(timed, 0.0)
        controller, plant = RobustFEL(robot, dt=DT), scenario.plant(robot, 0)
        key = "controller (compute, report_saturation)"
        controller.compute = _timed(key, controller.compute, spent)  # type: ignore[method-assign]
        controller.report_saturation = _timed(  # type: ignore[method-assign]
            key, controller.report_saturation, spent
        )
        plant._advance = _timed("plant (_advance)", plant._advance, spent)
        saved = {part: getattr(owner, attr) for part, (owner, attr) in CLASS_PARTS.items()}
        try:
            for part, (owner, attr) in CLASS_PARTS.items():
                setattr(owner, attr, _timed(part, saved[part], spent))
            t0 = CLOCK()
            simulate(robot, controller, circle, duration, plant=plant)
            total = CLOCK() - t0
        finally:
            for part, (owner, attr) in CLASS_PARTS.items():
                setattr(owner, attr, saved[part])
        if run:
            for part in timed:
                results[part].append(spent[part] / steps * 1e6)
            results["rest"].append((total - sum(spent.values())) / steps * 1e6)
            results["total"].append(total / steps * 1e6)
    return list(results.items())


def _table(title: str, tables: list[Rows]) -> None:
    print(f"\n| {title} | " + " | ".join(ARMS) + " |")
    print("|---|" + "---|" * len(ARMS))
    for i, (label, _) in enumerate(tables[0]):
        cells = " | ".join(_cell(t[i][1]) for t in tables)
        print(f"| {label.replace('  ', '&nbsp;&nbsp;')} | {cells} |")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=5, help="runs per figure")
    parser.add_argument("--duration", type=float, default=1.0, help="simulated s per run")
    parser.add_argument(
        "--only", choices=("hooks", "parts", "simulate"), default=None, help="one table"
    )
    args = parser.parse_args(argv)
    print(
        f"Wall time per period [us], median (min-max) of {args.runs} runs of {args.duration:g} s; "
        f"a timing wrapper adds {_cell(wrapper_cost(args.runs))} us to each timed call"
    )
    if args.only in (None, "hooks"):
        _table(
            "RobustFEL's period by hook (default parts)",
            [step_by_hook(arm, args.runs, args.duration) for arm in ARMS],
        )
    if args.only in (None, "parts"):
        _table(
            "RobustFEL's compute per period, by parts",
            [part_costs(arm, args.runs, args.duration) for arm in ARMS],
        )
    if args.only in (None, "simulate"):
        _table(
            "part of `simulate`, per step",
            [simulate_parts(arm, args.runs, args.duration) for arm in ARMS],
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
