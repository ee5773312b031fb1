"""The ``rfel-pin`` command: list robots, simulate a controller, compare them, redo the paper.

``main(argv)`` returns the exit code instead of exiting, so tests call it directly:
0 on success, 2 on a user error (a one-line ``rfel-pin: error: ...`` on stderr, no traceback,
no output file written), 1 when a simulation diverged, 130 when interrupted with Ctrl-C (the
partial result is still saved).

Subcommands are registered by functions ``register(subparsers)``: this module's own, then
``rfel_pin.sweep_cli.register`` when that module exists.  A registered parser sets
``func=handler`` with ``handler(args: argparse.Namespace) -> int``; the handler may raise
:class:`~rfel_pin.exceptions.RfelError` (reported as a user error) and may use
:func:`add_scenario_options`, :func:`scenario_from_args` and :func:`check_output_dir`.
"""

from __future__ import annotations

import argparse
import csv
import importlib
import importlib.util
import inspect
import io
import os
import sys
import tempfile
import textwrap
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from . import __version__
from ._atomic import atomic_write
from .exceptions import InvalidInput, RfelError

PROG = "rfel-pin"

#: Modules with a ``register(subparsers)`` function adding subcommands, imported if present.
EXTENSIONS = ("rfel_pin.sweep_cli",)

#: Constructor arguments that are not gains (set by other options, or not expressible).
_NOT_GAINS = frozenset({"dt", "basis", "model_robot"})

#: Exit codes.
EXIT_OK, EXIT_DIVERGED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


# ---------------------------------------------------------------------- parser
class _Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line: ``rfel-pin: error: ...``."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{PROG}: error: {message} (see '{self.prog} --help')\n")


class _Help(argparse.RawDescriptionHelpFormatter):
    """Keep the epilog's example lines as written."""


def _wrap(text: str) -> str:
    return textwrap.fill(text, width=92)


def _positive(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (np.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return x


def _fraction(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0.0 <= x < 1.0:
        raise argparse.ArgumentTypeError(f"expected a fraction in [0, 1), got {text!r}")
    return x


def _nonnegative(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (np.isfinite(x) and x >= 0):
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return x


def _gain_value(text: str) -> Any:
    """``"50"`` -> 50.0, ``"20,10"`` -> array, ``"1,0;0,1"`` -> matrix, ``true``/``false`` ->
    bool, anything else stays a string (``theta0=zero``, ``phi_on=measured``)."""
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        rows = [[float(x) for x in row.split(",")] for row in text.split(";")]
    except ValueError:
        return text
    if len(rows) == 1:
        return rows[0][0] if len(rows[0]) == 1 else np.array(rows[0])
    if len({len(r) for r in rows}) != 1:
        raise argparse.ArgumentTypeError(f"matrix rows of different lengths in {text!r}")
    return np.array(rows)


def _gain(text: str) -> tuple[str, Any]:
    key, sep, value = text.partition("=")
    key, value = key.strip(), value.strip()
    if not sep or not key.isidentifier() or not value:
        raise argparse.ArgumentTypeError(
            f"expected KEY=VALUE (e.g. K_D=50 or Lambda=20,10), got {text!r}"
        )
    return key, _gain_value(value)


def add_scenario_options(p: argparse.ArgumentParser) -> None:
    """The options shared by ``simulate`` and ``compare``: robot, timing, plant conditions."""
    from .bases import BASIS_NAMES

    p.add_argument("robot", help="a name of 'rfel-pin robots' or the path of a URDF file")
    p.add_argument(
        "--duration",
        type=_positive,
        default=None,
        metavar="S",
        help="simulated time [s] (default: the scenario's, 10 s)",
    )
    p.add_argument(
        "--dt",
        type=_positive,
        default=1e-3,
        metavar="S",
        help="control period [s] (default: 0.001)",
    )
    p.add_argument(
        "--basis",
        choices=BASIS_NAMES,
        default=None,
        help="basis of the learning controllers (default: pinocchio)",
    )
    p.add_argument(
        "--friction",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="friction in the plant (default: on)",
    )
    p.add_argument(
        "--disturbance",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="torque disturbance d(t) in the plant (default: on for twolink, the "
        "paper's; off for other arms)",
    )
    p.add_argument(
        "--param-error",
        type=_fraction,
        default=0.0,
        metavar="FRAC",
        help="seeded per-body error of the plant's inertial parameters (0.2 = +-20%%; default: 0)",
    )
    p.add_argument(
        "--payload",
        type=_nonnegative,
        default=0.0,
        metavar="KG",
        help="point mass at the end effector of the plant [kg] (default: 0)",
    )
    p.add_argument(
        "--seed", type=int, default=0, help="seed of the plant's random errors (default: 0)"
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


_ROBOTS_EPILOG = """example:
  rfel-pin robots
"""

_SIMULATE_EPILOG = """examples:
  rfel-pin simulate twolink                       # Theorem 1 on the paper's scenario
  rfel-pin simulate panda --controller pd --duration 4 --save run.npz
  rfel-pin simulate twolink --controller fel --basis table1-no-phi8 --gain eta=0.5
  rfel-pin simulate robots/threelink.urdf --gain K_D=5,3,1 --html replay.html --plot figs/

The trajectory is the paper's circle, eq. (36), for twolink and otherwise a default circle
where the arm is well conditioned (see CircleTrajectory).  twolink runs the paper's plant
(F_v = 2 N m s/rad, F_c = 1.5 N m, d(t) = [2 sin 3t, cos 5t] N m); other arms get the friction
of robustness_scenario(), scaled to each joint, without its parameter errors, and with
--disturbance sinusoids of 2 % of their effort limits.
"""

_COMPARE_EPILOG = """examples:
  rfel-pin compare twolink --out out/compare
  rfel-pin compare panda --duration 4 --param-error 0.2 --out out/panda
"""

_PAPER_EPILOG = """example:
  rfel-pin paper --out out/paper

Writes table.md, table.csv, Fig. 2 and Fig. 3 (fig2, fig3 as PNG and SVG), and replay.html
(open it in a browser: it needs no server and no network).
"""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``rfel-pin`` with every registered subcommand."""
    parser = _Parser(
        prog=PROG,
        description="Robust feedback-error learning (RFEL) control of URDF robot arms.",
        epilog="run 'rfel-pin COMMAND --help' for the options and an example of each command",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    register(sub)
    for name in EXTENSIONS:
        if importlib.util.find_spec(name) is not None:
            importlib.import_module(name).register(sub)
    return parser


def register(sub: Any) -> None:
    """Add this module's subcommands to ``sub`` (an ``add_subparsers`` object)."""
    from .controllers import CONTROLLERS

    p = sub.add_parser(
        "robots",
        help="list the known robots",
        epilog=_ROBOTS_EPILOG,
        formatter_class=_Help,
        description="The robots load_robot knows by name, with their sizes.",
    )
    p.set_defaults(func=cmd_robots)

    p = sub.add_parser(
        "simulate",
        help="simulate one controller on an arm",
        epilog=_SIMULATE_EPILOG,
        formatter_class=_Help,
        description=_wrap(
            "Simulate a controller tracking a circle and print the "
            "tracking errors and torque smoothness."
        ),
    )
    add_scenario_options(p)
    p.add_argument(
        "--controller",
        choices=list(CONTROLLERS),
        default="robust_fel",
        help="controller (default: robust_fel)",
    )
    p.add_argument(
        "--gain",
        type=_gain,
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

    p = sub.add_parser(
        "compare",
        help="all controllers on one scenario",
        epilog=_COMPARE_EPILOG,
        formatter_class=_Help,
        description=_wrap(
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

    p = sub.add_parser(
        "paper",
        help="reproduce Section 4 of the paper",
        epilog=_PAPER_EPILOG,
        formatter_class=_Help,
        description=_wrap(
            "Run the paper's two-link scenario: Theorem 1 with friction "
            "and disturbance for Fig. 2 and Fig. 3, and every controller with the "
            "full basis and with phi_8 omitted, ideal and with friction + "
            "disturbance, for the comparison table."
        ),
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("out/paper"),
        metavar="DIR",
        help="folder for the table, figures and replay (default: out/paper)",
    )
    p.add_argument("--quick", action="store_true", help=argparse.SUPPRESS)  # tests: 4 s runs
    p.add_argument(
        "--jobs", type=int, default=None, metavar="N", help="worker processes (default: up to 2)"
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_paper)


# ---------------------------------------------------------------------- entry point
def main(argv: Sequence[str] | None = None) -> int:
    """Run ``rfel-pin`` with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help / --version (0) or a usage error (2, already printed)
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return int(args.func(args))
    except KeyboardInterrupt:
        _say("interrupted")
        return EXIT_INTERRUPTED
    except RfelError as exc:
        return _fail(str(exc))
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        return _fail(f"{where}{exc.strerror or exc}")


def _show_warning(message: Warning | str, *_: Any, **__: Any) -> None:
    """Warnings as one line ``rfel-pin: warning: ...`` (no source line)."""
    _say(f"warning: {' '.join(str(message).split())}")


def _say(message: str) -> None:
    print(f"{PROG}: {message}", file=sys.stderr)


def _fail(message: str) -> int:
    print(f"{PROG}: error: {' '.join(message.split())}", file=sys.stderr)
    return EXIT_USAGE


# ---------------------------------------------------------------------- output paths
def check_output_dir(path: Path, what: str) -> None:
    """Raise :class:`InvalidInput` unless folder ``path`` exists and is writable, or can be
    created (its nearest existing ancestor is a writable folder).  Creates nothing."""
    probe = path
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise InvalidInput(f"{what} {str(path)!r}: {str(probe)!r} is not a folder")
    try:
        fd, tmp = tempfile.mkstemp(dir=probe, prefix=".rfel-pin-write-test-")
    except OSError as exc:
        raise InvalidInput(
            f"{what} {str(path)!r}: folder {str(probe)!r} is not writable ({exc.strerror})"
        ) from None
    os.close(fd)
    os.unlink(tmp)


def _check_output_file(path: Path | None, what: str, suffixes: tuple[str, ...]) -> None:
    if path is None:
        return
    if path.suffix not in suffixes:
        raise InvalidInput(f"{what} {str(path)!r} must end in {' or '.join(suffixes)}")
    if path.is_dir():
        raise InvalidInput(f"{what} {str(path)!r} is a folder, not a file")
    check_output_dir(path.parent, f"folder of {what}")


# ---------------------------------------------------------------------- shared pieces
def _progress(args: argparse.Namespace, description: str) -> Any:
    from .progress import ProgressBar

    return ProgressBar(description, enabled=False if args.quiet else None)


def is_paper_robot(robot: Any) -> bool:
    """The paper's two-link arm (by name, also when loaded from its URDF path)."""
    return bool(robot.name == "twolink" and robot.nv == 2)


def scenario_from_args(args: argparse.Namespace, robot: Any) -> Any:
    """The :class:`~rfel_pin.simulation.Scenario` of the scenario options for ``robot``."""
    from .simulation import paper_scenario, robustness_scenario

    paper = is_paper_robot(robot)
    friction = True if args.friction is None else args.friction
    disturbance = paper if args.disturbance is None else args.disturbance
    if paper:
        sc = paper_scenario(friction=friction, disturbance=disturbance)
    else:
        base = robustness_scenario()
        parts = (["relative friction"] if friction else []) + (
            ["disturbance"] if disturbance else []
        )
        sc = base.with_(
            name=" + ".join(parts) if parts else "ideal",
            parameter_error=0.0,
            friction_v=base.friction_v if friction else 0.0,
            friction_c=base.friction_c if friction else 0.0,
            disturbance="relative" if disturbance else "none",
            disturbance_scale=0.02,
        )
    name = sc.name
    if args.param_error:
        name += f", parameters +-{100 * args.param_error:g} %"
    if args.payload:
        name += f", payload {args.payload:g} kg"
    duration = sc.duration if args.duration is None else args.duration
    if duration < 2 * args.dt:
        raise InvalidInput(
            f"--duration {duration:g} s must be at least two control periods (--dt {args.dt:g})"
        )
    return sc.with_(
        name=name,
        dt=args.dt,
        duration=duration,
        parameter_error=args.param_error,
        payload=args.payload,
    )


def _trajectory(robot: Any) -> Any:
    from .trajectories import CircleTrajectory

    return CircleTrajectory.paper(robot) if is_paper_robot(robot) else CircleTrajectory(robot)


def _accepts_basis(name: str) -> bool:
    from .controllers import CONTROLLERS

    return "basis" in inspect.signature(CONTROLLERS[name].__init__).parameters


def _controller(
    name: str, robot: Any, dt: float, basis: str | None, gains: Sequence[tuple[str, Any]]
) -> Any:
    """Build controller ``name``; a bad ``--gain`` or ``--basis`` is an :class:`InvalidInput`."""
    from .controllers import CONTROLLERS, make_controller

    params = inspect.signature(CONTROLLERS[name].__init__).parameters
    valid = [k for k, p in params.items() if p.kind is p.KEYWORD_ONLY and k not in _NOT_GAINS]
    kwargs: dict[str, Any] = {}
    for key, value in gains:
        if key not in valid:
            raise InvalidInput(
                f"--gain {key}: {name} has no gain {key!r}; valid: {', '.join(valid)}"
            )
        kwargs[key] = value
    if basis is not None:
        if "basis" not in params:
            learning = ", ".join(k for k in CONTROLLERS if _accepts_basis(k))
            raise InvalidInput(
                f"--basis applies to the learning controllers ({learning}), not to {name}"
            )
        kwargs["basis"] = basis
    try:
        return make_controller(name, robot, dt=dt, **kwargs)
    except RfelError:
        raise
    except (TypeError, ValueError) as exc:  # a gain of the wrong kind reaching numpy
        raise InvalidInput(f"{name}: bad --gain value ({exc})") from exc


def _load(spec: str) -> Any:
    """``load_robot(spec)``, holding back what the C++ URDF parser prints on stderr: on a
    failure the one-line error says it all; on success the text is passed on."""
    from .loading import load_robot

    with _CStderr() as held:
        try:
            robot = load_robot(spec)
        except RfelError:
            held.discard()
            raise
    return robot


class _CStderr:
    """Redirect file descriptor 2 (where C++ libraries write) to a temporary file."""

    def __init__(self) -> None:
        self._saved: int | None = None
        self._file: Any = None
        self._keep = True

    def __enter__(self) -> _CStderr:
        try:
            sys.stderr.flush()
            self._file = tempfile.TemporaryFile()
            self._saved = os.dup(2)
            os.dup2(self._file.fileno(), 2)
        except (OSError, ValueError):  # no usable fd 2 (embedded interpreters): no redirect
            self._saved = None
        return self

    def discard(self) -> None:
        """Drop the held text instead of passing it on."""
        self._keep = False

    def __exit__(self, *exc: object) -> None:
        if self._saved is None:
            return
        os.dup2(self._saved, 2)
        os.close(self._saved)
        self._file.seek(0)
        text = self._file.read().decode(errors="replace")
        self._file.close()
        if text and self._keep:
            sys.stderr.write(text)


def _run(robot: Any, ctrl: Any, trajectory: Any, scenario: Any, args: Any, **kw: Any) -> Any:
    """``simulate`` that returns partial results instead of raising on divergence or Ctrl-C."""
    from .simulation import simulate

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="simulation interrupted")
        return simulate(
            robot,
            ctrl,
            trajectory,
            scenario.duration,
            scenario=scenario,
            seed=args.seed,
            on_divergence="stop",
            **kw,
        )


def _metrics(result: Any) -> dict[str, float] | None:
    return result.metrics() if result.n_samples >= 2 else None


def format_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """Plain text columns, numbers right-aligned."""
    cells = [[_cell(v) for v in row] for row in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) for i, h in enumerate(headers)]
    numeric = [all(isinstance(r[i], (int, float)) for r in rows) for i in range(len(headers))]

    def line(values: Sequence[str]) -> str:
        out = [
            v.rjust(w) if num else v.ljust(w)
            for v, w, num in zip(values, widths, numeric, strict=True)
        ]
        return "  ".join(out).rstrip()

    return "\n".join([line(headers), line(["-" * w for w in widths]), *map(line, cells)])


def _markdown(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(_cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _csv_text(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    out = io.StringIO()
    writer = csv.writer(out)
    writer.writerow(headers)
    for row in rows:
        writer.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in row])
    return out.getvalue()


def _cell(v: Any) -> str:
    if isinstance(v, float):
        if not np.isfinite(v):
            return "-"
        digits = 3 if abs(v) < 10 else 2 if abs(v) < 100 else 1 if abs(v) < 1000 else 0
        return f"{v:.{digits}f}"
    return str(v)


# ---------------------------------------------------------------------- robots
def robot_rows() -> list[list[Any]]:
    """One row per registered robot: name, nq, nv, end-effector frame, source, description.

    Sizes come from the URDF's kinematic model alone (no meshes: fast), minus the joints
    :func:`~rfel_pin.load_robot` locks by default; ``-`` where the URDF is not installed.
    """
    import pinocchio as pin

    from .loading import example_robot_data_dir, list_robots, repo_robots_dir, robot_spec

    rows: list[list[Any]] = []
    for name in list_robots():
        spec = robot_spec(name)
        nq: Any = "-"
        nv: Any = "-"
        try:
            folder = (
                repo_robots_dir()
                if spec.source == "rfel_pin"
                else example_robot_data_dir() / "robots"
            )
            model = pin.buildModelFromUrdf(str(folder / spec.urdf))
            locked = [model.joints[model.getJointId(j)] for j in spec.locked_joints]
            nq = model.nq - sum(j.nq for j in locked)
            nv = model.nv - sum(j.nv for j in locked)
        except Exception:  # not installed or unreadable: still list the name
            pass
        rows.append([name, nq, nv, spec.ee_frame, spec.source, spec.description])
    return rows


def cmd_robots(args: argparse.Namespace) -> int:
    """``rfel-pin robots``."""
    headers = ["name", "nq", "nv", "end effector", "source", "description"]
    print(format_table(headers, robot_rows()))
    print("\nAny URDF path works too: rfel-pin simulate path/to/arm.urdf")
    return EXIT_OK


# ---------------------------------------------------------------------- simulate
def _describe(robot: Any, ctrl: Any, scenario: Any, args: Any) -> str:
    return "\n".join(
        [
            f"robot       {robot.name} (nq = {robot.nq}, nv = {robot.nv}, "
            f"end effector {robot.ee_frame!r})",
            f"controller  {ctrl!r}",
            f"scenario    {scenario.name}: {scenario.duration:g} s at dt = "
            f"{1e3 * scenario.dt:g} ms, seed {args.seed}",
        ]
    )


def format_metrics(result: Any) -> str:
    """The metrics of a run: whole run and last period, errors in mm / mrad."""
    m = _metrics(result)
    if m is None:
        return "(fewer than two samples: no metrics)"
    last = result.period or 2.0
    rows = [
        ["RMS Cartesian error [mm]", 1e3 * m["rms_cart"], 1e3 * m["rms_cart_last"]],
        ["max Cartesian error [mm]", 1e3 * m["max_cart"], 1e3 * m["max_cart_last"]],
        ["RMS joint error [mrad]", 1e3 * m["rms_joint"], 1e3 * m["rms_joint_last"]],
        ["torque total variation [N m]", m["torque_tv"], m["torque_tv_last"]],
    ]
    table = format_table(["", "whole run", f"last period ({last:g} s)"], rows)
    return f"{table}\nmax |tau| {m['max_tau']:.4g} N m"


def cmd_simulate(args: argparse.Namespace) -> int:
    """``rfel-pin simulate ROBOT``."""
    # outputs first: a bad path must not cost a run
    _check_output_file(args.save, "--save", (".npz", ".csv"))
    _check_output_file(args.html, "--html", (".html", ".htm"))
    if args.plot is not None:
        check_output_dir(args.plot, "--plot")
    robot = _load(args.robot)
    scenario = scenario_from_args(args, robot)
    ctrl = _controller(args.controller, robot, scenario.dt, args.basis, args.gain)
    trajectory = _trajectory(robot)
    observers = []
    if args.viz:
        from .viz import LiveViewer

        viewer = LiveViewer(zmq_url=args.zmq_url)
        observers.append(viewer)
        if viewer.enabled and _interactive():
            input("Open the URL above in a browser, then press Enter to start the run. ")
    print(_describe(robot, ctrl, scenario, args))
    start = time.perf_counter()
    with _progress(args, f"{args.controller} on {robot.name}") as bar:
        result = _run(robot, ctrl, trajectory, scenario, args, progress=bar, observers=observers)
    wall = time.perf_counter() - start
    print(f"status      {result.status} ({result.duration:.3f} s simulated in {wall:.1f} s)\n")
    print(format_metrics(result))
    written = _write_outputs(result, robot, args)
    for path in written:
        print(f"wrote {path}")
    if observers and observers[0].enabled and args.zmq_url is None and _interactive():
        input("The live view closes when you press Enter. ")
    return _status_code(result, written)


def _interactive() -> bool:
    try:
        return sys.stdin.isatty() and sys.stdout.isatty()
    except (AttributeError, ValueError):
        return False


def _write_outputs(result: Any, robot: Any, args: argparse.Namespace) -> list[Path]:
    written: list[Path] = []
    for path in (args.save, args.html):  # checked before the run: creatable
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
    if args.save is not None:
        written.append(result.save(args.save))
    if result.n_samples < 2:
        return written
    if args.html is not None:
        from .viz import export_html

        written.append(Path(export_html(result, robot, args.html)))
    if args.plot is not None:
        args.plot.mkdir(parents=True, exist_ok=True)
        written += _figures(result, args.plot)
    return written


def _figures(result: Any, out: Path) -> list[Path]:
    from .viz import figures

    return [Path(p) for p in figures.all_figures(result, out)]


def _status_code(result: Any, written: Sequence[Path]) -> int:
    saved = f"; partial result saved to {', '.join(map(str, written))}" if written else ""
    if result.status == "interrupted":
        _say(f"interrupted at t = {result.duration:.3f} s{saved}")
        return EXIT_INTERRUPTED
    if result.status == "diverged":
        _say(f"{result.meta.get('failure', 'simulation diverged')}{saved}")
        return EXIT_DIVERGED
    return EXIT_OK


# ---------------------------------------------------------------------- compare
COMPARE_HEADERS = [
    "controller",
    "RMS cart [mm]",
    "RMS cart last [mm]",
    "max cart last [mm]",
    "RMS joint last [mrad]",
    "torque TV [N m]",
    "status",
]


def _compare_row(name: str, result: Any) -> list[Any]:
    m = _metrics(result)
    if m is None:
        return [name, *([float("nan")] * 5), result.status]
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
    from .controllers import CONTROLLERS

    check_output_dir(args.out, "--out")
    robot = _load(args.robot)
    scenario = scenario_from_args(args, robot)
    names = list(CONTROLLERS)
    ctrls = {
        n: _controller(n, robot, scenario.dt, args.basis if _accepts_basis(n) else None, ())
        for n in names
    }
    trajectory = _trajectory(robot)
    print(f"robot       {robot.name} (nq = {robot.nq}, nv = {robot.nv})")
    print(
        f"scenario    {scenario.name}: {scenario.duration:g} s at dt = "
        f"{1e3 * scenario.dt:g} ms, seed {args.seed}\n"
    )
    results: dict[str, Any] = {}
    interrupted = False
    with _progress(args, f"compare on {robot.name}") as bar:
        for i, (name, ctrl) in enumerate(ctrls.items()):
            res = _run(robot, ctrl, trajectory, scenario, args, progress=bar.part(i, len(ctrls)))
            results[name] = res
            if res.status == "interrupted":
                interrupted = True
                break
    rows = [_compare_row(n, r) for n, r in results.items()]
    print(format_table(COMPARE_HEADERS, rows))
    args.out.mkdir(parents=True, exist_ok=True)
    written = [
        atomic_write(args.out / "compare.md", _markdown(COMPARE_HEADERS, rows)),
        atomic_write(args.out / "compare.csv", _csv_text(COMPARE_HEADERS, rows)),
    ]
    plotted = {n: r for n, r in results.items() if r.n_samples >= 2}
    if args.plot and plotted:
        from .viz import figures

        written += figures.save_figure(figures.plot_comparison(plotted), args.out, "comparison")
    print()
    for path in written:
        print(f"wrote {path}")
    if interrupted:
        _say("interrupted; the table holds the runs done so far")
        return EXIT_INTERRUPTED
    return EXIT_OK


# ---------------------------------------------------------------------- paper
def cmd_paper(args: argparse.Namespace) -> int:
    """``rfel-pin paper --out DIR``."""
    from .paper import run_paper

    check_output_dir(args.out, "--out")
    if args.jobs is not None and args.jobs < 1:
        raise InvalidInput(f"--jobs must be >= 1; got {args.jobs}")
    start = time.perf_counter()
    with _progress(args, "paper, Section 4") as bar:
        results = run_paper(args.out, quick=args.quick, n_jobs=args.jobs, progress=bar)
    wall = time.perf_counter() - start
    print(results.table())
    for path in results.files:
        print(f"wrote {path}")
    print(f"done in {wall:.1f} s")
    return EXIT_OK
