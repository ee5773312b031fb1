"""``rfel-pin simulate ROBOT``: one controller on an arm; metrics, and optional outputs
(``--save`` npz/csv, ``--html`` replay, ``--plot`` figures, ``--viz`` live view)."""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .. import tables
from ..robot import Robot
from ..simulation import Scenario, SimulationResult
from .arguments import (
    add_controller_option,
    add_scenario_options,
    check_output_dir,
    check_output_file,
    gain,
)
from .common import (
    EXIT_DIVERGED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    build_controller,
    describe_scenario,
    load_robot_quietly,
    progress_bar,
    say,
    scenario_from_args,
)
from .parser import Help, wrap

_EPILOG = """examples:
  rfel-pin simulate twolink                       # Theorem 1 on the paper's scenario
  rfel-pin simulate panda --controller pd --duration 4 --save run.npz
  rfel-pin simulate twolink --controller fel --basis table1-no-phi8 --gain eta=0.5
  rfel-pin simulate robots/threelink.urdf --gain K_D=5,3,1 --html replay.html --plot figs/
  rfel-pin simulate pendulum.urdf --trajectory joint --html replay.html

The trajectory is the paper's circle, eq. (36), for twolink and otherwise a default circle
where the arm is well conditioned (see CircleTrajectory); --trajectory joint swings every
joint about a well-conditioned posture instead (the middle of its limits unless the arm is
almost inertia-free there; JointTrajectory.sinusoid), for any arm, one joint too; its
errors are joint errors (no Cartesian target).  twolink runs the paper's plant
(F_v = 2 N m s/rad, F_c = 1.5 N m, d(t) = [2 sin 3t, cos 5t] N m); other arms get the friction
of robustness_scenario(), scaled to each joint, without its parameter errors, and with
--disturbance sinusoids of 2 % of their effort limits.  Every plant also has the URDF's
declared joint <dynamics damping friction>, on either engine, unless --no-urdf-dynamics.
"""


def register(sub: Any) -> None:
    """Add ``simulate`` to ``sub`` (an ``add_subparsers`` object)."""
    p = sub.add_parser(
        "simulate",
        help="simulate one controller on an arm",
        epilog=_EPILOG,
        formatter_class=Help,
        description=wrap(
            "Simulate a controller tracking a circle (or a joint-space sinusoid) and print "
            "the tracking errors and torque smoothness."
        ),
    )
    add_scenario_options(p)
    add_controller_option(p, "controller")
    p.add_argument(
        "--gain",
        type=gain,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="controller argument (repeatable): a number, a comma-separated list "
        "(per joint), rows separated by ';' (a matrix), true/false or a word",
    )
    p.add_argument("--viz", action="store_true", help="show the run live in Meshcat")
    p.add_argument(
        "--zmq-url",
        default=None,
        metavar="URL",
        help="with --viz: a running meshcat-server (default: start one)",
    )
    p.add_argument(
        "--html", type=Path, default=None, metavar="FILE", help="write a self-contained HTML replay"
    )
    p.add_argument(
        "--plot",
        type=Path,
        default=None,
        metavar="DIR",
        help="write the figures (PNG and SVG) into DIR",
    )
    p.add_argument(
        "--save",
        type=Path,
        default=None,
        metavar="FILE",
        help="write the result as FILE.npz (all arrays) or FILE.csv",
    )
    p.set_defaults(func=cmd_simulate)


def cmd_simulate(args: argparse.Namespace) -> int:
    """``rfel-pin simulate ROBOT``."""
    from ..comparison import default_trajectory, run_controller

    # outputs first: a bad path must not cost a run
    check_output_file(args.save, "--save", (".npz", ".csv"))
    check_output_file(args.html, "--html", (".html", ".htm"))
    if args.plot is not None:
        check_output_dir(args.plot, "--plot")
    robot = load_robot_quietly(args.robot)
    scenario = scenario_from_args(args, robot)
    ctrl = build_controller(args.controller, robot, scenario.dt, args.basis, args.gain)
    trajectory = default_trajectory(robot, args.trajectory)
    observers = []
    if args.viz:
        from ..viz import LiveViewer

        viewer = LiveViewer(zmq_url=args.zmq_url)
        observers.append(viewer)
        if viewer.enabled and _interactive():
            input("Open the URL above in a browser, then press Enter to start the run. ")
    print(_describe(robot, ctrl, scenario, args.seed))
    start = time.perf_counter()
    with progress_bar(args, f"{args.controller} on {robot.name}") as bar:
        result = run_controller(
            robot,
            ctrl,
            scenario,
            trajectory=trajectory,
            duration=scenario.duration,
            seed=args.seed,
            progress=bar,
            observers=observers,
        )
    wall = time.perf_counter() - start
    print(f"status      {result.status} ({result.duration:.3f} s simulated in {wall:.1f} s)\n")
    print(format_metrics(result))
    written = _write_outputs(result, robot, args)
    for path in written:
        print(f"wrote {path}")
    if observers and observers[0].enabled and args.zmq_url is None and _interactive():
        input("The live view closes when you press Enter. ")
    return _status_code(result, written)


def _describe(robot: Robot, ctrl: Any, scenario: Scenario, seed: int) -> str:
    return "\n".join(
        [
            f"robot       {robot.name} (nq = {robot.nq}, nv = {robot.nv}, "
            f"end effector {robot.ee_frame!r})",
            f"controller  {ctrl!r}",
            describe_scenario(scenario, seed),
        ]
    )


#: The note under the metrics of a run without a Cartesian target.
NO_CARTESIAN = "no Cartesian errors: the trajectory is joint-space (no Cartesian target)"


def format_metrics(result: SimulationResult) -> str:
    """The metrics of a run: whole run and last period, errors in mm / mrad."""
    if result.n_samples < 2:
        return "(fewer than two samples: no metrics)"
    m = result.metrics()
    last = result.period or 2.0
    rows = [
        ["RMS Cartesian error [mm]", 1e3 * m["rms_cart"], 1e3 * m["rms_cart_last"]],
        ["max Cartesian error [mm]", 1e3 * m["max_cart"], 1e3 * m["max_cart_last"]],
        ["RMS joint error [mrad]", 1e3 * m["rms_joint"], 1e3 * m["rms_joint_last"]],
        ["torque total variation [N m]", m["torque_tv"], m["torque_tv_last"]],
    ]
    table = tables.text(["", "whole run", f"last period ({last:g} s)"], rows)
    note = "" if math.isfinite(m["rms_cart"]) else f"\n{NO_CARTESIAN}"
    return f"{table}\nmax |tau| {m['max_tau']:.4g} N m{note}"


def _interactive() -> bool:
    try:
        return sys.stdin.isatty() and sys.stdout.isatty()
    except (AttributeError, ValueError):
        return False


def _write_outputs(result: SimulationResult, robot: Robot, args: argparse.Namespace) -> list[Path]:
    written: list[Path] = []
    for path in (args.save, args.html):  # checked before the run: creatable
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
    if args.save is not None:
        written.append(result.save(args.save))
    if result.n_samples < 2:
        return written
    if args.html is not None:
        from ..viz import export_html

        written.append(Path(export_html(result, robot, args.html)))
    if args.plot is not None:
        from ..viz import figures

        args.plot.mkdir(parents=True, exist_ok=True)
        written += [Path(p) for p in figures.all_figures(result, args.plot)]
    return written


def _status_code(result: SimulationResult, written: Sequence[Path]) -> int:
    saved = f"; partial result saved to {', '.join(map(str, written))}" if written else ""
    if result.status == "interrupted":
        say(f"interrupted at t = {result.duration:.3f} s{saved}")
        return EXIT_INTERRUPTED
    if result.status == "diverged":
        say(f"{result.meta.get('failure', 'simulation diverged')}{saved}")
        return EXIT_DIVERGED
    return EXIT_OK
