"""The report's PNG plots, drawn with matplotlib's object API on the Agg canvas (no display).

Each function draws one figure from the run data and returns where it saved it, or ``None``
when the run has nothing for that plot. Event times are drawn as vertical lines on every time
plot; transients are marked on the surface and response plots with their peak deltas.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import msgspec
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from bench.recording import SignalTable
from bench.report.decimate import Array, envelope
from bench.report.loading import RunData

DPI = 100
WIDTH_IN = 10.0
ROW_HEIGHT_IN = 2.1
MARGIN_LEFT_IN = 0.85
MARGIN_RIGHT_IN = 0.2
MARGIN_TOP_IN = 0.45
MARGIN_BOTTOM_IN = 0.5
LEGEND_ROW_IN = 0.3
MAX_EVENT_LINES = 60
MAX_TRANSIENT_PANELS = 6
MAX_LATENCY_PANELS = 8
TRANSIENT_BEFORE_S = 0.5
TRANSIENT_AFTER_S = 2.0
LONGITUDINAL = ("q_dps", "theta_deg", "alpha_deg", "nz_g", "w_mps")
LATERAL = ("p_dps", "r_dps", "phi_deg", "beta_deg")
SURFACES = (
    ("eta_deg", "eta_cmd_deg"),
    ("xi_deg", "xi_cmd_deg"),
    ("zeta_deg", "zeta_cmd_deg"),
    ("collective_deg", "collective_cmd_deg"),  # recorded for an aircraft with a collective
)
RATES = ("q_dps", "p_dps", "r_dps")
_UNITS = {"dps": "deg/s", "deg": "deg", "g": "g", "mps": "m/s"}
_EVENT_COLOURS = ("tab:red", "tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive")


class Plot(msgspec.Struct, frozen=True):
    """One saved plot: its file and the caption the page shows under it."""

    path: Path
    title: str


def axis_label(column: str) -> str:
    """``q_dps`` -> ``q [deg/s]``: the column's quantity and its display unit."""
    stem, _, unit = column.rpartition("_")
    return f"{stem} [{_UNITS[unit]}]" if stem and unit in _UNITS else column


def _figure(rows: int, columns: int = 1, *, share_time: bool = True) -> tuple[Figure, list[Axes]]:
    """A figure of ``rows x columns`` axes on an Agg canvas, sharing the time axis per column."""
    figure = Figure(figsize=(WIDTH_IN, max(2.6, ROW_HEIGHT_IN * rows)), dpi=DPI)
    FigureCanvasAgg(figure)
    axes = figure.subplots(rows, columns, squeeze=False, sharex="col" if share_time else "none")
    return figure, list(axes.ravel())


def _save(figure: Figure, path: Path, title: str, *, legend_below: bool = False) -> Plot:
    """Title, fixed margins (tight_layout would double the drawing time) and save as PNG."""
    width, height = figure.get_size_inches()
    bottom = MARGIN_BOTTOM_IN + (LEGEND_ROW_IN if legend_below else 0.0)
    figure.subplots_adjust(
        left=MARGIN_LEFT_IN / width,
        right=1.0 - MARGIN_RIGHT_IN / width,
        top=1.0 - MARGIN_TOP_IN / height,
        bottom=bottom / height,
        hspace=0.3,
        wspace=0.25,
    )
    figure.suptitle(title)
    figure.savefig(path, format="png")
    return Plot(path=path, title=title)


def _event_times(events: Sequence[dict[str, Any]]) -> list[tuple[float, str]]:
    times: list[tuple[float, str]] = []
    for event in events:
        t_s = event.get("t_s")
        if isinstance(t_s, int | float) and math.isfinite(t_s):
            times.append((float(t_s), str(event.get("kind", "event"))))
    return times[:MAX_EVENT_LINES]


def _draw_events(axes: Iterable[Axes], events: Sequence[dict[str, Any]]) -> dict[str, str]:
    """Vertical lines at event times, one colour per kind; returns ``{kind: colour}``."""
    times = _event_times(events)
    kinds = sorted({kind for _, kind in times})
    colours = {kind: _EVENT_COLOURS[i % len(_EVENT_COLOURS)] for i, kind in enumerate(kinds)}
    for ax in axes:
        for t_s, kind in times:
            ax.axvline(t_s, color=colours[kind], linestyle=":", linewidth=1.0, alpha=0.8)
    return colours


def _event_legend(figure: Figure, colours: dict[str, str]) -> bool:
    """A legend of the event kinds below the plots; True when there is one."""
    if colours:
        handles = [
            Line2D([], [], color=colour, linestyle=":", label=kind)
            for kind, colour in colours.items()
        ]
        figure.legend(handles=handles, loc="lower center", ncol=min(6, len(handles)), fontsize=8)
    return bool(colours)


def _line(ax: Axes, t: Array, y: Array, **style: Any) -> None:
    td, yd = envelope(t, y)
    ax.plot(td, yd, **style)


def _plottable(signals: SignalTable | None) -> SignalTable | None:
    return signals if signals is not None and signals.rows >= 2 else None


def _comparison_series(data: RunData) -> tuple[str, dict[str, Array]]:
    """The summary's ``comparison.series`` (label, columns as arrays), empty when absent."""
    comparison = data.section("comparison")
    if not isinstance(comparison, dict):
        return "", {}
    label = str(comparison.get("label", "comparison"))
    series = comparison.get("series")
    if not isinstance(series, dict) or "t_s" not in series:
        return label, {}
    arrays: dict[str, Array] = {}
    for name, values in series.items():
        if isinstance(values, list) and all(
            v is None or (isinstance(v, int | float) and not isinstance(v, bool)) for v in values
        ):
            arrays[str(name)] = np.array(
                [math.nan if v is None else v for v in values], dtype=np.float64
            )
    if "t_s" not in arrays:
        return label, {}
    length = len(arrays["t_s"])
    return label, {name: array for name, array in arrays.items() if len(array) == length}


def _transients(data: RunData) -> list[dict[str, Any]]:
    transients = data.section("transients") or []
    return [
        item
        for item in transients
        if isinstance(item, dict) and isinstance(item.get("t_s"), int | float)
    ]


def _fmt(value: Any, unit: str) -> str:
    return f"{value:.3g} {unit}" if isinstance(value, int | float) else "n/a"


def _mark_transients(ax: Axes, transients: Sequence[dict[str, Any]], key: str, unit: str) -> None:
    """A marker at each transient's time on ``ax`` with its peak delta ``key`` written beside."""
    for item in transients:
        within = item.get("within_limits")
        colour = "tab:green" if within is True else "tab:red"
        t_s = float(item["t_s"])
        ax.axvline(t_s, color=colour, linewidth=1.2, alpha=0.6)
        ax.annotate(
            f"Δ {_fmt(item.get(key), unit)}",
            xy=(t_s, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(3, -12),
            textcoords="offset points",
            fontsize=8,
            color=colour,
        )


_RESPONSE_TRANSIENT_KEYS = {
    "q_dps": ("peak_delta_q_dps", "deg/s"),
    "nz_g": ("peak_delta_nz_g", "g"),
}


def plot_responses(data: RunData, path: Path, columns: Sequence[str], title: str) -> Plot | None:
    """Responses vs time, overlaid with the run without SAS where the run has one."""
    signals = _plottable(data.signals)
    if signals is None:
        return None
    present = [name for name in columns if signals.has(name)]
    if not present:
        return None
    nosas = signals.nosas_columns()
    label, series = _comparison_series(data)
    figure, axes = _figure(len(present))
    t = signals.time
    colours = _draw_events(axes, data.events)
    transients = _transients(data)
    for ax, name in zip(axes, present, strict=True):
        _line(ax, t, signals.column(name), color="tab:blue", linewidth=1.2, label="with SAS")
        if name in nosas:
            _line(
                ax,
                t,
                signals.column(nosas[name]),
                color="tab:gray",
                linestyle="--",
                linewidth=1.0,
                label="without SAS",
            )
        if name in series:
            _line(
                ax,
                series["t_s"],
                series[name],
                color="tab:gray",
                linestyle="-.",
                linewidth=1.0,
                label=label,
            )
        if name in _RESPONSE_TRANSIENT_KEYS:
            _mark_transients(ax, transients, *_RESPONSE_TRANSIENT_KEYS[name])
        ax.set_ylabel(axis_label(name))
        ax.grid(True, alpha=0.3)
        if name in nosas or name in series:
            ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    below = _event_legend(figure, colours)
    return _save(figure, path, title, legend_below=below)


def plot_surfaces(data: RunData, path: Path) -> Plot | None:
    """Surface positions with their commands, transients marked with the peak surface delta."""
    signals = _plottable(data.signals)
    if signals is None:
        return None
    present = [(pos, cmd) for pos, cmd in SURFACES if signals.has(pos) or signals.has(cmd)]
    if not present:
        return None
    figure, axes = _figure(len(present))
    t = signals.time
    colours = _draw_events(axes, data.events)
    for ax, (position, command) in zip(axes, present, strict=True):
        if signals.has(position):
            _line(
                ax, t, signals.column(position), color="tab:blue", linewidth=1.2, label="position"
            )
        if signals.has(command):
            _line(
                ax,
                t,
                signals.column(command),
                color="tab:orange",
                linestyle="--",
                linewidth=1.0,
                label="command",
            )
        if position == "eta_deg":
            _mark_transients(ax, _transients(data), "peak_delta_surface_deg", "deg")
        ax.set_ylabel(axis_label(position))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    below = _event_legend(figure, colours)
    return _save(figure, path, "Control surfaces and commands", legend_below=below)


def plot_lanes(data: RunData, path: Path) -> Plot | None:
    """Every voted signal: each lane's value and the voted value."""
    signals = _plottable(data.signals)
    if signals is None:
        return None
    groups = signals.voted_groups()
    if not groups:
        return None
    figure, axes = _figure(len(groups))
    t = signals.time
    colours = _draw_events(axes, data.events)
    for ax, (signal, lanes) in zip(axes, groups.items(), strict=True):
        for lane in lanes:
            _line(ax, t, signals.column(lane), linewidth=0.9, alpha=0.8, label=f"lane {lane[-1]}")
        _line(
            ax,
            t,
            signals.column(f"{signal}_voted"),
            color="black",
            linestyle="--",
            linewidth=1.3,
            label="voted",
        )
        ax.set_ylabel(axis_label(signal))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=len(lanes) + 1)
    axes[-1].set_xlabel("t [s]")
    below = _event_legend(figure, colours)
    return _save(figure, path, "Lane values and votes", legend_below=below)


def _is_histogram(entry: Any) -> bool:
    """Whether ``entry`` is a well-formed ``histogram`` of the summary (edges, counts)."""
    return (
        isinstance(entry, dict)
        and isinstance(entry.get("counts"), list)
        and isinstance(entry.get("bin_edges_us"), list)
        and bool(entry["counts"])
        and len(entry["bin_edges_us"]) == len(entry["counts"]) + 1
    )


def _stairs(ax: Axes, entry: dict[str, Any], label: str) -> None:
    """Draw a summary histogram as filled stairs."""
    edges = np.asarray(entry["bin_edges_us"], dtype=np.float64)
    counts = np.asarray(entry["counts"], dtype=np.float64)
    ax.stairs(counts, edges, fill=True, alpha=0.6, label=label)


def _mark(ax: Axes, value: Any, style: str, label: str) -> None:
    """A vertical line at ``value`` µs, labelled with it (nothing when it is no number)."""
    if isinstance(value, int | float) and value > 0:
        ax.axvline(
            value, color="black", linestyle=style, linewidth=1.0, label=f"{label} {value:.0f} µs"
        )


def plot_latency(data: RunData, path: Path) -> Plot | None:
    """Histogram of end-to-end latency per link, from the summary's ``latency_hist``."""
    hist = data.section("latency_hist")
    if not isinstance(hist, dict):
        return None
    links = [(str(link), entry) for link, entry in sorted(hist.items()) if _is_histogram(entry)][
        :MAX_LATENCY_PANELS
    ]
    if not links:
        return None
    stats = data.section("latency_us") or {}
    figure, axes = _figure(len(links), share_time=False)
    for ax, (link, entry) in zip(axes, links, strict=True):
        _stairs(ax, entry, link)
        link_stats = stats.get(link) if isinstance(stats, dict) else None
        if isinstance(link_stats, dict):
            for key, style in (("p50", "--"), ("p99", ":")):
                _mark(ax, link_stats.get(key), style, key)
        ax.set_ylabel("samples")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("latency [µs]")
    return _save(figure, path, "AHRS sample to command latency (sent to back at the bench)")


def plot_execution(data: RunData, path: Path) -> Plot | None:
    """Histogram of the cycles' execution time (TET), the period and the p99 marked, from the
    summary's ``execution_hist`` and ``timing``."""
    entry = data.section("execution_hist")
    timing = data.section("timing")
    if not (_is_histogram(entry) and isinstance(timing, dict)):
        return None
    figure, axes = _figure(1, share_time=False)
    ax = axes[0]
    _stairs(ax, entry, "cycles")
    execution = timing.get("execution_us")
    _mark(ax, execution.get("p99") if isinstance(execution, dict) else None, ":", "p99")
    _mark(ax, timing.get("period_us"), "-", "period")
    ax.set_yscale("log")
    ax.set_ylabel("cycles")
    ax.set_xlabel("execution time, wake-up to end of the cycle's work [µs]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    return _save(figure, path, "Cycle execution time (TET) against the period")


def plot_transients(data: RunData, path: Path) -> Plot | None:
    """A close look at each transient: surfaces and body rates around its time."""
    signals = _plottable(data.signals)
    transients = _transients(data)[:MAX_TRANSIENT_PANELS]
    if signals is None or not transients:
        return None
    surfaces = [pos for pos, _ in SURFACES if signals.has(pos)]
    rates = [name for name in RATES if signals.has(name)]
    figure, axes = _figure(len(transients), 2, share_time=False)
    t = signals.time
    for row, item in enumerate(transients):
        t0 = float(item["t_s"])
        window = (t >= t0 - TRANSIENT_BEFORE_S) & (t <= t0 + TRANSIENT_AFTER_S)
        left, right = axes[2 * row], axes[2 * row + 1]
        for name in surfaces:
            left.plot(
                t[window], signals.column(name)[window], linewidth=1.1, label=axis_label(name)
            )
        for name in rates:
            right.plot(
                t[window], signals.column(name)[window], linewidth=1.1, label=axis_label(name)
            )
        within = item.get("within_limits")
        verdict = "within limits" if within is True else "LIMITS EXCEEDED"
        colour = "tab:green" if within is True else "tab:red"
        text = "\n".join(
            (
                f"Δsurface {_fmt(item.get('peak_delta_surface_deg'), 'deg')}",
                f"Δq {_fmt(item.get('peak_delta_q_dps'), 'deg/s')}",
                f"Δnz {_fmt(item.get('peak_delta_nz_g'), 'g')}",
            )
        )
        for ax in (left, right):
            ax.axvline(t0, color=colour, linewidth=1.2)
            ax.grid(True, alpha=0.3)
            if window.any():
                ax.legend(loc="upper right", fontsize=7)
        left.set_title(
            f"t = {t0:.3f} s: {item.get('event', 'transient')} ({verdict})",
            fontsize=9,
            color=colour,
        )
        left.text(
            0.01,
            0.97,
            text,
            transform=left.transAxes,
            va="top",
            fontsize=8,
            bbox={"boxstyle": "round", "facecolor": "white", "alpha": 0.8},
        )
        left.set_ylabel("surface [deg]")
        right.set_ylabel("rate [deg/s]")
    axes[-2].set_xlabel("t [s]")
    axes[-1].set_xlabel("t [s]")
    return _save(figure, path, "Transients")
