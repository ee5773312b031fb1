"""The external URDF corpus: fixed-base arm URDFs that other installable packages ship.

Each URDF either tracks the default circle (RobustFEL nominal <= 0.5 mm last-period Cartesian
RMS; with +-20 % parameters and friction <= 1 mm and <= half of computed torque's; nothing
diverged: :func:`rfel_pin.loading.inspect.tracking_check`) or is refused by a typed error
naming the cause.  A URDF refused for a singular inertia matrix is tried again with
``inertia="geometry"`` (the documented way on), as a second row.

Usage::

    python benchmarks/urdf_corpus.py --out docs/urdf_corpus.md      # the whole table
    python benchmarks/urdf_corpus.py --only pendulum5 --duration 4  # a subset, quicker
    python benchmarks/urdf_corpus.py --coupling   # each URDF's coupling A (no simulation)

Packages: ``pybullet`` (its ``pybullet_data``) and ``example-robot-data`` (its arms beyond
the registry's), both in the ``test`` extra.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rfel_pin import load_robot
from rfel_pin.exceptions import RfelError, UncontrollableModel
from rfel_pin.loading import example_robot_data_dir
from rfel_pin.loading.inspect import tracking_check


@dataclass(frozen=True)
class Entry:
    """One URDF of the corpus: its package, its path inside the package's data folder."""

    package: str
    path: str
    note: str = ""
    ee_frame: str | None = None


#: pybullet's pybullet_data and example-robot-data's arms that the registry does not name.
CORPUS = (
    Entry("pybullet", "kuka_iiwa/model.urdf"),
    Entry("pybullet", "kuka_iiwa/model_vr_limits.urdf"),
    Entry("pybullet", "kuka_iiwa/model_free_base.urdf"),
    Entry("pybullet", "franka_panda/panda.urdf"),
    Entry("pybullet", "xarm/xarm6_robot.urdf"),
    Entry("pybullet", "pendulum5.urdf", "the 5-joint continuous chain of the blow-up"),
    Entry("pybullet", "TwoJointRobot_wo_fixedJoints.urdf"),
    Entry("pybullet", "TwoJointRobot_w_fixedJoints.urdf"),
    Entry("example-robot-data", "ur_description/urdf/ur3_gripper.urdf"),
    Entry("example-robot-data", "ur_description/urdf/ur5_gripper.urdf"),
    Entry("example-robot-data", "ur_description/urdf/ur3_joint_limited_robot.urdf"),
    Entry("example-robot-data", "ur_description/urdf/ur5_joint_limited_robot.urdf"),
    Entry("example-robot-data", "ur_description/urdf/ur10_joint_limited_robot.urdf"),
    Entry("example-robot-data", "panda_description/urdf/panda_collision.urdf"),
    Entry("example-robot-data", "so_arm_description/urdf/so100.urdf"),
    Entry("example-robot-data", "double_pendulum_description/urdf/double_pendulum.urdf"),
    Entry("example-robot-data", "double_pendulum_description/urdf/double_pendulum_continuous.urdf"),
    Entry("example-robot-data", "double_pendulum_description/urdf/double_pendulum_simple.urdf"),
    Entry("example-robot-data", "asr_twodof_description/urdf/TwoDofs.urdf"),
    Entry("example-robot-data", "talos_data/robots/talos_left_arm.urdf"),
    Entry("example-robot-data", "finger_edu_description/robots/finger_edu.urdf"),
    Entry("example-robot-data", "baxter_description/urdf/baxter.urdf"),
    Entry("example-robot-data", "baxter_description/urdf/baxter.urdf", ee_frame="right_gripper"),
)


def package_folder(package: str) -> Path:
    """The data folder of ``package`` (raises RfelError-free ImportError if not installed)."""
    if package == "pybullet":
        import pybullet_data

        return Path(pybullet_data.getDataPath())
    return example_robot_data_dir() / "robots"


def _findings(robot: object) -> str:
    audit = robot.audit()  # type: ignore[attr-defined]
    parts = []
    kinds: dict[str, int] = {}
    for f in audit.warnings:
        key = f.message.split(":")[0].split("(")[0].strip()
        key = {
            "is massless but has a non-zero inertia": "massless link with inertia",
            "has no <limit> with a positive effort and velocity": "joint without limits",
        }.get(key, key)
        kinds[key] = kinds.get(key, 0) + 1
    parts += [f"{n} x {k}" if n > 1 else k for k, n in kinds.items()]
    if audit.locked:
        parts.append(f"locked {', '.join(audit.locked)}")
    parts.append(f"ee {audit.ee_frame}")
    return "; ".join(parts)


def row(entry: Entry, duration: float, inertia: str = "urdf") -> list[str]:
    """``[URDF, package, nq/nv, audit findings, RFEL nominal, RFEL, CT, PD]`` (mm) or the
    refusal in the last cells."""
    path = package_folder(entry.package) / entry.path
    name = entry.path + (" (inertia='geometry')" if inertia != "urdf" else "")
    name += f" (ee_frame={entry.ee_frame!r})" if entry.ee_frame else ""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the audit's findings are the table's column
            robot = load_robot(path, inertia=inertia, ee_frame=entry.ee_frame)
    except RfelError as exc:
        reason = str(exc).replace("\n", " ").replace("|", "/")
        return [name, entry.package, "-", "-", f"refused: {type(exc).__name__}: {reason[:300]}"]
    except Exception as exc:  # a bug to fix (issue 13 item 7): shown, not hidden
        return [name, entry.package, "-", "-", f"BARE {type(exc).__name__}: {exc}"[:300]]
    sizes = f"{robot.nq}/{robot.nv}"
    try:
        check = tracking_check(robot, duration=duration)
    except Exception as exc:
        reason = str(exc).replace("\n", " ").replace("|", "/")
        return [
            name,
            entry.package,
            sizes,
            _findings(robot),
            f"refused: {type(exc).__name__}: {reason[:300]}",
        ]
    verdict = "tracks" if check.passed else "FAILS the criteria"
    return [name, entry.package, sizes, _findings(robot), *check.cells(), verdict]


def table(entries: tuple[Entry, ...], duration: float) -> list[list[str]]:
    """All rows, with a geometry-inertia retry for each URDF refused as uncontrollable."""
    rows = []
    for entry in entries:
        start = time.perf_counter()
        rows.append(row(entry, duration))
        if rows[-1][4].startswith(f"refused: {UncontrollableModel.__name__}"):
            rows.append(row(entry, duration, inertia="geometry"))
        print(f"{entry.path}: {time.perf_counter() - start:.1f} s", file=sys.stderr)
    return rows


def markdown(rows: list[list[str]], duration: float) -> str:
    """The table as Markdown (refusals span the four error columns)."""
    head = (
        "| URDF | package | nq/nv | audit findings | RFEL nominal [mm] | RFEL +-20 % [mm] | "
        "CT +-20 % [mm] | PD +-20 % [mm] | verdict |\n"
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
    )
    lines = []
    for r in rows:
        cells = r if len(r) == 9 else [*r[:4], r[4], "", "", "", "refused"]
        lines.append("| " + " | ".join(cells) + " |")
    return (
        f"Made by `python benchmarks/urdf_corpus.py --out docs/urdf_corpus.md` "
        f"({duration:g} s runs, last-period Cartesian RMS, dt = 1 ms, seed 0).\n\n"
        + head
        + "\n".join(lines)
        + "\n"
    )


def blowup_numbers(dt: float = 1e-3) -> dict[str, float]:
    """The sampled-loop shares on pybullet's 5-joint chain at the circle's start pose.

    ``s+ = (I - dt M^-1 (K_D + k P)) s`` is stable only while ``dt lambda_max(M^-1 (K_D + k
    P)) < 2``.  Returns ``dt lambda_max(M^-1 K_D)`` for the former default ``K_D = 60
    diag(m)`` (``kd_share_before``) and the present one (``kd_share``), the layer's share
    before (``layer_share_before``, a fixed layer gain 0.5) and now (``layer_share``, the
    ``LayerCap`` part's ``c_eff``).
    """
    from rfel_pin import CircleTrajectory, RobustFEL
    from rfel_pin.controllers.defaults import inverse_inertia_bound, robot_scales, sampled_gain
    from rfel_pin.controllers.parts import LayerCap

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot(package_folder("pybullet") / "pendulum5.urdf")
    q0 = CircleTrajectory(robot).q_start
    m0 = robot.mass_matrix(q0)
    sc = robot_scales(robot, dt)
    ctrl = RobustFEL(robot, dt=dt)
    zero = np.zeros(robot.nv)
    ctrl.step(0.0, q0, zero, q0, zero, zero)  # the first step fixes M_start (the cap's M)
    cap = next(part for part in ctrl.parts if isinstance(part, LayerCap))
    return {
        "kd_share_before": sampled_gain(m0, min(60.0, 0.15 / dt) * sc.m, dt),
        "layer_share_before": 0.5,
        "kd_share": sampled_gain(m0, ctrl.K_D, dt),
        # k dt lambda_max(P^1/2 M^-1 P^1/2) at the largest layer gain k = 1 / cap
        "layer_share": dt * inverse_inertia_bound(ctrl.P, (m0,)) / cap.cap,
    }


def coupling(entries: tuple[Entry, ...], dt: float = 1e-3) -> list[str]:
    """``URDF  A  kappa`` per entry: the coupling ``A`` (``RobotScales.coupling``, the median of
    ``lambda_max(M^-1 diag m)``) that decides RobustFEL's inertia-shaped ``K_D``
    (``RobotScales.coupled``, docs/math.md §9.9), and the diagonal's ``kappa`` at ``dt``."""
    from rfel_pin.controllers.defaults import robot_scales

    lines = []
    for entry in entries:
        name = entry.path + (f" (ee_frame={entry.ee_frame!r})" if entry.ee_frame else "")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                robot = load_robot(
                    package_folder(entry.package) / entry.path, ee_frame=entry.ee_frame
                )
            sc = robot_scales(robot, dt)
        except RfelError as exc:
            lines.append(f"{name:70s} refused: {type(exc).__name__}")
            continue
        shape = "inertia-shaped" if sc.coupled else "diagonal"
        lines.append(f"{name:70s} A {sc.coupling:7.2f}  kappa {sc.kappa:5.1f} /s  {shape}")
    return lines


def main(argv: list[str] | None = None) -> int:
    """Command line: see the module docstring."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="write the Markdown table here")
    parser.add_argument("--duration", type=float, default=10.0, help="[s] per run")
    parser.add_argument("--only", action="append", default=[], help="substring of the path")
    parser.add_argument(
        "--blowup", action="store_true", help="print the continuous chain's sampled-loop shares"
    )
    parser.add_argument(
        "--coupling", action="store_true", help="print each URDF's coupling A (docs/math.md §9.9)"
    )
    args = parser.parse_args(argv)
    if args.coupling:
        print("\n".join(coupling(CORPUS)))
        return 0
    if args.blowup:
        for key, value in blowup_numbers().items():
            print(f"{key:20s} {value:.2f}")
        return 0
    entries = tuple(e for e in CORPUS if not args.only or any(s in e.path for s in args.only))
    text = markdown(table(entries, args.duration), args.duration)
    if args.out is not None:
        args.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
