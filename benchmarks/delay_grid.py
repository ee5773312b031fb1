"""A user's own loop with torque delay and a velocity filter: PD, computed torque, RobustFEL.

The loop is written with the public API only (a :class:`~rfel_pin.Plant` advanced one control
period at a time around :meth:`~rfel_pin.Controller.step`)::

    q_m = encoder(q)                                   # each joint's angle, 16-bit
    v_hat = low_pass(backward_difference(q_m), f)      # first-order, cutoff f [Hz]
    tau_cmd = controller.step(t, q_m, v_hat, q_d, v_d, a_d)
    tau = command of d periods ago                     # torque delay, zero at first
    q, v = plant.advance(q, v, plant.saturate(tau), t, dt, substeps)

Plant: the controller's URDF with 0.5 N m s/rad of viscous friction on every joint and the
URDF effort limits (not the URDF's ``<dynamics damping friction>``: RobustFEL's model starts
with friction zero, ``theta0="nominal"``, to match); trajectory: the paper's circle on the
two-link arm, the default circle elsewhere; start at rest at ``q_d(0)``; 6 s.  Figures per
run:

* ``rms``: RMS over the last 2 s of the true joint error ``||q_d - q||`` [rad];
* ``tv``: mean over the run of ``||tau_k+1 - tau_k||_1``, the commanded torque [N m];
* ``diverged``: the time [s] at which the state left ``|v| < 1e3`` rad/s, became non-finite,
  or the controller raised (``None``: it did not).

Gains: ``--gains defaults`` (the constructors' defaults with no ``loop=``: the loop undeclared,
so sized for :meth:`Loop.assumed <rfel_pin.loop.Loop.assumed>`) or ``--gains derived`` (each
controller built with ``loop=`` the loop the run has: see :func:`derived_controller`).

Examples::

    python benchmarks/delay_grid.py --arms panda,xarm7,twolink --delays 1,2,4 --filters 100 \
        --out benchmarks/results/delay_grid_before.md
    python benchmarks/delay_grid.py --gains derived --arms panda --delays 0,2,4 --filters 20,200
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rfel_pin import PD, CircleTrajectory, ComputedTorque, Plant, RobustFEL, list_robots, load_robot
from rfel_pin.controllers.parts import (
    DEFAULT_PARTS,
    FrictionIdentifier,
    LayerCap,
    Part,
    WeightedNorm,
    replace,
    without,
)
from rfel_pin.exceptions import RfelError

FRICTION_V = 0.5  # [N m s/rad], every joint
DURATION = 6.0  # [s]
LAST = 2.0  # [s], the RMS window
COUNTS = 2**16  # encoder counts per revolution
CONTROLLERS = ("pd", "computed_torque", "robust_fel")


@dataclass
class Cell:
    """One run: arm, loop, controller and its figures (module docstring)."""

    arm: str
    dt: float
    delay: int
    cutoff: float
    controller: str
    rms: float
    tv: float
    diverged: float | None


def trajectory(robot: Any) -> CircleTrajectory:
    """The paper's circle on the two-link arm, the default circle elsewhere."""
    if robot.name == "twolink":
        return CircleTrajectory.paper(robot)
    return CircleTrajectory(robot)


def velocity_lag(dt: float, cutoff: float) -> float:
    """Low-frequency delay [s] of the backward difference through the first-order low-pass
    ``v += beta (v_raw - v)``, ``beta = 1 - exp(-2 pi f dt)``: ``dt / 2 + (1 - beta) dt / beta``."""
    beta = 1.0 - math.exp(-2.0 * math.pi * cutoff * dt)
    return 0.5 * dt + (1.0 - beta) * dt / beta


def derived_controller(
    name: str,
    robot: Any,
    dt: float,
    delay: int,
    cutoff: float,
    norm: str = "default",
    scale: float = 1.0,
) -> Any:
    """``name`` built for the loop of this run, declared: ``cls(robot, dt=dt, loop=Loop(...))``
    (the library sizes every default gain within the loop's budget, docs/math.md §10); with
    ``scale`` the declared delays are ``scale`` times the run's."""
    from rfel_pin.loop import Loop

    loop = Loop(torque_delay=scale * delay * dt, velocity_lag=scale * velocity_lag(dt, cutoff))
    return build(name, robot, dt, loop, norm)


#: RobustFEL's parts: the defaults, or (``--norm inertia``) with ``WeightedNorm(P="inertia")``,
#: or (``--norm friction``) with the ``FrictionIdentifier`` added.
PARTS = {
    "default": DEFAULT_PARTS,
    "inertia": replace(DEFAULT_PARTS, WeightedNorm(P="inertia")),
    "friction": (*DEFAULT_PARTS, FrictionIdentifier()),
}


def build(name: str, robot: Any, dt: float, loop: Any = None, norm: str = "default") -> Any:
    """``name`` with default gains for ``loop`` (None: undeclared); RobustFEL's model starts
    from the URDF's inertial parameters with friction zero (``theta0="nominal"``), as the
    plant here has no ``<dynamics damping friction>`` of the URDF, and its parts are
    ``PARTS[norm]``."""
    if name == "robust_fel":
        return RobustFEL(robot, dt=dt, loop=loop, theta0="nominal", parts=PARTS[norm])
    cls = {"pd": PD, "computed_torque": ComputedTorque}[name]
    return cls(robot, dt=dt, loop=loop)


def scale_friction_gain(ctrl: Any, factor: float) -> np.ndarray:
    """RobustFEL's ``Gamma`` with the rows and columns of its basis's friction columns (the
    last ``2 nv``: viscous, then Coulomb) times ``sqrt(factor)``: the friction block times
    ``factor``, its coupling to the other parameters times ``sqrt(factor)`` (still SPD)."""
    basis = ctrl.basis
    if not getattr(basis, "friction", False):
        raise ValueError("--friction-gamma-scale: RobustFEL's basis has no friction columns")
    root = np.ones(basis.p)
    root[basis.p - 2 * basis.n :] = math.sqrt(factor)
    return np.asarray(root[:, None] * ctrl.Gamma * root[None, :])


def full_inverse_gain(ctrl: Any) -> np.ndarray:
    """``Gamma = c F^+`` over all of ``F`` (``--gamma full-inverse``), the directions below
    ``EXCITED**2`` of its largest entry at the least gain: the full pseudo-inverse, without the
    blocks and the ridge of
    :func:`~rfel_pin.controllers.defaults.default_adaptation_gain`, so that combinations of
    several bodies are normalized too (docs/math.md §10.4)."""
    from rfel_pin.controllers.defaults import EXCITED, weighted_gram

    sc = ctrl.scales
    kappa = sc.bandwidth if sc.coupled else sc.kappa
    weighted, gram = weighted_gram(ctrl.basis, sc)
    w, u = np.linalg.eigh(gram)
    on = w > float(np.abs(gram).max()) * EXCITED**2
    inverse = (u[:, on] / w[on]) @ u[:, on].T
    c = (kappa / 3.0) ** 2 / max(
        float(np.linalg.eigvalsh(a @ inverse @ a.T).max()) for a in weighted
    )
    gamma = c * inverse + c / float(w.max()) * (u[:, ~on] @ u[:, ~on].T)
    return 0.5 * (gamma + gamma.T)


#: ``"auto"``: RobustFEL's ``K_D`` takes the inertia's shape ``kappa M(q0)`` where the
#: diagonal does not fit the damping limit; ``"diag"``: always the diagonal, lowered.
KD_SHAPE = os.environ.get("DELAY_GRID_KD", "auto")


def run(
    arm: str,
    dt: float,
    delay: int,
    cutoff: float,
    controller: str,
    gains: str = "defaults",
    counts: int = COUNTS,
    norm: str = "default",
    gamma_scale: float = 1.0,
    gamma: str = "default",
    scale: float = 1.0,
    friction_gamma_scale: float = 1.0,
    observer: Callable[[float, Any], None] | None = None,
) -> Cell:
    """One run of the loop of the module docstring, with encoders of ``counts`` per
    revolution (and RobustFEL's ``Gamma`` ``gamma_scale`` times its default, or times
    :func:`full_inverse_gain` with ``gamma="full-inverse"``; its friction columns' block
    of ``Gamma`` then ``friction_gamma_scale`` times that).  ``observer(t, controller)``, when
    given, is called after every step."""
    robot = load_robot(arm)
    if gains == "derived":
        ctrl = derived_controller(controller, robot, dt, delay, cutoff, norm, scale)
    else:
        ctrl = build(controller, robot, dt, None, norm)
    if controller == "robust_fel" and gamma == "full-inverse":
        ctrl.Gamma = full_inverse_gain(ctrl)
    if controller == "robust_fel" and gamma_scale != 1.0:
        ctrl.Gamma = gamma_scale * ctrl.Gamma
    if controller == "robust_fel" and friction_gamma_scale != 1.0:
        ctrl.Gamma = scale_friction_gain(ctrl, friction_gamma_scale)
    plant = Plant(robot, friction_v=FRICTION_V)
    traj = trajectory(robot)
    q_d, _, _ = traj.sample(0.0)
    q, v = np.array(q_d, dtype=float), np.zeros(robot.nv)
    substeps = plant.auto_substeps(q, dt)
    steps = int(round(DURATION / dt))
    first = steps - int(round(LAST / dt))
    step = 2.0 * math.pi / counts
    beta = 1.0 - math.exp(-2.0 * math.pi * cutoff * dt)
    line: deque[np.ndarray] = deque()
    q_prev: np.ndarray | None = None
    v_hat = np.zeros(robot.nv)
    sq, tv, prev, diverged = 0.0, 0.0, None, None
    zero = robot.neutral()  # the encoders count each joint's angle from here
    for k in range(steps):
        t = k * dt
        q_d, v_d, a_d = traj.sample(t)
        if k >= first:
            e = robot.difference(q, q_d)  # q_d (-) q, (nv,) [rad]
            sq += float(e @ e)
        angle = robot.difference(zero, q)  # each joint's angle, (nv,) [rad]
        q_m = robot.integrate(zero, np.round(angle / step) * step)  # the encoders' reading
        raw = v_hat if q_prev is None else robot.difference(q_prev, q_m) / dt
        q_prev = q_m
        v_hat = v_hat + beta * (raw - v_hat)
        try:
            tau_cmd = np.array(ctrl.step(t, q_m, v_hat, q_d, v_d, a_d), dtype=float)
        except RfelError:
            diverged = t
            break
        if observer is not None:
            observer(t, ctrl)
        if prev is not None:
            tv += float(np.abs(tau_cmd - prev).sum())
        prev = tau_cmd
        line.append(tau_cmd)
        u = line.popleft() if len(line) > delay else np.zeros(robot.nv)
        tau, clipped = plant.saturate(u)
        ctrl.report_saturation(clipped)
        q, v = plant.advance(q, v, tau, t, dt, substeps)
        if not (np.isfinite(q).all() and np.isfinite(v).all()) or np.abs(v).max() > 1e3:
            diverged = t
            break
    nan = math.nan
    return Cell(
        arm, dt, delay, cutoff, controller,
        rms=math.sqrt(sq / (steps - first)) if diverged is None else nan,
        tv=tv / (steps - 1) if diverged is None else nan,
        diverged=diverged,
    )  # fmt: skip


def fmt(c: Cell) -> str:
    """``rms / tv``, or ``diverges t s``."""
    if c.diverged is not None:
        return f"**diverges {c.diverged:.2f} s**"
    return f"{c.rms:.2e} / {c.tv:.3g}"


def table(cells: list[Cell], controllers: tuple[str, ...]) -> str:
    """A markdown table, one row per arm and loop, one column per controller, and the
    acceptance of issue 23 item 3 (RobustFEL finite, RMS <= computed torque's / 3, TV <= 2x
    PD's) where the three ran."""
    head = "| arm | dt [ms] | torque delay [periods] | filter [Hz] | "
    head += " | ".join(f"{c}: RMS [rad] / TV [N m]" for c in controllers) + " | target met |"
    lines = [head, "|" + "---|" * (5 + len(controllers))]
    rows: dict[tuple[Any, ...], dict[str, Cell]] = {}
    for c in cells:
        rows.setdefault((c.arm, c.dt, c.delay, c.cutoff), {})[c.controller] = c
    for (arm, dt, delay, cutoff), by in rows.items():
        cols = [fmt(by[c]) if c in by else "-" for c in controllers]
        ok = "-"
        if set(CONTROLLERS) <= set(by):
            r, ct, pd = by["robust_fel"], by["computed_torque"], by["pd"]
            if r.diverged is not None:
                ok = "no (diverges)"
            else:
                why = []
                if ct.diverged is None and not r.rms <= ct.rms / 3:
                    why.append(f"RMS {r.rms / ct.rms:.2f}x CT")
                if pd.diverged is None and not r.tv <= 2 * pd.tv:
                    why.append(f"TV {r.tv / pd.tv:.2f}x PD")
                ok = "yes" if not why else "no (" + ", ".join(why) + ")"
        lines.append(
            f"| {arm} | {dt * 1e3:g} | {delay} | {cutoff:g} | " + " | ".join(cols) + f" | {ok} |"
        )
    return "\n".join(lines)


def paper_check() -> str:
    """The paper's scenario (two-link, friction and disturbance, exact sensors, 1 ms) with
    RobustFEL's defaults, with the gains :func:`rfel_pin.loop.loop_bandwidths` gives for
    :meth:`Loop.exact() <rfel_pin.loop.Loop.exact>`, passed explicitly, and with the inertia
    weight (``PARTS["inertia"]``): last-period Cartesian
    RMS [mm] and the robust torque's mean change per step [N m]."""
    from rfel_pin import simulate
    from rfel_pin.controllers.defaults import sampled_gain
    from rfel_pin.loop import Loop, loop_bandwidths
    from rfel_pin.simulation.scenario import paper_scenario

    robot, dt = load_robot("twolink"), 1e-3
    traj = CircleTrajectory.paper(robot)
    bw = loop_bandwidths(Loop.exact(), dt)
    base = RobustFEL(robot, dt=dt)
    share = sampled_gain(robot.mass_matrix(traj.sample(0.0)[0]), base.K_D, dt)
    c = bw.layer(share / dt) * dt
    lines = [
        f"K_D's share at q0 {share:.3f}; the budget's layer share {c:.3f}; today's c_eff "
        f"{min(0.5, max(1.5 - share, 0.05)):.3f} (before the loop's budget); kappa {bw.kappa:g}, "
        f"lam {bw.lam:g}",
        "",
        "| gains | RMS last period [mm] | tau_r change per step [N m] |",
        "|---|---|---|",
    ]
    parts = replace(DEFAULT_PARTS, LayerCap(share=c))
    derived = RobustFEL(robot, dt=dt, K_D=base.K_D, Lambda=bw.lam, Gamma=base.Gamma, parts=parts)
    runs = (
        ("defaults", RobustFEL(robot, dt=dt)),
        ("budget, explicit", derived),
        ('WeightedNorm(P="inertia")', RobustFEL(robot, dt=dt, parts=PARTS["inertia"])),
    )
    for label, ctrl in runs:
        m = simulate(robot, ctrl, traj, scenario=paper_scenario()).metrics()
        lines.append(f"| {label} | {1e3 * m['rms_cart_last']:.4f} | {m['tau_r_tv_per_step']:.4f} |")
    return "\n".join(lines)


def exact_gains() -> str:
    """Per registered arm at 1 and 2 ms on :meth:`Loop.exact() <rfel_pin.loop.Loop.exact>`:
    the coupling ``A``, today's and the budget's ``kappa``, ``K_D``'s share at the start pose
    (today's fitted default), today's layer share ``c_eff`` and the budget's
    (``dt LoopBandwidths.layer``), and whether the diagonal's fastest mode fits the damping
    limit (else the inertia's shape)."""
    from rfel_pin.controllers.defaults import robot_scales, sampled_gain, start_damping
    from rfel_pin.loop import Loop, loop_bandwidths

    lines = [
        "| arm | dt [ms] | A | today's kappa | budget's kappa | K_D share at q0 | "
        "today's c_eff | budget's layer share | diagonal fits D |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for arm in list_robots():
        robot = load_robot(arm)
        q0 = trajectory(robot).sample(0.0)[0]
        for dt in (1e-3, 2e-3):
            sc, bw = robot_scales(robot, dt), loop_bandwidths(Loop.exact(), dt)
            M0 = robot.mass_matrix(q0)
            share = sampled_gain(M0, start_damping(sc, RobustFEL(robot, dt=dt).K_D, M0, dt), dt)
            median = np.median([sampled_gain(m, bw.kappa * sc.m, dt) for m in sc.mass_samples])
            lines.append(
                f"| {arm} | {dt * 1e3:g} | {sc.coupling:.1f} | {sc.kappa:.1f} | {bw.kappa:.0f} | "
                f"{share:.3f} | {min(0.5, max(1.5 - share, 0.05)):.3f} | "
                f"{bw.layer(share / dt) * dt:.3f} | "
                f"{'yes' if median <= bw.damping * dt else 'no'} |"
            )
    return "\n".join(lines)


#: The declared grid's tables (``--gains derived``, every registered arm in two halves) and the
#: block of docs/sensing.md that :func:`summary` renders from them.
DECLARED = (
    Path(__file__).resolve().parent / "results" / "delay_grid_declared_a.md",
    Path(__file__).resolve().parent / "results" / "delay_grid_declared_b.md",
)
SENSING_DOC = Path(__file__).resolve().parents[1] / "docs" / "sensing.md"
BLOCK = "delay-grid"


def parse(text: str) -> list[Cell]:
    """The cells of a table written by :func:`table` (``nan`` where a run diverged); its
    header names the controllers."""
    cells: list[Cell] = []
    names: list[str] = []
    for line in text.splitlines():
        cols = [c.strip() for c in line.strip().strip("|").split("|")]
        if cols and cols[0] == "arm":
            names = [c.split(":")[0] for c in cols[4:-1]]
            continue
        if not names or len(cols) != 5 + len(names) or not cols[1].replace(".", "").isdigit():
            continue
        arm, dt, delay, cutoff = cols[0], float(cols[1]) * 1e-3, int(cols[2]), float(cols[3])
        for name, col in zip(names, cols[4:-1], strict=True):
            if col.startswith("**diverges"):
                t = float(col.split()[1])
                cells.append(Cell(arm, dt, delay, cutoff, name, math.nan, math.nan, t))
            elif col != "-":
                rms, tv = (float(x) for x in col.split(" / "))
                cells.append(Cell(arm, dt, delay, cutoff, name, rms, tv, None))
    return cells


def summary(cells: list[Cell]) -> str:
    """Per arm over its loops: how many RobustFEL runs diverged, moved their torque more than
    2x PD's per step, tracked above computed torque's error / 3; and the largest ratios."""
    rows: dict[str, dict[tuple[Any, ...], dict[str, Cell]]] = {}
    for c in cells:
        rows.setdefault(c.arm, {}).setdefault((c.dt, c.delay, c.cutoff), {})[c.controller] = c
    lines = [
        "| arm | loops | RobustFEL diverged | TV > 2x PD | RMS > CT / 3 | RMS > CT | "
        "largest RMS / CT's | largest TV / PD's |",
        "|---|---|---|---|---|---|---|---|",
    ]
    total = [0, 0, 0, 0, 0]
    for arm, loops in rows.items():
        n, div, tv_miss, third, above = len(loops), 0, 0, 0, 0
        worst_rms, worst_tv = 0.0, 0.0
        for by in loops.values():
            r, ct, pd = by["robust_fel"], by["computed_torque"], by["pd"]
            if r.diverged is not None:
                div += 1
                continue
            if ct.diverged is None:
                worst_rms = max(worst_rms, r.rms / ct.rms)
                third += r.rms > ct.rms / 3
                above += r.rms > ct.rms
            if pd.diverged is None:
                worst_tv = max(worst_tv, r.tv / pd.tv)
                tv_miss += r.tv > 2 * pd.tv
        for i, x in enumerate((n, div, tv_miss, third, above)):
            total[i] += x
        lines.append(
            f"| {arm} | {n} | {div} | {tv_miss} | {third} | {above} | {worst_rms:.2f} | "
            f"{worst_tv:.2f} |"
        )
    lines.append("| all | " + " | ".join(str(x) for x in total) + " | | |")
    return "\n".join(lines) + "\n\n" + spread_of_misses(rows)


def spread_of_misses(rows: dict[str, dict[tuple[Any, ...], dict[str, Cell]]]) -> str:
    """Where RobustFEL's error is above computed torque's / 3, by torque delay and by filter,
    and the quantiles of the ratio over every loop where neither diverged."""
    ratios: list[float] = []
    by: dict[tuple[str, float], list[int]] = {}
    for loops in rows.values():
        for (_, delay, cutoff), loop in loops.items():
            r, ct = loop["robust_fel"], loop["computed_torque"]
            if r.diverged is not None or ct.diverged is not None:
                continue
            ratios.append(r.rms / ct.rms)
            for key in (("torque delay [periods]", delay), ("filter [Hz]", cutoff)):
                count = by.setdefault(key, [0, 0])
                count[0] += r.rms > ct.rms / 3
                count[1] += 1
    q = np.quantile(ratios, [0.5, 0.9, 1.0]) if ratios else [math.nan] * 3
    counts = ", ".join(
        f"{name} {value:g}: {miss} of {n}" for (name, value), (miss, n) in sorted(by.items())
    )
    return (
        f"RobustFEL's RMS / computed torque's over the {len(ratios)} loops: median {q[0]:.2f}, "
        f"90th percentile {q[1]:.2f}, largest {q[2]:.2f}.  Above computed torque's / 3: "
        f"{counts}."
    )


def render_block() -> str:
    """The docs/sensing.md block: the command and :func:`summary` of :data:`DECLARED`."""
    cells = [c for path in DECLARED for c in parse(path.read_text(encoding="utf-8"))]
    names = ", ".join(f"`benchmarks/results/{p.name}`" for p in DECLARED)
    return (
        "Made by `python benchmarks/delay_grid.py --gains derived --arms <half> --out <file>` "
        f"for the two halves of the registered arms ({names}, whose first lines give the "
        "commands), rendered by `python benchmarks/delay_grid.py --summary --write`.\n\n"
        + summary(cells)
        + "\n"
    )


def write_block(text: str, body: str) -> str:
    """``text`` with the block :data:`BLOCK` replaced by ``body`` (markers kept)."""
    start, end = f"<!-- {BLOCK}:begin -->\n", f"<!-- {BLOCK}:end -->"
    head, sep, rest = text.partition(start)
    if not sep or end not in rest:
        raise SystemExit(f"{SENSING_DOC}: no block <!-- {BLOCK}:begin --> ... :end -->")
    return head + start + "\n" + body + "\n" + end + rest.split(end, 1)[1]


def _floats(text: str) -> list[float]:
    return [float(x) for x in text.split(",") if x]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--arms", default=",".join(list_robots()))
    parser.add_argument("--delays", default="0,1,2,3,4", help="torque delays [periods]")
    parser.add_argument("--filters", default="20,100,200", help="velocity cutoffs [Hz]")
    parser.add_argument("--dts", default="0.001,0.002", help="control periods [s]")
    parser.add_argument("--controllers", default=",".join(CONTROLLERS))
    parser.add_argument("--gains", choices=("defaults", "derived"), default="defaults")
    parser.add_argument("--norm", choices=tuple(PARTS), default="default", help="PARTS")
    parser.add_argument(
        "--gamma-scale", type=float, default=1.0, help="RobustFEL's Gamma times this (> 0)"
    )
    parser.add_argument(
        "--friction-gamma-scale",
        type=float,
        default=1.0,
        help="RobustFEL's Gamma on its friction columns times this (> 0): an experiment",
    )
    parser.add_argument(
        "--gamma",
        choices=("default", "full-inverse"),
        default="default",
        help="RobustFEL's Gamma: the default, or full_inverse_gain()",
    )
    parser.add_argument(
        "--declared-scale",
        type=float,
        default=1.0,
        help="with --gains derived: declare the loop's delays times this (> 0)",
    )
    parser.add_argument(
        "--counts", type=int, default=COUNTS, help="encoder counts per revolution (> 0)"
    )
    parser.add_argument(
        "--without",
        default="",
        help="RobustFEL without these parts (class names, comma-separated): an ablation",
    )
    parser.add_argument("--out", type=Path, help="write the table (markdown) here")
    parser.add_argument(
        "--paper-check", action="store_true", help="only the paper scenario (paper_check)"
    )
    parser.add_argument("--exact-gains", action="store_true", help="only exact_gains()")
    parser.add_argument(
        "--summary", action="store_true", help="summarize the declared grid's tables (no run)"
    )
    parser.add_argument(
        "--write", action="store_true", help="with --summary: write it into docs/sensing.md"
    )
    parser.add_argument(
        "--tables",
        type=Path,
        nargs="+",
        help="with --summary: these tables instead (a later one's cells replace an earlier's)",
    )
    args = parser.parse_args(argv)
    if args.summary and args.tables:
        if args.write:
            parser.error("--write renders the declared tables only; drop --tables")
        merged: dict[tuple[Any, ...], Cell] = {}
        for path in args.tables:
            for c in parse(path.read_text(encoding="utf-8")):
                merged[(c.arm, c.dt, c.delay, c.cutoff, c.controller)] = c
        print(summary(list(merged.values())))
        return 0
    if args.summary:
        body = render_block()
        if args.write:
            text = SENSING_DOC.read_text(encoding="utf-8")
            SENSING_DOC.write_text(write_block(text, body), encoding="utf-8")
        print(body)
        return 0
    if args.paper_check:
        print(paper_check())
        return 0
    if args.exact_gains:
        print(exact_gains())
        return 0
    if args.counts <= 0:
        parser.error(f"--counts must be > 0; got {args.counts}")
    if not args.declared_scale > 0:
        parser.error(f"--declared-scale must be > 0; got {args.declared_scale}")
    if not args.gamma_scale > 0:
        parser.error(f"--gamma-scale must be > 0; got {args.gamma_scale}")
    if not args.friction_gamma_scale > 0:
        parser.error(f"--friction-gamma-scale must be > 0; got {args.friction_gamma_scale}")
    controllers = tuple(c for c in args.controllers.split(",") if c)
    if args.without:
        from rfel_pin.controllers import parts as part_classes

        names = [n for n in args.without.split(",") if n]
        found = {n: getattr(part_classes, n, None) for n in names}
        unknown = [n for n, c in found.items() if not (isinstance(c, type) and issubclass(c, Part))]
        if unknown:
            parser.error(f"--without: no part named {', '.join(unknown)}")
        PARTS[args.norm] = without(PARTS[args.norm], *(getattr(part_classes, n) for n in names))
    cells = []
    start = time.perf_counter()
    for arm in [a for a in args.arms.split(",") if a]:
        for dt in _floats(args.dts):
            for delay in [int(d) for d in _floats(args.delays)]:
                for cutoff in _floats(args.filters):
                    for name in controllers:
                        c = run(
                            arm,
                            dt,
                            delay,
                            cutoff,
                            name,
                            args.gains,
                            args.counts,
                            args.norm,
                            args.gamma_scale,
                            args.gamma,
                            args.declared_scale,
                            args.friction_gamma_scale,
                        )
                        cells.append(c)
                        print(f"{arm} dt={dt:g} d={delay} f={cutoff:g} {name}: {fmt(c)}",
                              flush=True)  # fmt: skip
    text = table(cells, controllers)
    print(text)
    if args.out:
        command = "python benchmarks/delay_grid.py " + " ".join(argv or sys.argv[1:])
        args.out.write_text(
            f"# Delay grid (gains: {args.gains})\n\nMade by `{command}` "
            f"({time.perf_counter() - start:.0f} s).  Loop: benchmarks/delay_grid.py's "
            f"docstring; RMS over the last {LAST:g} s of {DURATION:g} s, TV the mean "
            f"||tau_k+1 - tau_k||_1 per step.\n\n{text}\n"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
