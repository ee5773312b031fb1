"""``rfel-pin compare ROBOT``: every controller with its default gains on one scenario; a
table (printed, and as Markdown and CSV) and the comparison figure."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .. import tables
from .._atomic import atomic_write
from ..simulation import SimulationResult
from .arguments import add_scenario_options, check_output_dir
from .common import (
    EXIT_INTERRUPTED,
    EXIT_OK,
    accepts_basis,
    describe_scenario,
    load_robot_quietly,
    progress_bar,
    say,
    scenario_from_args,
)
from .parser import Help, wrap
from .simulate import NO_CARTESIAN

_EPILOG = """examples:
  rfel-pin compare twolink --out out/compare
  rfel-pin compare panda --duration 4 --param-error 0.2 --out out/panda
  rfel-pin compare pendulum.urdf --trajectory joint --out out/pendulum
"""

HEADERS = [
    "controller",
    "RMS cart [mm]",
    "RMS cart last [mm]",
    "max cart last [mm]",
    "RMS joint last [mrad]",
    "torque TV [N m]",
    "status",
]


def register(sub: Any) -> None:
    """Add ``compare`` to ``sub`` (an ``add_subparsers`` object)."""
    p = sub.add_parser(
        "compare",
        help="all controllers on one scenario",
        epilog=_EPILOG,
        formatter_class=Help,
        description=wrap(
            "Run every controller with its default gains on the same "
            "arm, trajectory and plant; write a table and a comparison figure."
        ),
    )
    add_scenario_options(p)
    p.add_argument(
        "--out",
        type=Path,
        default=Path("out/compare"),
        metavar="DIR",
        help="folder for compare.md, compare.csv and comparison.png / .svg (default: out/compare)",
    )
    p.add_argument("--no-plot", dest="plot", action="store_false", help="write the table only")
    p.set_defaults(func=cmd_compare)


def compare_row(name: str, result: SimulationResult) -> list[Any]:
    """The table row of one run: errors in mm / mrad, torque variation in N m, status."""
    if result.n_samples < 2:
        return [name, *([float("nan")] * 5), result.status]
    m = result.metrics()
    return [
        name,
        1e3 * m["rms_cart"],
        1e3 * m["rms_cart_last"],
        1e3 * m["max_cart_last"],
        1e3 * m["rms_joint_last"],
        m["torque_tv"],
        result.status,
    ]


def cmd_compare(args: argparse.Namespace) -> int:
    """``rfel-pin compare ROBOT``."""
    from ..comparison import default_trajectory, every_controller, run_controllers
    from ..controllers import CONTROLLERS

    check_output_dir(args.out, "--out")
    robot = load_robot_quietly(args.robot)
    scenario = scenario_from_args(args, robot)
    trajectory = default_trajectory(robot, args.trajectory)
    basis = {} if args.basis is None else {"basis": args.basis}
    runs = every_controller(**{n: basis for n in CONTROLLERS if accepts_basis(n)})
    print(f"robot       {robot.name} (nq = {robot.nq}, nv = {robot.nv})")
    print(describe_scenario(scenario, args.seed) + "\n")
    with progress_bar(args, f"compare on {robot.name}") as bar:
        results = run_controllers(
            robot, scenario, runs, trajectory=trajectory, seed=args.seed, progress=bar
        )
    rows = [compare_row(n, r) for n, r in results.items()]
    print(tables.text(HEADERS, rows))
    if args.trajectory == "joint":
        print(NO_CARTESIAN)
    args.out.mkdir(parents=True, exist_ok=True)
    written = [
        atomic_write(args.out / "compare.md", tables.markdown(HEADERS, rows) + "\n"),
        atomic_write(args.out / "compare.csv", tables.csv_text(HEADERS, rows)),
    ]
    plotted = {n: r for n, r in results.items() if r.n_samples >= 2}
    if args.plot and plotted:
        from ..viz import figures

        written += figures.save_figure(figures.plot_comparison(plotted), args.out, "comparison")
    print()
    for path in written:
        print(f"wrote {path}")
    if any(r.status == "interrupted" for r in results.values()):
        say("interrupted; the table holds the runs done so far")
        return EXIT_INTERRUPTED
    return EXIT_OK
