"""Sweeps: seeded trials that give the same rows on every backend, tables, figures, the CLI."""

from __future__ import annotations

import csv
import math
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from bench_scripts import script

from rfel_pin import cli
from rfel_pin.exceptions import InvalidInput, MissingDependency, UnknownName
from rfel_pin.simulation import paper_scenario
from rfel_pin.sweep import (
    METRICS,
    MonteCarlo,
    SweepResult,
    build_trials,
    run_trial,
    sweep,
    trial_seeds,
)

#: A small sweep: 2 grid points x 3 Monte-Carlo trials of 0.3 s on the two-link arm.
SMALL: dict[str, Any] = {
    "grid": {"gamma": [20.0, 80.0]},
    "trials": 3,
    "monte_carlo": MonteCarlo(),
    "duration": 0.3,
    "seed": 7,
}


def same_row(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Equal keys and values, NaN equal to NaN (exactly, no tolerance)."""
    if list(a) != list(b):
        return False
    for x, y in zip(a.values(), b.values(), strict=True):
        both_nan = isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y)
        if not (both_nan or x == y):
            return False
    return True


@pytest.fixture(scope="module")
def serial() -> SweepResult:
    return sweep("twolink", "robust_fel", backend="serial", **SMALL)


@pytest.fixture(scope="module")
def dask_cluster() -> Iterator[Any]:
    distributed = pytest.importorskip("dask.distributed")
    cluster = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    )
    try:
        yield cluster
    finally:
        cluster.close()


def test_serial_sweep_rows_in_trial_order_with_metrics(serial: SweepResult) -> None:
    """A 2 x 3 sweep gives 6 completed rows, in order, each with finite metrics."""
    assert len(serial) == 6
    assert [r["index"] for r in serial.rows] == list(range(6))
    assert [(r["point"], r["trial"]) for r in serial.rows] == [
        (p, j) for p in (0, 1) for j in (0, 1, 2)
    ]
    assert [r["gamma"] for r in serial.rows] == [20.0] * 3 + [80.0] * 3
    for r in serial.rows:
        assert r["status"] == "completed" and not r["diverged"] and r["samples"] == 301
        assert all(math.isfinite(r[m]) for m in METRICS)
        assert 0.0 <= r["payload"] <= 2.0 and 0.5 <= r["friction_scale"] <= 1.5
        assert 0.0 <= r["disturbance_scale"] <= 3.0 and r["initial_offset"] <= 0.02


def test_joblib_two_jobs_equals_serial_exactly(serial: SweepResult) -> None:
    """Two loky worker processes give the serial rows bit for bit."""
    par = sweep("twolink", "robust_fel", backend="joblib", n_jobs=2, **SMALL)
    assert par.meta["n_jobs"] == 2
    assert all(same_row(a, b) for a, b in zip(serial.rows, par.rows, strict=True))


def test_dask_local_cluster_equals_serial_exactly(serial: SweepResult, dask_cluster: Any) -> None:
    """A two-process Dask cluster on the loopback, reached by its address, gives the same rows."""
    par = sweep(
        "twolink", "robust_fel", backend="dask", scheduler=dask_cluster.scheduler_address, **SMALL
    )
    assert par.meta["backend"] == "dask"
    assert all(same_row(a, b) for a, b in zip(serial.rows, par.rows, strict=True))


def test_dask_with_a_client_object(serial: SweepResult, dask_cluster: Any) -> None:
    """A ``Client`` passed as ``scheduler`` is used and left open for its owner."""
    from dask.distributed import Client

    with Client(dask_cluster) as client:
        par = sweep("twolink", "robust_fel", backend="dask", scheduler=client, **SMALL)
        assert client.status == "running"
    assert all(same_row(a, b) for a, b in zip(serial.rows, par.rows, strict=True))


def test_trial_draws_depend_only_on_seed_and_trial_index() -> None:
    """Trial j of every grid point has the same draws; other seeds give other draws."""
    trials = build_trials("twolink", **SMALL)
    by_j = {}
    for t in trials:
        by_j.setdefault(t.trial, []).append((t.draws, t.seed, t.q_offset))
    for same in by_j.values():
        assert all(x == same[0] for x in same)
    assert len({t.seed for t in trials}) == 3
    other = build_trials("twolink", **{**SMALL, "seed": 8})
    assert other[0].draws != trials[0].draws
    rng_a, seed_a = trial_seeds(7, 2)
    rng_b, seed_b = trial_seeds(7, 2)
    assert seed_a == seed_b and rng_a.random() == rng_b.random()


def test_trial_applies_draws_to_scenario_and_grid_keys_to_their_owner() -> None:
    """Scenario fields of the grid set the scenario, other keys the controller."""
    trials = build_trials(
        "twolink",
        grid={"disturbance_scale": [0.5], "K_D": [30.0]},
        trials=1,
        monte_carlo=MonteCarlo(payload=(1.0, 1.0), friction_scale=(2.0, 2.0)),
        duration=0.2,
    )
    (t,) = trials
    assert t.controller_kwargs == {"K_D": 30.0}
    assert t.scenario.payload == 1.0
    assert t.scenario.friction_v == pytest.approx(4.0) and t.scenario.friction_c == 3.0
    assert t.scenario.disturbance_scale == pytest.approx(0.5 * t.draws["disturbance_scale"])


def test_diverging_and_failing_trials_are_rows_not_exceptions() -> None:
    """A gain that diverges gives status 'diverged'; an invalid one status 'error'."""
    res = sweep(
        "twolink",
        "pd",
        grid={"K_p": [1e9, -1.0]},
        scenario=paper_scenario().with_(torque_limit=False),
        duration=0.3,
        backend="serial",
    )
    diverged, error = res.rows
    assert diverged["status"] == "diverged" and diverged["diverged"]
    assert "diverged" in diverged["message"]
    assert error["status"] == "error" and "K_p" in error["message"]
    assert all(math.isnan(error[m]) for m in METRICS)
    assert res.n_diverged == 1


def test_csv_and_figure_are_written(serial: SweepResult, tmp_path: Path) -> None:
    """The CSV has a header and one line per trial; the figure files are non-empty."""
    path = serial.to_csv(tmp_path / "s.csv")
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 6 and float(rows[4]["gamma"]) == 80.0
    assert float(rows[0]["rms_cart_last"]) == serial.rows[0]["rms_cart_last"]
    assert not list(tmp_path.glob(".*.tmp"))  # atomic: no temporary left behind
    for suffix in (".png", ".svg"):
        fig = serial.figure("gamma", path=tmp_path / f"s{suffix}")
        assert (tmp_path / f"s{suffix}").stat().st_size > 1000
        assert fig.axes[0].get_xlabel() == "gamma"
    assert "| 20.0 | 3 | 0 |" in serial.summary()


def test_missing_dask_raises_missing_dependency(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without Dask installed, backend='dask' raises MissingDependency naming the extra."""
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # makes the import fail
    with pytest.raises(MissingDependency, match=r"rfel-pin\[dask\]"):
        sweep("twolink", "pd", duration=0.01, backend="dask")


@pytest.mark.parametrize(
    ("kwargs", "error", "words"),
    [
        ({"backend": "threads"}, UnknownName, "backend"),
        ({"scheduler": "tcp://127.0.0.1:1"}, InvalidInput, "scheduler"),
        ({"trials": 0}, InvalidInput, "trials"),
        ({"n_jobs": 0}, InvalidInput, "n_jobs"),
        ({"seed": -1}, InvalidInput, "seed"),
        ({"grid": {"gamma": []}}, InvalidInput, "empty"),
        ({"monte_carlo": MonteCarlo}, InvalidInput, "monte_carlo"),
    ],
)
def test_bad_arguments_raise_typed_errors(kwargs: dict[str, Any], error: type, words: str) -> None:
    """Each bad argument raises its typed error naming the argument."""
    with pytest.raises(error, match=words):
        sweep("twolink", "pd", duration=0.01, **kwargs)


def test_monte_carlo_ranges_are_checked() -> None:
    """A range with low > high or a negative bound is refused."""
    with pytest.raises(InvalidInput, match="payload"):
        MonteCarlo(payload=(2.0, 1.0))
    with pytest.raises(InvalidInput, match="friction_scale"):
        MonteCarlo(friction_scale=(-1.0, 1.0))


def test_run_trial_is_a_pure_function_of_the_trial() -> None:
    """Running the same Trial twice gives the same row."""
    (t,) = build_trials("twolink", trials=1, monte_carlo=MonteCarlo(), duration=0.1, seed=3)
    assert same_row(run_trial(t), run_trial(t))
    assert np.allclose(np.abs(t.q_offset).max(), t.draws["initial_offset"])


def test_cli_sweep_writes_table_and_figures(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`rfel-pin sweep` prints the summary and writes sweep.csv, sweep.md, sweep.png/.svg."""
    code = cli.main(
        [
            "sweep",
            "twolink",
            "--grid",
            "gamma=20,80",
            "--trials",
            "2",
            "--monte-carlo",
            "--duration",
            "0.2",
            "--backend",
            "serial",
            "--quiet",
            "--out",
            str(tmp_path),
        ]
    )
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "4 trials" in out and "| gamma |" in out
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "sweep.csv",
        "sweep.md",
        "sweep.png",
        "sweep.svg",
    ]


def test_cli_sweep_bad_grid_is_a_usage_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A malformed --grid exits with code 2 and a one-line message."""
    code = cli.main(["sweep", "twolink", "--grid", "gamma", "--out", str(tmp_path)])
    _, err = capsys.readouterr()
    assert code == 2 and "KEY=V1,V2" in err


# ---------------------------------------------------------------------------- the sensing study
REPO = Path(__file__).resolve().parent.parent
STUDY_PLANT = paper_scenario(disturbance=False).with_(friction_v=0.5, friction_c=0.0)


def test_sensing_sweep_gives_the_study_loops_figures() -> None:
    """A sweep over controllers and two deterministic sensings (encoder16; franka without its
    noise, jitter and ripple, so with its 1.6 ms actuator lag) gives the figures of the
    study's own hand-written loop (benchmarks/sensing_study.py, an independent implementation
    around Controller.step): the true-error RMS, the commanded torque's TV per step (which
    the lag makes differ from the applied torque's) and the largest estimates."""
    from rfel_pin.simulation.sensing import PRESETS

    lagged = PRESETS["franka"].with_(position_noise=0.0, jitter=0.0, torque_ripple=0.0)
    res = sweep(
        "twolink",
        grid={"controller": ["RobustFEL", "pd"], "sensing": ["encoder16", lagged]},
        scenario=STUDY_PLANT,
        duration=2.0,
        backend="serial",
    )
    study = script("sensing_study")
    assert [r["controller"] for r in res.rows] == ["RobustFEL"] * 2 + ["pd"] * 2  # as given
    for row, name in zip(res.rows, ["robust_fel"] * 2 + ["pd"] * 2, strict=True):
        ref = study.user_loop("twolink", row["sensing"], name, 2.0)
        assert row["status"] == "completed" and row["dt"] == 1e-3
        assert row["rms_joint_true_last"] == pytest.approx(ref.rms, rel=1e-3)
        assert row["command_tv_per_step"] == pytest.approx(ref.tv, rel=1e-3)
        if row["sensing"] is lagged:  # the lag smooths the applied torque
            assert row["torque_tv_per_step"] < 0.9 * row["command_tv_per_step"]
        if name == "robust_fel":
            assert row["max_theta_drift"] == pytest.approx(ref.theta, rel=1e-9)
            assert row["max_a_hat"] == pytest.approx(ref.a, rel=1e-9)
        else:  # PD learns no estimate
            assert math.isnan(row["max_theta_drift"]) and math.isnan(row["max_a_hat"])


def test_sensing_preset_runs_at_its_own_period_unless_the_grid_sets_dt() -> None:
    """The ur preset (stated for 2 ms) runs at 2 ms on a 1 ms scenario; with dt also in the
    grid the preset and dt disagree and the trial is an error row naming the period; an
    unknown controller of the grid is refused when the sweep is built."""
    trials = build_trials("twolink", grid={"sensing": ["exact", "ur"]}, duration=0.2)
    assert [t.scenario.dt for t in trials] == [1e-3, 2e-3]
    res = sweep("twolink", "pd", grid={"sensing": ["ur"]}, duration=0.2, backend="serial")
    assert res.rows[0]["dt"] == 2e-3 and res.rows[0]["samples"] == 101
    clash = sweep(
        "twolink", "pd", grid={"sensing": ["ur"], "dt": [1e-3]}, duration=0.1, backend="serial"
    )
    assert clash.rows[0]["status"] == "error" and "control period" in clash.rows[0]["message"]
    with pytest.raises(UnknownName, match="controller"):
        build_trials("twolink", grid={"controller": ["robust_fel", "nope"]})


def test_summary_of_several_metrics_has_a_column_each() -> None:
    """summary([m1, m2]) has one median column per metric, with (min to max) over trials."""
    rows = [
        {"point": 0, "trial": j, "a": 1.0, "diverged": False, "status": "completed", "x": x, "y": y}
        for j, (x, y) in enumerate([(1.0, 5.0), (3.0, 6.0), (2.0, math.nan)])
    ]
    table = SweepResult(rows, {"grid": ["a"]}).summary(["x", "y"])
    assert table.splitlines()[0] == "| a | trials | diverged | errors | median x | median y |"
    assert table.splitlines()[2] == "| 1.0 | 3 | 0 | 0 | 2 (1 to 3) | 5.5 (5 to 6) |"
    with pytest.raises(UnknownName, match="metric"):
        SweepResult(rows, {"grid": ["a"]}).summary(["x", "z"])


def test_docs_sensing_sweep_table_is_what_its_command_prints(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The table of docs/sensing.md section 8 is what its command writes to sweep.md now."""
    text = (REPO / "docs" / "sensing.md").read_text()
    block = text.split("<!-- sensing-sweep:begin -->")[1].split("<!-- sensing-sweep:end -->")[0]
    command = block.split("Made by `rfel-pin ")[1].split("`")[0].split()
    assert command[:2] == ["sweep", "twolink"]
    assert cli.main([*command, "--quiet", "--out", str(tmp_path)]) == 0, capsys.readouterr().err
    fresh = (tmp_path / "sweep.md").read_text().strip()
    table = "\n".join(line for line in block.splitlines() if line.startswith("|"))
    assert fresh == table
