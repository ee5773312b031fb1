"""The result of a sweep: one row per trial, as a table, a CSV file, a summary and a figure."""

from __future__ import annotations

import itertools
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import tables
from .._atomic import atomic_write
from ..exceptions import UnknownName


class SweepResult:
    """The rows of a sweep (one dict per trial, in trial order) and how it was run.

    Attributes:
        rows: ``index``, ``point``, ``trial``, the grid values, the Monte-Carlo draws,
            ``seed``, ``dt`` (the trial's control period [s]), ``status``, ``diverged``,
            ``samples``, ``message`` and :data:`~rfel_pin.sweep.METRICS`.
        meta: robot, controller, grid keys, trials, seed, backend, ``n_jobs``, ``wall_s``
            (wall-clock time of the runs) and ``simulated_s`` (total simulated time).
    """

    def __init__(self, rows: list[dict[str, Any]], meta: dict[str, Any]) -> None:
        self.rows = rows
        self.meta = meta

    def __len__(self) -> int:
        return len(self.rows)

    @property
    def columns(self) -> list[str]:
        """Column names, in the order of the first row (all rows have the same keys)."""
        return list(self.rows[0]) if self.rows else []

    def column(self, name: str) -> np.ndarray:
        """The values of column ``name`` over the rows (a float array where numeric)."""
        if name not in self.columns:
            raise UnknownName("column", name, self.columns)
        values = [r[name] for r in self.rows]
        try:
            return np.array(values, dtype=float)
        except (TypeError, ValueError):
            return np.array(values, dtype=object)

    @property
    def n_diverged(self) -> int:
        """Number of trials that diverged."""
        return sum(1 for r in self.rows if r["diverged"])

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write the rows as CSV (atomically: a reader never sees half a file); returns
        the path.  Floats are written in full (read back exactly); array-valued cells
        (per-joint gains) as JSON-like lists."""
        path = Path(path)
        cols = self.columns
        rows = [[r[c] for c in cols] for r in self.rows]
        text = tables.csv_text(cols, rows, float_format=None, lineterminator="\n")
        atomic_write(path, text.encode())
        return path

    def summary(self, metric: str | Sequence[str] = "rms_cart_last") -> str:
        """A Markdown table: per grid point, the median / min / max of ``metric`` over its
        completed trials, and how many trials diverged or failed (``status`` ``"error"``,
        e.g. a gain a controller does not take).

        With several metrics (a list of more than one), one column per metric: its median,
        followed by ``(min to max)`` when a grid point has more than one completed trial.
        """
        names = [metric] if isinstance(metric, str) else list(metric)
        for name in names:
            if name not in self.columns:
                raise UnknownName("metric", name, self.columns)
        keys = self.meta.get("grid", [])
        if len(names) == 1:
            head = [*keys, "trials", "diverged", f"median {names[0]}", "min", "max"]
        else:
            head = [*keys, "trials", "diverged", "errors", *(f"median {n}" for n in names)]
        lines = []
        for _, rows in itertools.groupby(self.rows, key=lambda r: r["point"]):
            group = list(rows)
            values = [str(tables.plain(group[0][k])) for k in keys]
            diverged = sum(1 for r in group if r["diverged"])
            counts = [str(len(group)), str(diverged)]
            if len(names) == 1:
                vals = _completed(group, names[0])
                stats = (
                    [f"{np.median(vals):.4g}", f"{vals.min():.4g}", f"{vals.max():.4g}"]
                    if vals.size
                    else ["-", "-", "-"]
                )
                lines.append([*values, *counts, *stats])
                continue
            errors = sum(1 for r in group if r["status"] == "error")
            lines.append([*values, *counts, str(errors), *(_cell(group, n) for n in names)])
        return tables.markdown(head, lines, cell=str)

    def figure(
        self,
        x: str | None = None,
        y: str = "rms_cart_last",
        *,
        path: str | os.PathLike[str] | None = None,
    ) -> Any:
        """``y`` against the swept ``x``: :func:`rfel_pin.viz.sweep_plots.plot_sweep`.

        With ``path`` the figure is also written (format from the suffix), atomically.

        Returns:
            The ``matplotlib.figure.Figure``.
        """
        from ..viz.sweep_plots import plot_sweep, save_sweep_figure

        fig = plot_sweep(self, x, y)
        if path is not None:
            save_sweep_figure(fig, path)
        return fig

    def __repr__(self) -> str:
        m = self.meta
        return (
            f"SweepResult({m.get('controller')!r} on {m.get('robot')!r}: {len(self)} trials, "
            f"{self.n_diverged} diverged, backend={m.get('backend')!r})"
        )


def _completed(group: list[dict[str, Any]], name: str) -> np.ndarray:
    """The finite values of ``name`` over the trials of ``group`` that did not diverge."""
    vals = np.array([r[name] for r in group if not r["diverged"]], dtype=float)
    return vals[np.isfinite(vals)]


def _cell(group: list[dict[str, Any]], name: str) -> str:
    """``median`` or ``median (min to max)`` of ``name`` over ``group``; ``-`` if none."""
    vals = _completed(group, name)
    if not vals.size:
        return "-"
    if vals.size == 1:
        return f"{vals[0]:.4g}"
    return f"{np.median(vals):.4g} ({vals.min():.4g} to {vals.max():.4g})"
