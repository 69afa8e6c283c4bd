#!/usr/bin/python3
"""Charts, a summary and an HTML report for one `relief study` directory.

Usage
    /usr/bin/python3 scripts/study_charts.py DIR [--time-column total_s]
        [--error-column rmse] [--silhouette-threshold 0.01] [--budgets 1,10,60]

Needs only the standard library, matplotlib (Agg backend, no display) and
numpy -- Debian's /usr/bin/python3 with python3-matplotlib.

Reads
    DIR/results.csv   one row per run, written by `relief study` (the header
                      names the columns; their order does not matter, unknown
                      columns are ignored, a key that repeats keeps its LAST
                      row, in the place of its first).  Required columns: key,
                      method, spp and the time and error columns.  Empty cells
                      are "not applicable"; NaN/inf/empty values drop that
                      point from a chart (and from the budgets and the front),
                      as do values <= 0 on a log axis.
    DIR/study.json    optional; its "name" titles the charts and the page.
    DIR/<image>       each run's render (the CSV's `image` column, relative
                      to DIR), for the thumbnails.

Writes into DIR (every file to a temporary file in DIR, then os.replace)
    time_vs_error.png/.svg  error vs time per image, log-log; one curve per
                      method over spp (displacement: one per dicing rate; a
                      method whose bump `step` is swept: one per step) and the
                      Pareto front over all of the chart's points.
    error_vs_<axis>.png/.svg  for each swept scene axis (amplitude,
                      elevation_deg, frequency, resolution): silhouette error
                      1 - IoU (top row, symlog so 0 shows) and interior RMSE
                      (bottom row) per method; one column per value of a
                      second swept scene axis (at most 6).
    dicing.png/.svg   displacement only: triangles, peak scene memory and
                      (if present) dicing time vs dicing rate.
    summary.json      best run under each time budget, silhouette failure
                      onsets, Pareto front (see below).
    index.html        the charts, the budget table and a thumbnail of every
                      run with its figures; opens from the file system.
    renders/thumbs/<key>.png  thumbnails about 160 px wide (rebuilt only when
                      older than their render).

Which rows each chart uses
    * The "scene setting": when scene axes are swept, time_vs_error, the
      budgets, the Pareto front and the dicing chart use only the rows at ONE
      setting of the swept scene axes -- the most common combination of their
      values; in a full grid, where every combination is equally common, the
      one nearest the middle of each sweep (amplitude 0.25, 0.5, 1, 2, 4 ->
      1; an even count takes the lower of the two middle values).  A row
      whose cell is empty for a swept axis matches any value.  The chosen
      setting is in the chart titles and in summary.json ("scene_setting").
    * error_vs_<axis>: x = <axis>; columns = the first other swept scene axis
      (in the order amplitude, elevation_deg, frequency, resolution); any
      further swept axes are held at the scene setting.  Per method the rows at
      its largest spp and (displacement) smallest dicing rate are used;
      several rows at one x are averaged.
    * dicing: displacement rows at the scene setting (or, if none, at the most
      common setting among displacement rows); the median over spp per rate.

summary.json
    {"time_column", "error_column",
     "scene_setting": {axis: value} (empty when no scene axis is swept),
     "budgets": {"<B>": {"method", "key", "spp", "dicing_rate", "time",
                         "error"} or null},    least error with time <= B
     "silhouette_threshold": t,
     "silhouette_failures": {method: {axis: {context: value or null}}},
     "pareto_front": [key, ...]}               in time order
    silhouette_failures: for each method (with " (step S)" when its step is
    swept), each swept scene axis and each combination of the values of the
    other swept scene axes ("elevation_deg=15", joined by "," when several;
    "all" when there are none), the first value of the axis, walking from
    its benign end, at which 1 - silhouette_iou > t (the smallest amplitude,
    frequency or resolution; the largest elevation, since grazing views are
    the hard ones), or null if it never does.  Rows as in
    error_vs_<axis> (largest spp, smallest dicing rate); a context with no
    silhouette data is left out.  The error column is assumed lower-is-better
    (rmse, relmse, flip, interior_rmse -- not psnr).

Exit status: 0 success; 2 bad input (`study_charts.py: DIR/results.csv:
<problem>` on stderr) or bad usage; 1 when an output cannot be written.

Restyling: edit STYLE (matplotlib rcParams, applied once at import) and the
constants below it -- figure sizes, per-method colours (METHOD_COLORS; other
methods take EXTRA_COLORS in name order), markers, thumbnail width, axis
labels (AXIS_LABELS, ERROR_LABELS, TIME_LABELS).
"""
import argparse
import csv
import html
import json
import math
import os
import re
import sys
import tempfile
import urllib.request
from collections import Counter

import matplotlib

matplotlib.use("Agg")

import matplotlib.colors  # noqa: E402
import matplotlib.image  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import (FixedLocator, FuncFormatter,  # noqa: E402
                               LogLocator, NullFormatter, NullLocator)

PROG = "study_charts.py"

# --- style -----------------------------------------------------------------

STYLE = {
    "font.family": "DejaVu Sans",
    "font.size": 12,
    "axes.titlesize": 13,
    "axes.labelsize": 12,
    "xtick.labelsize": 11,
    "ytick.labelsize": 11,
    "legend.fontsize": 11,
    "figure.titlesize": 14,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.8,
    "lines.markersize": 7,
    "savefig.dpi": 100,          # 10 x 6 in -> 1000 x 600 px
    "svg.fonttype": "path",      # "none" keeps text editable in the SVG
    "svg.hashsalt": "relief-study",  # stable ids: reruns give equal SVGs
}
matplotlib.rcParams.update(STYLE)

FIGSIZE_TIME = (10, 6)
FIGSIZE_AXIS = (10, 6.5)         # widened for more than 2 columns
FIGSIZE_DICING = (10, 4.8)       # widened to 13 in with a third panel
METHOD_ORDER = ("none", "bump", "normal", "parallax", "pom", "hybrid",
                "displacement")
METHOD_COLORS = {"none": "gray", "bump": "tab:blue", "normal": "tab:orange",
                 "parallax": "tab:purple", "pom": "tab:cyan", "hybrid": "tab:brown",
                 "displacement": "tab:green"}
EXTRA_COLORS = ("tab:red", "tab:purple", "tab:brown", "tab:pink",
                "tab:olive", "tab:cyan", "black")
VARIANT_MARKERS = ("o", "s", "^", "D", "v", "P", "X")
PARETO_STYLE = {"color": "black", "linewidth": 1.2, "linestyle": "--",
                "marker": "o", "markersize": 14, "markerfacecolor": "none",
                "markeredgewidth": 1.5, "zorder": 5}
THRESHOLD_STYLE = {"color": "crimson", "linestyle": "--", "linewidth": 1.3}
SILHOUETTE_LINTHRESH = 1e-3
MAX_COLUMNS = 6
THUMB_WIDTH = 160

AXIS_LABELS = {
    "amplitude": "relief amplitude (× scene height scale)",
    "elevation_deg": "camera elevation [deg] (90 = head-on, 0 = grazing)",
    "frequency": "height-field frequency (× scene)",
    "resolution": "image resolution [pixels]",
}
TIME_LABELS = {
    "total_s": "time per image [s] (total, incl. dicing and setup)",
    "render_s": "time per image [s] (rendering only)",
    "dicing_s": "dicing time per image [s]",
    "bvh_s": "BVH build time per image [s]",
}
ERROR_LABELS = {
    "rmse": "RMSE vs reference (linear radiance)",
    "relmse": "relative MSE vs reference",
    "flip": "mean FLIP vs reference",
    "interior_rmse": "RMSE away from silhouettes",
}
SILHOUETTE_LABEL = "silhouette error (1 − IoU)"
INTERIOR_LABEL = "RMSE away from silhouettes"

# --- the CSV ---------------------------------------------------------------

SCENE_AXES = ("amplitude", "elevation_deg", "frequency", "resolution")
STRING_COLUMNS = {"key", "method", "integrator", "resolution", "image"}
NUMERIC_COLUMNS = {
    "spp", "dicing_rate", "step", "amplitude", "elevation_deg", "frequency",
    "width", "height", "seed", "render_s", "total_s", "rays_per_s",
    "triangles", "dicing_s", "bvh_s", "peak_memory_bytes",
    "process_peak_rss_bytes", "rmse", "relmse", "flip", "psnr",
    "silhouette_pixels", "silhouette_iou", "interior_rmse", "interior_pixels",
}
REQUIRED_COLUMNS = ("key", "method", "spp")
RESOLUTION_RE = re.compile(r"^(\d+)x(\d+)$")


class StudyInputError(Exception):
    """results.csv is missing or malformed; the message names the problem."""


def read_results(path, required=REQUIRED_COLUMNS, numeric=()):
    """Reads a study's results.csv into a list of dicts, one per key.

    Known numeric columns (and the extra `numeric` ones) become floats
    ("nan"/"inf" included); empty cells become None; unknown columns stay
    strings.  A repeated key keeps its last row, at its first position.
    Raises StudyInputError for a missing or empty file, missing `required`
    columns, a row of the wrong length or a cell that is not a number.
    """
    numeric = set(NUMERIC_COLUMNS) | set(numeric)
    try:
        f = open(path, newline="", encoding="utf-8-sig")
    except FileNotFoundError:
        raise StudyInputError("no such file") from None
    except OSError as e:
        raise StudyInputError(e.strerror or str(e)) from None
    rows = {}
    with f:
        reader = csv.reader(f)
        header = None
        try:
            for fields in reader:
                if not any(x.strip() for x in fields):
                    continue
                if header is None:
                    header = [x.strip() for x in fields]
                    missing = [c for c in required if c not in header]
                    if missing:
                        raise StudyInputError(
                            "missing column(s): " + ", ".join(missing))
                    continue
                line = reader.line_num
                if len(fields) != len(header):
                    raise StudyInputError(
                        f"line {line}: {len(fields)} fields, the header has "
                        f"{len(header)}")
                row = {}
                for name, text in zip(header, fields):
                    row[name] = _cell(name, text.strip(), line, numeric)
                for name in ("key", "method"):
                    if name in row and not row[name]:
                        raise StudyInputError(f"line {line}: empty {name}")
                rows[row.get("key", line)] = row
        except UnicodeDecodeError:
            raise StudyInputError("not UTF-8 text") from None
        except csv.Error as e:
            raise StudyInputError(f"line {reader.line_num}: {e}") from None
    if header is None:
        raise StudyInputError("empty file (no header)")
    if not rows:
        raise StudyInputError("no runs (only a header)")
    return list(rows.values())


def _cell(name, text, line, numeric):
    if text == "":
        return None
    if name == "resolution":
        if not RESOLUTION_RE.match(text):
            raise StudyInputError(
                f"line {line}: resolution '{text}' is not WxH")
        return text
    if name in numeric and name not in STRING_COLUMNS:
        try:
            return float(text)
        except ValueError:
            raise StudyInputError(
                f"line {line}: {name} '{text}' is not a number") from None
    return text


def _finite(value):
    """value if it is a finite number, else None."""
    if isinstance(value, (int, float)) and math.isfinite(value):
        return value
    return None


def _positive(value):
    value = _finite(value)
    return value if value is not None and value > 0 else None


# --- analysis --------------------------------------------------------------

def pareto_front(points):
    """Indices of the non-dominated (time, error) points, in time order.

    A point is dominated when another has time <= and error <= with at least
    one strictly smaller.  Of identical points only the first is kept; points
    with a None or non-finite coordinate are never on the front.
    """
    valid = [(t, e, i) for i, (t, e) in enumerate(points)
             if _finite(t) is not None and _finite(e) is not None]
    valid.sort()
    front, best = [], math.inf
    for t, e, i in valid:
        if e < best:
            front.append(i)
            best = e
    return front


def best_under_budget(rows, budget, time_col, error_col):
    """The row of least error among rows whose time is <= budget, or None.

    Ties go to the faster run, then to the earlier row; rows with a missing
    or non-finite time or error are ignored.
    """
    best = None
    for i, row in enumerate(rows):
        t, e = _finite(row.get(time_col)), _finite(row.get(error_col))
        if t is None or e is None or t > budget:
            continue
        if best is None or (e, t, i) < best[0]:
            best = ((e, t, i), row)
    return None if best is None else best[1]


def axis_sort_key(axis, value):
    if axis == "resolution":
        w, h = (int(x) for x in RESOLUTION_RE.match(value).groups())
        return (w * h, w)
    return value


def axis_x(axis, value):
    """The plotting coordinate of an axis value (resolution: pixel count)."""
    if axis == "resolution":
        return float(axis_sort_key(axis, value)[0])
    return value


def axis_values(rows, axis):
    """Distinct usable values of a column, sorted."""
    values = set()
    for row in rows:
        v = row.get(axis)
        if axis == "resolution" and v is not None:
            values.add(v)
        elif _finite(v) is not None:
            values.add(v)
    return sorted(values, key=lambda v: axis_sort_key(axis, v))


def swept_scene_axes(rows):
    return [a for a in SCENE_AXES if len(axis_values(rows, a)) >= 2]


def scene_setting(rows, axes):
    """The most common combination of the axes' values.

    Ties (every combination of a full grid) go to the one nearest the middle
    of each axis's sorted values, then to the lower values: amplitude
    0.25..4 -> 1, elevation 4, 10, 20, 40, 70 -> 20.
    """
    if not axes:
        return {}
    counts = Counter()
    for row in rows:
        combo = tuple(row.get(a) for a in axes)
        if all(v is not None for v in combo):
            counts[combo] += 1
    if not counts:
        return {}
    rank = {a: {v: i for i, v in enumerate(axis_values(rows, a))}
            for a in axes}

    def place(combo):
        indices = tuple(rank[a].get(v, 0) for a, v in zip(axes, combo))
        off_middle = sum(abs(i - (len(rank[a]) - 1) / 2)
                         for a, i in zip(axes, indices))
        return (-counts[combo], off_middle, indices)

    return dict(zip(axes, min(counts, key=place)))


def matches(row, setting):
    """True when the row is at the setting (an empty cell matches anything)."""
    return all(row.get(a) is None or row.get(a) == v
               for a, v in setting.items())


def method_sort_key(method):
    if method in METHOD_ORDER:
        return (0, METHOD_ORDER.index(method), "")
    return (1, 0, method)


def method_colors(rows):
    colors = dict(METHOD_COLORS)
    others = sorted({r["method"] for r in rows} - set(colors))
    for i, m in enumerate(others):
        colors[m] = EXTRA_COLORS[i % len(EXTRA_COLORS)]
    return colors


def steps_swept(rows):
    """Methods whose rows have two or more distinct `step` values."""
    steps = {}
    for row in rows:
        s = _finite(row.get("step"))
        if s is not None:
            steps.setdefault(row["method"], set()).add(s)
    return {m for m, s in steps.items() if len(s) >= 2}


def fmt(value):
    """Short text for a number (%.3g, integers without a point) or string."""
    if value is None:
        return "–"
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        if value == int(value) and abs(value) < 1e6:
            return str(int(value))
        return f"{value:.3g}"
    return str(value)


def json_number(value):
    value = _finite(value)
    if value is not None and value == int(value) and abs(value) < 2 ** 53:
        return int(value)
    return value


def series_name(row, stepped):
    """Method, plus its bump step when that is swept."""
    name = row["method"]
    if name in stepped and _finite(row.get("step")) is not None:
        name += f" (step {fmt(row['step'])})"
    if row.get("fix"):
        name += f" [{row['fix']}]"
    return name


def series_label(row, stepped, with_rate=True):
    name = row["method"]
    rate = _finite(row.get("dicing_rate"))
    if with_rate and rate is not None:
        name += f", {fmt(rate)} px/edge"
    if row["method"] in stepped and _finite(row.get("step")) is not None:
        name += f", step {fmt(row['step'])}"
    if row.get("fix"):
        name += f", {row['fix']}"
    return name


def best_quality_rows(rows, stepped):
    """Per series: the rows at its largest spp and smallest dicing rate."""
    groups = {}
    for row in rows:
        groups.setdefault(series_name(row, stepped), []).append(row)
    out = {}
    for name, group in groups.items():
        spp = max((_finite(r.get("spp")) or 0) for r in group)
        rates = [_finite(r.get("dicing_rate")) for r in group]
        rates = [r for r in rates if r is not None]
        rate = min(rates) if rates else None
        out[name] = [r for r in group
                     if (_finite(r.get("spp")) or 0) == spp
                     and (rate is None
                          or _finite(r.get("dicing_rate")) == rate)]
    return out


def axis_text(axis, value):
    """Short text for a scene-axis value, for titles."""
    if axis == "amplitude":
        return f"amplitude ×{fmt(value)}"
    if axis == "elevation_deg":
        return f"elevation {fmt(value)}°"
    if axis == "frequency":
        return f"frequency ×{fmt(value)}"
    return f"{axis} {fmt(value)}"


def setting_text(setting):
    return ", ".join(axis_text(a, v) for a, v in setting.items())


def silhouette_error(row):
    iou = _finite(row.get("silhouette_iou"))
    return None if iou is None else 1.0 - iou


def silhouette_failures(rows, swept, threshold, stepped):
    """See the module doc: smallest failing value per method/axis/context."""
    result = {}
    if not any(_finite(r.get("silhouette_iou")) is not None for r in rows):
        return result
    by_series = best_quality_rows(rows, stepped)
    for name in sorted(by_series, key=lambda n: (method_sort_key(
            n.split(" ")[0]), n)):
        per_axis = {}
        for axis in swept:
            others = [a for a in swept if a != axis]
            contexts = {}
            for row in by_series[name]:
                combo = tuple(row.get(a) for a in others)
                err = silhouette_error(row)
                if row.get(axis) is None or err is None or None in combo:
                    continue
                contexts.setdefault(combo, []).append((row[axis], err))
            out = {}
            for combo in sorted(contexts, key=lambda c: tuple(
                    axis_sort_key(a, v) for a, v in zip(others, c))):
                label = ",".join(f"{a}={fmt(v)}"
                                 for a, v in zip(others, combo)) or "all"
                # Relief fails as amplitude and frequency grow, but as the
                # elevation falls (grazing): walk from the benign end.
                points = sorted(contexts[combo],
                                key=lambda p: axis_sort_key(axis, p[0]),
                                reverse=axis == "elevation_deg")
                fail = next((v for v, e in points if e > threshold), None)
                out[label] = json_number(fail) if axis != "resolution" \
                    else fail
            if out:
                per_axis[axis] = out
        if per_axis:
            result[name] = per_axis
    return result


def budget_entry(row, time_col, error_col):
    if row is None:
        return None
    return {"method": row["method"], "fix": row.get("fix") or None, "key": row["key"],
            "spp": json_number(row.get("spp")),
            "dicing_rate": json_number(row.get("dicing_rate")),
            "time": json_number(row.get(time_col)),
            "error": json_number(row.get(error_col))}


# --- output ----------------------------------------------------------------

def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path, write):
    """Calls write(tmp) on a temporary file next to path, then renames it."""
    directory = os.path.dirname(path) or "."
    base, ext = os.path.splitext(os.path.basename(path))
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{base}.", suffix=ext)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_text(path, text):
    def write(tmp):
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
    atomic_write(path, write)


def save_figure(fig, base):
    """Writes base.png and base.svg; returns the two paths."""
    paths = []
    for ext, metadata in (("png", None), ("svg", {"Date": None})):
        path = f"{base}.{ext}"
        atomic_write(path, lambda tmp: fig.savefig(
            tmp, format=ext, metadata=metadata))
        paths.append(path)
    return paths


def no_data(ax, text="no data"):
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center",
            va="center", color="gray")


def _shade(color, i, n):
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


def chart_time_vs_error(rows, time_col, error_col, title, base):
    colors = method_colors(rows)
    stepped = steps_swept(rows)
    series = {}
    for row in rows:
        rate = _finite(row.get("dicing_rate"))
        step = _finite(row.get("step")) if row["method"] in stepped else None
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
            t, e = _positive(row.get(time_col)), _positive(row.get(error_col))
            if t is not None and e is not None:
                points.append((_finite(row.get("spp")) or 0, t, e))
        if not points:
            continue
        points.sort()
        color = _shade(colors[method], i, variants[method])
        ax.plot([p[1] for p in points], [p[2] for p in points],
                marker=VARIANT_MARKERS[i % len(VARIANT_MARKERS)],
                color=color, label=series_label(series[key][0], stepped))
        drawn.extend(points)

    valid = [(_positive(r.get(time_col)), _positive(r.get(error_col)))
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

    columns = axis_values(subset, col_axis) if col_axis else [None]
    if len(columns) > MAX_COLUMNS:
        picks = sorted({round(i * (len(columns) - 1) / (MAX_COLUMNS - 1))
                        for i in range(MAX_COLUMNS)})
        columns = [columns[i] for i in picks]
    n = len(columns)
    width = max(FIGSIZE_AXIS[0], 2.7 * n + 3.5)
    fig = Figure(figsize=(width, FIGSIZE_AXIS[1]), layout="constrained")
    axes = fig.subplots(2, n, sharex=True, sharey="row", squeeze=False)

    xs_all = axis_values(subset, axis)
    sil_max = 0.0
    variants = Counter(by_series[s][0]["method"] for s in names)
    seen = Counter()
    handles = []
    for s in names:
        group = by_series[s]
        method = group[0]["method"]
        i = seen[method]
        seen[method] += 1
        color = _shade(colors[method], i, variants[method])
        style = {"color": color,
                 "marker": VARIANT_MARKERS[i % len(VARIANT_MARKERS)]}
        handles.append(Line2D([], [], label=series_label(group[0], stepped),
                              **style))
        for c, col in enumerate(columns):
            points = {}
            for row in group:
                if row.get(axis) is None or (
                        col_axis and row.get(col_axis) != col):
                    continue
                points.setdefault(row[axis], []).append(row)
            xs = sorted(points, key=lambda v: axis_sort_key(axis, v))
            for r, metric in enumerate((silhouette_error, lambda row: _finite(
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

    handles.append(Line2D([], [], label=f"silhouette threshold "
                          f"{fmt(threshold)}", **THRESHOLD_STYLE))
    axes[0][-1].legend(handles=handles, loc="upper left",
                       bbox_to_anchor=(1.02, 1.0), borderaxespad=0)

    notes = []
    spps = {_finite(by_series[s][0].get("spp")) for s in names}
    if len(spps) == 1 and None not in spps:
        notes.append(f"{fmt(spps.pop())} spp")
    elif spps:
        notes.append("each method at its largest spp")
    rates = {_finite(r.get("dicing_rate")) for s in names
             for r in by_series[s]} - {None}
    if rates:
        notes.append("dicing " + ", ".join(fmt(r) for r in sorted(rates))
                     + " px/edge")
    if fixed:
        notes.append(setting_text(fixed))
    what = axis.replace("_deg", "")
    fig.suptitle(f"{name}: silhouette and interior error vs {what}"
                 + (f"\n({'; '.join(notes)})" if notes else ""))
    return save_figure(fig, base)


def chart_dicing(rows, setting, name, base):
    disp = [r for r in rows if r["method"] == "displacement"
            and _positive(r.get("dicing_rate")) is not None]
    if not disp:
        return None
    at = [r for r in disp if matches(r, setting)]
    if not at:
        setting = scene_setting(disp, list(setting))
        at = [r for r in disp if matches(r, setting)]
    panels = [("triangles", "triangles", 1.0),
              ("peak_memory_bytes", "peak scene memory [MB]", 1e-6)]
    if any(_finite(r.get("dicing_s")) is not None for r in at):
        panels.append(("dicing_s", "dicing time [s]", 1.0))
    by_rate = {}
    for r in at:
        by_rate.setdefault(r["dicing_rate"], []).append(r)
    rates = sorted(by_rate)

    width = FIGSIZE_DICING[0] if len(panels) == 2 else 13
    fig = Figure(figsize=(width, FIGSIZE_DICING[1]), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (column, label, scale) in zip(axes, panels):
        line = []
        for rate in rates:
            vals = sorted(v for v in (_positive(r.get(column))
                                      for r in by_rate[rate])
                          if v is not None)
            if vals:
                line.append((rate, vals[len(vals) // 2] * scale))
        if line:
            ax.plot(*zip(*line), marker="o",
                    color=METHOD_COLORS["displacement"], label="measured")
            if column == "triangles" and len(line) >= 2:
                r0, v0 = line[0]
                guide = [(r, v0 * (r0 / r) ** 2) for r, _ in line]
                ax.plot(*zip(*guide), color="gray", linestyle=":",
                        label="∝ rate⁻²")
                ax.legend(loc="upper right")
            ax.set_xscale("log")
            ax.set_yscale("log")
            log_ticks(ax.yaxis, ax.get_ylim())
            set_value_ticks(ax, "dicing_rate", rates)
        else:
            no_data(ax)
        ax.grid(True, which="both", alpha=0.25)
        ax.set_xlabel("dicing rate [pixels per edge]")
        ax.set_ylabel(label)
        ax.set_title(label.split(" [")[0])
    at_text = setting_text(setting)
    fig.suptitle(f"{name}: displacement dicing cost"
                 + (f" ({at_text})" if at_text else ""))
    return save_figure(fig, base)


# --- thumbnails and the page -----------------------------------------------

def image_width(path):
    """Pixel width of an image (PNG from its header, else via imread)."""
    with open(path, "rb") as f:
        head = f.read(24)
    if head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR":
        return int.from_bytes(head[16:20], "big")
    return matplotlib.image.imread(path).shape[1]


def make_thumbnail(source, thumb):
    """Writes thumb (about THUMB_WIDTH wide) unless it is newer than source.

    Returns True when a usable thumbnail exists afterwards.
    """
    try:
        if os.path.getmtime(thumb) >= os.path.getmtime(source):
            return True
    except OSError:
        pass
    try:
        scale = THUMB_WIDTH / image_width(source)
        atomic_write(thumb, lambda tmp: matplotlib.image.thumbnail(
            source, tmp, scale=scale))
        return True
    except Exception as e:  # an unreadable render must not stop the report
        print(f"{PROG}: note: no thumbnail for {source}: {e}",
              file=sys.stderr)
        return False


def url(path):
    return html.escape(urllib.request.pathname2url(path), quote=True)


CSS = """
body { font-family: "DejaVu Sans", Verdana, sans-serif; margin: 1.5em;
       color: #222; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { font-size: 1.25em; margin-top: 1.6em; border-bottom: 1px solid #ccc; }
p.meta { color: #555; }
figure { margin: 1em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { color: #555; font-size: 0.9em; }
table.summary { border-collapse: collapse; }
table.summary th, table.summary td { border: 1px solid #ccc;
       padding: 0.25em 0.6em; text-align: left; }
table.summary th { background: #f2f2f2; }
.grid { display: flex; flex-wrap: wrap; gap: 12px; }
.run { width: 172px; border: 1px solid #ddd; padding: 5px;
       font-size: 11px; }
.run.pareto { border: 2px solid #000; }
.run img { width: 160px; display: block; }
.run .missing { width: 160px; height: 100px; background: #eee;
       color: #a00; display: flex; align-items: center;
       justify-content: center; }
.run .key { font-weight: bold; word-break: break-all; margin: 3px 0; }
.run table { border-collapse: collapse; width: 100%; }
.run td { padding: 0 2px; }
.run td:first-child { color: #666; }
"""


def run_card(directory, row, swept, time_col, error_col, on_front):
    key = row["key"]
    image = row.get("image")
    thumb_rel = os.path.join("renders", "thumbs",
                             re.sub(r"[^A-Za-z0-9._-]", "_", key) + ".png")
    source = os.path.join(directory, image) if image else None
    if source and os.path.isfile(source):
        os.makedirs(os.path.join(directory, "renders", "thumbs"),
                    exist_ok=True)
        if make_thumbnail(source, os.path.join(directory, thumb_rel)):
            picture = (f'<a href="{url(image)}"><img src="{url(thumb_rel)}" '
                       f'alt="{html.escape(key)}"></a>')
        else:
            picture = (f'<a href="{url(image)}"><div class="missing">'
                       'no thumbnail</div></a>')
    else:
        picture = '<div class="missing">missing</div>'
    figures = [("method", row["method"]), ("spp", row.get("spp"))]
    if _finite(row.get("dicing_rate")) is not None:
        figures.append(("dicing", f"{fmt(row['dicing_rate'])} px/edge"))
    if _finite(row.get("step")) is not None:
        figures.append(("step", row["step"]))
    for axis in swept:
        figures.append((axis.replace("_deg", ""), row.get(axis)))
    columns = ["total_s", "rmse", "flip"]
    for extra in (time_col, error_col):
        if extra not in columns:
            columns.append(extra)
    for column in columns:
        figures.append((column, row.get(column)))
    figures.append(("1−IoU", silhouette_error(row)))
    figures.append(("interior_rmse", row.get("interior_rmse")))
    cells = "".join(f"<tr><td>{html.escape(k)}</td>"
                    f"<td>{html.escape(fmt(v))}</td></tr>"
                    for k, v in figures)
    cls = "run pareto" if on_front else "run"
    return (f'<div class="{cls}">{picture}<div class="key">'
            f'{html.escape(key)}</div><table>{cells}</table></div>')


def write_index(directory, name, rows, charts, summary, swept, time_col,
                error_col):
    esc = html.escape
    front = set(summary["pareto_front"])
    parts = [
        "<!DOCTYPE html>", '<html lang="en">', "<head>",
        '<meta charset="utf-8">', f"<title>{esc(name)}</title>",
        f"<style>{CSS}</style>", "</head>", "<body>",
        f"<h1>{esc(name)}</h1>",
        f'<p class="meta">{len(rows)} runs; time: {esc(time_col)}, error: '
        f'{esc(error_col)} (against the reference renders)'
        + (f"; time/error chart, budgets and Pareto front at "
           f"{esc(setting_text(summary['scene_setting']))}"
           if summary["scene_setting"] else "") + ".</p>",
        "<h2>Charts</h2>",
    ]
    for base, caption in charts:
        parts.append(f'<figure><a href="{url(base + ".svg")}"><img '
                     f'src="{url(base + ".png")}" alt="{esc(caption)}"></a>'
                     f"<figcaption>{esc(caption)} (click for SVG)"
                     "</figcaption></figure>")
    parts.append("<h2>Best run under a time budget</h2>")
    parts.append('<table class="summary"><tr><th>budget</th><th>method</th>'
                 "<th>key</th><th>spp</th><th>dicing rate</th>"
                 f"<th>{esc(time_col)}</th><th>{esc(error_col)}</th></tr>")
    for budget, entry in summary["budgets"].items():
        if entry is None:
            parts.append(f"<tr><td>{esc(budget)} s</td>"
                         '<td colspan="6">no run this fast</td></tr>')
            continue
        cells = [entry["method"], entry["key"], entry["spp"],
                 entry["dicing_rate"], entry["time"], entry["error"]]
        parts.append(f"<tr><td>{esc(budget)} s</td>" + "".join(
            f"<td>{esc(fmt(float(c) if isinstance(c, int) else c))}</td>"
            for c in cells) + "</tr>")
    parts.append("</table>")
    parts.append("<h2>Runs</h2>")
    parts.append('<p class="meta">Click a thumbnail for the full render; '
                 "a black frame marks a run on the Pareto front.</p>")
    parts.append('<div class="grid">')
    for row in rows:
        parts.append(run_card(directory, row, swept, time_col, error_col,
                              row["key"] in front))
    parts.append("</div>")
    parts.append("</body>")
    parts.append("</html>")
    write_text(os.path.join(directory, "index.html"), "\n".join(parts) + "\n")


# --- main ------------------------------------------------------------------

def parse_budgets(text):
    try:
        budgets = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"'{text}' is not a comma-separated list of seconds") from None
    if not budgets or any(not math.isfinite(b) or b < 0 for b in budgets):
        raise argparse.ArgumentTypeError(
            f"'{text}' is not a comma-separated list of seconds")
    return budgets


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog=PROG, description="Charts, summary.json and index.html for a "
        "relief study directory.")
    parser.add_argument("dir", metavar="DIR",
                        help="the study directory holding results.csv")
    parser.add_argument("--time-column", default="total_s")
    parser.add_argument("--error-column", default="rmse")
    parser.add_argument("--silhouette-threshold", type=float, default=0.01)
    parser.add_argument("--quiet", "-q", action="store_true",
                        help="print errors only")
    parser.add_argument("--budgets", type=parse_budgets,
                        default=[1.0, 10.0, 60.0],
                        help="comma-separated time budgets in seconds")
    return parser.parse_args(argv)


def study_name(directory):
    path = os.path.join(directory, "study.json")
    fallback = os.path.basename(os.path.abspath(directory)) or "study"
    try:
        with open(path, encoding="utf-8") as f:
            name = json.load(f).get("name")
    except FileNotFoundError:
        return fallback
    except (OSError, ValueError, AttributeError) as e:
        print(f"{PROG}: note: {path}: ignored ({e})", file=sys.stderr)
        return fallback
    return str(name) if name else fallback


def main(argv):
    try:
        args = parse_args(argv)
    except SystemExit as e:
        return e.code
    directory = args.dir
    csv_path = os.path.join(directory, "results.csv")
    time_col, error_col = args.time_column, args.error_column
    try:
        for column in (time_col, error_col):
            if column in STRING_COLUMNS:
                raise StudyInputError(f"{column} is not a numeric column")
        required = tuple(dict.fromkeys(REQUIRED_COLUMNS
                                       + (time_col, error_col)))
        rows = read_results(csv_path, required=required,
                            numeric=(time_col, error_col))
    except StudyInputError as e:
        print(f"{PROG}: {csv_path}: {e}", file=sys.stderr)
        return 2

    for row in rows:            # a NaN/inf scene-axis cell: not applicable
        for axis in SCENE_AXES[:3]:
            if row.get(axis) is not None and _finite(row[axis]) is None:
                row[axis] = None
    name = study_name(directory)
    swept = swept_scene_axes(rows)
    setting = scene_setting(rows, swept)
    subset = [r for r in rows if matches(r, setting)]
    stepped = steps_swept(rows)
    threshold = args.silhouette_threshold

    points = [(r.get(time_col), r.get(error_col)) for r in subset]
    summary = {
        "time_column": time_col,
        "error_column": error_col,
        "scene_setting": {a: json_number(v) if a != "resolution" else v
                          for a, v in setting.items()},
        "budgets": {fmt(b): budget_entry(best_under_budget(
            subset, b, time_col, error_col), time_col, error_col)
            for b in args.budgets},
        "silhouette_threshold": threshold,
        "silhouette_failures": silhouette_failures(rows, swept, threshold,
                                                   stepped),
        "pareto_front": [subset[i]["key"] for i in pareto_front(points)],
    }

    charts = []
    try:
        title = f"{name}: error vs time per image"
        if setting:
            title += f"\n(at {setting_text(setting)})"
        chart_time_vs_error(subset, time_col, error_col, title,
                            os.path.join(directory, "time_vs_error"))
        charts.append(("time_vs_error", "error vs time per image"))
        has_errors = any(silhouette_error(r) is not None
                         or _finite(r.get("interior_rmse")) is not None
                         for r in rows)
        for axis in swept:
            if not has_errors:
                print(f"{PROG}: note: no silhouette_iou or interior_rmse "
                      f"values; no error_vs_{axis} chart")
                break
            base = f"error_vs_{axis}"
            chart_error_vs_axis(rows, axis, swept, setting, threshold, name,
                                os.path.join(directory, base))
            charts.append((base, f"silhouette and interior error vs {axis}"))
        if chart_dicing(rows, setting, name,
                        os.path.join(directory, "dicing")):
            charts.append(("dicing", "displacement dicing cost"))
        else:
            print(f"{PROG}: note: no displacement rows with a dicing rate; "
                  "no dicing chart")
        write_text(os.path.join(directory, "summary.json"),
                   json.dumps(summary, indent=2, allow_nan=False,
                              ensure_ascii=False) + "\n")
        write_index(directory, name, rows, charts, summary, swept, time_col,
                    error_col)
    except OSError as e:
        print(f"{PROG}: {directory}: cannot write: {e}", file=sys.stderr)
        return 1
    if not args.quiet:
        print(f"{PROG}: wrote {len(charts)} chart(s), summary.json and "
              f"index.html ({len(rows)} runs) in {directory}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
