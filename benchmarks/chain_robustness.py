"""The 12-joint continuous chain under ``robustness_scenario()``: why computed torque misses,
whether RobustFEL converges, and what limits it (issue 13's arm criterion).

Every figure of benchmarks/results/chain_robustness.md is printed by one part of this script::

    python benchmarks/chain_robustness.py scales            # gains, friction, draws (no run)
    python benchmarks/chain_robustness.py baseline          # RFEL / CT / PD, 4 s, seed 0
    python benchmarks/chain_robustness.py ct                # CT: default vs uncapped gains
    python benchmarks/chain_robustness.py rfel              # RFEL: split of the scenario, options
    python benchmarks/chain_robustness.py long [--duration 20]   # RFEL per period
    python benchmarks/chain_robustness.py seeds [--seeds 1 2]    # other parameter draws
    python benchmarks/chain_robustness.py shaped            # RFEL with K_D = c M(q0)
    python benchmarks/chain_robustness.py defaults          # RFEL's defaults since §9.9

The parts before ``defaults`` study the diagonal default ``K_D = kappa diag(m)`` (fitted to the
start pose) with ``Gamma`` at the lowered ``kappa``, RobustFEL's defaults when the study was
made; they run it as :func:`diagonal_rfel`, so they still give the study's figures.  Since
then the default ``K_D`` of a coupled chain is ``60 M(q0)`` with ``Gamma`` at 60 /s
(docs/math.md §9.9): ``defaults`` runs that.

Each run is the default circle at dt = 1 ms, ``on_divergence="stop"``; the error is the
last-period (2 s) Cartesian RMS unless a part says otherwise.  ``--json PATH`` appends the rows.
Deterministic: the plant's parameter draw is ``simulate(..., seed=)``; no timing is reported,
so single runs suffice (a rerun gives the same digits).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import urdf_models as um  # noqa: E402  (the chain's URDF, written by the tests' builder)

from rfel_pin import PD, CircleTrajectory, ComputedTorque, RobustFEL, load_robot, simulate  # noqa: E402
from rfel_pin.controllers.defaults import robot_scales, sampled_gain  # noqa: E402
from rfel_pin.controllers.parts import (  # noqa: E402
    DEFAULT_PARTS,
    DesiredRegressor,
    HybridDamping,
    without,
)
from rfel_pin.simulation.scenario import robustness_scenario  # noqa: E402

DT = 1e-3
PARTS = ("scales", "baseline", "ct", "rfel", "long", "seeds", "shaped", "defaults")
ROWS: list[dict[str, Any]] = []


def chain() -> Any:
    path = um.write(Path(tempfile.mkdtemp()) / "chain12.urdf", um.continuous_chain(12))
    return load_robot(path)


def scenarios() -> dict[str, Any]:
    full = robustness_scenario()
    return {
        "nominal": None,
        "params": full.with_(friction_v=0.0, friction_c=0.0, name="params"),
        "friction": full.with_(parameter_error=0.0, name="friction"),
        "viscous": full.with_(parameter_error=0.0, friction_c=0.0, name="viscous"),
        "coulomb": full.with_(parameter_error=0.0, friction_v=0.0, name="coulomb"),
        "full": full,
    }


def flips(s: np.ndarray) -> float:
    """Share of steps where ``s`` nearly reverses (``s_k . s_k-1 < -0.5 |s_k|^2``)."""
    dots = np.einsum("ij,ij->i", s[1:], s[:-1])
    return float((dots < -0.5 * np.einsum("ij,ij->i", s[1:], s[1:])).mean())


def run(robot: Any, label: str, ctrl: Any, scen: str, duration: float = 4.0, seed: int = 0) -> Any:
    traj = CircleTrajectory(robot)
    result = simulate(
        robot, ctrl, traj, duration, scenario=scenarios()[scen], seed=seed, on_divergence="stop"
    )
    w = result.window(2.0)
    row = {
        "label": label,
        "scenario": scen,
        "seed": seed,
        "duration": duration,
        "status": result.status,
        "rms_cart_last_mm": 1e3 * result.metrics()["rms_cart_last"],
        "rms_joint_last_rad": result.metrics()["rms_joint_last"],
        "max_tau": float(np.abs(result.tau).max()),
        "saturated_share": float(
            (np.abs(result.tau) >= 0.999 * robot.effort_limit).any(axis=1).mean()
        ),
        "rho_hat_max": float(result.rho_hat.max()),
        "rho_hat_end": float(result.rho_hat[-1]),
        "Phi_end": float(result.Phi[-1]),
        "s_flips_last": flips(result.s[w]),
        "tau_r_rms_last": float(np.sqrt((result.tau_r[w] ** 2).sum(1).mean())),
    }
    ROWS.append(row)
    print(
        f"{label:34s} {scen:9s} seed {seed} {duration:4.0f} s {result.status:9s} "
        f"last {row['rms_cart_last_mm']:9.3f} mm  max|tau| {row['max_tau']:7.1f}  "
        f"sat {row['saturated_share']:.3f}  rho_max {row['rho_hat_max']:8.3g}  "
        f"flips {row['s_flips_last']:.3f}",
        flush=True,
    )
    return result


def diagonal_rfel(robot: Any, **options: Any) -> Any:
    """RobustFEL with the diagonal ``kappa diag(m)`` fitted to the start pose's budget and
    ``Gamma`` at the lowered ``kappa``: the defaults this study was made on."""
    sc = robot_scales(robot, DT)
    m0 = robot.mass_matrix(CircleTrajectory(robot).q_start)
    k_d = np.diag(sc.kappa * sc.m)
    k_d = k_d * min(1.0, sc.damping * DT / sampled_gain(m0, k_d, DT))
    return RobustFEL(robot, dt=DT, K_D=options.pop("K_D", k_d), **options)


def part_scales(robot: Any) -> None:
    """Gains, friction and parameter draws; no simulation."""
    sc = robot_scales(robot, DT)
    kappa0 = min(60.0, 0.15 / DT)
    traj = CircleTrajectory(robot)
    q0 = traj.q_start
    m0 = robot.mass_matrix(q0)
    print(f"kappa default {kappa0:g} /s, lowered to {sc.kappa:.4g} /s on this chain")
    print(
        "median over sampled poses of dt lambda_max(M^-1 kappa0 diag m): "
        f"{np.median([sampled_gain(m, kappa0 * sc.m, DT) for m in sc.mass_samples]):.4g}"
    )
    print(f"m_i (median M_ii) [kg m^2]: {np.round(sc.m, 3).tolist()}")
    print(f"M_ii at the circle's start:  {np.round(np.diag(m0), 3).tolist()}")
    ev = np.linalg.eigvals(np.linalg.solve(m0, np.diag(sc.m))).real
    print(f"lambda(M(q0)^-1 diag m): max {ev.max():.4g} min {ev.min():.4g} [dimensionless]")
    ct = ComputedTorque(robot, dt=DT)
    rf = diagonal_rfel(robot)
    print(
        f"CT gains: K_p {np.max(ct.K_p):.4g} /s^2, K_v {np.max(ct.K_v):.4g} /s "
        f"(uncapped: {kappa0**2 / 4:g}, {kappa0:g})"
    )
    print(
        f"RFEL: Lambda {np.max(rf.Lambda):.4g} /s, "
        f"Gamma {float(np.max(rf.Gamma)):.4g}, gamma {rf.gamma:.4g}, "
        f"K_D share at q0 {sampled_gain(m0, np.diag(sc.kappa * sc.m), DT):.4g} "
        "(fitted to 1 at step 0)"
    )
    # friction of the scenario (friction_relative: F = value * m_i)
    fv, fc = 1.0 * sc.m, 0.75 * sc.m
    g = robot.gravity(q0) if hasattr(robot, "gravity") else None
    print(f"F_v [N m s/rad] = 1.0 m_i: {np.round(fv, 2).tolist()}")
    print(f"F_c [N m] = 0.75 m_i:      {np.round(fc, 2).tolist()}")
    if g is not None:
        print(f"|g(q0)| [N m]:             {np.round(np.abs(g), 1).tolist()}")
    rate = np.linalg.eigvals(np.linalg.solve(m0, np.diag(fv))).real
    print(
        f"viscous modal rates lambda(M(q0)^-1 F_v) [1/s]: max {rate.max():.4g}, "
        f"min {rate.min():.4g}"
    )
    q_d, v_d, a_d = traj.sample(0.5)
    acc = np.linalg.solve(robot.mass_matrix(q_d), fc * np.sign(v_d))
    print(
        f"Coulomb as an acceleration at t=0.5 s, |M^-1 F_c sign(v_d)|_inf = "
        f"{np.abs(acc).max():.4g} rad/s^2 against |a_d|_inf {np.abs(a_d).max():.3g}; "
        f"static error under CT's K_p: {np.abs(acc).max() / np.max(ct.K_p):.3g} rad (default), "
        f"{np.abs(acc).max() / (kappa0**2 / 4):.3g} rad (uncapped)"
    )
    speeds = [np.abs(traj.sample(t)[1]).max() for t in np.linspace(0, 2, 41)]
    print(
        f"circle: radius {traj.radius:.3g} m, period {traj.period:g} s, "
        f"max joint speed {max(speeds):.3g} rad/s"
    )
    for seed in (0, 1, 2):
        true = robustness_scenario().true_robot(robot, seed)
        scale = true.parameters()[0::10] / robot.parameters()[0::10]
        mt = true.mass_matrix(q0)
        r = np.linalg.eigvals(np.linalg.solve(m0, mt)).real
        print(
            f"seed {seed}: body mass scales {np.round(scale, 2).tolist()}; "
            f"lambda(M^-1 M_true) in [{r.min():.3f}, {r.max():.3f}]"
        )


def part_baseline(robot: Any) -> None:
    run(robot, "RobustFEL, diagonal K_D", diagonal_rfel(robot), "full")
    run(robot, "ComputedTorque", ComputedTorque(robot, dt=DT), "full")
    run(robot, "PD", PD(robot, dt=DT), "full")


def ct_uncapped(robot: Any) -> Any:
    kappa0 = min(60.0, 0.15 / DT)
    return ComputedTorque(robot, dt=DT, K_p=kappa0**2 / 4, K_v=kappa0)


def part_ct(robot: Any) -> None:
    for scen in ("nominal", "params", "friction", "full"):
        run(robot, "CT default gains", ComputedTorque(robot, dt=DT), scen)
    for scen in ("nominal", "params", "viscous", "coulomb", "full"):
        run(robot, "CT kappa=60 gains", ct_uncapped(robot), scen)


def part_rfel(robot: Any) -> None:
    for scen in ("params", "friction", "viscous", "coulomb"):
        run(robot, "RobustFEL, diagonal K_D", diagonal_rfel(robot), scen)
    base = diagonal_rfel(robot)
    kappa0 = min(60.0, 0.15 / DT)
    boost = (kappa0 / base.scales.kappa) ** 2
    run(
        robot,
        f"RFEL Gamma x{boost:.0f} (kappa0)",
        diagonal_rfel(robot, Gamma=base.Gamma * boost),
        "full",
    )
    run(robot, "RFEL Gamma x25", diagonal_rfel(robot, Gamma=base.Gamma * 25), "full")
    # Y at the measured state, the paper's (results/chain_robustness.md: "RFEL regressor=measured")
    measured = without(DEFAULT_PARTS, DesiredRegressor, HybridDamping)
    run(robot, "RFEL Y measured", diagonal_rfel(robot, parts=measured), "full")


def part_shaped(robot: Any) -> None:
    """RobustFEL with a constant K_D shaped like the start pose's inertia, ``c M(q0)``: every
    mode gets the bandwidth ``c`` (its sampled share is ``c dt``), where the default diagonal
    ``kappa diag(m)`` gives the chain's modes 0.87 to 1000 /s."""
    q0 = CircleTrajectory(robot).q_start
    m0 = robot.mass_matrix(q0)
    for c in (15.0, 60.0):
        run(robot, f"RFEL K_D = {c:g} M(q0)", diagonal_rfel(robot, K_D=c * m0), "full")
    run(robot, "RFEL K_D = 60 M(q0)", diagonal_rfel(robot, K_D=60.0 * m0), "nominal")
    run(robot, "RFEL K_D = 60 M(q0)", diagonal_rfel(robot, K_D=60.0 * m0), "full", 10.0)


def part_defaults(robot: Any, seeds: list[int]) -> None:
    """RobustFEL's defaults since docs/math.md §9.9: ``K_D = 60 M0(q_d)`` at the desired pose and
    ``Gamma`` at 60 /s; against computed torque at its default gains (60 /s since §10)."""
    run(robot, "RobustFEL defaults", RobustFEL(robot, dt=DT), "nominal")
    for seed in [0, *seeds]:
        run(robot, "RobustFEL defaults", RobustFEL(robot, dt=DT), "full", seed=seed)
        run(robot, "ComputedTorque", ComputedTorque(robot, dt=DT), "full", seed=seed)
    part_long(robot, 10.0, RobustFEL(robot, dt=DT), "RobustFEL defaults")


def part_long(
    robot: Any, duration: float, ctrl: Any = None, label: str = "RobustFEL, diagonal K_D"
) -> None:
    ctrl = diagonal_rfel(robot) if ctrl is None else ctrl
    result = run(robot, label, ctrl, "full", duration)
    ec = np.linalg.norm(result.cartesian_error, axis=1)
    for k in range(int(duration // 2)):
        w = (result.t >= 2 * k) & (result.t < 2 * k + 2)
        rms = 1e3 * float(np.sqrt(np.mean(ec[w] ** 2)))
        ROWS.append(
            {
                "label": f"{label} per period",
                "period": k,
                "rms_cart_mm": rms,
                "rho_hat_end": float(result.rho_hat[w][-1]),
                "weight_norm_end": float(result.weight_norm[w][-1]),
                "s_flips": flips(result.s[w]),
            }
        )
        print(
            f"  period {k:2d} ({2 * k:2d}-{2 * k + 2:2d} s): {rms:8.3f} mm  "
            f"rho_hat {result.rho_hat[w][-1]:9.4g}  |theta| {result.weight_norm[w][-1]:.5g}  "
            f"flips {flips(result.s[w]):.3f}",
            flush=True,
        )


def part_seeds(robot: Any, seeds: list[int]) -> None:
    for seed in seeds:
        run(robot, "RobustFEL, diagonal K_D", diagonal_rfel(robot), "full", seed=seed)
        run(robot, "CT default gains", ComputedTorque(robot, dt=DT), "full", seed=seed)
        run(robot, "CT kappa=60 gains", ct_uncapped(robot), "full", seed=seed)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("part", choices=PARTS)
    p.add_argument("--duration", type=float, default=20.0, help="for 'long' [s]")
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2], help="for 'seeds'")
    p.add_argument("--json", type=Path, help="append the rows to this JSON file")
    args = p.parse_args(argv)
    robot = chain()
    {
        "scales": lambda: part_scales(robot),
        "baseline": lambda: part_baseline(robot),
        "ct": lambda: part_ct(robot),
        "rfel": lambda: part_rfel(robot),
        "long": lambda: part_long(robot, args.duration),
        "seeds": lambda: part_seeds(robot, args.seeds),
        "shaped": lambda: part_shaped(robot),
        "defaults": lambda: part_defaults(robot, args.seeds),
    }[args.part]()
    if args.json:
        old = json.loads(args.json.read_text()) if args.json.exists() else []
        args.json.write_text(json.dumps(old + ROWS, indent=1) + "\n")


if __name__ == "__main__":
    main()
