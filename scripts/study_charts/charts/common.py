"""Helpers every chart uses: colours per method, ticks, scales, the "no data"
note."""
import math

import matplotlib.colors
from matplotlib.ticker import (FixedLocator, FuncFormatter, LogLocator,
                               NullFormatter, NullLocator)

from ..analysis import axis_x
from ..style import EXTRA_COLORS, METHOD_COLORS
from ..text import fmt


def method_colors(rows):
    colors = dict(METHOD_COLORS)
    others = sorted({r["method"] for r in rows} - set(colors))
    for i, m in enumerate(others):
        colors[m] = EXTRA_COLORS[i % len(EXTRA_COLORS)]
    return colors


def no_data(ax, text="no data"):
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center",
            va="center", color="gray")


def shade(color, i, n):
    """The i-th of n variants of a colour: the colour itself, then lighter."""
    if n <= 1 or i == 0:
        return color
    rgb = matplotlib.colors.to_rgb(color)
    t = 0.55 * i / (n - 1)
    return tuple(c + (1 - c) * t for c in rgb)


def set_value_ticks(ax, axis, values):
    """Ticks at the swept values (labelled WxH for resolution)."""
    if len(values) > 8 and axis != "resolution":
        return
    ax.xaxis.set_major_locator(FixedLocator(
        [axis_x(axis, v) for v in values]))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xticklabels([fmt(v) for v in values])


def x_scale(axis, values):
    """Log for resolution and for multipliers spanning a factor of >= 4."""
    if axis == "resolution":
        return "log"
    if axis in ("amplitude", "frequency") and values and min(values) > 0 \
            and max(values) / min(values) >= 4:
        return "log"
    return "linear"


def short_tick(value, _pos=None):
    """Tick text: 0.05, 2, 300, 20k, 1.5M."""
    # (threshold, unit, suffix): thousands from 10k up, so that 5000 stays "5000".
    for threshold, unit, suffix in ((1e9, 1e9, "G"), (1e6, 1e6, "M"),
                                    (1e4, 1e3, "k")):
        if abs(value) >= threshold:
            return f"{value / unit:g}{suffix}"
    return f"{value:g}"


def log_ticks(axis, limits):
    """Labelled ticks at 1, 2, 5 per decade (1 per decade on wide ranges)."""
    lo, hi = sorted(limits)
    decades = math.log10(hi / lo) if lo > 0 else math.inf
    subs = (1.0, 2.0, 5.0) if decades <= 2.5 else (1.0,)
    axis.set_major_locator(LogLocator(base=10, subs=subs, numticks=30))
    axis.set_major_formatter(FuncFormatter(short_tick))
    axis.set_minor_formatter(NullFormatter())
