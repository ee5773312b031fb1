"""The numbers published in README.md and docs/robustness.md are what their commands give.

Each published table sits between markers and is rendered by ``benchmarks/published.py``
from a JSON file of ``benchmarks/results/`` written at full precision.  Checked here: every
block is exactly what its JSON gives, and fresh runs of a cheap subset (a few of the 18 paper
runs, one saturation policy, three Monte-Carlo draws; about 10 s in all) reproduce their JSON
rows to 1e-6 relative.  The full regeneration is ``benchmarks/published.py paper`` and
``... robustness`` after the ``monte_carlo.py`` commands of docs/robustness.md.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from bench_scripts import script

REPO = Path(__file__).resolve().parents[1]
BENCH = REPO / "benchmarks"


monte_carlo = script("monte_carlo")
published = script("published")
saturation = script("saturation")

REL = 1e-6


def _close(fresh: dict[str, Any], committed: dict[str, Any], keys: tuple[str, ...]) -> None:
    for key in keys:
        assert fresh[key] == pytest.approx(committed[key], rel=REL, abs=1e-12), key


def test_every_published_block_is_what_its_json_gives() -> None:
    """README's paper table and docs/robustness.md's saturation and Monte-Carlo tables equal
    their rendering from the committed JSON files, character for character."""
    assert published.differences() == []


def test_readme_paper_table_is_docs_paper_table() -> None:
    """The README's table is the ``table.md`` that ``rfel-pin paper`` wrote in docs/paper."""
    block = published.read_block((REPO / "README.md").read_text(), "paper-table")
    assert block.rstrip("\n") == (REPO / "docs" / "paper" / "table.md").read_text().rstrip("\n")


#: (label, variant, condition) of the paper runs rerun here: one per controller family.
PAPER_SUBSET = (
    ("PD", "-", "ideal"),
    ("RobustFEL (Thm 1), Table 1", "phi_8 omitted", "friction + disturbance"),
    ("RobustFEL (Thm 1), Pinocchio basis", "full", "friction + disturbance"),
)


@pytest.mark.parametrize("key", PAPER_SUBSET, ids=lambda k: f"{k[0]}|{k[1]}|{k[2]}")
def test_fresh_paper_runs_reproduce_the_committed_rows(key: tuple[str, str, str]) -> None:
    """A fresh 10 s run of a cell of the paper table (its controller, basis and plant from
    ``rfel_pin.paper.paper_runs``, through the public API) gives the committed figures."""
    from rfel_pin import load_robot, simulate
    from rfel_pin.controllers import make_controller
    from rfel_pin.paper import CONDITIONS, paper_runs
    from rfel_pin.simulation import paper_scenario
    from rfel_pin.trajectories import CircleTrajectory

    committed = next(
        r
        for r in json.loads(published.PAPER_JSON.read_text())["rows"]
        if (r["label"], r["variant"], r["condition"]) == key
    )
    run = next(r for r in paper_runs() if (r.label, r.variant, r.condition) == key)
    robot = load_robot("twolink")
    friction, disturbance = CONDITIONS[run.condition]
    scenario = paper_scenario(friction=friction, disturbance=disturbance)
    kwargs = dict(run.kwargs)
    if run.basis is not None:
        kwargs["basis"] = run.basis
    ctrl = make_controller(run.controller, robot, dt=scenario.dt, **kwargs)
    res = simulate(robot, ctrl, CircleTrajectory.paper(robot), scenario.duration, scenario=scenario)
    m = res.metrics()
    fresh = {
        "rms_cart_last_mm": 1e3 * m["rms_cart_last"],
        "max_cart_last_mm": 1e3 * m["max_cart_last"],
        "rms_joint_last_mrad": 1e3 * m["rms_joint_last"],
        "torque_tv": m["torque_tv"],
        "tau_r_tv_per_step": m["tau_r_tv_per_step"],
    }
    _close(fresh, committed, tuple(fresh))


def test_fresh_saturation_run_reproduces_the_committed_row() -> None:
    """The library's policy (freeze + relax) of docs/robustness.md section 3, rerun, gives the
    committed row of ``benchmarks/results/saturation.json``."""
    data = json.loads(published.SATURATION_JSON.read_text())
    args = data["args"]
    label, cls = saturation.policies()[0]
    committed = next(r for r in data["rows"] if r["policy"] == label)
    fresh = saturation.policy_row(label, cls, args["limit"], args["offset"], args["duration"])
    keys = ("saturated_fraction", "max_weight_norm", "max_rho_hat", "rms_cart_last_mm")
    _close(fresh, committed, keys)
    assert fresh["last_saturated_s"] == pytest.approx(committed["last_saturated_s"], rel=REL)


@pytest.mark.parametrize(("robot", "index"), [("twolink", 0), ("twolink", 1), ("panda", 0)])
def test_fresh_monte_carlo_draws_reproduce_the_committed_runs(robot: str, index: int) -> None:
    """RobustFEL on a held-out Monte-Carlo draw, rerun by ``monte_carlo.run_one``, gives the
    committed JSON row (error, worst error, peak torque)."""
    data = json.loads(published.HELD_OUT[robot].read_text())
    runs = [r for r in data["runs"] if r["controller"] == "robust_fel"]
    committed = runs[index]
    args = data["args"]
    fresh = monte_carlo.run_one(
        robot, committed["seed"], "robust_fel", args["duration"], args["max_offset"]
    )
    assert fresh["status"] == committed["status"]
    _close(fresh, committed, ("rms_cart_last_mm", "max_cart_last_mm", "max_tau"))


@pytest.mark.parametrize("robot", ["twolink", "panda"])
def test_monte_carlo_figures_are_on_held_out_seeds(robot: str) -> None:
    """The published Monte-Carlo table uses no seed of the runs that chose
    ``saturation_relax`` (two-link 0-199, Panda 0-49), and its JSON ran with the library's
    default ``saturation_relax``."""
    data = json.loads(published.HELD_OUT[robot].read_text())
    seeds = {r["seed"] for r in data["runs"]}
    assert not seeds & set(published.SELECTION_SEEDS[robot])
    assert data["args"]["saturation_relax"] is None
    assert len(seeds) == data["args"]["draws"]


def test_docs_long_run_table_is_what_its_json_files_give() -> None:
    """docs/robustness.md's long-run table is ``long_run.py --table`` of the committed JSON
    files (the runs' commands are printed above it)."""
    long_run = script("long_run")
    doc = published.ROBUSTNESS.read_text(encoding="utf-8")
    block = doc.split("<!-- long-run-table:start -->\n")[1].split("\n<!-- long-run-table:end -->")[
        0
    ]
    assert block == long_run.render_table(published.RESULTS)


def test_docs_budget_table_is_what_the_loop_gives() -> None:
    """docs/math.md §10.4's table of the loop budget is ``budget_table.py``'s rendering of
    :func:`~rfel_pin.loop.loop_bandwidths` for its loops."""
    budget_table = script("budget_table")
    doc = budget_table.MATH.read_text(encoding="utf-8")
    block = doc.split(budget_table.START)[1].split(budget_table.END)[0]
    assert block == budget_table.render()
