#!/usr/bin/env python3
"""Old against new figures of two runs of one study: a Markdown table, one row per run present
in NEW (matched to OLD by method, fix and the scene axes), with each figure as "old → new".

    python3 scripts/study_diff.py OLD/results.csv NEW/results.csv [--methods bump,normal]
        [--figures silhouette_iou,silhouette_pixels,interior_rmse,rmse]

A run of NEW whose fix OLD does not have is matched to OLD's run of that method without a fix
(how a study that gained a fix axis compares with its earlier self); "—" where OLD has none.
"""
import argparse
import csv
import math

AXES = ["scene", "amplitude", "elevation_deg", "frequency", "resolution", "spp", "dicing_rate"]


def key(row, fix):
    return (row["method"], fix) + tuple(row.get(a, "") for a in AXES)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--methods", default="")
    ap.add_argument("--figures", default="silhouette_iou,silhouette_pixels,interior_rmse,rmse")
    args = ap.parse_args()
    old = {}
    for r in csv.DictReader(open(args.old)):
        old[key(r, r.get("fix", ""))] = r
    methods = set(filter(None, args.methods.split(",")))
    figures = args.figures.split(",")
    new_rows = [r for r in csv.DictReader(open(args.new)) if not methods or r["method"] in methods]
    axes = [a for a in AXES if any(r.get(a) for r in new_rows)]
    print("| method | fix | " + " | ".join(axes) + " | " + " | ".join(figures) + " |")
    print("|---" * (2 + len(axes) + len(figures)) + "|")
    for r in new_rows:
        fix = r.get("fix", "")
        o = old.get(key(r, fix)) or old.get(key(r, ""))

        def cell(f):
            def fmt(v):
                if v in (None, ""):
                    return "—"
                x = float(v)
                if not math.isfinite(x):  # psnr of identical images is inf
                    return v
                return str(int(x)) if x == int(x) and abs(x) >= 1 else "%.4f" % x
            return "%s → %s" % (fmt(o.get(f)) if o else "—", fmt(r.get(f)))
        print("| %s | %s | " % (r["method"], fix or "") + " | ".join(r.get(a, "") for a in axes) +
              " | " + " | ".join(cell(f) for f in figures) + " |")


if __name__ == "__main__":
    main()
