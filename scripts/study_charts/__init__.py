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
                      share/report/page.html filled in, with report.css and
                      report.js inline and summary.json in <script
                      type="application/json" id="report-data">.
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

Restyling: edit study_charts/style.py -- STYLE (matplotlib rcParams, applied
once at import) and the constants below it: figure sizes, per-method colours
(METHOD_COLORS; other methods take EXTRA_COLORS in name order), markers,
thumbnail width, axis labels (AXIS_LABELS, ERROR_LABELS, TIME_LABELS).  The
page's look is share/report/report.css, the stylesheet `relief regress`'s
report.html uses too.

Modules
    results.py   reading results.csv and study.json
    analysis.py  scene setting, Pareto front, budgets, series, failure onsets
    text.py      short text for numbers and settings
    charts/      one module per chart kind (time_vs_error, error_vs_axis,
                 dicing) and their shared helpers (common)
    page.py      thumbnails and index.html (from share/report/page.html)
    output.py    atomic file writes
    cli.py       the command line (main)
"""

PROG = "study_charts.py"
