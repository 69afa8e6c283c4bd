"""The command line: arguments, then results.csv -> summary.json, the charts
and index.html."""
import argparse
import json
import math
import os
import sys

from . import PROG
from .analysis import (best_under_budget, budget_entry, matches, pareto_front,
                       scene_setting, silhouette_error, silhouette_failures,
                       steps_swept, swept_scene_axes)
from .charts.dicing import chart_dicing
from .charts.error_vs_axis import chart_error_vs_axis
from .charts.time_vs_error import chart_time_vs_error
from .output import write_text
from .page import share_dir, write_index
from .results import (REQUIRED_COLUMNS, SCENE_AXES, STRING_COLUMNS,
                      StudyInputError, finite, read_results, study_name)
from .text import fmt, json_number, setting_text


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


def load_rows(csv_path, time_col, error_col):
    """results.csv's rows; a NaN/inf scene-axis cell: not applicable."""
    for column in (time_col, error_col):
        if column in STRING_COLUMNS:
            raise StudyInputError(f"{column} is not a numeric column")
    required = tuple(dict.fromkeys(REQUIRED_COLUMNS + (time_col, error_col)))
    rows = read_results(csv_path, required=required,
                        numeric=(time_col, error_col))
    for row in rows:
        for axis in SCENE_AXES[:3]:
            if row.get(axis) is not None and finite(row[axis]) is None:
                row[axis] = None
    return rows


def make_summary(rows, subset, setting, swept, args):
    """summary.json's contents (see the package doc)."""
    time_col, error_col = args.time_column, args.error_column
    points = [(r.get(time_col), r.get(error_col)) for r in subset]
    return {
        "time_column": time_col,
        "error_column": error_col,
        "scene_setting": {a: json_number(v) if a != "resolution" else v
                          for a, v in setting.items()},
        "budgets": {fmt(b): budget_entry(best_under_budget(
            subset, b, time_col, error_col), time_col, error_col)
            for b in args.budgets},
        "silhouette_threshold": args.silhouette_threshold,
        "silhouette_failures": silhouette_failures(
            rows, swept, args.silhouette_threshold, steps_swept(rows)),
        "pareto_front": [subset[i]["key"] for i in pareto_front(points)],
    }


def write_charts(directory, name, rows, subset, setting, swept, args):
    """Every chart the rows allow; returns [(base, caption)] for the page."""
    charts = []
    title = f"{name}: error vs time per image"
    if setting:
        title += f"\n(at {setting_text(setting)})"
    chart_time_vs_error(subset, args.time_column, args.error_column, title,
                        os.path.join(directory, "time_vs_error"))
    charts.append(("time_vs_error", "error vs time per image"))
    has_errors = any(silhouette_error(r) is not None
                     or finite(r.get("interior_rmse")) is not None
                     for r in rows)
    for axis in swept:
        if not has_errors:
            print(f"{PROG}: note: no silhouette_iou or interior_rmse "
                  f"values; no error_vs_{axis} chart")
            break
        base = f"error_vs_{axis}"
        chart_error_vs_axis(rows, axis, swept, setting,
                            args.silhouette_threshold, name,
                            os.path.join(directory, base))
        charts.append((base, f"silhouette and interior error vs {axis}"))
    if chart_dicing(rows, setting, name, os.path.join(directory, "dicing")):
        charts.append(("dicing", "displacement dicing cost"))
    else:
        print(f"{PROG}: note: no displacement rows with a dicing rate; "
              "no dicing chart")
    return charts


def main(argv):
    try:
        args = parse_args(argv)
    except SystemExit as e:
        return e.code
    directory = args.dir
    csv_path = os.path.join(directory, "results.csv")
    try:
        rows = load_rows(csv_path, args.time_column, args.error_column)
    except StudyInputError as e:
        print(f"{PROG}: {csv_path}: {e}", file=sys.stderr)
        return 2

    try:
        share_dir()     # before any output, so a broken install writes nothing
    except FileNotFoundError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 1
    name = study_name(directory)
    swept = swept_scene_axes(rows)
    setting = scene_setting(rows, swept)
    subset = [r for r in rows if matches(r, setting)]
    summary = make_summary(rows, subset, setting, swept, args)
    try:
        charts = write_charts(directory, name, rows, subset, setting, swept,
                              args)
        write_text(os.path.join(directory, "summary.json"),
                   json.dumps(summary, indent=2, allow_nan=False,
                              ensure_ascii=False) + "\n")
        write_index(directory, name, rows, charts, summary, swept,
                    args.time_column, args.error_column)
    except OSError as e:
        print(f"{PROG}: {directory}: cannot write: {e}", file=sys.stderr)
        return 1
    if not args.quiet:
        print(f"{PROG}: wrote {len(charts)} chart(s), summary.json and "
              f"index.html ({len(rows)} runs) in {directory}")
    return 0
