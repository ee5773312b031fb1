"""The README's library example runs as printed and says what it claims."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_library_example_runs(capsys) -> None:
    """The first Python block of README.md runs, is at most 15 lines, and prints an error
    within the paper scenario's target (<= 0.2 mm)."""
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    code = blocks[0]
    assert len(code.strip().splitlines()) <= 15
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    mm = float(re.search(r"([0-9.]+) mm", out).group(1))
    assert 0 < mm <= 0.2


def test_readme_speed_figures_are_the_committed_benchmark_run() -> None:
    """The README's speed sentence quotes benchmarks/results/before_after_parts.md (the
    output of bench_engine_before_after.py): each median (old, new, ratio) as rounded there."""
    root = Path(__file__).resolve().parents[1]
    readme = " ".join((root / "README.md").read_text(encoding="utf-8").split())
    results = (root / "benchmarks/results/before_after_parts.md").read_text(encoding="utf-8")
    sim = {
        (m[1], m[2]): (float(m[3]), m[4])
        for m in re.finditer(r"^\| (\w+) \| wall \| (before|after)[^|]*\| \d+ \| \d+ \| ([\d.]+) "
                             r"\|[^|]*\|[^|]*\| ([\d.]*x?) ?\|$", results, re.M)
    }  # fmt: skip
    step = {
        (m[1], m[2]): (float(m[3]), m[4])
        for m in re.finditer(r"^\| (\w+) \| \| (old|new) \| \d+ \| ([\d.]+) \|[^|]*\|[^|]*\| "
                             r"([\d.]*x?) ?\|$", results, re.M)
    }  # fmt: skip
    quoted = (
        f"`simulate` takes {sim['twolink', 'after'][0]:.0f} µs per step on the two-link paper "
        f"scenario ({sim['twolink', 'before'][0]:.0f} µs at 223d820, "
        f"{sim['twolink', 'after'][1]}) and {sim['panda', 'after'][0]:.0f} µs on the Panda "
        f"({sim['panda', 'before'][0]:.0f} µs, {sim['panda', 'after'][1]}); the public "
        f"`RobustFEL.step` {step['twolink', 'new'][0]:.0f} µs on the two-link arm "
        f"({step['twolink', 'old'][0]:.0f} µs, {step['twolink', 'new'][1]}) and "
        f"{step['panda', 'new'][0]:.0f} µs on the Panda ({step['panda', 'old'][0]:.0f} µs, "
        f"{step['panda', 'new'][1]})"
    )
    assert quoted in readme


def test_readme_real_time_factors_are_the_committed_run_all() -> None:
    """The README's sentence on benchmarks/RESULTS.md (the output of run_all.py) quotes its
    targets table: the two real-time factors' medians and the sweep's speed-up, as rounded."""
    root = Path(__file__).resolve().parents[1]
    readme = " ".join((root / "README.md").read_text(encoding="utf-8").split())
    results = (root / "benchmarks/RESULTS.md").read_text(encoding="utf-8")
    median = {
        (m[1], m[2]): float(m[3])
        for m in re.finditer(r"^\| ([^|]+?) \| (\w+) \| [<>]= [\d.]+ \| ([\d.]+) \|", results, re.M)
    }  # fmt: skip
    rtf = "real-time factor of simulate(), RobustFEL"
    quoted = (
        f"`simulate()` runs RobustFEL at {median[rtf, 'twolink']:.1f} times real time on the "
        f"two-link arm and {median[rtf, 'panda']:.1f} on the Panda"
    )
    assert quoted in readme
    sweep = median["sweep throughput, 2 workers / fastest 1 worker", "twolink"]
    assert f"the sweep's 2-worker speed-up ({sweep:.2f}x) is met" in readme


def test_readme_first_step_figures_are_the_committed_run() -> None:
    """The README's first-step sentence quotes benchmarks/results/first_step.md (the output of
    bench_first_step.py): the cold first step and p99 medians of both arms, as rounded there."""
    root = Path(__file__).resolve().parents[1]
    readme = " ".join((root / "README.md").read_text(encoding="utf-8").split())
    results = (root / "benchmarks/results/first_step.md").read_text(encoding="utf-8")
    cold = {
        m[1]: (m[2], m[3])
        for m in re.finditer(
            r"^\| (\w+) \| cold \| [^|]+\| ([\d.]+) \([^|]+\| [^|]+\| ([\d.]+) \(", results, re.M
        )
    }
    quoted = (
        f"the first `RobustFEL.step` after construction takes {cold['twolink'][0]} ms on the "
        f"two-link arm and {cold['panda'][0]} ms on the Panda, and the 99th percentile of the "
        f"first 500 steps {cold['twolink'][1]} ms and {cold['panda'][1]} ms"
    )
    assert quoted in readme


def test_readme_adaptive_fel_torque_ratio_is_the_paper_table() -> None:
    """'its own moves 2.5 times as much as RobustFEL's': AdaptiveFEL's torque variation over
    RobustFEL's, Table 1 without phi_8, friction and disturbance, in results/paper_table.json."""
    import json

    rows = json.loads((README.parent / "benchmarks/results/paper_table.json").read_text())["rows"]
    tv = {
        r["label"].split(" ")[0]: r["torque_tv"]
        for r in rows
        if r["variant"] == "phi_8 omitted" and r["condition"] == "friction + disturbance"
    }
    ratio = tv["AdaptiveFEL"] / tv["RobustFEL"]
    assert f"its own moves {ratio:.1f} times as much as RobustFEL's" in " ".join(
        README.read_text(encoding="utf-8").split()
    )
