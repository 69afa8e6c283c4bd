"""time_vs_error.png/.svg: error against time per image, one curve per
series, and the Pareto front."""
import math
from collections import Counter

from matplotlib.figure import Figure

from ..analysis import method_sort_key, pareto_front, series_label, steps_swept
from ..output import save_figure
from ..results import finite, positive
from ..style import (ERROR_LABELS, FIGSIZE_TIME, PARETO_STYLE, STYLE,
                     TIME_LABELS, VARIANT_MARKERS)
from ..text import fmt
from .common import log_ticks, method_colors, no_data, shade


def chart_time_vs_error(rows, time_col, error_col, title, base):
    colors = method_colors(rows)
    stepped = steps_swept(rows)
    series = {}
    for row in rows:
        rate = finite(row.get("dicing_rate"))
        step = finite(row.get("step")) if row["method"] in stepped else None
        key = (method_sort_key(row["method"]), row["method"],
               math.inf if rate is None else rate,
               math.inf if step is None else step, row.get("fix") or "")
        series.setdefault(key, []).append(row)
    variants = Counter(k[1] for k in series)
    seen = Counter()

    fig = Figure(figsize=FIGSIZE_TIME, layout="constrained")
    ax = fig.add_subplot()
    drawn = []
    for key in sorted(series):
        method = key[1]
        i = seen[method]
        seen[method] += 1
        points = []
        for row in series[key]:
            t, e = positive(row.get(time_col)), positive(row.get(error_col))
            if t is not None and e is not None:
                points.append((finite(row.get("spp")) or 0, t, e))
        if not points:
            continue
        points.sort()
        color = shade(colors[method], i, variants[method])
        ax.plot([p[1] for p in points], [p[2] for p in points],
                marker=VARIANT_MARKERS[i % len(VARIANT_MARKERS)],
                color=color, label=series_label(series[key][0], stepped))
        drawn.extend(points)

    valid = [(positive(r.get(time_col)), positive(r.get(error_col)))
             for r in rows]
    front = pareto_front(valid)
    if front:
        ts = [valid[i][0] for i in front]
        es = [valid[i][1] for i in front]
        ax.plot(ts, es, drawstyle="steps-post", label="Pareto front",
                **PARETO_STYLE)
        for i in front:
            ax.annotate(fmt(rows[i].get("spp")), valid[i], xytext=(7, 5),
                        textcoords="offset points",
                        fontsize=STYLE["xtick.labelsize"])
    if drawn:
        ax.set_xscale("log")
        ax.set_yscale("log")
        log_ticks(ax.xaxis, ax.get_xlim())
        log_ticks(ax.yaxis, ax.get_ylim())
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0),
                  borderaxespad=0, title="numbers: spp on the front",
                  title_fontsize=STYLE["legend.fontsize"])
    else:
        no_data(ax, "no run with a positive time and error")
    ax.grid(True, which="both", alpha=0.25)
    ax.set_xlabel(TIME_LABELS.get(time_col, f"{time_col} [s]"))
    ax.set_ylabel(ERROR_LABELS.get(error_col, f"{error_col} vs reference"))
    ax.set_title(title)
    return save_figure(fig, base)
