"""``rfel-pin sweep ROBOT``: :func:`rfel_pin.sweep.sweep` from the command line.

Writes ``sweep.csv`` (one row per trial), ``sweep.md`` (the per-grid-point summary) and
``sweep.png`` / ``sweep.svg`` (the first metric against the first numeric swept value) into
``--out``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .. import tables
from .._atomic import atomic_write
from ..exceptions import InvalidInput
from .arguments import (
    add_controller_option,
    add_scenario_options,
    check_output_dir,
    count,
    gain,
    grid,
    names,
)
from .common import EXIT_OK, load_robot_quietly, progress_bar, scenario_from_args
from .parser import Help, wrap

_EPILOG = """examples:
  rfel-pin sweep twolink --grid gamma=10,50,200 --trials 8 --monte-carlo --duration 4
  rfel-pin sweep panda --grid K_D=1,3,10 --trials 4 --backend dask --scheduler tcp://10.0.0.5:8786
  rfel-pin sweep twolink --grid controller=robust_fel,computed_torque,pd \\
      --grid sensing=exact,encoder16,franka,ur --set friction_v=0.5 --set friction_c=0 \\
      --no-disturbance --duration 30 --metric rms_joint_true_last,command_tv_per_step

Grid values are numbers (or words), one sweep dimension per --grid; a key that is a scenario
field (payload, disturbance_scale, parameter_error, sensing, ...) sets the plant, the key
controller compares controllers (replacing --controller), any other key is a controller
argument.  A sensing preset that states a control period (ur: 2 ms) runs at it.  Trial j of
every grid point gets the same seeded Monte-Carlo draws.  The last example is the sensing
study of docs/sensing.md.
"""


def register(sub: Any) -> None:
    """Add ``sweep`` to ``sub`` (an ``add_subparsers`` object)."""
    from ..sweep import BACKENDS, METRICS

    p = sub.add_parser(
        "sweep",
        help="grid of gains or scenario values x seeded Monte-Carlo trials, in parallel",
        epilog=_EPILOG,
        formatter_class=Help,
        description=wrap(
            "Simulate a controller over a grid of gains or scenario values and seeded "
            "Monte-Carlo trials (payload, friction, disturbance, initial offset) on several "
            "processes or a Dask cluster; write a CSV table and a figure."
        ),
    )
    add_scenario_options(p)
    add_controller_option(p, "the controller")
    p.add_argument(
        "--grid",
        type=grid,
        action="append",
        default=[],
        metavar="KEY=V1,V2,...",
        help="a swept value (repeatable: the cartesian product is run)",
    )
    p.add_argument(
        "--gain",
        type=gain,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a controller argument common to every trial (repeatable)",
    )
    p.add_argument(
        "--set",
        type=gain,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a scenario field common to every trial, e.g. friction_v=0.5 (repeatable; "
        "fields of rfel_pin.Scenario)",
    )
    p.add_argument(
        "--trials", type=count, default=1, metavar="N", help="trials per grid point (default: 1)"
    )
    p.add_argument(
        "--monte-carlo",
        action="store_true",
        help="perturb each trial: payload 0-2 kg, friction +-50 %%, disturbance x0-3, "
        "initial offset up to 0.02 rad per joint",
    )
    p.add_argument("--backend", choices=BACKENDS, default="joblib", help="(default: joblib)")
    p.add_argument(
        "--jobs", type=count, default=None, metavar="N", help="worker processes (default: cores)"
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="with --backend dask: a scheduler, e.g. tcp://host:8786 (default: a local cluster)",
    )
    p.add_argument(
        "--metric",
        type=names(METRICS),
        default=None,
        metavar="NAME[,NAME...]",
        help=f"the summarised metric(s), one column each: {', '.join(METRICS)} (the first is "
        f"plotted; default: rms_cart_last, with --trajectory joint rms_joint_last)",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("out/sweep"),
        metavar="DIR",
        help="folder for sweep.csv, sweep.md and sweep.png / .svg (default: out/sweep)",
    )
    p.add_argument("--no-plot", dest="plot", action="store_false", help="write the tables only")
    p.set_defaults(func=cmd_sweep)


def cmd_sweep(args: argparse.Namespace) -> int:
    """``rfel-pin sweep ROBOT``."""
    from ..sweep import MonteCarlo, sweep

    check_output_dir(args.out, "--out")
    if args.scheduler is not None and args.backend != "dask":
        raise InvalidInput("--scheduler needs --backend dask")
    keys = [k for k, _ in args.grid]
    if len(set(keys)) != len(keys):
        raise InvalidInput(f"--grid: each key once; got {', '.join(keys)}")
    robot = load_robot_quietly(args.robot)
    scenario = scenario_from_args(args, robot)
    if args.set:
        changes = dict(args.set)
        named = ", ".join(f"{k}={tables.plain(v)}" for k, v in changes.items())
        scenario = scenario.with_(**changes, name=f"{scenario.name}, {named}")
    kwargs = dict(args.gain)
    if args.basis is not None:
        kwargs["basis"] = args.basis
    with progress_bar(args, f"sweep on {robot.name}") as bar:
        result = sweep(
            args.robot,
            args.controller,
            grid=dict(args.grid),
            trials=args.trials,
            monte_carlo=MonteCarlo() if args.monte_carlo else None,
            scenario=scenario,
            seed=args.seed,
            controller_kwargs=kwargs,
            trajectory=args.trajectory,
            backend=args.backend,
            n_jobs=args.jobs,
            scheduler=args.scheduler,
            progress=lambda done, total: bar(done / total),
        )
    m = result.meta
    print(
        f"{len(result)} trials of {scenario.duration:g} s ({scenario.name}) on {robot.name}: "
        f"{result.n_diverged} diverged, {m['wall_s']:.1f} s on {m['n_jobs']} "
        f"worker(s) ({m['backend']})\n"
    )
    if args.metric is None:
        args.metric = ["rms_joint_last" if args.trajectory == "joint" else "rms_cart_last"]
    table = result.summary(args.metric)
    print(table)
    args.out.mkdir(parents=True, exist_ok=True)
    written = [result.to_csv(args.out / "sweep.csv")]
    written.append(atomic_write(args.out / "sweep.md", table + "\n"))
    if args.plot and keys:
        numeric = [k for k in keys if result.column(k).dtype != object]  # the figure's x axis
        for suffix in (".png", ".svg") if numeric else ():
            path = args.out / f"sweep{suffix}"
            result.figure(numeric[0], args.metric[0], path=path)
            written.append(path)
        if not numeric:
            print(f"\nno figure: no grid key has numbers ({', '.join(keys)}); the table is all")
    print()
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK
