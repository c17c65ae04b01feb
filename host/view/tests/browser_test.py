#!/usr/bin/python3
"""`clothmpc view` in a real browser (docs/viewer.md "Tests"): Debian's chromium, headless, with
software WebGL (SwiftShader). A run of the default scheme with every mesh logged is turned into
a page; the page's self-check (--dump-dom) must show no script error, the expected scene and
frame counts and the slider's steps; two screenshots at two times with only the lower-corner
markers shown must have the markers where the run's log.csv puts the corners, projected with
this script's own pinhole model of the view's camera (eye, target and field of view set in the
URL). Bad input is one line, exit 2, nothing written. Needs chromium (tools/setup installs it):
without it the test fails, it does not skip."""
import argparse
import csv
import json
import math
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import matplotlib.image

FAILURES = []
PASSED = [0]


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if ok:
        PASSED[0] += 1
    else:
        FAILURES.append(what)


def chromium():
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name) or (os.path.exists("/usr/bin/" + name) and "/usr/bin/" + name)
        if path:
            return path
    sys.exit("FAIL: no chromium on PATH or in /usr/bin; tools/setup installs Debian's chromium")


def browse(page, query, size, out_png=None):
    """Runs headless chromium on page?query; returns the DOM text (or writes the screenshot)."""
    args = [chromium(), "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
            "--hide-scrollbars", "--disable-gpu-sandbox", "--no-first-run", "--window-size=%d,%d" % size,
            "--user-data-dir=" + os.path.join(os.path.dirname(page), "chromium-profile")]
    args += ["--screenshot=" + out_png] if out_png else ["--dump-dom"]
    r = subprocess.run(args + ["file://" + page + "?" + query], capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        sys.exit("FAIL: chromium exited %d: %s" % (r.returncode, r.stderr[-2000:]))
    return r.stdout


def self_check(dom):
    m = re.search(r'<pre id="clothmpc-selfcheck">(.*?)</pre>', dom, re.S)
    if not m:
        sys.exit("FAIL: the page wrote no self-check (its script did not run to the end)")
    return json.loads(m.group(1).replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&"))


def project(p, eye, target, fov_deg, w, h):
    """Pixel (column, row) of world point p in a perspective view from eye at target, z up."""
    f = target - eye
    f /= np.linalg.norm(f)
    right = np.cross(f, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, f)
    d = p - eye
    x, y, z = d @ right, d @ up, d @ f
    focal = (h / 2) / math.tan(math.radians(fov_deg) / 2)
    return np.array([w / 2 + focal * x / z, h / 2 - focal * y / z])


def marker(png, rgb):
    """Centroid (column, row) and pixel count of the pixels of exactly colour rgb (0..1)."""
    img = matplotlib.image.imread(png)[:, :, :3]
    mask = np.all(np.abs(img - np.array(rgb)) < 0.08, axis=2)
    rows, cols = np.nonzero(mask)
    if len(rows) == 0:
        return None, 0
    return np.array([cols.mean() + 0.5, rows.mean() + 0.5]), len(rows)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--clothmpc", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    work = os.path.abspath(a.work)
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    run = os.path.join(work, "run")
    r = subprocess.run([a.clothmpc, "run", "configs/default.json", "--set", "/output/mesh_every_steps=1", "--out", run,
                        "--quiet"], cwd=a.source, capture_output=True, text=True)
    check(r.returncode == 0, "the default run with every mesh logged: " + r.stderr.strip()[-300:])
    page = os.path.join(work, "view.html")
    r = subprocess.run([a.clothmpc, "view", run, "--out", page], capture_output=True, text=True)
    check(r.returncode == 0 and os.path.exists(page), "clothmpc view wrote the page: " + r.stdout.strip() + r.stderr.strip())
    size_mb = os.path.getsize(page) / 1e6
    print("page size %.2f MB (25 s at n 10, every step)" % size_mb)
    check(size_mb < 20, "the page of a 25 s run at n 10 at every step is under 20 MB (%.2f MB)" % size_mb)

    with open(os.path.join(run, "log.csv")) as f:
        rows = list(csv.DictReader(f))
    with open(os.path.join(run, "kpis.json")) as f:
        kpis = json.load(f)
    ts = float(rows[1]["t_s"]) - float(rows[0]["t_s"])

    # The self-check at t = 10 s after three slider steps.
    i0 = 499
    sc = self_check(browse(page, "t=%s&steps=3" % rows[i0]["t_s"], (1000, 700)))
    check(sc["errors"] == [], "no script error: %s" % sc["errors"])
    check(sc["webgl"], "WebGL is there")
    check(sc["frames"] == len(rows), "one frame per log row (%d, log %d)" % (sc["frames"], len(rows)))
    expected = {"som_surface", "vision_nodes", "estimate_nodes", "reference_left", "trails_right", "corner_left",
                "corner_right", "tcp_frame", "rigid_piece", "frustum"}
    check(expected <= set(sc["objects"]), "the scene has every layer: missing %s" % (expected - set(sc["objects"])))
    check(sc["mesh_frames"]["som"] == len(rows) and sc["mesh_frames"]["estimate"] == len(rows),
          "SOM and estimate meshes at every step (%s)" % sc["mesh_frames"])
    delivered = sum(kpis[k] for k in ("feedback_accepted", "feedback_far", "feedback_late", "feedback_invalid", "feedback_passed"))
    check(sc["mesh_frames"]["vision"] == delivered,
          "one vision mesh per sample the observer got (%d, kpis.json %d)" % (sc["mesh_frames"]["vision"], delivered))
    want = [float(rows[i0 + k]["t_s"]) for k in (1, 2, 3)]
    check(all(abs(x - y) < 1e-9 for x, y in zip(sc["slider"], want)) and len(sc["slider"]) == 3,
          "the slider steps one row at a time: %s vs %s" % (sc["slider"], want))
    check(abs(sc["t"] - want[-1]) < 1e-9 and sc["layers"]["som"]["frame"] == i0 + 3, "the SOM shows the stepped frame")

    # The frame-cost probe works (its speed is a measurement, docs/viewer.md "Speed", not a test).
    bench = self_check(browse(page, "bench_frames=20", (1000, 700))).get("bench")
    check(bench is not None and bench["frames"] == 20 and bench["ms_per_frame"] > 0,
          "?bench_frames=20 times 20 played frames: %s" % bench)

    # Screenshots at two times: the markers where log.csv's lower corners project.
    w, h = 800, 600
    times = (150, 900)
    corners = {i: {s: np.array([float(rows[i]["y_%s%s_m" % (ax, s)]) for ax in "xyz"]) for s in "LR"} for i in times}
    # One camera for both times, so that the markers move in the image as the cloth moves.
    target = sum(corners[i]["L"] + corners[i]["R"] for i in times) / 4
    eye = target + np.array([0.35, -1.1, 0.25])
    cam = ",".join("%.9g" % v for v in list(eye) + list(target) + [35.0])
    seen = []
    for i in times:
        y = corners[i]
        png = os.path.join(work, "corners_%d.png" % i)
        browse(page, "t=%s&ui=0&layers=corners&cam=%s" % (rows[i]["t_s"], cam), (w, h), png)
        img_h, img_w = matplotlib.image.imread(png).shape[:2]
        check((img_w, img_h) == (w, h), "screenshot %dx%d" % (img_w, img_h))
        for side, rgb in (("L", (1, 0, 1)), ("R", (0, 1, 1))):
            want_px = project(y[side], eye, target, 35.0, w, h)
            got, count = marker(png, rgb)
            # The sphere (1.2 cm at 1.2 m) covers ~200 px; its centroid is its centre's image
            # within a fraction of a pixel; 1.5 px allows for the rasteriser's edge rule.
            ok = got is not None and np.linalg.norm(got - want_px) < 1.5
            check(ok, "t %s s, %s corner at pixel %s, projected %s (%d px)" % (rows[i]["t_s"], side, got, want_px, count))
            seen.append(got)
    check(len(seen) == 4 and seen[0] is not None and seen[2] is not None and np.linalg.norm(seen[0] - seen[2]) > 20,
          "the left corner moved in the image between the two times (%s -> %s)" % (seen[0], seen[2]))

    # A screenshot with every layer: the cloth is drawn (non-white pixels) and the README figure.
    full = os.path.join(work, "view.png")
    browse(page, "t=%s" % rows[i0]["t_s"], (1000, 620), full)
    img = matplotlib.image.imread(full)[:, :, :3]
    check(np.mean(np.any(img < 0.9, axis=2)) > 0.05, "the full view draws something")

    # A recording with the model's replay beside it, and a diagnosis of it (its heat maps written
    # here: the page's input, not diagnose's numbers, is what is tested).
    rec = os.path.join(work, "rec")
    r = subprocess.run([a.clothmpc, "synth", "configs/diagnose/fem5.json", "--out", rec, "--duration-s", "2"],
                       cwd=a.source, capture_output=True, text=True)
    check(r.returncode == 0, "synth made a recording: " + r.stderr.strip()[-300:])
    rec_page = os.path.join(work, "rec.html")
    r = subprocess.run([a.clothmpc, "view", rec, "--config", "configs/diagnose/fem5.json", "--out", rec_page],
                       cwd=a.source, capture_output=True, text=True)
    check(r.returncode == 0 and os.path.exists(rec_page), "view of a recording: " + r.stderr.strip()[-300:])
    sc = self_check(browse(rec_page, "", (800, 600)))
    check(sc["errors"] == [] and sc["kind"] == "recording", "recording page: kind %s, errors %s" % (sc["kind"], sc["errors"]))
    check(sc["mesh_frames"].get("measured", 0) == sc["frames"] and sc["mesh_frames"].get("model", 0) == sc["frames"],
          "the measured mesh and the model's replay at every frame (%s, %d frames)" % (sc["mesh_frames"], sc["frames"]))
    diag = os.path.join(work, "diag")
    os.makedirs(diag)
    with open(os.path.join(diag, "diagnosis.json"), "w") as f:
        json.dump({"format": "clothmpc-diagnosis/1", "verdict": "effect/drag", "recordings": [{"recording": "rec"}]}, f)
    for k, scale in ((1, 0.01), (2, 0.002)):
        with open(os.path.join(diag, "round%d_heatmap.csv" % k), "w") as f:
            f.write("t_s," + ",".join("node%d_m" % i for i in range(25)) + "\n")
            for j in range(5):
                f.write("%g," % (0.2 * j) + ",".join("%g" % (scale * (i + 1)) for i in range(25)) + "\n")
    diag_page = os.path.join(work, "diag.html")
    r = subprocess.run([a.clothmpc, "view", diag, "--out", diag_page], capture_output=True, text=True)
    check(r.returncode == 0 and os.path.exists(diag_page), "view of a diagnosis: " + r.stderr.strip()[-300:])
    sc = self_check(browse(diag_page, "", (800, 600)))
    check(sc["errors"] == [] and sc["kind"] == "diagnosis", "diagnosis page: kind %s, errors %s" % (sc["kind"], sc["errors"]))
    check(sc["mesh_frames"].get("residual_mesh", 0) == 5, "the residual drawn on the recording's mesh at the heat map's 5 times (%s)"
          % sc["mesh_frames"])
    check({"residual_before", "residual_after"} <= set(sc["layers"]), "before and after residual layers: %s" % sorted(sc["layers"]))

    # Bad input: one line, exit 2, nothing written.
    empty = os.path.join(work, "empty")
    os.makedirs(empty)
    bad = os.path.join(work, "bad.html")
    r = subprocess.run([a.clothmpc, "view", empty, "--out", bad], capture_output=True, text=True)
    check(r.returncode == 2 and not os.path.exists(bad) and len(r.stderr.strip().splitlines()) == 1
          and "is neither a run folder" in r.stderr, "bad input: exit %d, %r" % (r.returncode, r.stderr))
    print("browser: %d passed, %d failed" % (PASSED[0], len(FAILURES)))
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
