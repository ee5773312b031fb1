"""What each default part of RobustFEL changes: the default against the default less one part.

For each part of :data:`~rfel_pin.controllers.parts.DEFAULT_PARTS`, RobustFEL with the default
parts and with that part left out (``without(DEFAULT_PARTS, Part)``) run the same cases:

* ``paper``: the two-link arm on the paper's circle and plant (friction and disturbance), 10 s;
* ``robustness``: the Panda's default circle under +-20 % parameters and friction, 4 s;
* ``franka``: the Panda with the ``franka`` sensing preset (encoders, filtered velocity), 4 s;
* ``chain``: a 12-joint chain of continuous joints on its circle, 4 s (``--no-chain`` skips it).

Reported per case: the last-period Cartesian RMS [mm] (true joint RMS [mrad] under sensing)
and the mean torque change per step [N m], and the relative change against the defaults.

Usage::

    PYTHONPATH=$PWD .venv/bin/python benchmarks/parts_ablation.py \
        --out benchmarks/results/parts_ablation.md
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import warnings
from pathlib import Path
from typing import Any

from rfel_pin import CircleTrajectory, RobustFEL, load_robot, paper_scenario, simulate
from rfel_pin.controllers.parts import DEFAULT_PARTS, without
from rfel_pin.simulation.scenario import robustness_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))


def cases(chain: bool) -> dict[str, tuple[Any, Any, Any, float, str]]:
    """name -> (robot, trajectory, scenario, duration, metric)."""
    twolink, panda = load_robot("twolink"), load_robot("panda")
    out = {
        "paper": (twolink, CircleTrajectory.paper(twolink), paper_scenario(), 10.0, "cart"),
        "robustness": (panda, CircleTrajectory(panda), robustness_scenario(), 4.0, "cart"),
        "franka": (
            panda,
            CircleTrajectory(panda),
            robustness_scenario().with_(parameter_error=0.0, sensing="franka"),
            4.0,
            "joint",
        ),
    }
    if chain:
        import urdf_models as um  # tests/urdf_models.py: the continuous chain

        folder = Path(tempfile.mkdtemp())
        path = folder / "chain12.urdf"
        path.write_text(um.continuous_chain(12))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            robot = load_robot(str(path))
        out["chain"] = (robot, CircleTrajectory(robot), robustness_scenario(), 4.0, "cart")
    return out


def figures(robot: Any, trajectory: Any, scenario: Any, duration: float, metric: str,
            parts: Any) -> tuple[float, float]:  # fmt: skip
    """(error, torque change per step) of one run; nan where the run diverged."""
    ctrl = RobustFEL(robot, dt=scenario.dt, parts=parts)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = simulate(robot, ctrl, trajectory, duration, scenario=scenario,
                          on_divergence="stop")  # fmt: skip
    if result.status != "completed":
        return math.nan, math.nan
    sm = result.sensing_metrics()
    error = 1e3 * (result.metrics()["rms_cart_last"] if metric == "cart"
                   else sm["rms_joint_true_last"])  # fmt: skip
    return error, sm["torque_tv_per_step"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=None, help="write the table here")
    parser.add_argument("--no-chain", action="store_true", help="skip the 12-joint chain")
    args = parser.parse_args(argv)
    runs = cases(not args.no_chain)
    base = {name: figures(*case, DEFAULT_PARTS) for name, case in runs.items()}
    head = " | ".join(f"{n} error | {n} TV" for n in runs)
    lines = [f"| parts | {head} |", "|---|" + "---|" * (2 * len(runs))]
    lines.append(
        "| defaults | " + " | ".join(f"{e:.4g} | {tv:.4g}" for e, tv in base.values()) + " |"
    )
    for part in DEFAULT_PARTS:
        cells = []
        for name, case in runs.items():
            e, tv = figures(*case, without(DEFAULT_PARTS, type(part)))
            e0, tv0 = base[name]
            cells.append(
                f"{e:.4g} ({100 * (e / e0 - 1):+.1f} %) | {tv:.4g} ({100 * (tv / tv0 - 1):+.1f} %)"
            )
        lines.append(f"| without {type(part).__name__} | " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    text = (
        "Errors: last-period Cartesian RMS [mm] (franka: true joint RMS over the last period "
        "[mrad]); TV: mean torque change per step [N m]; nan: diverged.\n\n" + "\n".join(lines)
    )
    print(text)
    if args.out:
        args.out.write_text(
            "# RobustFEL's default parts, one left out at a time\n\n"
            "`PYTHONPATH=$PWD .venv/bin/python benchmarks/parts_ablation.py --out "
            f"{args.out}`\n\n{text}\n"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
