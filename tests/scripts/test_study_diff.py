"""Tests of scripts/study_diff.py (old against new figures of two runs of one study)."""
import contextlib
import io
import os
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "scripts"))

import study_diff  # noqa: E402

HEADER = "method,fix,scene,amplitude,elevation_deg,spp,silhouette_iou,interior_rmse\n"


class StudyDiff(unittest.TestCase):
    def run_diff(self, old, new, *extra):
        with tempfile.TemporaryDirectory() as d:
            paths = []
            for name, text in (("old.csv", old), ("new.csv", new)):
                paths.append(os.path.join(d, name))
                with open(paths[-1], "w") as f:
                    f.write(HEADER + text)
            out = io.StringIO()
            argv = sys.argv
            sys.argv = ["study_diff.py"] + paths + ["--figures", "silhouette_iou,interior_rmse"] + list(extra)
            try:
                with contextlib.redirect_stdout(out):
                    study_diff.main()
            finally:
                sys.argv = argv
            return out.getvalue().splitlines()

    def test_matches_runs_by_method_fix_and_axes(self):
        lines = self.run_diff(
            "bump,,flagship,1,4,16,0.9743,0.0568\nbump,,flagship,1,20,16,0.9875,0.0545\n",
            "bump,,flagship,1,20,16,0.5883,0.0243\nbump,,flagship,1,4,16,0.5000,0.0179\n")
        self.assertEqual(len(lines), 4)
        self.assertIn("| 20 | 16 | 0.9875 → 0.5883 | 0.0545 → 0.0243 |", lines[2])
        self.assertIn("| 4 | 16 | 0.9743 → 0.5000 | 0.0568 → 0.0179 |", lines[3])

    def test_a_new_fix_is_matched_to_the_run_without_fixes(self):
        lines = self.run_diff("normal,,flagship,1,4,16,0.9743,0.0572\n",
                              "normal,mesh,flagship,1,4,16,0.5,0.0174\n"
                              "normal,image-space,flagship,1,4,16,0.5,0.0202\n"
                              "hybrid,,flagship,1,4,16,0.97,0.039\n")
        self.assertIn("| normal | mesh |", lines[2])
        self.assertIn("0.0572 → 0.0174", lines[2])
        self.assertIn("0.0572 → 0.0202", lines[3])
        self.assertIn("— → 0.0390", lines[4])  # no old hybrid run

    def test_infinite_figures_are_shown_as_written(self):
        lines = self.run_diff("bump,,flagship,1,4,16,inf,0.05\n", "bump,,flagship,1,4,16,inf,0.02\n")
        self.assertIn("inf → inf", lines[2])

    def test_methods_filter(self):
        lines = self.run_diff("bump,,flagship,1,4,16,0.9,0.05\n",
                              "bump,,flagship,1,4,16,0.5,0.02\nnone,,flagship,1,4,16,0.5,0.03\n",
                              "--methods", "bump")
        self.assertEqual(len(lines), 3)


if __name__ == "__main__":
    unittest.main()
