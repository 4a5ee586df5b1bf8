#!/usr/bin/env python3
"""Tables and plots for `mavric eval`: reads DIR/jobs.tsv and DIR/json/<i>.json
(one result line per run, as the commands print with --json) and writes
DIR/tables.md and DIR/{reach,ablation,explore_len,pr}.png; the tables of
control of any point come from tools/point_tables.py.

usage: tools/plot-eval.py DIR"""
import csv
import json
import math
import os
import statistics as st
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import point_tables  # noqa: E402


def load(d):
    rows = []
    with open(os.path.join(d, "jobs.tsv")) as f:
        for r in csv.DictReader(f, delimiter="\t"):
            p = os.path.join(d, "json", r["index"] + ".json")
            try:
                lines = [l for l in open(p) if l.startswith("{")]
                r["res"] = json.loads(lines[-1]) if lines else None
            except (OSError, ValueError):
                r["res"] = None
            rows.append(r)
    return rows


def med(xs):
    xs = [x for x in xs if x is not None and not (isinstance(x, float) and math.isnan(x))]
    return st.median(xs) if xs else float("nan")


def fmt(x, nd=2):
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{nd}f}"


def reach_table(rows, out):
    tools = ["no-tool", "wrench", "pliers", "pencil", "marker"]
    out.append("## 3-D point reaching (paper Table I)\n")
    out.append("Median 3-D error of the true end-effector from the goal at the end (cm) over every goal of every seed, "
               "and early-termination rate (within 5 px of the goal).\n")
    out.append("| method | " + " | ".join(f"{t} error (cm) | {t} ETR" for t in tools) + " | average error | average ETR |")
    out.append("|---" * (2 * len(tools) + 3) + "|")
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for mi, m in enumerate(["oracle", "mavric"]):
        cells, avg_e, avg_t, bars = [], [], [], []
        for t in tools:
            errs, ends = [], []
            for r in rows:
                if r["experiment"] == "reach" and r["label"] == m and r["x"] == t and r["res"]:
                    errs += r["res"]["errors_cm"]
                    ends += r["res"]["ends"]
            e = med(errs)
            etr = sum(x == "converged" for x in ends) / len(ends) if ends else float("nan")
            cells += [fmt(e), fmt(etr)]
            avg_e.append(e)
            avg_t.append(etr)
            bars.append(e)
        name = "Oracle VS" if m == "oracle" else "MAVRIC"
        out.append(f"| {name} | " + " | ".join(cells) + f" | {fmt(st.mean(avg_e))} | {fmt(st.mean(avg_t))} |")
        ax.bar([i + 0.4 * mi for i in range(len(tools))], bars, 0.4, label=name)
    ax.set_xticks([i + 0.2 for i in range(len(tools))])
    ax.set_xticklabels(tools)
    ax.set_ylabel("median error (cm)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(D, "reach.png"), dpi=110)
    out.append("\n![reaching](reach.png)\n")


def recog_table(rows, out):
    out.append("## Self-recognition on every shipped scenario\n")
    out.append("End-effector region hit rate and median end-effector point error (cm) of the MRCP.\n")
    out.append("| scenario | MAVRIC region hit | MAVRIC error (cm) | Max-motion region hit | Max-motion error (cm) |")
    out.append("|---|---|---|---|---|")
    scen = []
    for r in rows:
        if r["experiment"] == "recog" and r["x"] not in scen:
            scen.append(r["x"])
    for s in scen:
        cells = []
        for m in ["mavric", "maxmotion"]:
            rs = [r["res"] for r in rows if r["experiment"] == "recog" and r["x"] == s and r["label"] == m and r["res"]]
            hit = sum(bool(x.get("region_hit")) for x in rs) / len(rs) if rs else float("nan")
            cells += [fmt(hit), fmt(med([x.get("ee_error_cm") for x in rs]))]
        out.append(f"| {s} | " + " | ".join(cells) + " |")
    out.append("")


def ablation(rows, out):
    out.append("## Ablations (paper Fig. 5)\n")
    out.append("Over the tool settings and seeds: region hit rate and median end-effector error (cm).\n")
    out.append("| variant | value | region hit | error (cm) | runs |")
    out.append("|---|---|---|---|---|")
    fig, axs = plt.subplots(1, 3, figsize=(9, 3))
    for ai, lab in enumerate(["stages", "noise_var", "top_k"]):
        xs = []
        for r in rows:
            if r["experiment"] == "ablation" and r["label"] == lab and r["x"] not in xs:
                xs.append(r["x"])
        errs = []
        for x in xs:
            rs = [r["res"] for r in rows if r["experiment"] == "ablation" and r["label"] == lab and r["x"] == x and r["res"]]
            hit = sum(bool(v.get("region_hit")) for v in rs) / len(rs) if rs else float("nan")
            e = med([v.get("ee_error_cm") for v in rs])
            errs.append(e)
            out.append(f"| {lab} | {x} | {fmt(hit)} | {fmt(e)} | {len(rs)} |")
        axs[ai].bar(xs, errs)
        axs[ai].set_title(lab)
        axs[ai].set_ylabel("median error (cm)")
    fig.tight_layout()
    fig.savefig(os.path.join(D, "ablation.png"), dpi=110)
    out.append("\n![ablations](ablation.png)\n")


def explore_len(rows, out):
    out.append("## End-effector error against exploration length (paper Fig. 7a)\n")
    tools = []
    for r in rows:
        if r["experiment"] == "explore_len" and r["label"] not in tools:
            tools.append(r["label"])
    steps = ["10", "20", "30", "50", "100"]
    out.append("| setting | " + " | ".join(f"{s} steps" for s in steps) + " |")
    out.append("|---" * (len(steps) + 1) + "|")
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for t in tools:
        es = []
        for s in steps:
            rs = [r["res"] for r in rows if r["experiment"] == "explore_len" and r["label"] == t and r["x"] == s and r["res"]]
            es.append(med([v.get("ee_error_cm") for v in rs]))
        out.append(f"| {t} | " + " | ".join(fmt(e) for e in es) + " |")
        ax.plot([int(s) for s in steps], es, marker="o", label=t)
    ax.set_xlabel("exploration steps")
    ax.set_ylabel("median end-effector error (cm)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(D, "explore_len.png"), dpi=110)
    out.append("\n![exploration length](explore_len.png)\n")


def pr(rows, out):
    out.append("## Control points: precision-recall (paper Fig. 7d)\n")
    out.append("The threshold delta swept; mean body precision and recall over the runs.\n")
    out.append("| curve | delta (nats) | precision | recall |")
    out.append("|---|---|---|---|")
    fig, ax = plt.subplots(figsize=(4.5, 3.5))
    for lab in ["without outlier removal", "with outlier removal"]:
        xs = []
        for r in rows:
            if r["experiment"] == "pr" and r["label"] == lab and r["x"] not in xs:
                xs.append(r["x"])
        P, R = [], []
        for x in xs:
            rs = [r["res"] for r in rows if r["experiment"] == "pr" and r["label"] == lab and r["x"] == x and r["res"]]
            ps = [v.get("body_precision") for v in rs if v.get("body_precision") is not None]
            rc = [v.get("body_recall") for v in rs if v.get("body_recall") is not None]
            p = st.mean(ps) if ps else float("nan")
            q = st.mean(rc) if rc else float("nan")
            P.append(p)
            R.append(q)
            out.append(f"| {lab} | {x} | {fmt(p)} | {fmt(q)} |")
        ax.plot(R, P, marker="o", label=lab)
    ax.set_xlabel("recall")
    ax.set_ylabel("precision")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.05)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(D, "pr.png"), dpi=110)
    out.append("\n![precision-recall](pr.png)\n")


def any_point(rows, out):
    pts = [r for r in rows if r["experiment"] == "point"]
    changes = [r["res"] for r in rows if r["experiment"] == "tool_change" and r["res"]]
    if not pts and not changes:
        return
    out.append("## Control of any point (docs/results/any-point.md)\n")
    out.append("Reaching with the control points of the last two discovered links, and the tool's tip and direction "
               "(`--pose`) against the tip alone (`--position-only`) on the same goals: median error over every goal "
               "of every seed, median direction error, ETR.\n")
    out += point_tables.POINT_HEADER
    keys = []
    for r in pts:
        if (r["x"], r["label"]) not in keys:
            keys.append((r["x"], r["label"]))
    for scene, point in keys:
        res = [r["res"] for r in pts if r["x"] == scene and r["label"] == point and r["res"]]
        out.append(point_tables.point_row(scene, point, res))
    if changes:
        out.append("\nA tool change, marker to pencil after 170 actions (`scenarios/tool-change.ini`, "
                   "`--between sequence --detect-tool-change`):\n")
        out += point_tables.CHANGE_HEADER + point_tables.change_lines(changes)
    out.append("")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    D = sys.argv[1]
    rows = load(D)
    done = sum(r["res"] is not None for r in rows)
    out = [f"# MAVRIC-C evaluation ({done} of {len(rows)} runs gave a result)\n"]
    for f in (reach_table, recog_table, ablation, explore_len, pr, any_point):
        f(rows, out)
    with open(os.path.join(D, "tables.md"), "w") as f:
        f.write("\n".join(out) + "\n")
