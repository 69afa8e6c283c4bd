#!/usr/bin/python3
"""Charts, a summary and an HTML report for one `relief study` directory.

    /usr/bin/python3 scripts/study_charts.py DIR [--time-column total_s]
        [--error-column rmse] [--silhouette-threshold 0.01] [--budgets 1,10,60]

The command line of the study_charts package beside this file (its
__init__.py documents the inputs, the outputs and the exit status).
"""
import os
import sys

# The package sits next to this file, in the source tree and when installed.
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from study_charts.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
