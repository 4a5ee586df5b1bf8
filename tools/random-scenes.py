#!/usr/bin/env python3
"""Randomised self-recognition scenes (issue 13), drawn from the distribution
scenarios/README.md documents ("Random scenes"), run through
`mavric recognize`.

For each seed S in [FIRST, FIRST+N) it draws one scene from Random(S) (draws
where the true end-effector is out of view or hidden at frame 0 are redrawn
from the same stream, and counted), writes DIR/ini/S.ini, runs
`mavric recognize --json` on it once per --tip value, and writes one CSV row
per scene and tip (DIR/results.csv: the drawn parameters and the results)
and a summary JSON line per tip on stdout. Progress goes to stderr.

usage: tools/run-py random-scenes.py --first S --n N --out DIR
           [--tips 1,0] [--bin build/mavric] [--extra "ARGS"]
Tuning seeds are 1-100; reporting seeds 1001-1200 (docs/results/random-scenes.md: protocol)."""
import argparse
import csv
import json
import math
import os
import random
import shlex
import statistics as st
import subprocess
import sys
import time

import matplotlib.image as mpimg

SIZES = [(320, 240), (424, 240), (640, 480), (848, 480), (1280, 720)]
MORPHS = [("none", 0), ("pencil", 0), ("marker", 0), ("wrench", 0), ("pliers", 0), ("none", 1), ("none", 2)]
# Between the arm's base and its end-effector at the start pose (0.31, 0, 0.16).
CENTRE = (0.25, 0.0, 0.15)
# SIM_LABEL_ARM0 + part for arm 0 (src/sim_ode/sim.h).
LABEL_ARM0 = 32
PART_FOREARM, PART_WRIST, PART_HAND, PART_FL, PART_FR, PART_TOOL = 3, 4, 5, 6, 7, 8
VISIBLE_PX = 4   # the true end-effector region must show within this of its projection


def unit(v):
    n = math.sqrt(sum(x * x for x in v))
    return [x / n for x in v]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def draw(rng):
    """One scene's parameters from the documented distribution."""
    d = {}
    az = rng.uniform(0.0, 360.0)
    el = rng.uniform(10.0, 80.0)
    dist = rng.uniform(0.45, 1.5)
    target = [c + rng.uniform(-0.10, 0.10) for c in CENTRE]
    ea, ee_ = math.radians(az), math.radians(el)
    eye = [CENTRE[0] + dist * math.cos(ee_) * math.cos(ea),
           CENTRE[1] + dist * math.cos(ee_) * math.sin(ea),
           CENTRE[2] + dist * math.sin(ee_)]
    roll = rng.uniform(-15.0, 15.0)
    # up: world z made perpendicular to the view direction, turned by roll about it
    f = unit([t - e for t, e in zip(target, eye)])
    right = unit(cross(f, [0.0, 0.0, 1.0]))
    up0 = cross(right, f)
    r = math.radians(roll)
    up = [math.cos(r) * u + math.sin(r) * x for u, x in zip(up0, right)]
    w, h = SIZES[rng.randrange(len(SIZES))]
    hfov = rng.uniform(50.0, 90.0)
    fx = (w / 2.0) / math.tan(math.radians(hfov) / 2.0)
    tool, amp = MORPHS[rng.randrange(len(MORPHS))]
    # light: uniform over the whole sphere of directions
    z = rng.uniform(-1.0, 1.0)
    phi = rng.uniform(0.0, 2.0 * math.pi)
    s = math.sqrt(1.0 - z * z)
    light = [s * math.cos(phi), s * math.sin(phi), z]
    d.update(azimuth_deg=az, elevation_deg=el, distance_m=dist, roll_deg=roll,
             target=target, eye=eye, up=up, width=w, height=h, hfov_deg=hfov, fx=fx,
             tool=tool, amputate=amp, light=light, ambient=rng.uniform(0.1, 0.5),
             pixel_noise=rng.uniform(1.0, 5.0), depth_noise_mm=rng.uniform(0.5, 4.0),
             act_noise=rng.uniform(0.05, 0.25), shake_rot_deg=rng.uniform(0.0, 0.5),
             shake_trans_mm=rng.uniform(0.0, 3.0), distractor=int(rng.random() < 1.0 / 3.0),
             distractor_tool=MORPHS[rng.randrange(5)][0], clutter=rng.randint(0, 16),
             steps=rng.randint(30, 150))
    return d


def vec(v):
    return ", ".join("%.6f" % x for x in v)


def write_ini(path, seed, d):
    with open(path, "w") as f:
        f.write("; random scene %d (tools/random-scenes.py)\n" % seed)
        f.write("[scene]\nseed = %d\nclutter = %d\nlight_dir = %s\nambient = %.4f\n"
                % (seed, d["clutter"], vec(d["light"]), d["ambient"]))
        f.write("[camera]\nwidth = %d\nheight = %d\nfx = %.4f\nfy = %.4f\ncx = %.1f\ncy = %.1f\n"
                % (d["width"], d["height"], d["fx"], d["fx"], d["width"] / 2.0, d["height"] / 2.0))
        f.write("eye = %s\ntarget = %s\nup = %s\n" % (vec(d["eye"]), vec(d["target"]), vec(d["up"])))
        f.write("shake_rot_deg = %.4f\nshake_trans_mm = %.4f\npixel_noise = %.4f\ndepth_noise_mm = %.4f\n"
                % (d["shake_rot_deg"], d["shake_trans_mm"], d["pixel_noise"], d["depth_noise_mm"]))
        f.write("[robot]\ntool = %s\namputate = %d\nact_noise = %.4f\n" % (d["tool"], d["amputate"], d["act_noise"]))
        if d["distractor"]:
            f.write("[distractor]\nenabled = 1\ntool = %s\nseed = %d\n" % (d["distractor_tool"], seed + 100000))
        f.write("[explore]\nsteps = %d\n" % d["steps"])


def ee_parts(d):
    if d["amputate"] == 1:
        return {PART_WRIST}
    if d["amputate"] == 2:
        return {PART_FOREARM}
    if d["tool"] != "none":
        return {PART_TOOL}
    return {PART_HAND, PART_FL, PART_FR}


def visible(binary, ini, tmp, d):
    """Frame 0 from the simulator: is the true end-effector in view and not hidden?"""
    r = subprocess.run([binary, "render", "--scenario", ini, "--steps", "0", "--labels", "--no-log",
                        "--out", tmp], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    if r.returncode != 0:
        return False
    with open(os.path.join(tmp, "groundtruth.csv")) as f:
        g = list(csv.DictReader(f))[0]
    u, v, z = float(g["u_px"]), float(g["v_px"]), float(g["depth_m"])
    w, h = d["width"], d["height"]
    if not (VISIBLE_PX <= u < w - VISIBLE_PX and VISIBLE_PX <= v < h - VISIBLE_PX) or z <= 0.1:
        return False
    lab = mpimg.imread(os.path.join(tmp, "label_0000.png"))
    parts = ee_parts(d)
    for y in range(int(v) - VISIBLE_PX, int(v) + VISIBLE_PX + 1):
        for x in range(int(u) - VISIBLE_PX, int(u) + VISIBLE_PX + 1):
            if (x - u) ** 2 + (y - v) ** 2 > VISIBLE_PX ** 2:
                continue
            l = int(round(float(lab[y, x]) * 255.0))
            if LABEL_ARM0 <= l < LABEL_ARM0 + 16 and (l - LABEL_ARM0) in parts:
                return True
    return False


def pct(xs, p):
    xs = sorted(xs)
    if not xs:
        return float("nan")
    k = (len(xs) - 1) * p
    lo = int(math.floor(k))
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (k - lo)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--first", type=int, required=True)
    ap.add_argument("--n", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--tips", default="1,0")
    ap.add_argument("--bin", default="build/mavric")
    ap.add_argument("--extra", default="")
    a = ap.parse_args()
    tips = [int(t) for t in a.tips.split(",")]
    os.makedirs(os.path.join(a.out, "ini"), exist_ok=True)
    os.makedirs(os.path.join(a.out, "json"), exist_ok=True)
    tmp = os.path.join(a.out, "tmp")
    keys = ["seed", "redraws", "width", "height", "hfov_deg", "azimuth_deg", "elevation_deg", "distance_m",
            "roll_deg", "tool", "amputate", "ambient", "pixel_noise", "depth_noise_mm", "act_noise",
            "shake_rot_deg", "shake_trans_mm", "distractor", "clutter", "steps", "tip", "ok", "ee_error_cm",
            "ee_error_px", "region_hit", "mrcp_source", "compute_ms"]
    rows = []
    redraw_total = 0
    csvf = open(os.path.join(a.out, "results.csv"), "w", newline="")
    wr = csv.DictWriter(csvf, fieldnames=keys)
    wr.writeheader()
    t0 = time.time()
    for i, seed in enumerate(range(a.first, a.first + a.n)):
        rng = random.Random(seed)
        ini = os.path.join(a.out, "ini", "%d.ini" % seed)
        redraws = 0
        while True:
            d = draw(rng)
            write_ini(ini, seed, d)
            if visible(a.bin, ini, tmp, d):
                break
            redraws += 1
        redraw_total += redraws
        for tip in tips:
            cmd = [a.bin, "recognize", "--scenario", ini, "--json", "--no-log", "--no-pictures",
                   "--out", tmp, "--tip", str(tip)] + shlex.split(a.extra)
            r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
            lines = [l for l in r.stdout.splitlines() if l.startswith("{")]
            res = json.loads(lines[-1]) if lines else {}
            with open(os.path.join(a.out, "json", "%d_tip%d.json" % (seed, tip)), "w") as jf:
                jf.write((lines[-1] if lines else "{}") + "\n")
            row = {k: d.get(k, "") for k in keys}
            row.update(seed=seed, redraws=redraws, tip=tip, ok=int(r.returncode == 0 and bool(res.get("ok"))),
                       ee_error_cm=res.get("ee_error_cm", ""), ee_error_px=res.get("ee_error_px", ""),
                       region_hit=int(bool(res.get("region_hit"))), mrcp_source=res.get("mrcp_source", ""),
                       compute_ms=res.get("compute_ms", ""))
            rows.append(row)
            wr.writerow({k: ("%.4f" % v if isinstance(v, float) else v) for k, v in row.items()})
            csvf.flush()
            sys.stderr.write("random %d/%d seed %d %dx%d %s/%d tip %d: %s cm%s\n" % (
                i + 1, a.n, seed, d["width"], d["height"], d["tool"], d["amputate"], tip,
                ("%.2f" % res["ee_error_cm"]) if "ee_error_cm" in res else "failed",
                "" if not res.get("mrcp_source") else " (" + res["mrcp_source"] + ")"))
    csvf.close()
    for tip in tips:
        rs = [r for r in rows if r["tip"] == tip]
        errs = [r["ee_error_cm"] if r["ok"] else float("inf") for r in rs]
        fin = [e for e in errs if e != float("inf")]
        comp = [r["compute_ms"] for r in rs if r["ok"]]
        print(json.dumps({"first_seed": a.first, "scenes": len(rs), "tip": tip, "redraws": redraw_total,
                          "failed": len(errs) - len(fin),
                          "region_hit_rate": round(sum(r["region_hit"] for r in rs) / max(1, len(rs)), 4),
                          "median_cm": round(pct(errs, 0.5), 3), "p90_cm": round(pct(errs, 0.9), 3),
                          "max_cm": round(max(errs), 3) if errs else None,
                          "within_1cm": sum(e <= 1.0 for e in errs), "over_5cm": sum(e > 5.0 for e in errs),
                          "compute_ms_median": round(st.median(comp), 1) if comp else None,
                          "wall_s": round(time.time() - t0, 1)}))


if __name__ == "__main__":
    main()
