"""dicing.png/.svg: the cost of displacement's dicing (triangles, memory,
time) against the dicing rate."""
from matplotlib.figure import Figure

from ..analysis import matches, scene_setting
from ..output import save_figure
from ..results import finite, positive
from ..style import FIGSIZE_DICING, METHOD_COLORS
from ..text import setting_text
from .common import log_ticks, no_data, set_value_ticks


def chart_dicing(rows, setting, name, base):
    disp = [r for r in rows if r["method"] == "displacement"
            and positive(r.get("dicing_rate")) is not None]
    if not disp:
        return None
    at = [r for r in disp if matches(r, setting)]
    if not at:
        setting = scene_setting(disp, list(setting))
        at = [r for r in disp if matches(r, setting)]
    panels = [("triangles", "triangles", 1.0),
              ("peak_memory_bytes", "peak scene memory [MB]", 1e-6)]
    if any(finite(r.get("dicing_s")) is not None for r in at):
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
            vals = sorted(v for v in (positive(r.get(column))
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
