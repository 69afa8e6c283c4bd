#!/usr/bin/env python3
"""The "every scene x method x fix" table of scenes/stress/README.md, from the results.csv of
`relief study scenes/studies/failure-modes.json -o DIR`: each cell is
black pixels · RMSE · energy against the study's reference.

    python3 scripts/stress_table.py DIR/results.csv > table.md
"""
import csv
import sys

FIXES = ["off", "flip_invalid", "valid_reflection", "leak_guard", "terminator_chiang",
         "terminator_conty", "shadow_terminator", "microfacet", "defaults"]
METHODS = ["none", "bump", "normal", "normal-image-space", "parallax", "pom", "hybrid",
           "displacement"]


def table(rows):
    scenes, cells = [], {}
    for r in rows:
        if r["scene"] not in scenes:
            scenes.append(r["scene"])
        cell = "%d · %.3f · %.2f" % (int(r["black_pixels"]), float(r["rmse"]),
                                     float(r["energy"]))
        if r["fix"]:
            cells[(r["scene"], r["method"], r["fix"])] = cell
        else:  # a method without fixes: shown as its defaults unless a defaults run exists
            cells.setdefault((r["scene"], r["method"], "defaults"), cell)
    methods = [m for m in METHODS if any(k[1] == m for k in cells)]
    methods += sorted({k[1] for k in cells} - set(methods))
    out = ["| scene | method | " + " | ".join("`%s`" % f for f in FIXES) + " |",
           "|---|---|" + "---|" * len(FIXES)]
    for s in scenes:
        for m in methods:
            if not any((s, m, f) in cells for f in FIXES):
                continue
            out.append("| %s | %s | " % (s, m) +
                       " | ".join(cells.get((s, m, f), "") for f in FIXES) + " |")
    return "\n".join(out)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    with open(sys.argv[1], newline="") as f:
        print(table(list(csv.DictReader(f))))
