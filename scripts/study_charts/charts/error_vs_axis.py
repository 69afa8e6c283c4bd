"""error_vs_<axis>.png/.svg: silhouette error and interior RMSE against one
swept scene axis, one column per value of a second swept axis."""
import math
from collections import Counter

from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter

from ..analysis import (axis_sort_key, axis_values, axis_x, best_quality_rows,
                        matches, method_sort_key, series_label,
                        silhouette_error, steps_swept)
from ..output import save_figure
from ..results import finite
from ..style import (AXIS_LABELS, FIGSIZE_AXIS, INTERIOR_LABEL, MAX_COLUMNS,
                     SILHOUETTE_LABEL, SILHOUETTE_LINTHRESH, STYLE,
                     THRESHOLD_STYLE, VARIANT_MARKERS)
from ..text import axis_text, fmt, setting_text
from .common import (method_colors, no_data, set_value_ticks, shade,
                     short_tick, x_scale)


def chart_error_vs_axis(rows, axis, swept, setting, threshold, name, base):
    others = [a for a in swept if a != axis]
    col_axis = others[0] if others else None
    fixed = {a: setting[a] for a in others[1:] if a in setting}
    subset = [r for r in rows if matches(r, fixed)]
    stepped = steps_swept(rows)
    colors = method_colors(rows)
    by_series = best_quality_rows(subset, stepped)
    names = sorted(by_series, key=lambda n: (
        method_sort_key(by_series[n][0]["method"]), n))

    columns = chart_columns(subset, col_axis)
    n = len(columns)
    width = max(FIGSIZE_AXIS[0], 2.7 * n + 3.5)
    fig = Figure(figsize=(width, FIGSIZE_AXIS[1]), layout="constrained")
    axes = fig.subplots(2, n, sharex=True, sharey="row", squeeze=False)

    sil_max = 0.0
    variants = Counter(by_series[s][0]["method"] for s in names)
    seen = Counter()
    handles = []
    for s in names:
        group = by_series[s]
        method = group[0]["method"]
        i = seen[method]
        seen[method] += 1
        color = shade(colors[method], i, variants[method])
        style = {"color": color,
                 "marker": VARIANT_MARKERS[i % len(VARIANT_MARKERS)]}
        handles.append(Line2D([], [], label=series_label(group[0], stepped),
                              **style))
        sil_max = max(sil_max, plot_series(axes, group, axis, col_axis,
                                           columns, style))

    finish_axes(fig, axes, axis, col_axis, columns,
                axis_values(subset, axis), threshold, sil_max)
    handles.append(Line2D([], [], label=f"silhouette threshold "
                          f"{fmt(threshold)}", **THRESHOLD_STYLE))
    axes[0][-1].legend(handles=handles, loc="upper left",
                       bbox_to_anchor=(1.02, 1.0), borderaxespad=0)

    notes = title_notes(by_series, names, fixed)
    what = axis.replace("_deg", "")
    fig.suptitle(f"{name}: silhouette and interior error vs {what}"
                 + (f"\n({'; '.join(notes)})" if notes else ""))
    return save_figure(fig, base)


def chart_columns(rows, col_axis):
    """The column axis's values, at most MAX_COLUMNS spread over its range."""
    columns = axis_values(rows, col_axis) if col_axis else [None]
    if len(columns) > MAX_COLUMNS:
        picks = sorted({round(i * (len(columns) - 1) / (MAX_COLUMNS - 1))
                        for i in range(MAX_COLUMNS)})
        columns = [columns[i] for i in picks]
    return columns


def plot_series(axes, group, axis, col_axis, columns, style):
    """One series' silhouette (top row) and interior (bottom row) lines in
    each column, several rows at one x averaged; returns the largest
    silhouette error drawn (0 when none)."""
    sil_max = 0.0
    for c, col in enumerate(columns):
        points = {}
        for row in group:
            if row.get(axis) is None or (
                    col_axis and row.get(col_axis) != col):
                continue
            points.setdefault(row[axis], []).append(row)
        xs = sorted(points, key=lambda v: axis_sort_key(axis, v))
        for r, metric in enumerate((silhouette_error, lambda row: finite(
                row.get("interior_rmse")))):
            line = []
            for x in xs:
                vals = [metric(p) for p in points[x]]
                vals = [v for v in vals if v is not None]
                if vals:
                    line.append((axis_x(axis, x), sum(vals) / len(vals)))
            if line:
                axes[r][c].plot(*zip(*line), **style)
                if r == 0:
                    sil_max = max(sil_max, max(v for _, v in line))
    return sil_max


def finish_axes(fig, axes, axis, col_axis, columns, xs_all, threshold,
                sil_max):
    """Threshold line, titles, labels, scales and ticks of every panel."""
    n = len(columns)
    for c, col in enumerate(columns):
        top, bottom = axes[0][c], axes[1][c]
        top.axhline(threshold, **THRESHOLD_STYLE)
        if col_axis:
            top.set_title(axis_text(col_axis, col))
        if len(top.lines) < 2:      # the threshold line only
            no_data(top)
        if not bottom.lines:
            no_data(bottom)
        bottom.set_xlabel(AXIS_LABELS[axis] if n == 1 else "")
    if n > 1:
        fig.supxlabel(AXIS_LABELS[axis], fontsize=STYLE["axes.labelsize"])
    axes[0][0].set_yscale("symlog", linthresh=SILHOUETTE_LINTHRESH,
                          linscale=0.5)
    top = max(sil_max * 1.2, threshold * 2, SILHOUETTE_LINTHRESH)
    axes[0][0].set_ylim(0, min(1.0, 10 ** math.ceil(math.log10(top))))
    axes[0][0].yaxis.set_major_formatter(FuncFormatter(short_tick))
    axes[1][0].set_ylim(bottom=0)
    axes[0][0].set_ylabel(SILHOUETTE_LABEL)
    axes[1][0].set_ylabel(INTERIOR_LABEL)
    xs_plot = [axis_x(axis, v) for v in xs_all]
    axes[1][0].set_xscale(x_scale(axis, xs_plot))
    if xs_all:
        set_value_ticks(axes[1][0], axis, xs_all)
        if axis == "resolution":
            for ax in axes[1]:
                ax.tick_params(axis="x", labelrotation=30)


def title_notes(by_series, names, fixed):
    """The title's second line: spp, dicing rates and the held setting."""
    notes = []
    spps = {finite(by_series[s][0].get("spp")) for s in names}
    if len(spps) == 1 and None not in spps:
        notes.append(f"{fmt(spps.pop())} spp")
    elif spps:
        notes.append("each method at its largest spp")
    rates = {finite(r.get("dicing_rate")) for s in names
             for r in by_series[s]} - {None}
    if rates:
        notes.append("dicing " + ", ".join(fmt(r) for r in sorted(rates))
                     + " px/edge")
    if fixed:
        notes.append(setting_text(fixed))
    return notes
