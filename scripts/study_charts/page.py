"""index.html: the charts, the budget table and a thumbnail card per run,
filled into the page template share/report/page.html with the one stylesheet
(report.css) that `relief regress`'s report.html uses too."""
import html
import json
import os
import re
import sys
import urllib.request

import matplotlib.image

from . import PROG
from .analysis import silhouette_error
from .output import atomic_write, write_text
from .results import finite
from .style import THUMB_WIDTH
from .text import fmt, setting_text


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


def viewer_links(directory):
    """viewers/viewers.json (written by relief study): run key -> its page in
    the interactive viewer, beside its reference; {} when there is none."""
    try:
        with open(os.path.join(directory, "viewers", "viewers.json"),
                  encoding="utf-8") as f:
            links = json.load(f)
    except (OSError, ValueError):
        return {}
    return links if isinstance(links, dict) else {}


def viewer_href(link):
    """The link as relief wrote it (already percent-encoded), escaped for
    an attribute."""
    return html.escape(link, quote=True)


def run_card(directory, row, swept, time_col, error_col, on_front,
             viewer=None):
    key = row["key"]
    image = row.get("image")
    thumb_rel = os.path.join("renders", "thumbs",
                             re.sub(r"[^A-Za-z0-9._-]", "_", key) + ".png")
    source = os.path.join(directory, image) if image else None
    if source and os.path.isfile(source):
        os.makedirs(os.path.join(directory, "renders", "thumbs"),
                    exist_ok=True)
        target = viewer_href(viewer) if viewer else url(image)
        if make_thumbnail(source, os.path.join(directory, thumb_rel)):
            picture = (f'<a class="thumb" href="{target}"><img '
                       f'src="{url(thumb_rel)}" alt="{html.escape(key)}"></a>')
        else:
            picture = (f'<a href="{url(image)}"><div class="missing">'
                       'no thumbnail</div></a>')
    else:
        picture = '<div class="missing">missing</div>'
    figures = [("method", row["method"]), ("spp", row.get("spp"))]
    if finite(row.get("dicing_rate")) is not None:
        figures.append(("dicing", f"{fmt(row['dicing_rate'])} px/edge"))
    if finite(row.get("step")) is not None:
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
    name = (f'<a href="{url(image)}">{html.escape(key)}</a>' if source
            and os.path.isfile(source) else html.escape(key))
    return (f'<div class="{cls}">{picture}<div class="key">'
            f'{name}</div><table>{cells}</table></div>')


def share_dir():
    """share/report: in the source tree (scripts/../share/report) or
    installed (<prefix>/share/relief/scripts/../report)."""
    scripts = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    candidates = (os.path.join(scripts, "..", "share", "report"),
                  os.path.join(scripts, "..", "report"))
    for candidate in candidates:
        if os.path.isfile(os.path.join(candidate, "page.html")):
            return os.path.normpath(candidate)
    raise FileNotFoundError(
        "the page template share/report/page.html was not found in "
        + " or ".join(os.path.normpath(c) for c in candidates))


def report_file(name):
    with open(os.path.join(share_dir(), name), encoding="utf-8") as f:
        return f.read()


def fill_template(text, fields):
    """text with each {{name}} replaced by fields[name], inserted as is (the
    caller escapes); as fillTemplate in renderer/src/core/html.cpp."""
    def field(match):
        try:
            return fields[match.group(1)]
        except KeyError:
            raise ValueError(f"page template: no field '{match.group(1)}'") \
                from None
    return re.sub(r"\{\{(.*?)\}\}", field, text)


def script_safe_json(data):
    """JSON for a <script> block: `<` only occurs inside JSON strings, where
    \\u003c means the same, so nothing in it can end the block."""
    return json.dumps(data, allow_nan=False, ensure_ascii=False).replace(
        "<", "\\u003c")


def html_page(page, title, content, data):
    """The shared page template filled in, as `relief regress` fills it."""
    return fill_template(report_file("page.html"), {
        "title": html.escape(title), "page": page,
        "style": report_file("report.css"), "content": content,
        "data": script_safe_json(data), "script": report_file("report.js")})


def budget_table(summary, time_col, error_col):
    esc = html.escape
    parts = ['<table class="budgets"><tr><th>budget</th><th>method</th>'
             "<th>key</th><th>spp</th><th>dicing rate</th>"
             f"<th>{esc(time_col)}</th><th>{esc(error_col)}</th></tr>"]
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
    return parts


def write_index(directory, name, rows, charts, summary, swept, time_col,
                error_col):
    esc = html.escape
    front = set(summary["pareto_front"])
    parts = [
        f"<h1>{esc(name)}</h1>",
        f'<p class="meta">{len(rows)} runs; time: {esc(time_col)}, error: '
        f'{esc(error_col)} (against the reference renders)'
        + (f"; time/error chart, budgets and Pareto front at "
           f"{esc(setting_text(summary['scene_setting']))}"
           if summary["scene_setting"] else "") + ".</p>",
        '<h2 class="part">Charts</h2>', '<div class="charts">',
    ]
    for base, caption in charts:
        parts.append(f'<figure><a href="{url(base + ".svg")}"><img '
                     f'src="{url(base + ".png")}" alt="{esc(caption)}"></a>'
                     f"<figcaption>{esc(caption)} (click for SVG)"
                     "</figcaption></figure>")
    parts.append("</div>")
    parts.append('<h2 class="part">Best run under a time budget</h2>')
    parts += budget_table(summary, time_col, error_col)
    parts.append('<h2 class="part">Runs</h2>')
    viewers = viewer_links(directory)
    parts.append('<p class="meta">Click a thumbnail to open the run in the '
                 "viewer beside its reference (split, zoom, exposure, FLIP "
                 "and mismatch overlays), its name for the full render; "
                 "a black frame marks a run on the Pareto front.</p>")
    parts.append('<div class="grid">')
    for row in rows:
        parts.append(run_card(directory, row, swept, time_col, error_col,
                              row["key"] in front, viewers.get(row["key"])))
    parts.append("</div>")
    page = html_page("study", name, "\n".join(parts), summary)
    write_text(os.path.join(directory, "index.html"), page)
