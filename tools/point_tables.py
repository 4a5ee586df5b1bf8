"""Tables of reaching with any point (docs/results/any-point.md), from
the JSON lines `mavric reach` prints: `--point link:N`, `--pose` and
`--pose --position-only` runs give one row per scene and point; tool-change
runs (scenarios/tool-change.ini, `--between sequence --detect-tool-change`)
one row per seed. tools/eval-point.sh and tools/plot-eval.py both print
them through here.

usage (eval-point.sh): point_tables.py DIR "SCENES" "POINTS"
  reads DIR/SCENE-POINT-sS.json (POINT without ':') and DIR/tc-sS.json"""
import glob
import json
import statistics as st
import sys

POINT_HEADER = [
    "| scene | point | median error (cm) | median direction error (deg) | ETR | goals | runs | median goal distance (cm) |",
    "|---|---|---|---|---|---|---|---|",
]
CHANGE_HEADER = [
    "| seed | change at action | noticed after (actions) | why | re-recognitions | goals from the change within 1.5 cm | their median (cm) |",
    "|---|---|---|---|---|---|---|",
]


def point_row(scene, point, results):
    """One table line over every goal of the runs' results (JSON objects)."""
    errs, dirs, dists, early, n = [], [], [], 0, 0
    for j in results:
        dirs += [d for d in j.get("direction_errors_deg", []) if d is not None]
        for e, end, d in zip(j["errors_cm"], j["ends"], j["goal_dist_cm"]):
            n += 1
            early += end == "converged"
            dists.append(d)
            if e is not None:
                errs.append(e)
    med = st.median(errs) if errs else float("nan")
    md = st.median(dists) if dists else float("nan")
    mdir = f"{st.median(dirs):.2f}" if dirs else "-"
    etr = early / n if n else float("nan")
    return f"| {scene} | {point} | {med:.2f} | {mdir} | {etr:.2f} | {n} | {len(results)} | {md:.1f} |"


def change_goal(j):
    """The goal the tool change falls in: the first whose cumulated actions
    (after the 100 of the exploration) pass it."""
    acc, at = 100, j["tool_change_at_step"]
    for k, steps in enumerate(j["steps"]):
        acc += steps
        if acc > at:
            return k
    return len(j["steps"])


def change_lines(results):
    """One line per tool-change run (sorted by seed) and a closing line."""
    out, noticed, one, near, after = [], 0, 0, 0, 0
    for j in sorted(results, key=lambda j: j["seed"]):
        at = j["tool_change_at_step"]
        ev = [e for e in j["rerecognitions_at"] if e["actions"] >= at]
        first = ev[0]["actions"] - at if ev else None
        noticed += first is not None and first <= 10
        one += len(j["rerecognitions_at"]) == 1
        rest = [e for e in j["errors_cm"][change_goal(j):] if e is not None]
        close = sum(e <= 1.5 for e in rest)
        near += close
        after += len(rest)
        med = f"{st.median(rest):.2f}" if rest else "-"
        out.append(f"| {j['seed']} | {at} | {first if first is not None else 'never'} | "
                   f"{ev[0]['why'] if ev else '-'} | {len(j['rerecognitions_at'])} | {close} of {len(rest)} | {med} |")
    runs = len(results)
    out.append(f"| all | | noticed within 10 on {noticed} of {runs} | | exactly one on {one} of {runs} | "
               f"{near} of {after} | |")
    return out


def _last_json(path):
    try:
        return json.loads(open(path).read().strip().splitlines()[-1])
    except (OSError, ValueError, IndexError):
        return None


def main(out, scenes, points):
    lines = list(POINT_HEADER)
    for sc in scenes:
        for p in [q for q in points if q != "tool-change"]:
            files = sorted(glob.glob(f"{out}/{sc}-{p.replace(':', '')}-s*.json"))
            lines.append(point_row(sc, p, [j for j in map(_last_json, files) if j]))
    if "tool-change" in points:
        runs = [j for j in map(_last_json, glob.glob(f"{out}/tc-s*.json")) if j]
        lines += [""] + CHANGE_HEADER + change_lines(runs)
    print("\n".join(lines))


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2].split(), sys.argv[3].split())
