"""Tests of scripts/study_charts.py and its package scripts/study_charts/ (the
`relief study` charts and report).

Run with Debian's Python, which has matplotlib and numpy:
    /usr/bin/python3 -m unittest discover -s tests/scripts -v
"""
import contextlib
import io
import json
import math
import os
import sys
import tempfile
import unittest
import xml.etree.ElementTree as ET

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "scripts"))

from study_charts import analysis, cli, page, results  # noqa: E402
from study_charts.charts import common  # noqa: E402

SOURCE = os.path.normpath(os.path.join(HERE, "..", ".."))
SHARE = os.path.join(SOURCE, "share", "report")

COLUMNS = (
    "key,method,spp,dicing_rate,step,amplitude,elevation_deg,frequency,"
    "resolution,width,height,integrator,seed,render_s,total_s,rays_per_s,"
    "triangles,dicing_s,bvh_s,peak_memory_bytes,process_peak_rss_bytes,"
    "rmse,relmse,flip,psnr,silhouette_pixels,silhouette_iou,interior_rmse,"
    "interior_pixels,image").split(",")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def make_row(method, spp, total_s, rmse, iou, rate=None, **axes):
    """One results.csv row as a dict of strings (empty = not applicable)."""
    parts = [method, f"spp{spp}"]
    if rate is not None:
        parts.append(f"rate{rate:g}")
    for name, value in axes.items():
        parts.append(f"{name[:4]}{value:g}")
    key = "_".join(parts)
    row = dict.fromkeys(COLUMNS, "")
    row.update({
        "key": key, "method": method, "spp": str(spp),
        "dicing_rate": "" if rate is None else f"{rate:g}",
        "width": "48", "height": "32", "integrator": "path", "seed": "1",
        "render_s": f"{total_s * 0.8:g}", "total_s": f"{total_s:g}",
        "rays_per_s": "1e6", "rmse": f"{rmse:g}",
        "relmse": f"{rmse * rmse:g}", "flip": f"{rmse / 2:g}", "psnr": "30",
        "silhouette_pixels": "3", "silhouette_iou": f"{iou:g}",
        "interior_rmse": f"{rmse * 0.7:g}", "interior_pixels": "1000",
        "image": f"renders/{key}.png",
    })
    if rate is not None:
        row.update({"triangles": f"{200000 / rate ** 2:g}",
                    "dicing_s": f"{0.5 / rate:g}",
                    "peak_memory_bytes": f"{2e7 / rate ** 2:g}"})
    else:
        row.update({"triangles": "2000", "peak_memory_bytes": "1e6"})
    for name, value in axes.items():
        row[name] = f"{value:g}"
    return row


def write_csv(path, rows, columns=COLUMNS):
    with open(path, "w") as f:
        f.write(",".join(columns) + "\n")
        for row in rows:
            f.write(",".join(row.get(c, "") for c in columns) + "\n")


def write_renders(directory, rows, skip=()):
    os.makedirs(os.path.join(directory, "renders"), exist_ok=True)
    image = np.linspace(0, 1, 32 * 48 * 3).reshape(32, 48, 3)
    for row in rows:
        if row["key"] not in skip:
            plt.imsave(os.path.join(directory, row["image"]), image)


# The end-to-end table: bump and normal x amplitude {1, 2} x spp {4, 16},
# displacement x dicing rate {1, 4} x amplitude x spp.  Every amplitude has
# 8 rows; of the two middle values the scene setting takes the lower: 1.
# (method, rate, spp) -> (total_s, rmse, 1 - IoU) at amplitude 1:
AMP1 = {
    ("bump", None, 4): (0.5, 0.30, 0.008),
    ("bump", None, 16): (2.0, 0.20, 0.008),
    ("normal", None, 4): (0.4, 0.35, 0.009),
    ("normal", None, 16): (1.5, 0.25, 0.009),
    ("displacement", 1, 4): (8.0, 0.05, 0.0),
    ("displacement", 1, 16): (30.0, 0.02, 0.0),
    ("displacement", 4, 4): (3.0, 0.10, 0.002),
    ("displacement", 4, 16): (12.0, 0.06, 0.002),
}


def synthetic_rows():
    rows = []
    for amplitude in (1, 2):
        for (method, rate, spp), (t, e, sil) in AMP1.items():
            if amplitude == 2:
                # Twice the error and silhouettes of the fakes fail.
                t, e = t * 1.1, e * 2
                sil = 0.05 if method != "displacement" else sil
            rows.append(make_row(method, spp, t, e, 1 - sil, rate=rate,
                                 amplitude=amplitude))
    return rows


def run_main(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(argv)
    return code, out.getvalue(), err.getvalue()


class ParetoFrontTest(unittest.TestCase):
    def test_hand_made_table(self):
        points = [(1, 5), (2, 3), (2, 4), (3, 3), (4, 1), (5, 2), (0.5, 10),
                  (None, 0)]
        # (0.5, 10), (1, 5), (2, 3), (4, 1) in time order.
        self.assertEqual(analysis.pareto_front(points), [6, 0, 1, 4])

    def test_ties(self):
        # Same time: only the smaller error.  Same error: only the faster.
        points = [(2, 4), (2, 3), (1, 6), (3, 3), (0.5, 6)]
        self.assertEqual(analysis.pareto_front(points), [4, 1])

    def test_duplicates_keep_first(self):
        points = [(3, 1), (1, 2), (1, 2), (3, 1)]
        self.assertEqual(analysis.pareto_front(points), [1, 0])

    def test_single_and_empty(self):
        self.assertEqual(analysis.pareto_front([(7, 0.1)]), [0])
        self.assertEqual(analysis.pareto_front([]), [])

    def test_missing_and_non_finite_never_on_front(self):
        points = [(None, None), (math.nan, 0.0), (1.0, math.nan),
                  (0.0, None), (math.inf, 0.0), (5.0, 5.0)]
        self.assertEqual(analysis.pareto_front(points), [5])
        self.assertEqual(analysis.pareto_front([(None, 1)]), [])


class BestUnderBudgetTest(unittest.TestCase):
    ROWS = [
        {"key": "a", "t": 0.5, "e": 0.3},
        {"key": "b", "t": 2.0, "e": 0.1},
        {"key": "c", "t": 9.0, "e": 0.02},
        {"key": "d", "t": 1.0, "e": None},
        {"key": "e", "t": math.nan, "e": 0.0},
        {"key": "f", "t": 10.0, "e": 0.01},
        {"key": "g", "t": 8.0, "e": 0.02},
    ]

    def best(self, budget):
        row = analysis.best_under_budget(self.ROWS, budget, "t", "e")
        return None if row is None else row["key"]

    def test_budgets(self):
        self.assertEqual(self.best(1), "a")
        self.assertEqual(self.best(5), "b")
        self.assertEqual(self.best(9), "g")       # tie on error: faster
        self.assertEqual(self.best(10), "f")      # time == budget counts
        self.assertEqual(self.best(1000), "f")

    def test_budget_below_every_time(self):
        self.assertIsNone(self.best(0.1))
        self.assertIsNone(analysis.best_under_budget([], 10, "t", "e"))


class SeriesTest(unittest.TestCase):
    def test_fix_and_step_name_their_own_series(self):
        bump = {"method": "bump", "step": 0.001, "fix": "filtered",
                "dicing_rate": None}
        self.assertEqual(analysis.series_name(bump, {"bump"}),
                         "bump (step 0.001) [filtered]")
        self.assertEqual(analysis.series_label(bump, {"bump"}),
                         "bump, step 0.001, filtered")
        plain = {"method": "displacement", "dicing_rate": 2.0, "fix": ""}
        self.assertEqual(analysis.series_name(plain, set()), "displacement")
        self.assertEqual(analysis.series_label(plain, set()),
                         "displacement, 2 px/edge")


class TickTest(unittest.TestCase):
    def test_short_tick_keeps_the_value(self):
        cases = {0.05: "0.05", 2: "2", 5000: "5000", 20000: "20k",
                 500000: "500k", 1.5e6: "1.5M", 2e9: "2G"}
        for value, text in cases.items():
            self.assertEqual(common.short_tick(value), text, value)


class SceneSettingTest(unittest.TestCase):
    def test_full_grid_takes_the_middle(self):
        rows = [{"amplitude": a, "elevation_deg": e}
                for a in (0.25, 0.5, 1.0, 2.0, 4.0) for e in (4.0, 10.0)]
        self.assertEqual(
            analysis.scene_setting(rows, ["amplitude", "elevation_deg"]),
            {"amplitude": 1.0, "elevation_deg": 4.0})

    def test_most_common_wins(self):
        rows = [{"amplitude": a} for a in (0.5, 1.0, 2.0, 4.0, 4.0)]
        self.assertEqual(analysis.scene_setting(rows, ["amplitude"]),
                         {"amplitude": 4.0})
        self.assertEqual(analysis.scene_setting(rows, []), {})


class ReadResultsTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.path = os.path.join(self.tmp.name, "results.csv")

    def tearDown(self):
        self.tmp.cleanup()

    def test_numbers_empties_order_extras_and_repeated_keys(self):
        with open(self.path, "w") as f:
            f.write("rmse,notes,key,method,spp,dicing_rate,resolution\n")
            f.write("0.5,first try,a,bump,4,,240x160\n")
            f.write("nan,,b,displacement,16,2,\n")
            f.write("\n")
            f.write("0.25,rerun,a,bump,8,,240x160\n")
        rows = results.read_results(self.path)
        self.assertEqual([r["key"] for r in rows], ["a", "b"])
        a, b = rows
        self.assertEqual(a["rmse"], 0.25)           # the last row for "a"
        self.assertEqual(a["spp"], 8.0)
        self.assertIsNone(a["dicing_rate"])
        self.assertEqual(a["notes"], "rerun")
        self.assertEqual(a["resolution"], "240x160")
        self.assertTrue(math.isnan(b["rmse"]))
        self.assertEqual(b["dicing_rate"], 2.0)
        self.assertIsNone(b["notes"])
        self.assertIsNone(b["resolution"])

    def test_bad_files(self):
        cases = {
            "": "empty",
            "key,method,spp\n": "no runs",
            "key,method\na,bump\n": "spp",
            "key,method,spp\na,bump,four\n": "four",
            "key,method,spp\na,bump\n": "line 2",
            "key,method,spp,resolution\na,bump,4,big\n": "WxH",
        }
        for text, problem in cases.items():
            with open(self.path, "w") as f:
                f.write(text)
            with self.assertRaises(results.StudyInputError,
                                   msg=repr(text)) as ctx:
                results.read_results(self.path)
            self.assertIn(problem, str(ctx.exception))


class EndToEndTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def assert_chart(self, base):
        png = os.path.join(self.dir, base + ".png")
        svg = os.path.join(self.dir, base + ".svg")
        with open(png, "rb") as f:
            self.assertEqual(f.read(8), PNG_SIGNATURE, png)
        self.assertGreater(os.path.getsize(svg), 0)
        self.assertTrue(ET.parse(svg).getroot().tag.endswith("svg"))

    def test_study(self):
        rows = synthetic_rows()
        write_csv(os.path.join(self.dir, "results.csv"), rows)
        write_renders(self.dir, rows, skip={rows[-1]["key"]})
        with open(os.path.join(self.dir, "study.json"), "w") as f:
            json.dump({"name": "tiles amplitude study"}, f)
        code, out, err = run_main([self.dir])
        self.assertEqual(code, 0, err)

        charts = ["time_vs_error", "error_vs_amplitude", "dicing"]
        for base in charts:
            self.assert_chart(base)
        for name in ("summary.json", "index.html"):
            self.assertGreater(
                os.path.getsize(os.path.join(self.dir, name)), 0)
        leftovers = [n for n in os.listdir(self.dir) if n.startswith(".")]
        self.assertEqual(leftovers, [])

        with open(os.path.join(self.dir, "summary.json")) as f:
            summary = json.load(f)
        self.assertEqual(summary["scene_setting"], {"amplitude": 1})
        budgets = summary["budgets"]
        self.assertEqual(set(budgets), {"1", "10", "60"})
        self.assertEqual(budgets["1"]["key"], "bump_spp4_ampl1")
        self.assertEqual(budgets["10"]["key"], "displacement_spp4_rate1_ampl1")
        self.assertEqual(budgets["10"]["dicing_rate"], 1)
        self.assertEqual(budgets["10"]["time"], 8)
        self.assertEqual(budgets["60"],
                         {"method": "displacement", "fix": None,
                          "key": "displacement_spp16_rate1_ampl1",
                          "spp": 16, "dicing_rate": 1, "time": 30,
                          "error": 0.02})
        self.assertEqual(summary["pareto_front"], [
            "normal_spp4_ampl1", "bump_spp4_ampl1", "normal_spp16_ampl1",
            "bump_spp16_ampl1", "displacement_spp4_rate4_ampl1",
            "displacement_spp4_rate1_ampl1",
            "displacement_spp16_rate1_ampl1"])
        self.assertEqual(summary["silhouette_threshold"], 0.01)
        self.assertEqual(summary["silhouette_failures"], {
            "bump": {"amplitude": {"all": 2}},
            "normal": {"amplitude": {"all": 2}},
            "displacement": {"amplitude": {"all": None}},
        })

        with open(os.path.join(self.dir, "index.html")) as f:
            page = f.read()
        for base in charts:
            self.assertIn(f'src="{base}.png"', page)
            self.assertIn(f'href="{base}.svg"', page)
        for row in rows:
            self.assertIn(row["key"], page)
        for row in rows[:-1]:
            self.assertIn(f'href="{row["image"]}"', page)
            thumb = os.path.join(self.dir, "renders", "thumbs",
                                 row["key"] + ".png")
            with open(thumb, "rb") as f:
                self.assertEqual(f.read(8), PNG_SIGNATURE)
            self.assertIn(f'src="renders/thumbs/{row["key"]}.png"', page)
        self.assertIn("missing", page)
        self.assertIn("tiles amplitude study", page)
        self.assertNotIn("http://", page.replace("http://www.w3.org", ""))

        # A second run rewrites everything in place.
        code, _, err = run_main([self.dir, "--budgets", "0.1,5"])
        self.assertEqual(code, 0, err)
        with open(os.path.join(self.dir, "summary.json")) as f:
            budgets = json.load(f)["budgets"]
        self.assertEqual(budgets, {
            "0.1": None,
            "5": {"method": "displacement", "fix": None,
                  "key": "displacement_spp4_rate4_ampl1", "spp": 4,
                  "dicing_rate": 4, "time": 3, "error": 0.1}})

    def test_thumbnails_open_the_viewer_when_relief_wrote_one(self):
        rows = synthetic_rows()
        write_csv(os.path.join(self.dir, "results.csv"), rows)
        write_renders(self.dir, rows)
        with open(os.path.join(self.dir, "study.json"), "w") as f:
            json.dump({"name": "viewers"}, f)
        viewed, plain = rows[0]["key"], rows[1]["key"]
        os.makedirs(os.path.join(self.dir, "viewers"))
        link = f"viewers/ampl1.html#a={viewed}&b=reference"
        with open(os.path.join(self.dir, "viewers", "viewers.json"), "w") as f:
            json.dump({viewed: link}, f)
        code, out, err = run_main([self.dir, "--quiet"])
        self.assertEqual(code, 0, err)
        with open(os.path.join(self.dir, "index.html")) as f:
            page = f.read()
        escaped = link.replace("&", "&amp;")
        self.assertIn(f'<a class="thumb" href="{escaped}"><img', page)
        self.assertIn(f'<a href="{rows[0]["image"]}">{viewed}</a>', page)
        # A run without a viewer page: its thumbnail opens the full render.
        self.assertIn(f'<a class="thumb" href="{rows[1]["image"]}"><img', page)
        self.assertIn(f'<a href="{rows[1]["image"]}">{plain}</a>', page)

    def test_two_scene_axes_no_displacement_and_bad_values(self):
        rows = []
        for elevation in (5, 30, 60, 90):
            for amplitude in (0.5, 1, 2):
                for method in ("none", "bump", "normal", "pom"):
                    sil = 0.0 if method == "none" else \
                        0.004 * amplitude * (90 - elevation) / 30
                    rows.append(make_row(method, 8, 0.2, 0.1 * amplitude,
                                         1 - sil, amplitude=amplitude,
                                         elevation_deg=elevation))
        rows[0]["rmse"] = "nan"
        rows[1]["silhouette_iou"] = ""
        rows[2]["total_s"] = "inf"
        write_csv(os.path.join(self.dir, "results.csv"), rows)
        code, out, err = run_main([self.dir, "--error-column", "flip"])
        self.assertEqual(code, 0, err)
        for base in ("time_vs_error", "error_vs_amplitude",
                     "error_vs_elevation_deg"):
            self.assert_chart(base)
        self.assertFalse(os.path.exists(os.path.join(self.dir, "dicing.png")))
        self.assertIn("no dicing chart", out)
        with open(os.path.join(self.dir, "summary.json")) as f:
            summary = json.load(f)
        failures = summary["silhouette_failures"]
        # bump, 1 - IoU = 0.004 * amplitude * (90 - elevation) / 30.
        self.assertEqual(failures["bump"]["amplitude"], {
            "elevation_deg=5": 1, "elevation_deg=30": 2,
            "elevation_deg=60": None, "elevation_deg=90": None})
        # Elevation is walked from head-on down: the largest failing one.
        self.assertEqual(failures["bump"]["elevation_deg"], {
            "amplitude=0.5": None, "amplitude=1": 5, "amplitude=2": 30})
        self.assertEqual(failures["none"]["amplitude"]["elevation_deg=5"],
                         None)
        with open(os.path.join(self.dir, "index.html")) as f:
            page = f.read()
        self.assertEqual(page.count('class="missing">missing<'), len(rows))


def style_block(page_text):
    """The text of a page's one <style> element."""
    start = page_text.index("<style>") + len("<style>")
    end = page_text.index("</style>", start)
    assert page_text.count("<style>") == 1, "one <style> block"
    return page_text[start:end]


def data_block(page_text):
    """The JSON of a page's <script type="application/json"> block."""
    opening = '<script type="application/json" id="report-data">'
    start = page_text.index(opening) + len(opening)
    return json.loads(page_text[start:page_text.index("</script>", start)])


class PageTest(unittest.TestCase):
    """index.html is the shared template filled in, with the one stylesheet."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name
        rows = synthetic_rows()
        write_csv(os.path.join(self.dir, "results.csv"), rows)
        write_renders(self.dir, rows)

    def tearDown(self):
        self.tmp.cleanup()

    def read(self, *parts):
        with open(os.path.join(*parts), encoding="utf-8") as f:
            return f.read()

    def test_index_uses_the_shared_stylesheet_and_embeds_the_summary(self):
        code, _, err = run_main([self.dir, "--quiet"])
        self.assertEqual(code, 0, err)
        index = self.read(self.dir, "index.html")
        self.assertEqual(style_block(index), self.read(SHARE, "report.css"))
        self.assertIn(self.read(SHARE, "report.js"), index)
        self.assertIn('<body class="study">', index)
        self.assertNotIn("{{", index)
        summary = json.loads(self.read(self.dir, "summary.json"))
        self.assertEqual(data_block(index), summary)
        # The page's markup uses classes the stylesheet defines.
        css = self.read(SHARE, "report.css")
        for cls in ("charts", "budgets", "grid", "run", "pareto", "part"):
            self.assertIn(f'class="{cls}', index.replace('class="run pareto',
                                                         'class="pareto'))
            self.assertIn(f".{cls}", css)

    def test_entry_script_runs_from_the_source_tree_and_installed(self):
        import shutil
        import subprocess
        script = os.path.join(SOURCE, "scripts", "study_charts.py")
        env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
        done = subprocess.run([sys.executable, script, self.dir, "--quiet"],
                              capture_output=True, text=True, env=env)
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertEqual(done.stdout, "")
        source_page = self.read(self.dir, "index.html")
        # The installed layout: <prefix>/share/relief/{scripts,report}.
        with tempfile.TemporaryDirectory() as prefix:
            share = os.path.join(prefix, "share", "relief")
            os.makedirs(os.path.join(share, "scripts"))
            shutil.copy(script, os.path.join(share, "scripts"))
            shutil.copytree(os.path.join(SOURCE, "scripts", "study_charts"),
                            os.path.join(share, "scripts", "study_charts"),
                            ignore=shutil.ignore_patterns("__pycache__"))
            shutil.copytree(SHARE, os.path.join(share, "report"))
            done = subprocess.run(
                [sys.executable, os.path.join(share, "scripts",
                                              "study_charts.py"),
                 self.dir, "--quiet"],
                capture_output=True, text=True, env=env, cwd=prefix)
            self.assertEqual(done.returncode, 0, done.stderr)
            self.assertEqual(style_block(self.read(self.dir, "index.html")),
                             style_block(source_page))
            # Without its share/relief/report the script says what is missing.
            shutil.rmtree(os.path.join(share, "report"))
            done = subprocess.run(
                [sys.executable, os.path.join(share, "scripts",
                                              "study_charts.py"),
                 self.dir, "--quiet"],
                capture_output=True, text=True, env=env, cwd=prefix)
            self.assertEqual(done.returncode, 1)
            self.assertIn("page.html", done.stderr)
            self.assertNotIn("Traceback", done.stderr)

    def test_fill_template(self):
        self.assertEqual(page.fill_template("a{{x}}b{{y}}{{x}}",
                                            {"x": "<1>", "y": "{{x}}"}),
                         "a<1>b{{x}}<1>")
        with self.assertRaises(ValueError):
            page.fill_template("{{missing}}", {})

    def test_script_safe_json_cannot_close_the_block(self):
        data = {"key": "</script><!-- x", "n": 1}
        text = page.script_safe_json(data)
        self.assertNotIn("<", text)
        self.assertEqual(json.loads(text), data)


class BadInputTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def test_missing_file(self):
        code, _, err = run_main([self.dir])
        self.assertEqual(code, 2)
        self.assertIn(os.path.join(self.dir, "results.csv"), err)
        self.assertTrue(err.startswith("study_charts.py: "))
        self.assertEqual(os.listdir(self.dir), [])

    def test_missing_error_column(self):
        rows = synthetic_rows()
        columns = [c for c in COLUMNS if c != "rmse"]
        write_csv(os.path.join(self.dir, "results.csv"), rows, columns)
        code, _, err = run_main([self.dir])
        self.assertEqual(code, 2)
        self.assertIn("results.csv", err)
        self.assertIn("rmse", err)
        self.assertEqual(os.listdir(self.dir), ["results.csv"])

    def test_unparsable_number_and_empty_file(self):
        path = os.path.join(self.dir, "results.csv")
        rows = synthetic_rows()
        rows[3]["total_s"] = "1.5s"
        write_csv(path, rows)
        code, _, err = run_main([self.dir])
        self.assertEqual(code, 2)
        self.assertIn("1.5s", err)
        open(path, "w").close()
        code, _, err = run_main([self.dir])
        self.assertEqual(code, 2)
        self.assertIn("empty", err)


if __name__ == "__main__":
    unittest.main()
