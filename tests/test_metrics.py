"""``SimulationResult.metrics()`` against values worked out by hand on a constructed result.

The signals below are small integers chosen so that every norm is exact (3-4-5 and 2-3-6
triangles); the expected figures are written as the arithmetic that gives them, so a reader
can check each one without running anything.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rfel_pin import InvalidInput, SimulationResult
from rfel_pin.exceptions import MetricsWindowWarning
from rfel_pin.simulation.result import DEFAULT_WINDOW, metrics_window

# six samples, 0.5 s apart: t = 0, 0.5, ..., 2.5 s
T = np.arange(6) * 0.5
# joint error e [rad]; ||e|| = 5, 1, 1, 2, 10, 0
E = np.array([[3.0, 4.0], [0.0, 1.0], [1.0, 0.0], [0.0, 2.0], [6.0, 8.0], [0.0, 0.0]])
# Cartesian target x_d [m] (x = 0); ||x_d - x|| = 3, 1, 7, 0, 5, 1
X_D = np.array(
    [[1.0, 2.0, 2.0], [0.0, 0.0, 1.0], [2.0, 3.0, 6.0], [0.0, 0.0, 0.0], [0.0, 4.0, 3.0], [1, 0, 0]]
)
# applied torque [N m]; ||tau_{k+1} - tau_k||_1 = 2, 2, 2, 0, 4; max |tau| = 3
TAU = np.array([[0.0, 0.0], [1.0, -1.0], [1.0, 1.0], [3.0, 1.0], [3.0, 1.0], [0.0, 0.0]])
# robust torque [N m]; ||Delta tau_r||_1 = 1, 1, 7, 5, 6 (rows 3 -> 4 -> 5: 5 and 6)
TAU_R = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [4.0, -3.0], [2.0, 0.0], [-2.0, 2.0]])


def _result(period: Any = 1.0) -> SimulationResult:
    n = len(T)
    zeros2, zeros1 = np.zeros((n, 2)), np.zeros(n)
    return SimulationResult(
        t=T,
        q=zeros2,
        v=zeros2,
        q_d=zeros2,
        v_d=zeros2,
        e=E,
        x=np.zeros((n, 3)),
        x_d=X_D,
        tau=TAU,
        tau_pd=zeros2,
        tau_nn=zeros2,
        tau_r=TAU_R,
        s=zeros2,
        rho_hat=zeros1,
        Phi=zeros1,
        weight_norm=zeros1,
        lyapunov=zeros1,
        meta={} if period is None else {"period": period},
    )


def test_metrics_over_the_last_period_equal_the_hand_computed_values() -> None:
    """Default window = the trajectory period (1 s): the samples with t > 2.5 - 1 s, i.e. the
    last two (t = 2, 2.5 s).  Every figure equals its hand-computed value to 1e-12."""
    m = _result(period=1.0).metrics()
    expected = {
        "rms_joint": math.sqrt((25 + 1 + 1 + 4 + 100 + 0) / 6),
        "rms_joint_last": math.sqrt((100 + 0) / 2),
        "rms_cart": math.sqrt((9 + 1 + 49 + 0 + 25 + 1) / 6),
        "rms_cart_last": math.sqrt((25 + 1) / 2),
        "max_joint": 10.0,
        "max_cart": 7.0,
        "max_cart_last": 5.0,
        "torque_tv": 2 + 2 + 2 + 0 + 4,
        "torque_tv_last": 4.0,  # the one step inside the window, t = 2 -> 2.5 s
        "tau_r_tv_per_step": 6.0,  # |(-2) - 2| + |2 - 0|, one step in the window
        "max_tau": 3.0,
    }
    assert set(m) == set(expected)
    for key, value in expected.items():
        assert m[key] == pytest.approx(value, rel=1e-12, abs=1e-12), key


def test_metrics_with_an_explicit_window() -> None:
    """``last=1.2`` s takes the samples with t > 1.3 s (t = 1.5, 2, 2.5): the last-window
    figures change accordingly and the whole-run figures do not."""
    m = _result(period=1.0).metrics(last=1.2)
    assert m["rms_joint_last"] == pytest.approx(math.sqrt((4 + 100 + 0) / 3), rel=1e-12)
    assert m["rms_cart_last"] == pytest.approx(math.sqrt((0 + 25 + 1) / 3), rel=1e-12)
    assert m["max_cart_last"] == pytest.approx(5.0, rel=1e-12)
    assert m["torque_tv_last"] == pytest.approx(0 + 4, rel=1e-12)
    assert m["tau_r_tv_per_step"] == pytest.approx((5 + 6) / 2, rel=1e-12)
    assert m["rms_joint"] == pytest.approx(math.sqrt(131 / 6), rel=1e-12)
    assert m["torque_tv"] == pytest.approx(10.0, rel=1e-12)


def test_metrics_window_defaults_to_two_seconds_without_a_period() -> None:
    """No period in ``meta``: the window is the last 2 s (t > 0.5 s: t = 1, 1.5, 2, 2.5 s)."""
    m = _result(period=None).metrics()
    assert m["rms_joint_last"] == pytest.approx(math.sqrt((1 + 4 + 100 + 0) / 4), rel=1e-12)
    assert m["rms_cart_last"] == pytest.approx(math.sqrt((49 + 0 + 25 + 1) / 4), rel=1e-12)
    assert m["max_cart_last"] == pytest.approx(7.0, rel=1e-12)
    assert m["torque_tv_last"] == pytest.approx(2 + 0 + 4, rel=1e-12)
    assert m["tau_r_tv_per_step"] == pytest.approx((7 + 5 + 6) / 3, rel=1e-12)


def test_metrics_need_two_samples() -> None:
    """A one-sample result has no RMS over a window nor a torque variation: a typed error."""
    with pytest.raises(InvalidInput, match="two samples"):
        _result().truncated(1).metrics()


#: The figures over the last 2 s (t = 1, 1.5, 2, 2.5 s), from the hand values above.
LAST_TWO_SECONDS = {
    "rms_joint_last": math.sqrt((1 + 4 + 100 + 0) / 4),
    "rms_cart_last": math.sqrt((49 + 0 + 25 + 1) / 4),
    "torque_tv_last": 2 + 0 + 4,
}


@pytest.mark.parametrize(
    ("period", "seconds", "reason"),
    [
        (1.0, 1.0, ""),
        (2.5, 2.5, ""),  # the whole run: exactly one period
        (2.4, 2.4, ""),  # fits, though the run is not a whole number of periods
        (3.0, 3.0, ""),  # within one sample spacing (0.5 s) past the last sample
        (None, DEFAULT_WINDOW, "the trajectory has no period"),
        (3.01, DEFAULT_WINDOW, "the trajectory's period 3.01 s is longer than the run (2.5 s)"),
        (10, DEFAULT_WINDOW, "the trajectory's period 10 s is longer than the run (2.5 s)"),
        (0.0, DEFAULT_WINDOW, "the trajectory's period 0.0 is not a positive number"),
        (-1.0, DEFAULT_WINDOW, "the trajectory's period -1.0 is not a positive number"),
        (math.nan, DEFAULT_WINDOW, "the trajectory's period nan is not a positive number"),
        (math.inf, DEFAULT_WINDOW, "the trajectory's period inf is not a positive number"),
        ("2", DEFAULT_WINDOW, "the trajectory's period '2' is not a positive number"),
        (True, DEFAULT_WINDOW, "the trajectory's period True is not a positive number"),
    ],
)
def test_the_final_window_is_the_period_only_when_it_fits_in_the_run(
    period: Any, seconds: float, reason: str
) -> None:
    """metrics_window on a 2.5 s run sampled every 0.5 s: the period when it is a positive
    number at most one spacing longer than the run, else the default window and why."""
    window = metrics_window(period, 2.5, 0.5)
    source = "period" if not reason else "default"
    assert window == {"seconds": seconds, "source": source, "reason": reason}


def test_a_period_longer_than_the_run_is_recorded_and_the_metrics_warn() -> None:
    """period = 10 s on a 2.5 s run: meta says the window is the default 2 s and why, and
    ``period`` is None; the metrics warn (MetricsWindowWarning naming both lengths) and their
    last-window figures are those of the last 2 s, not of the whole run.  An explicit
    window does not warn."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = _result(period=10.0)
        result.metrics(last=2.0)
    assert result.meta["metrics_window"] == {
        "seconds": 2.0,
        "source": "default",
        "reason": "the trajectory's period 10 s is longer than the run (2.5 s)",
    }
    assert result.period is None and result.last_window == 2.0
    match = (
        r"period 10 s is longer than the run \(2.5 s\): the last-period metrics cover the last 2 s"
    )
    with pytest.warns(MetricsWindowWarning, match=match):
        m = result.metrics()
    for key, value in LAST_TWO_SECONDS.items():
        assert m[key] == pytest.approx(value, rel=1e-12), key
    assert m["rms_joint_last"] != pytest.approx(m["rms_joint"])
    with pytest.warns(MetricsWindowWarning, match=match):
        result.sensing_metrics()


def test_a_period_that_fits_or_none_is_used_without_a_warning(tmp_path: Path) -> None:
    """A period that fits (1 s) is the window, no period gives 2 s, neither warns; the window
    is kept in the saved file, and loading it neither warns nor changes it."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fits, none = _result(period=1.0), _result(period=None)
        loaded = SimulationResult.load(fits.save(tmp_path / "run.npz"))
        assert loaded.metrics() == fits.metrics()
        none.metrics(), none.sensing_metrics()
    assert fits.period == 1.0 and fits.last_window == 1.0
    assert none.period is None and none.last_window == 2.0
    assert none.meta["metrics_window"]["reason"] == "the trajectory has no period"
    assert loaded.meta["metrics_window"] == fits.meta["metrics_window"]


def test_a_truncated_result_chooses_its_own_window() -> None:
    """The first three samples (t = 0, 0.5, 1 s) of a run with a 2 s period: the period no
    longer fits (1 s plus one 0.5 s spacing), so the truncated result's window is the
    default and its metrics warn."""
    whole = _result(period=2.0)
    part = whole.truncated(3)
    assert whole.period == 2.0 and whole.meta["metrics_window"]["source"] == "period"
    assert part.period is None and part.meta["metrics_window"]["source"] == "default"
    with pytest.warns(
        MetricsWindowWarning, match=r"\(1 s\): the last-period metrics cover the whole run"
    ):
        part.metrics()
