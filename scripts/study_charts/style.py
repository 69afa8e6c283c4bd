"""The look of the charts: matplotlib rcParams (applied once, on import),
figure sizes, colours, markers and axis labels.  Restyle here."""
import matplotlib

matplotlib.use("Agg")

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
