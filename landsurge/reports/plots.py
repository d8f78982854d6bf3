"""PNG figures of probe signals, optionally against experimental data.

Figures are built with :class:`matplotlib.figure.Figure` and rendered by
:class:`matplotlib.backends.backend_agg.FigureCanvasAgg`, without pyplot: no global
figure state and no backend switch, so these functions are safe to call from scripts,
worker processes and interactive sessions alike. PNGs are written atomically.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from landsurge.output.files import TIME_COLUMN, atomic_path

SIMULATION_COLOR = "tab:blue"
EXPERIMENT_COLOR = "black"
EXTRA_COLOR = "tab:red"
EXTRA_MARKERS = ("s", "^", "D", "v")
DPI = 150
PROBE_FIGSIZE_IN = (7.0, 4.0)
GRID_PANEL_HEIGHT_IN = 2.2
_NORMALISE_KEYS = {"time_factor", "value_factor", "x_label", "y_label"}
_UNIT_SUFFIXES = {"s", "m", "m2", "m3", "Pa", "kPa", "MPa", "N", "J", "W", "kg", "K", "Hz"}


def plot_probe(time_s: np.ndarray, values: np.ndarray, *, out_png: str | os.PathLike, **figure_options) -> Path:
    """:func:`probe_figure` written to ``out_png`` (its folder made); returns the PNG path."""
    return _save_png(probe_figure(time_s, values, **figure_options), out_png)


def probe_figure(
    time_s: np.ndarray,
    values: np.ndarray,
    *,
    name: str,
    unit: str,
    experiment: tuple[np.ndarray, np.ndarray] | None = None,
    experiment_label: str = "experiment",
    title: str | None = None,
    x_label: str = "time [s]",
    normalise: Mapping | None = None,
    extra_experiments: Sequence[tuple[np.ndarray, np.ndarray, str]] = (),
) -> Path:
    """One probe signal (line) and optionally the experiment (markers), as a figure.

    ``extra_experiments`` adds further data sets ``(t, v, label)`` with their own marker shapes.

    ``experiment`` is ``(t_exp, v_exp)`` in the same units as ``(time_s, values)``.
    ``normalise`` draws dimensionless axes: a dict with ``time_factor`` and
    ``value_factor`` (both curves are multiplied by them) and the axis labels
    ``x_label`` and ``y_label``; missing keys default to 1 and to the plain labels.
    """
    scale = _normalisation(normalise, x_label=x_label, y_label=f"{name} [{unit}]")
    fig = Figure(figsize=PROBE_FIGSIZE_IN, layout="constrained")
    ax = fig.add_subplot()
    ax.plot(
        np.asarray(time_s) * scale["time_factor"],
        np.asarray(values) * scale["value_factor"],
        color=SIMULATION_COLOR,
        linewidth=1.5,
        label="simulation",
    )
    if experiment is not None:
        t_exp, v_exp = experiment
        ax.plot(
            np.asarray(t_exp) * scale["time_factor"],
            np.asarray(v_exp) * scale["value_factor"],
            linestyle="none",
            marker="o",
            markersize=4,
            markerfacecolor="none",
            color=EXPERIMENT_COLOR,
            label=experiment_label,
        )
    for (t_exp, v_exp, label), marker in zip(extra_experiments, EXTRA_MARKERS):
        ax.plot(np.asarray(t_exp) * scale["time_factor"], np.asarray(v_exp) * scale["value_factor"],
                linestyle="none", marker=marker, markersize=4, markerfacecolor="none", color=EXTRA_COLOR, label=label)
    _decorate(ax, x_label=scale["x_label"], y_label=scale["y_label"], title=title or name)
    ax.legend(loc="best")
    return fig


def plot_timeseries_grid(
    columns: Mapping[str, np.ndarray],
    out_png: str | os.PathLike,
    title: str | None = None,
) -> Path:
    """Plot every non-time column against ``time_s``, one stacked panel each; return the PNG path.

    Panel labels are taken from the column names: a trailing unit token becomes the unit
    (``P1_Pa`` -> ``P1 [Pa]``, ``front_m`` -> ``front [m]``).
    """
    signals = [name for name in columns if name != TIME_COLUMN]
    if TIME_COLUMN not in columns or not signals:
        raise ValueError(f"need {TIME_COLUMN!r} and at least one other column, got {list(columns)}")
    time_s = np.asarray(columns[TIME_COLUMN])
    fig = Figure(
        figsize=(PROBE_FIGSIZE_IN[0], GRID_PANEL_HEIGHT_IN * len(signals) + 0.6), layout="constrained"
    )
    axes = fig.subplots(len(signals), 1, sharex=True, squeeze=False)[:, 0]
    for ax, name in zip(axes, signals):
        ax.plot(time_s, np.asarray(columns[name]), color=SIMULATION_COLOR, linewidth=1.2)
        _decorate(ax, x_label=None, y_label=column_label(name), title=None)
    axes[-1].set_xlabel(column_label(TIME_COLUMN))
    if title:
        fig.suptitle(title)
    return _save_png(fig, out_png)


def column_label(name: str) -> str:
    """Turn a column name into an axis label: ``"P1_Pa"`` -> ``"P1 [Pa]"``.

    Only a trailing token from a short list of SI units is treated as a unit; other
    names are returned unchanged.
    """
    quantity, _, suffix = name.rpartition("_")
    return f"{quantity} [{suffix}]" if quantity and suffix in _UNIT_SUFFIXES else name


def _normalisation(normalise: Mapping | None, *, x_label: str, y_label: str) -> dict:
    """Return the axis scale factors and labels, filled with defaults."""
    scale = {"time_factor": 1.0, "value_factor": 1.0, "x_label": x_label, "y_label": y_label}
    if normalise is None:
        return scale
    unknown = set(normalise) - _NORMALISE_KEYS
    if unknown:
        raise ValueError(f"unknown normalise keys {sorted(unknown)}; allowed: {sorted(_NORMALISE_KEYS)}")
    scale.update(normalise)
    return scale


def _decorate(ax, *, x_label: str | None, y_label: str, title: str | None) -> None:
    """Set labels, title and a light grid on one axes."""
    if x_label:
        ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.35)


def _save_png(fig: Figure, out_png: str | os.PathLike) -> Path:
    """Render ``fig`` with the Agg canvas and write it atomically as a PNG."""
    FigureCanvasAgg(fig)
    with atomic_path(out_png) as tmp:
        fig.savefig(tmp, format="png", dpi=DPI)
    return Path(out_png)
