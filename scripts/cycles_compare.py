#!/usr/bin/python3
"""relief against Blender 3.4's Cycles on the same scene: equal samples and equal error.

    /usr/bin/python3 scripts/cycles_compare.py -o out/cycles --threads 2 --res 512x384 \
        --spp-ladder 1,2,4,8,16,32 --ref-spp 1024 --methods none,bump,normal,displacement

For each method, each renderer renders the scene at every spp of the ladder (seed 0) and once
at --ref-spp (seed 1, so the ladder's samples are not the reference's own), in a fresh process
each time; wall seconds include the process's start-up (Blender: loading a .blend built once
per method, untimed; relief: reading the JSON). Every image's RMSE (R, G, B, all pixels) is
taken against that renderer's own reference, and the two references against each other (with
their mean colours) to show the scenes match. Equal error: for the target RMSE (relief's at
--at-spp), the spp each renderer needs (log-log along its ladder) and the time for it (from
wall = start-up + cost·spp, fitted to its ladder).

Writes to -o: runs.csv and results.json (every run), table.txt (the printed table), the
references as EXR and PNG, side by side (relief | Cycles | 4×|difference|) as compare-METHOD.png.
Needs blender (Debian 12: apt-get install blender) and oiiotool. Run the whole script
under `nice` on a shared machine: the renders inherit it. See scenes/cycles/README.md.
"""
import argparse
import csv
import json
import math
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import time


REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
METHODS = ("none", "bump", "normal", "displacement")


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--scene", default=os.path.join(REPO, "scenes/cycles/sphere-plane.json"))
    p.add_argument("--relief-bin", default=os.environ.get("RELIEF", os.path.join(REPO, "build/relief")),
                   help="the relief executable (default $RELIEF or REPO/build/relief)")
    p.add_argument("--blender", default="blender")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--res", default="512x384", help="WxH")
    p.add_argument("--spp-ladder", default="1,2,4,8,16,32")
    p.add_argument("--ref-spp", type=int, default=1024)
    p.add_argument("--at-spp", type=int, default=16,
                   help="the spp of the table's equal-spp columns and of the target error "
                        "(the largest ladder spp not above it)")
    p.add_argument("--methods", default=",".join(METHODS))
    p.add_argument("--repeats", type=int, default=1,
                   help="timed runs per ladder point (the median is used)")
    a = p.parse_args()
    try:
        a.width, a.height = (int(x) for x in a.res.lower().split("x"))
        a.ladder = sorted({int(x) for x in a.spp_ladder.split(",")})
    except ValueError:
        p.error("--res is WxH and --spp-ladder a list of integers")
    a.methods = a.methods.split(",")
    for m in a.methods:
        if m not in METHODS:
            p.error("unknown method %s (use %s)" % (m, ",".join(METHODS)))
    if len(a.ladder) < 2 or min(a.ladder) < 1:
        p.error("--spp-ladder needs at least two positive spp")
    a.scene = os.path.abspath(a.scene)
    a.output = os.path.abspath(a.output)
    return a


LAST_CPU_S = [0.0]  # user + system CPU seconds of the last run's process tree


def run(cmd, env=None, log=None):
    """Runs cmd, returns wall seconds (its CPU seconds in LAST_CPU_S); stdout+stderr go to
    `log`; fails loudly."""
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    proc = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    wall = time.monotonic() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    LAST_CPU_S[0] = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
    text = proc.stdout.decode(errors="replace")
    if log:
        with open(log, "a") as f:
            f.write("$ " + " ".join(cmd) + "\n" + text + "\n")
    if proc.returncode != 0:
        sys.exit("failed (exit %d): %s\n%s" % (proc.returncode, " ".join(cmd), text[-3000:]))
    return wall, text


# ------------------------------------------------------------------------ images


def rmse(a, b):
    """RMSE over R, G, B and every pixel of two EXRs (oiiotool's --diff "RMS error")."""
    proc = subprocess.run(["oiiotool", a, "--ch", "R,G,B", b, "--ch", "R,G,B", "--diff"],
                          capture_output=True, text=True)  # exit 1 when they differ
    m = re.search(r"RMS error = ([0-9.eE+-]+|nan|inf)", proc.stdout)
    if not m:
        sys.exit("oiiotool --diff %s %s failed:\n%s%s" % (a, b, proc.stdout, proc.stderr))
    return float(m.group(1))


def mean_rgb(exr):
    proc = subprocess.run(["oiiotool", exr, "--ch", "R,G,B", "--printstats"],
                          capture_output=True, text=True, check=True)
    m = re.search(r"Stats Avg: ([^(]*)", proc.stdout)
    return [float(x) for x in m.group(1).split()]


def exr_attr(exr, name):
    text = subprocess.run(["oiiotool", "--info", "-v", exr], capture_output=True, text=True).stdout
    m = re.search(re.escape(name) + r': "?([^"\n]*)"?', text)
    return m.group(1) if m else None


def blender_seconds(stamp):
    """'00:01.23' or '01:02:03.45' → seconds."""
    if not stamp:
        return None
    parts = [float(x) for x in stamp.split(":")]
    s = 0.0
    for x in parts:
        s = s * 60 + x
    return s


# ------------------------------------------------------------------------ renderers


class Relief:
    name = "relief"

    def __init__(self, a, work):
        self.a, self.work = a, work
        self.env = dict(os.environ, XDG_CACHE_HOME=os.path.join(work, "cache", "full"))

    def render(self, method, spp, seed, out):
        stats = out[:-4] + ".json"
        cmd = [self.a.relief_bin, "render", self.a.scene, "-o", out, "--res", self.a.res,
               "--spp", str(spp), "--seed", str(seed), "--threads", str(self.a.threads),
               "--relief", method, "--quiet", "--stats", stats]
        wall, _ = run(cmd, self.env, os.path.join(self.work, "relief.log"))
        with open(stats) as f:
            s = json.load(f)
        return wall, {"render_s": s.get("render_s"), "in_process_wall_s": s.get("wall_s"),
                      "triangles": s.get("triangles")}


class Cycles:
    name = "cycles"

    def __init__(self, a, work):
        self.a, self.work = a, work
        self.blends = {}

    def prepare(self, method, normal_maps):
        blend = os.path.join(self.work, "cycles-%s.blend" % method)
        cfg = os.path.join(self.work, "cycles-%s.json" % method)
        with open(cfg, "w") as f:
            json.dump({"scene": self.a.scene, "method": method, "width": self.a.width,
                       "height": self.a.height, "blend": blend, "normal_maps": normal_maps}, f)
        run([self.a.blender, "-b", "--factory-startup", "-t", str(self.a.threads), "--python",
             os.path.join(REPO, "scripts", "cycles_scene.py"), "--", cfg],
            log=os.path.join(self.work, "blender.log"))
        self.blends[method] = blend

    def render(self, method, spp, seed, out):
        stem = out[:-4]
        expr = ("import bpy; s = bpy.context.scene; s.cycles.samples = %d; s.cycles.seed = %d"
                % (spp, seed))
        cmd = [self.a.blender, "-b", self.blends[method], "-t", str(self.a.threads),
               "--python-expr", expr, "-o", stem + "_#", "-F", "OPEN_EXR", "-f", "1"]
        wall, text = run(cmd, log=os.path.join(self.work, "blender.log"))
        os.replace(stem + "_1.exr", out)
        return wall, {
            "render_s": blender_seconds(exr_attr(out, "cycles.ViewLayer.render_time")),
            "sync_s": blender_seconds(exr_attr(out, "cycles.ViewLayer.synchronization_time"))}


def relief_normal_maps(a, work):
    """relief's per-mesh baked normal maps, one per object, for Blender's Normal Map nodes.

    Each object is rendered alone (tiny, untimed) with its own cache folder, so the one map in
    it is that object's; the map's name hashes only the mesh, height and layout, so the full
    scene finds the same files once they are copied into its cache (the timed renders then
    never bake)."""
    with open(a.scene) as f:
        scene = json.load(f)
    maps = {}
    full = os.path.join(work, "cache", "full", "relief", "normalmaps")
    os.makedirs(full, exist_ok=True)
    for i, obj in enumerate(scene["objects"]):
        mat = scene.get("materials", {}).get(obj.get("material"), {})
        if not isinstance(mat, dict) or "relief" not in mat:
            continue
        one = dict(scene, objects=[obj])
        one.pop("compare", None)
        path = os.path.join(work, "object%d.json" % i)
        with open(path, "w") as f:
            json.dump(one, f)
        cache = os.path.join(work, "cache", "object%d" % i)
        shutil.rmtree(cache, ignore_errors=True)
        env = dict(os.environ, XDG_CACHE_HOME=cache)
        print("baking relief's normal map of object %d (once, untimed)..." % i, flush=True)
        bake_s, _ = run([a.relief_bin, "render", path, "-o", os.path.join(work, "object%d.exr" % i),
             "--search-path", os.path.dirname(a.scene), "--res", "8x8", "--spp", "1",
             "--threads", str(a.threads), "--relief", "normal", "--quiet"], env,
            os.path.join(work, "relief.log"))
        folder = os.path.join(cache, "relief", "normalmaps")
        found = [n for n in os.listdir(folder) if n.startswith("nm-mesh-")]
        if len(found) != 1:
            sys.exit("expected one baked map in %s, found %s" % (folder, found))
        print("  %.1f s" % bake_s, flush=True)
        shutil.copy2(os.path.join(folder, found[0]), os.path.join(full, found[0]))
        maps[str(i)] = os.path.join(full, found[0])
    return maps


# ------------------------------------------------------------------------ equal error


def interp_loglog(xs, ys, x):
    """y at x, piecewise linear in (log x, log y) through the points sorted by x; outside
    them, the end segment extended. Returns (y, extrapolated)."""
    pts = sorted((math.log(px), math.log(py)) for px, py in zip(xs, ys) if px > 0 and py > 0)
    if len(pts) < 2:
        return float("nan"), True
    lx = math.log(x)
    for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
        if x0 <= lx <= x1:
            break
    else:
        (x0, y0), (x1, y1) = pts[:2] if lx < pts[0][0] else pts[-2:]
    if x1 == x0:
        return math.exp(y0), True
    y = y0 + (y1 - y0) * (lx - x0) / (x1 - x0)
    return math.exp(y), not (pts[0][0] <= lx <= pts[-1][0])


def needed_spp(rows, target):
    """The spp a renderer needs to reach RMSE `target`: log spp against log error, piecewise
    linear along the ladder. Beyond the ladder's errors, from its nearest end with Monte
    Carlo's spp ∝ RMSE^-2 (marked extrapolated): the end segments' own slopes are too noisy
    to extend."""
    pts = [(r["rmse"], r["spp"]) for r in rows if r["rmse"] > 0]
    if len(pts) < 2:
        return float("nan"), True
    lo, hi = min(pts), max(pts)  # lowest and highest error
    if target < lo[0]:
        return lo[1] * (lo[0] / target) ** 2, True
    if target > hi[0]:
        return hi[1] * (hi[0] / target) ** 2, True
    return interp_loglog([e for e, _ in pts], [n for _, n in pts], target)[0], False


def time_model(rows):
    """wall = t0 + c·spp, least squares over the ladder (start-up and set-up, then a cost per
    sample): wall seconds of single runs are too noisy to interpolate point to point."""
    xs = [r["spp"] for r in rows]
    ys = [r["wall_s"] for r in rows]
    n, mx, my = len(xs), sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    c = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx > 0 else 0.0
    c = max(c, 0.0)
    t0 = max(my - c * mx, 0.0)
    return t0, c


# ------------------------------------------------------------------------ main


def main():
    a = parse_args()
    work = a.output
    os.makedirs(work, exist_ok=True)
    for tool in (a.relief_bin, a.blender, "oiiotool"):
        if not shutil.which(tool):
            sys.exit("not found: " + tool)
    relief, cycles = Relief(a, work), Cycles(a, work)
    load = open("/proc/loadavg").read().split()[:3]
    meta = {"scene": os.path.relpath(a.scene, REPO), "threads": a.threads, "res": a.res,
            "ladder": a.ladder, "ref_spp": a.ref_spp, "repeats": a.repeats,
            "load_before": load, "started": time.strftime("%Y-%m-%d %H:%M:%S"),
            "blender": subprocess.run([a.blender, "-v"], capture_output=True, text=True)
            .stdout.splitlines()[0], "nproc": os.cpu_count()}
    normal_maps = relief_normal_maps(a, work) if "normal" in a.methods else {}

    runs, results = [], {}
    for method in a.methods:
        print("== %s" % method, flush=True)
        cycles.prepare(method, normal_maps if method == "normal" else {})
        # One untimed warm-up each (file cache; for relief also checks no bake is left).
        relief.render(method, 1, 0, os.path.join(work, "warmup-relief-%s.exr" % method))
        cycles.render(method, 1, 0, os.path.join(work, "warmup-cycles-%s.exr" % method))
        refs = {}
        for r in (relief, cycles):
            out = os.path.join(work, "ref-%s-%s.exr" % (r.name, method))
            wall, extra = r.render(method, a.ref_spp, 1, out)
            extra["cpu_s"] = LAST_CPU_S[0]
            refs[r.name] = out
            runs.append(dict(method=method, renderer=r.name, spp=a.ref_spp, seed=1, repeat=0,
                             wall_s=wall, rmse=0.0, reference=True, **extra))
            print("  %-6s ref %5d spp %8.2f s (CPU %6.2f s)" % (r.name, a.ref_spp, wall, LAST_CPU_S[0]),
                  flush=True)
        ladder = {"relief": [], "cycles": []}
        for spp in a.ladder:
            for r in (relief, cycles):  # interleaved, so drift in the machine hits both
                walls, cpus = [], []
                for rep in range(a.repeats):
                    out = os.path.join(work, "%s-%s-%04d.exr" % (r.name, method, spp))
                    wall, extra = r.render(method, spp, 0, out)
                    extra["cpu_s"] = LAST_CPU_S[0]
                    walls.append(wall)
                    cpus.append(LAST_CPU_S[0])
                    e = rmse(out, refs[r.name])
                    runs.append(dict(method=method, renderer=r.name, spp=spp, seed=0, repeat=rep,
                                     wall_s=wall, rmse=e, reference=False, **extra))
                os.remove(out)
                os.remove(out[:-4] + ".json") if os.path.exists(out[:-4] + ".json") else None
                ladder[r.name].append(dict(extra, spp=spp, wall_s=statistics.median(walls),
                                           cpu_s=statistics.median(cpus), rmse=e))
                print("  %-6s %5d spp %8.2f s (CPU %6.2f s)  RMSE %.5f"
                      % (r.name, spp, ladder[r.name][-1]["wall_s"], ladder[r.name][-1]["cpu_s"], e),
                      flush=True)

        # The references against each other, and what they look like.
        rr, cr = refs["relief"], refs["cycles"]
        png = {}
        for name in ("relief", "cycles"):
            exr = os.path.join(work, "ref-%s-%s.exr" % (name, method))
            png[name] = exr[:-4] + ".png"
            subprocess.run(["oiiotool", exr, "--ch", "R,G,B", "--colorconvert", "linear", "sRGB",
                            "-o", png[name]], check=True)
        subprocess.run(["oiiotool", os.path.join(work, "ref-relief-%s.exr" % method), "--ch", "R,G,B",
                        os.path.join(work, "ref-cycles-%s.exr" % method), "--ch", "R,G,B",
                        "--absdiff", "--mulc", "4", "--colorconvert", "linear", "sRGB",
                        "-o", os.path.join(work, "diff-%s.png" % method)], check=True)
        subprocess.run(["oiiotool", png["relief"], png["cycles"],
                        os.path.join(work, "diff-%s.png" % method), "--mosaic", "3x1",
                        "-o", os.path.join(work, "compare-%s.png" % method)], check=True)

        at = max([s for s in a.ladder if s <= a.at_spp] or [a.ladder[0]])
        pick = {n: next(x for x in ladder[n] if x["spp"] == at) for n in ladder}
        target = pick["relief"]["rmse"]
        eq = {}
        for n in ladder:
            spp, extra = needed_spp(ladder[n], target)
            t0, c = time_model(ladder[n])
            u0, uc = time_model([dict(x, wall_s=x["cpu_s"]) for x in ladder[n]])
            eq[n] = {"spp": spp, "wall_s": t0 + c * spp, "cpu_s": u0 + uc * spp,
                     "extrapolated": extra, "time_model": {"startup_s": t0, "per_spp_s": c},
                     "cpu_model": {"startup_s": u0, "per_spp_s": uc}}
        results[method] = {
            "at_spp": at, "target_rmse": target,
            "relief": {"ladder": ladder["relief"], "equal_error": eq["relief"]},
            "cycles": {"ladder": ladder["cycles"], "equal_error": eq["cycles"]},
            "time_ratio_at_spp": pick["relief"]["wall_s"] / pick["cycles"]["wall_s"],
            "equal_error_time_ratio": eq["relief"]["wall_s"] / eq["cycles"]["wall_s"],
            "equal_error_spp_ratio": eq["relief"]["spp"] / eq["cycles"]["spp"],
            "cpu_ratio_at_spp": pick["relief"]["cpu_s"] / pick["cycles"]["cpu_s"],
            "equal_error_cpu_ratio": eq["relief"]["cpu_s"] / eq["cycles"]["cpu_s"],
            "refs_rmse": rmse(rr, cr),
            "refs_mean_relief": mean_rgb(rr),
            "refs_mean_cycles": mean_rgb(cr),
        }

    meta["load_after"] = open("/proc/loadavg").read().split()[:3]
    with open(os.path.join(work, "results.json"), "w") as f:
        json.dump({"meta": meta, "methods": results, "runs": runs}, f, indent=1)
    keys = ["method", "renderer", "spp", "seed", "repeat", "reference", "wall_s", "rmse",
            "cpu_s", "render_s", "in_process_wall_s", "sync_s", "triangles"]
    with open(os.path.join(work, "runs.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in runs:
            w.writerow(r)

    lines = ["relief vs Cycles (%s), %s, %d thread(s), %s, ladder %s, refs %d spp; load %s → %s"
             % (meta["blender"], meta["scene"], a.threads, a.res, ",".join(map(str, a.ladder)),
                a.ref_spp, " ".join(meta["load_before"]), " ".join(meta["load_after"])),
             "ratios are relief / Cycles (< 1: relief faster or needs fewer samples); "
             "* = extrapolated beyond the ladder", ""]
    hdr = ("method", "relief s @N", "cycles s @N", "ratio", "relief RMSE @N", "cycles RMSE @N",
           "eq-err time ratio", "eq-err spp ratio", "N")
    rows = []
    for m in a.methods:
        r = results[m]
        rl = next(x for x in r["relief"]["ladder"] if x["spp"] == r["at_spp"])
        cl = next(x for x in r["cycles"]["ladder"] if x["spp"] == r["at_spp"])
        star = "*" if r["relief"]["equal_error"]["extrapolated"] or r["cycles"]["equal_error"]["extrapolated"] else ""
        rows.append((m, "%.2f" % rl["wall_s"], "%.2f" % cl["wall_s"], "%.2f" % r["time_ratio_at_spp"],
                     "%.4f" % rl["rmse"], "%.4f" % cl["rmse"],
                     "%.2f%s" % (r["equal_error_time_ratio"], star),
                     "%.2f%s" % (r["equal_error_spp_ratio"], star), str(r["at_spp"])))
    lines += table(hdr, rows)
    lines.append("")
    hdr2 = ("method", "RMSE relief ref vs Cycles ref", "relative to mean", "mean RGB relief ref",
            "mean RGB Cycles ref")
    rows2 = []
    for m in a.methods:
        r = results[m]
        rows2.append((m, "%.4f" % r["refs_rmse"], "%.1f%%" % (100 * r["refs_rmse"] / (sum(r["refs_mean_relief"]) / 3)),
                      " ".join("%.4f" % x for x in r["refs_mean_relief"]),
                      " ".join("%.4f" % x for x in r["refs_mean_cycles"])))
    lines += table(hdr2, rows2)
    lines.append("")
    hdr3 = ("method", "relief start-up s", "relief s/spp", "cycles start-up s", "cycles s/spp",
            "target RMSE", "relief spp for it", "cycles spp for it", "CPU-s ratio @N",
            "eq-err CPU-s ratio")
    rows3 = []
    for m in a.methods:
        r = results[m]
        fr, fc = r["relief"]["equal_error"], r["cycles"]["equal_error"]
        rows3.append((m, "%.2f" % fr["time_model"]["startup_s"], "%.3f" % fr["time_model"]["per_spp_s"],
                      "%.2f" % fc["time_model"]["startup_s"], "%.3f" % fc["time_model"]["per_spp_s"],
                      "%.4f" % r["target_rmse"], "%.1f" % fr["spp"], "%.1f" % fc["spp"],
                      "%.2f" % r["cpu_ratio_at_spp"], "%.2f" % r["equal_error_cpu_ratio"]))
    lines += table(hdr3, rows3)
    text = "\n".join(lines)
    print("\n" + text)
    with open(os.path.join(work, "table.txt"), "w") as f:
        f.write(text + "\n")


def table(hdr, rows):
    widths = [max(len(str(x)) for x in col) for col in zip(hdr, *rows)]
    fmt = lambda row: "| " + " | ".join(str(x).ljust(w) for x, w in zip(row, widths)) + " |"
    return [fmt(hdr), "|" + "|".join("-" * (w + 2) for w in widths) + "|"] + [fmt(r) for r in rows]


if __name__ == "__main__":
    main()
