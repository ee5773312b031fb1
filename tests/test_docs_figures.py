"""Figures quoted in the prose of docs/robustness.md, docs/sensing.md and docs/mujoco.md are
what the committed results files give (each file is written by the command its docs name)."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

from bench_scripts import script

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results"


def _prose(name: str) -> str:
    return " ".join((REPO / "docs" / name).read_text(encoding="utf-8").split())


def test_the_saturation_prose_is_the_saturation_json() -> None:
    """Section 3's reading of the saturation table (benchmarks/results/saturation.json)."""
    rows = {r["policy"]: r for r in json.loads((RESULTS / "saturation.json").read_text())["rows"]}
    learn, lib = rows["learn"], rows["freeze + relax 100/s (library)"]
    doc = _prose("robustness.md")
    assert f'"learn" stays saturated until {learn["last_saturated_s"]:.1f} s' in doc
    assert f"at {learn['max_weight_norm']:.0f} and a last-period error of" in doc
    assert f"{learn['rms_cart_last_mm']:.2f} mm, against the library's" in doc
    assert f"the library's {lib['rms_cart_last_mm']:.3f} mm" in doc
    assert f"of 1 /s ({rows['leak 1/s']['rms_cart_last_mm']:.2f} mm)" in doc
    assert f"100 /s ({rows['leak 100/s']['rms_cart_last_mm']:.3f} mm)" in doc
    assert f"`‖θ̂‖` of {lib['max_weight_norm']:.2f} is the plant's own scale" in doc


def _reports(name: str) -> list[dict]:
    return json.loads((RESULTS / f"long_run_{name}.json").read_text())["reports"]


def test_the_long_run_prose_is_the_long_run_json() -> None:
    """Section 5's bullets under the long-run table: the error's range, the settled and the
    drifting bound, the weights' range, with and without the constant weight leak."""
    doc = _prose("robustness.md")
    two, panda = _reports("twolink_sigma0.01"), _reports("panda_sigma0.01")

    def span(reports: list[dict], key: str, fmt: str, sep: str = "to") -> str:
        values = [r[key] for r in reports]
        return f"{min(values):{fmt}} {sep} {max(values):{fmt}}"

    assert f"it is {span(two, 'rms_last_period_mm', '.3f')} mm on the two-link arm" in doc
    assert f"and {span(panda, 'rms_last_period_mm', '.2f')} mm on the Panda" in doc
    for name, text in (("twolink_sigma0", "on the two-link arm"), ("panda_sigma0", "on the Panda")):
        r = _reports(name)
        slope = (r[-1]["a_hat"][0] - r[0]["a_hat"][0]) / (r[-1]["t"] - r[0]["t"])
        assert f"+{slope:.2f} N m/s {text} ({r[-1]['a_hat'][0]:.3g} N m at 600 s)" in doc, name
    assert f"`‖θ̂‖` moves between {span(two, 'theta_norm', '.2f', 'and')} over 600 s" in doc
    assert f"on the Panda between {span(panda, 'theta_norm', '.2f', 'and')}" in doc
    leak = _reports("twolink_sigma0.01_leak0.01")
    assert f"`‖θ̂‖` at {span(leak, 'theta_norm', '.2f')} for" in doc
    assert f"for {span(leak, 'rms_last_period_mm', '.3f')} mm of error" in doc


def test_the_sensing_grid_prose_is_the_grid_json() -> None:
    """Section 5's targets: the largest RMS ratio to computed torque's / 3, the largest torque
    motion against twice PD's, and the ablation's torque motion against PD's."""
    runs = json.loads((RESULTS / "sensing" / "grid.json").read_text())
    cell = {(r["arm"], r["preset"], r["controller"]): r for r in runs}
    cases = {(a, p) for a, p, _ in cell}
    rms = {
        k: cell[(*k, "robust_fel")]["rms"] / (cell[(*k, "computed_torque")]["rms"] / 3)
        for k in cases
    }
    tv = {k: cell[(*k, "robust_fel")]["tv"] / (2 * cell[(*k, "pd")]["tv"]) for k in cases}
    doc = _prose("sensing.md")
    assert f"at most {max(tv.values()):.2f} of twice PD's, in every cell" in doc
    assert f"the largest ratio is {max(rms.values()):.2f}" in doc
    before = [
        cell[(*k, "robust_fel_before")]["tv"] / cell[(*k, "pd")]["tv"]
        for k in cases
        if k[1] != "exact"
    ]
    low, high = round(min(before)), 10 * round(max(before) / 10)
    assert f"moves its torque {low} to {high} times as much per step as PD" in doc


def test_the_mujoco_prose_is_the_equivalence_table() -> None:
    """docs/mujoco.md's reading of the equivalence run (benchmarks/results/
    mujoco_equivalence.txt): the disturbance gaps and the friction gap on the Panda."""
    text = (RESULTS / "mujoco_equivalence.txt").read_text(encoding="utf-8")
    row = {}
    for line in text.splitlines():
        cols = [c.strip() for c in line.strip("|").split("|")]
        if len(cols) == 4 and cols[1][:1].isdigit():
            row[cols[0]] = [float(c) for c in cols[1:]]
    doc = _prose("mujoco.md")

    def short(x: float, digits: int) -> str:
        return re.sub(r"e-0?(\d)", r"e-\1", f"{x:.{digits}e}")

    assert f"({short(row['panda disturbance, 1 MuJoCo step(s)'][0], 2)} rad at one" in doc
    assert f"{short(row['panda disturbance, 8 MuJoCo step(s)'][0], 2)} rad at 8" in doc
    assert f"two-link arm ({short(row['twolink disturbance, 1 MuJoCo step(s)'][0], 1)} rad)" in doc
    gap, pin, mj = row["panda friction, MuJoCo RK4"]
    assert f"and {gap:.4f} rad on the Panda over 2 s" in doc
    assert f"MuJoCo's RMS error is {round(100 * (mj / pin - 1))} % larger" in doc
    assert math.isfinite(gap)


def _chain_rows() -> dict[tuple[str, str, str], float]:
    """benchmarks/results/chain_robustness/defaults.txt's 4 s rows: (controller, scenario,
    seed) -> last-period error [mm]."""
    rows = {}
    text = (RESULTS / "chain_robustness" / "defaults.txt").read_text(encoding="utf-8")
    for m in re.finditer(
        r"^(\S+(?: \S+)?)\s+(nominal|full)\s+seed (\d)\s+4 s .*?last\s+([\d.]+) mm", text, re.M
    ):
        rows[(m[1], m[2], m[3])] = float(m[4])
    return rows


def test_the_chain_prose_is_the_chain_defaults_output() -> None:
    """docs/urdf.md's and chain_robustness.md's figures of the 12-joint chain under the
    defaults are the committed output of ``chain_robustness.py defaults``."""
    rows = _chain_rows()
    rfel = {s: rows[("RobustFEL defaults", "full", s)] for s in "012"}
    ct = {s: rows[("ComputedTorque", "full", s)] for s in "012"}
    nominal = rows[("RobustFEL defaults", "nominal", "0")]
    doc = _prose("urdf.md")
    assert f"gives {rfel['0']:.3f} mm against computed torque's {ct['0']:.3f}" in doc
    assert f"{rfel['1']:.3f} against {ct['1']:.3f}, {rfel['2']:.3f} against {ct['2']:.3f}" in doc
    assert f"and {nominal:.3f} mm nominal" in doc
    study = " ".join((RESULTS / "chain_robustness.md").read_text(encoding="utf-8").split())
    for s in "012":
        ratio = rfel[s] / ct[s]
        assert f"| full, seed {s} | {rfel[s]:.3f} | {ct[s]:.3f} | {ratio:.2f} |" in study
        assert rfel[s] <= 1.0 and ratio <= 0.5  # the study's criterion


def test_the_ablation_and_miss_prose_is_the_sensing_tables() -> None:
    """docs/sensing.md: the torque motion of the robust term before the fix (the ablation's
    two-link row) and the SO-101's PD and computed-torque errors over its missed loops."""
    doc = _prose("sensing.md")
    runs = json.loads((RESULTS / "sensing" / "ablation.json").read_text())
    before = next(
        r for r in runs if (r["arm"], r["controller"]) == ("twolink", "robust_fel_before")
    )
    assert f"before: {before['tv_parts']['tau_r']:.2f} N m per step on the two-link arm" in doc
    grid = script("delay_grid")
    cells = [c for path in grid.DECLARED for c in grid.parse(path.read_text(encoding="utf-8"))]
    by_loop: dict[tuple, dict] = {}
    for c in cells:
        by_loop.setdefault((c.arm, c.dt, c.delay, c.cutoff), {})[c.controller] = c
    missed = [
        v for k, v in by_loop.items()
        if k[0] == "so101" and v["robust_fel"].rms > v["computed_torque"].rms / 3
    ]  # fmt: skip
    pd = [v["pd"].rms for v in missed]
    ct = [v["computed_torque"].rms for v in missed]
    assert (
        f"(PD {min(pd):.2f} to {max(pd):.2f} rad, "
        f"computed torque {min(ct):.2f} to {max(ct):.2f} rad)" in doc
    )
