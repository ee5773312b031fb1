"""The record of one simulated run: time series, metrics, and ``.npz`` / ``.csv`` files."""

from __future__ import annotations

import csv
import io
import json
import math
import numbers
import os
import warnings
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from .._atomic import atomic_write
from .._validation import FloatArray
from ..exceptions import InvalidInput, MetricsWindowWarning

#: Per-step arrays of a result, with their units (the CSV header uses these names).
SERIES = {
    "t": "s",
    "q": "rad",
    "v": "rad/s",
    "q_d": "rad",
    "v_d": "rad/s",
    "e": "rad",
    "x": "m",
    "x_d": "m",
    "tau": "N m",
    "tau_pd": "N m",
    "tau_nn": "N m",
    "tau_r": "N m",
    "s": "rad/s",
    "rho_hat": "N m",
    "Phi": "-",
    "weight_norm": "-",
    "lyapunov": "-",
}


#: Final window [s] of the metrics of a run whose trajectory has no period that fits in it.
DEFAULT_WINDOW = 2.0


def metrics_window(period: Any, span: float, spacing: float = 0.0) -> dict[str, Any]:
    """The default final window of the metrics of a run covering ``span`` seconds.

    It is the trajectory's ``period`` when that is a positive number not longer than the run
    (to within one sample ``spacing`` [s], the recorded samples ending up to one spacing
    before the run does): the window then holds the last full period, whether or not the run
    is a whole number of periods.  Otherwise it is :data:`DEFAULT_WINDOW` (the whole run if
    the run is shorter).

    Returns:
        ``{"seconds": window [s], "source": "period" or "default", "reason": why the
        default (``""`` for the period)}``, as recorded in ``meta["metrics_window"]``.
    """
    default = {"seconds": DEFAULT_WINDOW, "source": "default"}
    if period is None:
        return {**default, "reason": "the trajectory has no period"}
    number = isinstance(period, numbers.Real) and not isinstance(period, bool)
    value = float(period) if number else math.nan
    if not (value > 0 and math.isfinite(value)):
        return {**default, "reason": f"the trajectory's period {period!r} is not a positive number"}
    if value > span + spacing:
        return {
            **default,
            "reason": f"the trajectory's period {value:g} s is longer than the run ({span:g} s)",
        }
    return {"seconds": value, "source": "period", "reason": ""}


@dataclass
class SimulationResult:
    """Time series of a run, sampled every ``record_every`` control steps.

    Arrays have ``N`` rows (samples).  Joint quantities have ``nv`` columns except ``q`` and
    ``q_d`` (``nq``); ``x`` and ``x_d`` are end-effector positions in the world [m] (``x_d`` is
    the trajectory's Cartesian target ``cartesian(t)``, NaN where it has none, so the
    Cartesian metrics of a run without one are NaN).
    ``q``, ``v`` and ``x`` are the engine's (true) state; ``tau`` is the torque the engine
    received (after the actuator and the saturation); ``e``, ``s``, ``tau_pd``, ``tau_nn``,
    ``tau_r`` are the controller's signals, computed from the estimated state its devices
    gave it (the true state with ideal devices; zero where a controller has no such part).
    ``rho_hat``, ``Phi``, ``weight_norm`` (``||theta_hat||``) and ``lyapunov`` (eq. 22, NaN
    where not evaluated) are scalars per sample.

    The default final window of the metrics is chosen when the result is made
    (:func:`metrics_window`) and recorded in ``meta["metrics_window"]``; where a trajectory
    period cannot be that window, the metrics warn
    (:class:`~rfel_pin.exceptions.MetricsWindowWarning`).

    Attributes:
        meta: JSON-serialisable description (robot, controller and its gains, scenario,
            engine, devices, seed, ``dt``, ``period``, ``metrics_window``, status).
        status: ``"completed"``, ``"diverged"`` or ``"interrupted"``.
    """

    t: FloatArray
    q: FloatArray
    v: FloatArray
    q_d: FloatArray
    v_d: FloatArray
    e: FloatArray
    x: FloatArray
    x_d: FloatArray
    tau: FloatArray
    tau_pd: FloatArray
    tau_nn: FloatArray
    tau_r: FloatArray
    s: FloatArray
    rho_hat: FloatArray
    Phi: FloatArray
    weight_norm: FloatArray
    lyapunov: FloatArray
    meta: dict[str, Any] = field(default_factory=dict)
    status: str = "completed"

    def __post_init__(self) -> None:
        if "metrics_window" not in self.meta and self.n_samples >= 2:
            spacing = float(self.t[1] - self.t[0])
            window = metrics_window(self.meta.get("period"), self.duration, spacing)
            self.meta["metrics_window"] = window  # in place: the run's meta may grow after this

    # ------------------------------------------------------------------ convenience
    @property
    def n_samples(self) -> int:
        """Number of recorded samples."""
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        """Simulated time covered [s]."""
        return float(self.t[-1] - self.t[0]) if self.n_samples else 0.0

    @property
    def period(self) -> float | None:
        """The trajectory's period [s] when it is the metrics' final window, else ``None``
        (no period, or one that does not fit in the run: see :func:`metrics_window`)."""
        window = self.meta.get("metrics_window") or {}
        return float(window["seconds"]) if window.get("source") == "period" else None

    @property
    def last_window(self) -> float:
        """Length [s] of the metrics' default final window (``meta["metrics_window"]``)."""
        window = self.meta.get("metrics_window") or {}
        return float(window.get("seconds", DEFAULT_WINDOW))

    def _final_window(self, last: float | None) -> slice:
        """The samples of the final window: the last ``last`` seconds, by default
        :attr:`last_window`, warning when a trajectory period could not be that window."""
        if last is not None:
            return self.window(last)
        window = self.meta.get("metrics_window") or {}
        seconds = self.last_window
        if window.get("source") == "default" and self.meta.get("period") is not None:
            span = "the whole run" if seconds >= self.duration else f"the last {seconds:g} s"
            warnings.warn(
                f"{window['reason']}: the last-period metrics cover {span} "
                f"(meta['metrics_window'])",
                MetricsWindowWarning,
                stacklevel=3,
            )
        return self.window(seconds)

    @property
    def cartesian_error(self) -> FloatArray:
        """``x_d - x`` [m], shape ``(N, 3)``."""
        return self.x_d - self.x

    def window(self, seconds: float) -> slice:
        """Slice of the samples of the last ``seconds`` of the run."""
        if self.n_samples == 0:
            return slice(0, 0)
        start = int(np.searchsorted(self.t, self.t[-1] - seconds + 1e-12))
        return slice(min(start, self.n_samples - 1), self.n_samples)

    def truncated(self, n: int) -> SimulationResult:
        """The first ``n`` samples (used for partial results)."""
        kw = {f.name: getattr(self, f.name)[:n] for f in fields(self) if f.name in SERIES}
        meta = {key: value for key, value in self.meta.items() if key != "metrics_window"}
        return SimulationResult(**kw, meta=meta, status=self.status)

    # ------------------------------------------------------------------ metrics
    def metrics(self, last: float | None = None) -> dict[str, float]:
        """Tracking and smoothness figures.

        Args:
            last: length of the final window [s]; default :attr:`last_window` (the
                trajectory's period when it fits in the run, else :data:`DEFAULT_WINDOW`,
                with a :class:`~rfel_pin.exceptions.MetricsWindowWarning` if there is a
                period).

        Returns:
            ``rms_joint`` [rad] (RMS over samples of ``||e||``), ``rms_joint_last``,
            ``rms_cart`` [m] (RMS of ``||x_d - x||``), ``rms_cart_last``, ``max_joint``,
            ``max_cart``, ``max_cart_last``, ``torque_tv`` [N m] (total variation
            ``sum_k ||tau_{k+1} - tau_k||_1`` of the applied torque over the run),
            ``torque_tv_last`` (same over the final window), ``tau_r_tv_per_step`` (mean
            ``||Delta tau_r||_1`` per sample over the final window) and ``max_tau`` [N m].
        """
        if self.n_samples < 2:
            raise InvalidInput("metrics need at least two samples")
        w = self._final_window(last)
        ej = np.linalg.norm(self.e, axis=1)
        ec = np.linalg.norm(self.cartesian_error, axis=1)
        dtau = np.abs(np.diff(self.tau, axis=0)).sum(axis=1)
        dtr = np.abs(np.diff(self.tau_r[w], axis=0)).sum(axis=1)

        def rms(x: FloatArray) -> float:
            return float(np.sqrt(np.mean(x**2))) if x.size else float("nan")

        return {
            "rms_joint": rms(ej),
            "rms_joint_last": rms(ej[w]),
            "rms_cart": rms(ec),
            "rms_cart_last": rms(ec[w]),
            "max_joint": float(ej.max()),
            "max_cart": float(ec.max()),
            "max_cart_last": float(ec[w].max()),
            "torque_tv": float(dtau.sum()),
            "torque_tv_last": float(dtau[w.start :].sum()),
            "tau_r_tv_per_step": float(dtr.mean()) if dtr.size else 0.0,
            "max_tau": float(np.abs(self.tau).max()),
        }

    def sensing_metrics(self, last: float | None = None) -> dict[str, float]:
        """The figures of the sensing study (docs/sensing.md), beside :meth:`metrics`.

        Args:
            last: length of the final window [s]; default :attr:`last_window`.

        Returns:
            ``rms_joint_true_last`` [rad]: RMS over the final window of the true joint error
            ``||q_d - q||`` of the engine's state (``e`` is the controller's, from its
            estimated state; on an arm with ``nq != nv``, which takes exact sensing only,
            ``e`` is used); ``torque_tv_per_step`` [N m]: mean ``||tau_k+1 - tau_k||_1`` of
            the applied torque over the run; ``command_tv_per_step`` [N m]: the same of the
            commanded torque ``tau_pd + tau_nn + tau_r`` (before the actuator and the
            clipping).  "Per step" is per recorded sample: per control step at
            ``record_every = 1``.
        """
        if self.n_samples < 2:
            raise InvalidInput("metrics need at least two samples")
        w = self._final_window(last)
        same_size = self.q.shape[1] == self.e.shape[1]
        error = np.linalg.norm(self.q_d - self.q if same_size else self.e, axis=1)  # (N,) [rad]
        command = self.tau_pd + self.tau_nn + self.tau_r  # (N, nv) [N m]: every controller's
        return {
            "rms_joint_true_last": float(np.sqrt(np.mean(error[w] ** 2))),
            "torque_tv_per_step": float(np.abs(np.diff(self.tau, axis=0)).sum(axis=1).mean()),
            "command_tv_per_step": float(np.abs(np.diff(command, axis=0)).sum(axis=1).mean()),
        }

    # ------------------------------------------------------------------ files
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the result to ``.npz`` (all arrays + meta) or ``.csv`` (one row per sample).

        The file is written to a temporary name in the same folder, then renamed, so an
        interrupted write never leaves a partial file.

        Raises:
            InvalidInput: the suffix is neither ``.npz`` nor ``.csv``, or the folder is missing.
        """
        path = Path(path)
        if path.suffix not in (".npz", ".csv"):
            raise InvalidInput(f"result path must end in .npz or .csv; got {str(path)!r}")
        if not path.parent.is_dir():
            raise InvalidInput(
                f"folder {str(path.parent)!r} of the result path does not exist; create it first"
            )
        if path.is_dir():
            raise InvalidInput(f"result path {str(path)!r} is a folder; give a file name")
        if path.suffix == ".npz":
            buf = io.BytesIO()
            arrays = {name: getattr(self, name) for name in SERIES}
            meta = dict(self.meta, status=self.status)
            np.savez_compressed(buf, **arrays, meta=np.array(json.dumps(meta, default=str)))
            data = buf.getvalue()
        else:
            data = self._csv().encode()
        atomic_write(path, data)
        return path

    def _csv(self) -> str:
        out = io.StringIO()
        writer = csv.writer(out)
        header: list[str] = []
        columns: list[FloatArray] = []
        for name, unit in SERIES.items():
            arr = getattr(self, name)
            if arr.ndim == 1:
                header.append(f"{name} [{unit}]")
                columns.append(arr[:, None])
            else:
                header += [f"{name}[{j}] [{unit}]" for j in range(arr.shape[1])]
                columns.append(arr)
        writer.writerow(header)
        table = np.hstack(columns) if columns else np.zeros((0, 0))
        for row in table:
            writer.writerow([f"{x:.10g}" for x in row])
        return out.getvalue()

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> SimulationResult:
        """Read a result written by :meth:`save` as ``.npz``.

        Raises:
            InvalidInput: ``path`` is not an existing ``.npz`` file, or not one written by
                :meth:`save` (unreadable, truncated, or missing arrays).
        """
        path = Path(path)
        if path.suffix != ".npz" or not path.is_file():
            what = "a folder" if path.is_dir() else "missing" if not path.exists() else "a file"
            raise InvalidInput(
                f"result path must be an existing .npz file written by SimulationResult.save; "
                f"got {str(path)!r} ({what})"
            )
        try:
            with np.load(path, allow_pickle=False) as z:
                missing = [name for name in ("meta", *SERIES) if name not in z.files]
                if missing:
                    raise KeyError(f"no array {missing[0]!r}")
                meta = json.loads(str(z["meta"]))
                arrays = {name: np.array(z[name]) for name in SERIES}
        except Exception as exc:  # zip, pickle, JSON and key errors: all mean "not ours"
            raise InvalidInput(
                f"result file {str(path)!r} is not a result written by SimulationResult.save "
                f"({type(exc).__name__}: {exc})"
            ) from exc
        status = meta.pop("status", "completed")
        return cls(**arrays, meta=meta, status=status)
