"""Figures of runs with matplotlib: the paper's Fig. 2 and Fig. 3, and the other signals.

Every ``plot_*`` function returns a ``matplotlib.figure.Figure`` built without pyplot (no
display, no global state; PNG goes through Agg).  :func:`paper_figures` and
:func:`all_figures` write them as PNG and SVG, each file through a temporary name.

From a shell::

    python -m rfel_pin.viz.figures run.npz --out figures/            # one saved run
    python -m rfel_pin.viz.figures --paper --out docs/figures/       # simulate Section 4
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._atomic import atomic_savefig
from ..exceptions import InvalidInput, MissingDependency

try:
    import matplotlib
    from matplotlib.figure import Figure
except ImportError as _exc:  # pragma: no cover - exercised by a test that hides matplotlib
    raise MissingDependency("matplotlib", "Figures (rfel_pin.viz.figures)", "viz") from _exc

if TYPE_CHECKING:
    from ..simulation.result import SimulationResult

#: File formats written by default.
FORMATS = ("png", "svg")

_AXIS_NAMES = ("x", "y", "z")
_STYLE: Any = {
    "font.size": 10,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.frameon": False,
    "svg.hashsalt": "rfel_pin",  # reproducible SVG ids
    "svg.fonttype": "none",
}


def _figure(width: float = 6.4, height: float = 3.6, **kwargs: Any) -> Figure:
    with matplotlib.rc_context(_STYLE):
        return Figure(figsize=(width, height), layout="constrained", **kwargs)


def _axes(fig: Figure, *args: Any, **kwargs: Any) -> Any:
    with matplotlib.rc_context(_STYLE):
        return fig.add_subplot(*args, **kwargs)


def _check(result: SimulationResult) -> None:
    if result.n_samples < 2:
        raise InvalidInput(
            f"a figure needs at least two samples; the result has {result.n_samples}"
        )


def _title(result: SimulationResult, what: str) -> str:
    parts = [str(result.meta.get(k)) for k in ("robot", "controller") if result.meta.get(k)]
    return f"{what} ({', '.join(parts)})" if parts else what


def task_plane_axes(result: SimulationResult) -> list[tuple[int, str]]:
    """World axes of the task plane with the paper's names: ``[(0, "x"), (2, "y")]`` for the
    two-link arm, whose circle lies in the world x-z plane.

    When the desired path is flat along one world axis, the other two are the paper's x and
    y; otherwise all three world axes are returned with their own names.
    """
    spread = np.ptp(np.asarray(result.x_d, dtype=float), axis=0)
    flat = np.flatnonzero(spread <= 1e-6 * max(float(spread.max()), 1e-9))
    if flat.size == 1:
        keep = [i for i in range(3) if i != int(flat[0])]
        return [(keep[0], "x"), (keep[1], "y")]
    return [(i, _AXIS_NAMES[i]) for i in range(3)]


#: What Fig. 2 shows for a run without a Cartesian target.
NO_TARGET_NOTE = "joint-space trajectory: no Cartesian target\n(see joint_errors)"


# ---------------------------------------------------------------------- single runs
def plot_errors_xy(result: SimulationResult) -> Figure:
    """Fig. 2 of the paper: the x and y tracking errors ``x_d - x`` [mm] over time [s].

    x is solid and y dashed; for the two-link arm the paper's x and y are world x and z
    (see :func:`task_plane_axes`).
    """
    _check(result)
    fig = _figure()
    ax = _axes(fig, 1, 1, 1)
    err = 1e3 * result.cartesian_error
    styles = ("-", "--", ":")
    for (i, name), style in zip(task_plane_axes(result), styles, strict=False):
        world = _AXIS_NAMES[i]
        label = f"$e_{name}$" + (f" (world {world})" if world != name else "")
        ax.plot(result.t, err[:, i], style, lw=1.2, color="k", label=label)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("tracking error $x_d - x$ [mm]")
    ax.set_title(_title(result, "Fig. 2: Cartesian tracking errors"))
    if np.isfinite(err).all():
        ax.legend(loc="upper right")
    else:  # a joint-space trajectory: no x_d to plot against
        ax.text(0.5, 0.5, NO_TARGET_NOTE, transform=ax.transAxes, ha="center", va="center")
    return fig


def plot_torques_joint1(result: SimulationResult, joint: int = 0) -> Figure:
    """Fig. 3 of the paper: joint-1 torques [N m]: ``tau_pd`` solid, ``tau_nn`` dashed,
    ``tau_r`` dash-dot.

    Args:
        result: the run.
        joint: velocity index of the joint (0 is the paper's joint 1).
    """
    _check(result)
    if not 0 <= joint < result.tau.shape[1]:
        raise InvalidInput(f"joint must be in [0, {result.tau.shape[1]}); got {joint!r}")
    fig = _figure()
    ax = _axes(fig, 1, 1, 1)
    ax.plot(result.t, result.tau_pd[:, joint], "-", lw=1.0, color="k", label=r"$\tau_{PD}$")
    ax.plot(result.t, result.tau_nn[:, joint], "--", lw=1.0, color="C0", label=r"$\tau_{nn}$")
    ax.plot(result.t, result.tau_r[:, joint], "-.", lw=1.0, color="C3", label=r"$\tau_r$")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(f"joint {joint + 1} torque [N m]")
    ax.set_title(_title(result, f"Fig. 3: joint-{joint + 1} torques"))
    ax.legend(loc="best", ncol=3)
    return fig


def plot_joint_errors(result: SimulationResult) -> Figure:
    """Joint tracking errors ``e = q_d (-) q`` of every joint [mrad] over time [s]."""
    _check(result)
    fig = _figure()
    ax = _axes(fig, 1, 1, 1)
    for j in range(result.e.shape[1]):
        ax.plot(result.t, 1e3 * result.e[:, j], lw=1.0, label=f"$e_{{{j + 1}}}$")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("joint error e [mrad]")
    ax.set_title(_title(result, "Joint tracking errors"))
    ax.legend(loc="best", ncol=min(7, result.e.shape[1]))
    return fig


def plot_robust_terms(result: SimulationResult) -> Figure:
    """The robust term's bound estimate ``rho_hat`` [N m] (15) and boundary layer ``Phi``
    [N m rad/s] (19) over time [s], stacked."""
    _check(result)
    fig = _figure(6.4, 4.6)
    ax1 = _axes(fig, 2, 1, 1)
    ax2 = _axes(fig, 2, 1, 2, sharex=ax1)
    ax1.plot(result.t, result.rho_hat, color="C3", lw=1.2)
    ax1.set_ylabel(r"$\hat\rho$ [N m]")
    ax1.set_title(_title(result, r"Bound estimate $\hat\rho$ and boundary layer $\Phi$"))
    ax2.plot(result.t, result.Phi, color="C0", lw=1.2)
    if np.all(result.Phi > 0) and result.Phi.max() > 20 * result.Phi.min():
        ax2.set_yscale("log")
    ax2.set_ylabel(r"$\Phi$ [N m rad/s]")
    ax2.set_xlabel("time t [s]")
    return fig


def plot_weight_norm(result: SimulationResult) -> Figure:
    """Norm of the learned weights ``||theta_hat||`` (mixed units of the basis) over time."""
    _check(result)
    fig = _figure()
    ax = _axes(fig, 1, 1, 1)
    ax.plot(result.t, result.weight_norm, color="C2", lw=1.2)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(r"$\|\hat\theta\|$ [basis units]")
    ax.set_title(_title(result, "Norm of the learned weights"))
    return fig


def plot_lyapunov(result: SimulationResult) -> Figure | None:
    """The Lyapunov function V (22) [J] over time [s]; ``None`` when it was not recorded."""
    _check(result)
    v = np.asarray(result.lyapunov, dtype=float)
    ok = np.isfinite(v)
    if not ok.any():
        return None
    fig = _figure()
    ax = _axes(fig, 1, 1, 1)
    ax.plot(result.t[ok], v[ok], color="C4", lw=1.2)
    if np.all(v[ok] > 0) and v[ok].max() > 20 * v[ok].min():
        ax.set_yscale("log")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("Lyapunov function V [J]")
    ax.set_title(_title(result, "Lyapunov function V, eq. (22)"))
    return fig


# ---------------------------------------------------------------------- comparisons
#: Bars of :func:`plot_comparison`: metric key, label, scale to the shown unit.
COMPARISON_METRICS = (
    ("rms_cart_last", "RMS error\nlast period [mm]", 1e3),
    ("max_cart_last", "max error\nlast period [mm]", 1e3),
    ("torque_tv_last", "torque variation\nlast period [N m]", 1.0),
)
#: The same for runs without a Cartesian target (joint-space trajectories): joint errors.
COMPARISON_METRICS_JOINT = (
    ("rms_joint_last", "RMS joint error\nlast period [mrad]", 1e3),
    ("max_joint", "max joint error\nwhole run [mrad]", 1e3),
    ("torque_tv_last", "torque variation\nlast period [N m]", 1.0),
)


def plot_comparison(results: Mapping[str, SimulationResult], last: float | None = None) -> Figure:
    """Controllers side by side: Cartesian error norm [mm] over time [s], and bar charts of
    accuracy and torque smoothness over the final window.  Runs on a joint-space trajectory
    (no Cartesian target, ``x_d`` NaN) show the joint error norm [mrad] instead.

    Args:
        results: controller name -> its run (same trajectory, same duration).
        last: final window [s] of the metrics; default each run's trajectory period.
    """
    if not results:
        raise InvalidInput("results must name at least one run")
    for name, r in results.items():
        if r.n_samples < 2:
            raise InvalidInput(f"run {name!r} has fewer than two samples")
    fig = _figure(11.0, 4.0)
    grid = fig.add_gridspec(1, 4, width_ratios=(2.2, 1, 1, 1))
    with matplotlib.rc_context(_STYLE):
        ax = fig.add_subplot(grid[0, 0])
        bars = [fig.add_subplot(grid[0, i + 1]) for i in range(len(COMPARISON_METRICS))]
    names = list(results)
    colors = [f"C{i % 10}" for i in range(len(names))]
    cartesian = all(np.isfinite(r.x_d).all() for r in results.values())
    floor = math.inf
    for name, color in zip(names, colors, strict=True):
        r = results[name]
        err = 1e3 * np.linalg.norm(r.cartesian_error if cartesian else r.e, axis=1)
        ax.plot(r.t, err, lw=1.0, color=color, label=name)
        # the run starts on the reference (zero error): scale to the settled errors
        settled = err[r.t >= r.t[0] + 0.1 * r.duration]
        floor = min(floor, float(settled.min())) if settled.size else floor
    if math.isfinite(floor) and floor > 0:
        ax.set_yscale("log")
        ax.set_ylim(bottom=0.5 * floor)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(r"$\|x_d - x\|$ [mm]" if cartesian else r"$\|e\|$ [mrad]")
    ax.set_title("Cartesian tracking error" if cartesian else "joint tracking error")
    ax.legend(loc="best", fontsize=8)
    metrics = {name: results[name].metrics(last) for name in names}
    pos = np.arange(len(names))
    shown = COMPARISON_METRICS if cartesian else COMPARISON_METRICS_JOINT
    for bar_ax, (key, label, scale) in zip(bars, shown, strict=True):
        values = [scale * metrics[n][key] for n in names]
        bar_ax.bar(pos, values, color=colors)
        bar_ax.set_xticks(pos, names, rotation=35, ha="right", fontsize=8)
        bar_ax.set_title(label, fontsize=9)
        finite = [v for v in values if math.isfinite(v) and v > 0]
        if finite and max(finite) > 50 * min(finite):
            bar_ax.set_yscale("log")
    return fig


# ---------------------------------------------------------------------- files
def save_figure(
    fig: Figure, out_dir: str | os.PathLike[str], stem: str, formats: Sequence[str] = FORMATS
) -> list[Path]:
    """Write ``fig`` as ``out_dir/stem.<format>`` for each format (PNG at 150 dpi)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for fmt in formats:
        if fmt not in ("png", "svg", "pdf"):
            raise InvalidInput(f"figure format must be png, svg or pdf; got {fmt!r}")
        meta: dict[str, Any] = {"Date": None} if fmt in ("svg", "pdf") else {}
        with matplotlib.rc_context(_STYLE):
            path = atomic_savefig(fig, out / f"{stem}.{fmt}", dpi=150, metadata=meta)
        paths.append(path)
    return paths


def paper_figures(
    result: SimulationResult, out_dir: str | os.PathLike[str], formats: Sequence[str] = FORMATS
) -> list[Path]:
    """Write the paper's Fig. 2 (``fig2``) and Fig. 3 (``fig3``) of ``result`` to ``out_dir``.

    Returns:
        The files written: ``fig2.png``, ``fig2.svg``, ``fig3.png``, ``fig3.svg`` by default.
    """
    files = save_figure(plot_errors_xy(result), out_dir, "fig2", formats)
    files += save_figure(plot_torques_joint1(result), out_dir, "fig3", formats)
    return files


def all_figures(
    result: SimulationResult,
    out_dir: str | os.PathLike[str],
    *,
    comparison: Mapping[str, SimulationResult] | None = None,
    formats: Sequence[str] = FORMATS,
) -> list[Path]:
    """Write every figure of ``result`` (and of a comparison of runs) to ``out_dir``.

    Files: ``fig2``, ``fig3`` (the paper's), ``joint_errors``, ``robust_terms``,
    ``weight_norm``, ``lyapunov`` (only when recorded) and ``comparison`` (with
    ``comparison``), each in every format.
    """
    files = paper_figures(result, out_dir, formats)
    files += save_figure(plot_joint_errors(result), out_dir, "joint_errors", formats)
    files += save_figure(plot_robust_terms(result), out_dir, "robust_terms", formats)
    files += save_figure(plot_weight_norm(result), out_dir, "weight_norm", formats)
    lyap = plot_lyapunov(result)
    if lyap is not None:
        files += save_figure(lyap, out_dir, "lyapunov", formats)
    if comparison:
        files += save_figure(plot_comparison(comparison), out_dir, "comparison", formats)
    return files


# ---------------------------------------------------------------------- command line
def build_parser() -> argparse.ArgumentParser:
    """The parser of ``python -m rfel_pin.viz.figures``."""
    p = argparse.ArgumentParser(
        prog="python -m rfel_pin.viz.figures",
        description="Write the figures of a saved run (.npz), or simulate the paper's "
        "Section 4 and write its figures.",
    )
    p.add_argument("result", nargs="?", help="a run saved with SimulationResult.save (.npz)")
    p.add_argument("--out", default="figures", help="output folder (default: figures)")
    p.add_argument(
        "--compare",
        nargs="*",
        default=[],
        metavar="NAME=RUN.npz",
        help="more runs for the comparison figure",
    )
    p.add_argument(
        "--paper",
        action="store_true",
        help="simulate the paper's scenario (two-link arm, Theorem 1, friction and "
        "disturbance, 10 s) with PD, computed torque and FEL for the comparison",
    )
    p.add_argument("--duration", type=float, default=None, help="simulated time with --paper [s]")
    p.add_argument("--formats", default="png,svg", help="comma-separated: png,svg,pdf")
    return p


def comparison_runs(duration: float | None = None) -> dict[str, SimulationResult]:
    """Simulate the paper's scenario (friction + disturbance) for the comparison figure.

    Two-link arm, the circle (36), :func:`~rfel_pin.simulation.paper_scenario`, each
    controller with the library's default gains for the arm.  The first entry is Theorem 1
    (robust FEL), the run of Fig. 2 and Fig. 3, recorded with its Lyapunov function; then
    Theorem 2, classic FEL, computed torque and PD.

    Args:
        duration: simulated time [s]; default the scenario's (10 s).
    """
    from ..comparison import ControllerRun, run_controllers
    from ..loading import load_robot
    from ..simulation.scenario import default_scenario

    robot = load_robot("twolink")
    runs = [
        ControllerRun("robust FEL (Thm 1)", "robust_fel", lyapunov=True),
        ControllerRun("adaptive FEL (Thm 2)", "adaptive_fel"),
        ControllerRun("FEL", "fel"),
        ControllerRun("computed torque", "computed_torque"),
        ControllerRun("PD", "pd"),
    ]
    return run_controllers(robot, default_scenario(robot), runs, duration=duration)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m rfel_pin.viz.figures``; returns the exit status."""
    from ..simulation.result import SimulationResult

    args = build_parser().parse_args(argv)
    formats = [f.strip() for f in args.formats.split(",") if f.strip()]
    comparison: dict[str, SimulationResult] = {}
    for item in args.compare:
        name, sep, path = item.partition("=")
        if not sep:
            print(f"error: --compare takes NAME=RUN.npz; got {item!r}", file=sys.stderr)
            return 2
        comparison[name] = SimulationResult.load(path)
    if args.paper:
        runs = comparison_runs(args.duration)
        main_run = next(iter(runs.values()))
        comparison = {**runs, **comparison}
    elif args.result:
        main_run = SimulationResult.load(args.result)
    else:
        print("error: give a saved run (.npz) or --paper", file=sys.stderr)
        return 2
    files = all_figures(main_run, args.out, comparison=comparison or None, formats=formats)
    for f in files:
        print(f)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
