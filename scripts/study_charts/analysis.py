"""What the charts and summary.json show: the scene setting, the Pareto
front, the best run under a budget, the series of a chart and the silhouette
failure onsets."""
import math
from collections import Counter

from .results import RESOLUTION_RE, SCENE_AXES, finite
from .style import METHOD_ORDER
from .text import fmt, json_number


def pareto_front(points):
    """Indices of the non-dominated (time, error) points, in time order.

    A point is dominated when another has time <= and error <= with at least
    one strictly smaller.  Of identical points only the first is kept; points
    with a None or non-finite coordinate are never on the front.
    """
    valid = [(t, e, i) for i, (t, e) in enumerate(points)
             if finite(t) is not None and finite(e) is not None]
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
        t, e = finite(row.get(time_col)), finite(row.get(error_col))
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
        elif finite(v) is not None:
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


def steps_swept(rows):
    """Methods whose rows have two or more distinct `step` values."""
    steps = {}
    for row in rows:
        s = finite(row.get("step"))
        if s is not None:
            steps.setdefault(row["method"], set()).add(s)
    return {m for m, s in steps.items() if len(s) >= 2}


def series_name(row, stepped):
    """Method, plus its bump step when that is swept."""
    name = row["method"]
    if name in stepped and finite(row.get("step")) is not None:
        name += f" (step {fmt(row['step'])})"
    if row.get("fix"):
        name += f" [{row['fix']}]"
    return name


def series_label(row, stepped, with_rate=True):
    name = row["method"]
    rate = finite(row.get("dicing_rate"))
    if with_rate and rate is not None:
        name += f", {fmt(rate)} px/edge"
    if row["method"] in stepped and finite(row.get("step")) is not None:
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
        spp = max((finite(r.get("spp")) or 0) for r in group)
        rates = [finite(r.get("dicing_rate")) for r in group]
        rates = [r for r in rates if r is not None]
        rate = min(rates) if rates else None
        out[name] = [r for r in group
                     if (finite(r.get("spp")) or 0) == spp
                     and (rate is None
                          or finite(r.get("dicing_rate")) == rate)]
    return out


def silhouette_error(row):
    iou = finite(row.get("silhouette_iou"))
    return None if iou is None else 1.0 - iou


def silhouette_failures(rows, swept, threshold, stepped):
    """See the module doc: smallest failing value per method/axis/context."""
    result = {}
    if not any(finite(r.get("silhouette_iou")) is not None for r in rows):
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
