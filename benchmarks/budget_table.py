"""The loop budget's table of docs/math.md §10.4: each bandwidth of
:func:`~rfel_pin.loop.loop_bandwidths` for the exact, assumed and sensing presets' loops.

Usage::

    python benchmarks/budget_table.py            # print the table
    python benchmarks/budget_table.py --write    # and put it into docs/math.md
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rfel_pin import load_robot
from rfel_pin.loop import Loop, loop_bandwidths
from rfel_pin.simulation.sensing import PRESETS, sensing_devices

MATH = Path(__file__).resolve().parents[1] / "docs" / "math.md"
START, END = "<!-- budget-table:start -->\n", "\n<!-- budget-table:end -->"


def loops() -> list[tuple[str, Loop, float]]:
    """The table's loops: (label, loop, dt [s])."""
    robot = load_robot("twolink")
    rows = [(f"{name}, {dt * 1e3:g} ms", make(dt), dt)
            for name, make in (("exact", lambda dt: Loop.exact()), ("assumed", Loop.assumed))
            for dt in (1e-3, 2e-3)]  # fmt: skip
    for name, preset in PRESETS.items():
        if preset.dt is None or name == "exact":
            continue
        dt = preset.dt
        loop = sensing_devices(preset, robot, dt).loop(dt)
        rows.append((f"`{name}` ({dt * 1e3:g} ms)", loop, dt))
    return rows


def render() -> str:
    """The markdown table of :func:`loops`' budgets [1/s]."""
    lines = [
        "| loop | T [ms] | δ | limit a*/dt [1/s] | budget B | damping D | κ | λ | "
        "adaptation κ/3 | ℓ_max |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, loop, dt in loops():
        bw = loop_bandwidths(loop, dt)
        lines.append(
            f"| {label} | {1e3 * loop.dead_time(dt):.2f} | {loop.delay_periods(dt):.2f} | "
            f"{loop.limit(dt):.0f} | {bw.budget:.0f} | {bw.damping:.0f} | {bw.kappa:.0f} | "
            f"{bw.lam:.1f} | {bw.adaptation:.1f} | {bw.layer_limit:.0f} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="update docs/math.md's table")
    args = parser.parse_args()
    table = render()
    print(table)
    if args.write:
        text = MATH.read_text(encoding="utf-8")
        head, rest = text.split(START)
        _, tail = rest.split(END)
        MATH.write_text(head + START + table + END + tail, encoding="utf-8")


if __name__ == "__main__":
    main()
