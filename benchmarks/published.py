"""Regenerate the published numbers: the README's paper table and docs/robustness.md's tables.

Every table of figures in the README and in docs/robustness.md sits between two markers
(``<!-- NAME:start -->`` ... ``<!-- NAME:end -->``) and is rendered here from a JSON file in
``benchmarks/results/`` that a command wrote at full precision; ``tests/test_published_numbers.py``
checks that the blocks are what the JSON files give, and that a fresh run of a cheap subset
reproduces the JSON to 1e-6 relative.

Commands::

    # Section 4 of the paper: 18 runs of 10 s (about a minute on 2 quiet cores); writes
    # docs/paper/table.md, table.csv, fig2.png, fig3.png, results/paper_table.json and the
    # README block
    .venv/bin/python benchmarks/published.py paper
    # the saturation policies (6 runs of 6 s) -> results/saturation.json, then every
    # docs/robustness.md block from the JSON files (the Monte-Carlo JSON files come from the
    # monte_carlo.py commands given in docs/robustness.md)
    .venv/bin/python benchmarks/published.py robustness
    # only re-render the blocks from the JSON files (no simulation); exit 1 if one differs
    .venv/bin/python benchmarks/published.py check
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
RESULTS = HERE / "results"
README = REPO / "README.md"
ROBUSTNESS = REPO / "docs" / "robustness.md"
PAPER_JSON = RESULTS / "paper_table.json"
SATURATION_JSON = RESULTS / "saturation.json"
#: Monte-Carlo runs on seeds that chose nothing (SaturationFreeze(relax=100) was chosen on the
#: two-link seeds 0-199 and the Panda seeds 0-49).
HELD_OUT = {
    "twolink": RESULTS / "monte_carlo_twolink_heldout.json",
    "panda": RESULTS / "monte_carlo_panda_heldout.json",
}
SELECTION_SEEDS = {"twolink": range(0, 200), "panda": range(0, 50)}
THRESHOLD_MM = 10.0


# ---------------------------------------------------------------------- blocks
def replace_block(text: str, name: str, body: str) -> str:
    """``text`` with the block ``name`` replaced by ``body`` (markers kept)."""
    rx = re.compile(rf"(<!-- {name}:start -->\n)(.*?)(<!-- {name}:end -->)", re.DOTALL)
    if not rx.search(text):
        raise SystemExit(f"no block {name!r} (<!-- {name}:start --> ... :end -->)")
    return rx.sub(lambda m: m.group(1) + body.rstrip("\n") + "\n" + m.group(3), text, count=1)


def read_block(text: str, name: str) -> str:
    m = re.search(rf"<!-- {name}:start -->\n(.*?)<!-- {name}:end -->", text, re.DOTALL)
    if m is None:
        raise KeyError(name)
    return m.group(1)


# ---------------------------------------------------------------------- paper
def paper_table() -> str:
    """The README's paper table, from ``results/paper_table.json``."""
    from rfel_pin.paper import PaperRow, markdown_table

    rows = json.loads(PAPER_JSON.read_text())["rows"]
    return markdown_table([PaperRow(**r) for r in rows])


def run_paper(jobs: int | None) -> None:
    from dataclasses import asdict

    import rfel_pin
    from rfel_pin.paper import run_paper as run

    with tempfile.TemporaryDirectory() as tmp:
        results = run(tmp, n_jobs=jobs, html=False)
        out = REPO / "docs" / "paper"
        out.mkdir(parents=True, exist_ok=True)
        for name in ("table.md", "table.csv", "fig2.png", "fig3.png"):
            shutil.copy2(Path(tmp) / name, out / name)
    PAPER_JSON.write_text(
        json.dumps(
            {
                "command": "benchmarks/published.py paper",
                "version": rfel_pin.__version__,
                "rows": [asdict(r) for r in results.rows],
            },
            indent=1,
        )
        + "\n"
    )
    README.write_text(replace_block(README.read_text(), "paper-table", paper_table()))
    print(paper_table())


# ---------------------------------------------------------------------- saturation
def saturation_table() -> str:
    rows = json.loads(SATURATION_JSON.read_text())["rows"]
    lines = [
        "| policy | saturated steps | last saturated [s] | max ‖θ̂‖ (‖θ0‖) | max ρ̂ [N m] "
        "| last-period RMS [mm] |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        last = "-" if r["last_saturated_s"] is None else f"{r['last_saturated_s']:.3f}"
        lines.append(
            f"| {r['policy']} | {100 * r['saturated_fraction']:.1f} % | {last} | "
            f"{r['max_weight_norm']:.3g} ({r['theta0_norm']:.3g}) | {r['max_rho_hat']:.4g} | "
            f"{r['rms_cart_last_mm']:.3g} |"
        )
    return "\n".join(lines) + "\n"


def run_saturation() -> None:
    sys.path.insert(0, str(HERE))
    import saturation

    saturation.main(["--json", str(SATURATION_JSON)])


# ---------------------------------------------------------------------- Monte Carlo
_ROBOT = {"twolink": "two-link", "panda": "Panda"}
_CONTROLLER = {"robust_fel": "RobustFEL", "pd": "PD", "fel": "FEL", "adaptive_fel": "AdaptiveFEL"}


def _runs(robot: str) -> list[dict[str, Any]]:
    return list(json.loads(HELD_OUT[robot].read_text())["runs"])


def monte_carlo_table() -> str:
    """Failures and error distribution per arm and controller, on the held-out seeds, and
    RobustFEL's advantage over each other controller on the same draw."""
    lines = [
        f"| robot | seeds | controller | runs | diverged | failed (diverged or > "
        f"{THRESHOLD_MM:g} mm) | median [mm] | 90th percentile [mm] | max [mm] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    notes = []
    for robot in HELD_OUT:
        runs = _runs(robot)
        seeds = sorted({r["seed"] for r in runs})
        span = f"{seeds[0]}-{seeds[-1]}"
        by: dict[str, dict[int, float]] = {}
        for r in runs:
            by.setdefault(r["controller"], {})[r["seed"]] = float(r["rms_cart_last_mm"])
        for ctrl, errs in by.items():
            err = np.array([errs[s] for s in seeds])
            finite = err[np.isfinite(err)]
            diverged = sum(not np.isfinite(x) for x in err)
            failed = int(np.sum(~(err <= THRESHOLD_MM)))
            lines.append(
                f"| {_ROBOT[robot]} | {span} | {_CONTROLLER[ctrl]} | {len(err)} | {diverged} | "
                f"{failed} ({100 * failed / len(err):.1f} %) | {np.median(finite):.3g} | "
                f"{np.percentile(finite, 90):.3g} | {finite.max():.3g} |"
            )
        if "robust_fel" in by:
            for ctrl, errs in by.items():
                if ctrl == "robust_fel":
                    continue
                ratio = np.array([errs[s] / by["robust_fel"][s] for s in seeds])
                notes.append(
                    f"{_ROBOT[robot]}: {_CONTROLLER[ctrl]}'s error / RobustFEL's on the same "
                    f"draw: min {ratio.min():.3g}, median {np.median(ratio):.3g}"
                )
    return "\n".join(lines) + "\n\n" + ";\n".join(notes) + ".\n"


# ---------------------------------------------------------------------- all blocks
#: (file, block name, renderer)
BLOCKS: tuple[tuple[Path, str, Callable[[], str]], ...] = (
    (README, "paper-table", paper_table),
    (ROBUSTNESS, "saturation-table", saturation_table),
    (ROBUSTNESS, "monte-carlo-table", monte_carlo_table),
)


def differences() -> list[str]:
    """The blocks whose text is not what their JSON gives (empty: all up to date)."""
    out = []
    for path, name, render in BLOCKS:
        if read_block(path.read_text(), name).rstrip("\n") != render().rstrip("\n"):
            out.append(f"{path.relative_to(REPO)}: block {name!r}")
    return out


def write_blocks() -> None:
    for path, name, render in BLOCKS:
        path.write_text(replace_block(path.read_text(), name, render()))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("what", choices=("paper", "robustness", "check"))
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (paper)")
    args = parser.parse_args(argv)
    if args.what == "paper":
        run_paper(args.jobs)
    elif args.what == "robustness":
        run_saturation()
        write_blocks()
    diff = differences()
    for d in diff:
        print(f"out of date: {d}")
    return 1 if diff else 0


if __name__ == "__main__":
    sys.exit(main())
