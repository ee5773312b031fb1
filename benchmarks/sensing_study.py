"""Real sensing in a user's own loop: error and torque smoothness per controller and preset.

The loop is the one a user writes around :meth:`~rfel_pin.Controller.step` (issue 14), with
the public API only: a :class:`~rfel_pin.Plant` advanced one control period at a time, and the
sensor, estimator and actuator of a sensing preset
(:func:`~rfel_pin.simulation.sensing.sensing_devices`)::

    q_m, v_m = sensor.measure(t, q, v)
    q_hat, v_hat = estimator.update(t, q_m, v_m)
    tau_cmd = controller.step(t, q_hat, v_hat, q_d, v_d, a_d)
    tau, clipped = plant.saturate(actuator.apply(t, tau_cmd))
    controller.report_saturation(clipped)
    q, v = plant.advance(q, v, tau, t, dt, substeps)

Plant: the controller's URDF with 0.5 N m s/rad of viscous friction on every joint and the
URDF effort limits; trajectory: the paper's circle on the two-link arm, the default circle
elsewhere; runs start at rest at ``q_d(0)``; default gains everywhere, each controller built
with ``loop=`` the loop its preset's devices make (:meth:`Devices.loop
<rfel_pin.simulation.devices.Devices.loop>`, as :func:`~rfel_pin.simulation.simulate`
declares it).  Figures per run:

* ``rms``: RMS over the last trajectory period of the true joint error ``||q_d - q||`` [rad];
* ``tv``: torque total variation per step, mean of ``||tau_k+1 - tau_k||_1`` over the run, of
  the commanded torque [N m];
* ``theta``, ``a``: largest ``||theta_hat - theta0||`` and ``||a_hat||`` over the run.

Examples::

    .venv/bin/python benchmarks/sensing_study.py                       # the grid, 30 s
    .venv/bin/python benchmarks/sensing_study.py --write               # + docs/sensing.md table
    .venv/bin/python benchmarks/sensing_study.py --arms twolink --presets encoder16
    .venv/bin/python benchmarks/sensing_study.py --long 600 --arms twolink --presets franka

``--write`` replaces the table between the markers of docs/sensing.md and draws
docs/figures/sensing.png; ``--long`` prints the estimates per 60 s window of one RobustFEL run.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rfel_pin import PD, CircleTrajectory, ComputedTorque, Plant, RobustFEL, load_robot
from rfel_pin.controllers.parts import (
    DEFAULT_PARTS,
    DesiredRegressor,
    HybridDamping,
    NoiseBand,
    WeightLeak,
    without,
)
from rfel_pin.exceptions import RfelError
from rfel_pin.simulation.sensing import PRESETS, as_sensing, sensing_devices

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "sensing.md"
FIGURE = ROOT / "docs" / "figures" / "sensing.png"
MARKERS = {
    "table": ("<!-- sensing-table:begin -->", "<!-- sensing-table:end -->"),
    "ablation": ("<!-- sensing-ablation:begin -->", "<!-- sensing-ablation:end -->"),
}
#: The runs of the ablation: RobustFEL before, each half of the fix, and both.
ABLATION = (
    "robust_fel_before",
    "robust_fel_desired_only",
    "robust_fel_noise_only",
    "robust_fel_desired",
    "robust_fel",
)

ARMS = ("twolink", "panda", "ur5")
STUDY_PRESETS = ("exact", "encoder16", "franka", "ur")
FRICTION_V = 0.5  # [N m s/rad], every joint

#: The controllers of the study: name -> (class, keyword arguments).
_MEASURED = (DesiredRegressor, HybridDamping)  # the regressor on the measured state

CONTROLLERS: dict[str, tuple[type, dict[str, Any]]] = {
    "pd": (PD, {}),
    "computed_torque": (ComputedTorque, {}),
    "robust_fel": (RobustFEL, {}),
    # RobustFEL before the noise band: the regressor on the measured state, no noise band
    "robust_fel_before": (RobustFEL, {"parts": without(DEFAULT_PARTS, *_MEASURED, NoiseBand)}),
    # each half of the fix alone (the ablation of docs/sensing.md)
    "robust_fel_desired_only": (
        RobustFEL,
        {"parts": without(DEFAULT_PARTS, HybridDamping, NoiseBand)},
    ),
    "robust_fel_noise_only": (RobustFEL, {"parts": without(DEFAULT_PARTS, *_MEASURED)}),
    # the defaults with the model on the desired trajectory alone, without the hybrid damping
    "robust_fel_desired": (RobustFEL, {"parts": without(DEFAULT_PARTS, HybridDamping)}),
    # the defaults without the weights' leak inside the noise band
    "robust_fel_no_leak": (RobustFEL, {"parts": without(DEFAULT_PARTS, WeightLeak)}),
}

#: The controllers of the main table.
MAIN = ("pd", "computed_torque", "robust_fel", "robust_fel_before")


@dataclass
class LoopResult:
    """Figures of one run of :func:`user_loop` (see the module docstring)."""

    arm: str
    preset: str
    controller: str
    rms: float
    tv: float
    tv_parts: dict[str, float]
    theta: float
    a: float
    diverged_at: float | None
    windows: list[dict[str, float]]


def trajectory(robot: Any) -> CircleTrajectory:
    """The paper's circle on the two-link arm, the default circle elsewhere."""
    if robot.name == "twolink":
        return CircleTrajectory.paper(robot)
    return CircleTrajectory(robot)


def user_loop(
    arm: str,
    preset: str,
    controller: str,
    duration: float = 30.0,
    seed: int = 0,
    window: float = 60.0,
) -> LoopResult:
    """One run of the loop of the module docstring; ``window`` [s]: the estimates' maxima are
    also kept per window of that length (the drift test of ``--long``)."""
    robot = load_robot(arm)
    spec = as_sensing(preset)
    dt = spec.dt or 1e-3
    devices = sensing_devices(spec, robot, dt, seed)
    cls, kwargs = CONTROLLERS[controller]
    ctrl = cls(robot, dt=dt, loop=devices.loop(dt), **kwargs)  # the loop the devices make
    plant = Plant(robot, friction_v=FRICTION_V)
    sensor, estimator, actuator = devices
    traj = trajectory(robot)
    q_d, _, _ = traj.sample(0.0)
    q, v = np.array(q_d, dtype=float), np.zeros(robot.nv)
    substeps = plant.auto_substeps(q, dt)
    steps = int(round(duration / dt))
    assert traj.period is not None  # a circle has a period
    last = steps - int(round(traj.period / dt))
    theta0 = getattr(ctrl, "theta0", None)
    sq_err, tv, prev = 0.0, 0.0, None
    parts = {"tau_pd": 0.0, "tau_nn": 0.0, "tau_r": 0.0}
    prev_parts: dict[str, np.ndarray] = {}
    theta_max = a_max = 0.0
    windows: list[dict[str, float]] = []
    w_theta = w_a = 0.0
    per_window = int(round(window / dt))
    diverged_at = None
    for k in range(steps):
        t = k * dt
        q_d, v_d, a_d = traj.sample(t)
        if k >= last:
            e = q_d - q
            sq_err += float(e @ e)
        q_m, v_m = sensor.measure(t, q, v)
        q_hat, v_hat = estimator.update(t, q_m, v_m)
        try:
            tau_cmd = ctrl.step(t, q_hat, v_hat, q_d, v_d, a_d)
        except RfelError:
            diverged_at = t
            break
        if prev is not None:
            tv += float(np.abs(tau_cmd - prev).sum())
            for name in parts:  # the controller's terms (zeros where it has none)
                parts[name] += float(np.abs(getattr(ctrl, name) - prev_parts[name]).sum())
        prev = tau_cmd
        prev_parts = {name: getattr(ctrl, name).copy() for name in parts}
        tau, clipped = plant.saturate(actuator.apply(t, tau_cmd))
        ctrl.report_saturation(clipped)
        q, v = plant.advance(q, v, tau, t, dt, substeps)
        if not (np.isfinite(q).all() and np.isfinite(v).all()) or np.abs(v).max() > 1e3:
            diverged_at = t
            break
        if theta0 is not None:
            w_theta = max(w_theta, float(np.linalg.norm(ctrl.theta_hat - theta0)))
            w_a = max(w_a, float(np.linalg.norm(ctrl.a_hat)))
        if (k + 1) % per_window == 0:
            windows.append({"t": (k + 1) * dt, "theta": w_theta, "a": w_a})
            theta_max, a_max = max(theta_max, w_theta), max(a_max, w_a)
            w_theta = w_a = 0.0
    theta_max, a_max = max(theta_max, w_theta), max(a_max, w_a)
    n_last = steps - last
    return LoopResult(
        arm=arm,
        preset=preset,
        controller=controller,
        rms=math.sqrt(sq_err / n_last) if diverged_at is None else math.nan,
        tv=tv / max(steps - 1, 1) if diverged_at is None else math.nan,
        tv_parts={name: value / max(steps - 1, 1) for name, value in parts.items()},
        theta=theta_max,
        a=a_max,
        diverged_at=diverged_at,
        windows=windows,
    )


def table(results: list[LoopResult]) -> str:
    """The markdown table: per arm and preset, RMS and TV of each controller."""
    names = list(dict.fromkeys(r.controller for r in results))
    head = "| arm | sensing | " + " | ".join(f"{n}: RMS [rad], TV [N m]" for n in names) + " |"
    lines = [head, "|" + "---|" * (2 + len(names))]
    index = {(r.arm, r.preset, r.controller): r for r in results}
    for arm in dict.fromkeys(r.arm for r in results):
        for preset in dict.fromkeys(r.preset for r in results):
            cells = []
            for n in names:
                r = index.get((arm, preset, n))
                if r is None:
                    cells.append("-")
                elif r.diverged_at is not None:
                    cells.append(f"diverged at {r.diverged_at:.2f} s")
                else:
                    cells.append(f"{r.rms:.2e}, {r.tv:.2f}")
            lines.append(f"| {arm} | {preset} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def ablation_table(results: list[LoopResult]) -> str:
    """Per run: RMS, TV and the TV of each term of the torque, and the largest ``||a_hat||``."""
    lines = [
        "| arm | sensing | controller | RMS [rad] | TV [N m] | TV of K_D s | TV of Y theta_hat "
        "| TV of tau_r | max a_hat |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        p = r.tv_parts
        lines.append(
            f"| {r.arm} | {r.preset} | {r.controller} | {r.rms:.2e} | {r.tv:.2f} | "
            f"{p['tau_pd']:.2f} | {p['tau_nn']:.2f} | {p['tau_r']:.2f} | {r.a:.3g} |"
        )
    return "\n".join(lines)


def write_doc(key: str, text_block: str, command: str) -> None:
    """Replace the block between the ``key`` markers of docs/sensing.md."""
    begin, end = MARKERS[key]
    text = DOC.read_text(encoding="utf-8")
    start, stop = text.index(begin) + len(begin), text.index(end)
    body = f"\n\nMade by {command}.\n\n{text_block}\n\n"
    DOC.write_text(text[:start] + body + text[stop:], encoding="utf-8")


def figure(results: list[LoopResult]) -> None:
    """Two panels: RMS and TV per (arm, preset), one bar per controller (log scale)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(dict.fromkeys(r.controller for r in results))
    cases = list(dict.fromkeys((r.arm, r.preset) for r in results))
    index = {(r.arm, r.preset, r.controller): r for r in results}
    fig, axes = plt.subplots(2, 1, figsize=(11, 6.5), sharex=True)
    width = 0.8 / len(names)
    x = np.arange(len(cases))
    for i, n in enumerate(names):
        for ax, key in zip(axes, ("rms", "tv"), strict=True):
            vals = [
                getattr(index[(a, p, n)], key) if (a, p, n) in index else np.nan for a, p in cases
            ]
            ax.bar(x + (i - (len(names) - 1) / 2) * width, vals, width, label=n)
    axes[0].set_ylabel("last-period RMS [rad]")
    axes[1].set_ylabel("torque TV per step [N m]")
    for ax in axes:
        ax.set_yscale("log")
        ax.grid(True, axis="y", alpha=0.3)
    axes[1].set_xticks(x, [f"{a}\n{p}" for a, p in cases], fontsize=8)
    axes[0].legend(fontsize=8, ncol=len(names))
    fig.suptitle("User loop, 30 s, default gains: error and torque smoothness per sensing preset")
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=110)
    plt.close(fig)


def _commands(paths: list[Path]) -> list[str]:
    """The commands that made the ``--json`` files ``paths`` (kept next to each as .cmd)."""
    return [path.with_suffix(".cmd").read_text().strip() for path in paths]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arms", default=",".join(ARMS))
    parser.add_argument("--presets", default=",".join(STUDY_PRESETS))
    parser.add_argument("--controllers", default=",".join(MAIN))
    parser.add_argument("--duration", type=float, default=30.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--long", type=float, default=None, help="one RobustFEL run this long")
    parser.add_argument("--long-controller", default="robust_fel", choices=list(CONTROLLERS))
    parser.add_argument("--ablation", action="store_true", help="the ablation of the fix")
    parser.add_argument("--write", action="store_true", help="update docs/sensing.md")
    parser.add_argument("--json", type=Path, default=None, help="write the runs to this file")
    parser.add_argument(
        "--merge", type=Path, nargs="+", default=None, help="table the runs of these --json files"
    )
    args = parser.parse_args(argv)
    arms, presets = args.arms.split(","), args.presets.split(",")
    for p in presets:
        if p not in PRESETS:
            parser.error(f"unknown preset {p!r}; choose from {', '.join(PRESETS)}")
    if args.long:
        for arm in arms:
            for p in presets:
                r = user_loop(arm, p, args.long_controller, args.long, args.seed)
                print(
                    f"{arm} {p}: rms {r.rms:.3e} rad, tv {r.tv:.3f} N m, diverged {r.diverged_at}"
                )
                for w in r.windows:
                    print(
                        f"  t <= {w['t']:6.0f} s: max ||theta - theta0|| {w['theta']:.4f}, "
                        f"max ||a_hat|| {w['a']:.4f}"
                    )
        return 0
    controllers = ABLATION if args.ablation else args.controllers.split(",")
    results = []
    for path in args.merge or []:  # runs made by other invocations (e.g. one per arm)
        results += [LoopResult(**r) for r in json.loads(path.read_text())]
    for arm in arms if args.merge is None else []:
        for p in presets:
            for c in controllers:
                start = time.perf_counter()
                r = user_loop(arm, p, c, args.duration, args.seed)
                results.append(r)
                print(
                    f"{arm:8s} {p:10s} {c:20s} rms {r.rms:.3e} tv {r.tv:7.3f} "
                    f"theta {r.theta:.3g} a {r.a:.3g} diverged {r.diverged_at} "
                    f"({time.perf_counter() - start:.0f} s)",
                    flush=True,
                )
    # the runs asked for, the last of each (arm, preset, controller) (a later --merge file wins)
    latest = {
        (r.arm, r.preset, r.controller): r
        for r in results
        if r.arm in arms and r.preset in presets and r.controller in controllers
    }
    results = list(latest.values())
    text_block = ablation_table(results) if args.ablation else table(results)
    print(text_block)
    if args.json:
        args.json.write_text(json.dumps([asdict(r) for r in results], indent=1))
        command = "python benchmarks/sensing_study.py " + " ".join(argv or sys.argv[1:])
        args.json.with_suffix(".cmd").write_text(command + "\n")
    if args.write:
        if args.merge:
            command = " and ".join(f"`{c}`" for c in _commands(args.merge))
        else:
            command = "`python benchmarks/sensing_study.py " + " ".join(argv or sys.argv[1:]) + "`"
        write_doc("ablation" if args.ablation else "table", text_block, command)
        if not args.ablation:
            figure(results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
