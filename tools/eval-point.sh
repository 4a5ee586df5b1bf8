#!/usr/bin/env bash
# Reaching with the control points of discovered links (README "Control of
# any point"): `mavric reach --point P --json` on the given scenes x points x
# seeds, in parallel; prints per scene and point the median error over all
# goals and the ETR over all goals. Tuning seeds 1-10, reporting seeds 11-20.
# The point "pose" runs `reach --pose` (tip and direction) and
# "position-only" `reach --pose --position-only` (the tip alone, same goals);
# their rows add the median direction error over all goals. The point
# "tool-change" runs scenarios/tool-change.ini (the scene is ignored: give
# -t with one scene) with `reach --between sequence --detect-tool-change`
# and prints its own table: the change noticed within 10 actions, runs with
# exactly one re-recognition, goals from the change on within 1.5 cm.
#
# usage: tools/eval-point.sh [-b BIN] [-s "1 .. 10"] [-j JOBS] [-o DIR] [-p "link:-1 link:-2"] [-t "no-tool pencil marker"]
set -uo pipefail
cd "$(dirname "$0")/.."
bin=build/mavric seeds="1 2 3 4 5 6 7 8 9 10" jobs=2 out=$(mktemp -d) points="link:-1 link:-2" scenes="no-tool pencil marker"
while getopts "b:s:j:o:p:t:" opt; do
    case $opt in
        b) bin=$OPTARG ;; s) seeds=$OPTARG ;; j) jobs=$OPTARG ;; o) out=$OPTARG ;; p) points=$OPTARG ;;
        t) scenes=$OPTARG ;;
        *) echo "usage: $0 [-b BIN] [-s SEEDS] [-j JOBS] [-o DIR] [-p POINTS] [-t SCENES]" >&2; exit 2 ;;
    esac
done
[[ -x $bin ]] || { echo "eval-point: $bin not built" >&2; exit 2; }
mkdir -p "$out"
: >"$out/jobs.txt"
for sc in $scenes; do
    for p in $points; do
        for s in $seeds; do echo "$sc $p $s" >>"$out/jobs.txt"; done
    done
done
run_one() {
    local sc=$1 p=$2 s=$3 tag=${2//:/} what
    case $p in
        pose) what="--pose" ;; position-only) what="--pose --position-only" ;;
        tool-change) nice -n 10 "$bin" reach --scenario scenarios/tool-change.ini --between sequence \
            --detect-tool-change --seed "$s" --json --quiet --no-log --out "$out/run-tc-s$s" 2>"$out/tc-s$s.err" |
            tail -1 >"$out/tc-s$s.json"
            return ;;
        *) what="--point $p" ;;
    esac
    # shellcheck disable=SC2086
    nice -n 10 "$bin" reach --scenario "scenarios/$sc.ini" $what --seed "$s" --json --quiet \
        --no-log --out "$out/run-$sc-$tag-s$s" 2>"$out/$sc-$tag-s$s.err" | tail -1 >"$out/$sc-$tag-s$s.json"
}
export -f run_one
export bin out
xargs -P "$jobs" -L 1 bash -c 'run_one "$@"' _ <"$out/jobs.txt"
echo "eval-point: runs in $out" >&2
/usr/bin/python3 - "$out" "$scenes" "$points" <<'PY'
import json, sys, glob, statistics as st
out, scenes, points = sys.argv[1], sys.argv[2].split(), sys.argv[3].split()
print("| scene | point | median error (cm) | median direction error (deg) | ETR | goals | runs | median goal distance (cm) |")
print("|---|---|---|---|---|---|---|---|")
for sc in scenes:
    for p in [q for q in points if q != "tool-change"]:
        errs, dirs, dists, early, n, runs = [], [], [], 0, 0, 0
        for f in sorted(glob.glob(f"{out}/{sc}-{p.replace(':', '')}-s*.json")):
            try:
                j = json.loads(open(f).read())
            except Exception:
                continue
            runs += 1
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
        print(f"| {sc} | {p} | {med:.2f} | {mdir} | {early / n if n else float('nan'):.2f} | {n} | {runs} | {md:.1f} |")
if "tool-change" in points:
    print()
    print("| seed | change at action | noticed after (actions) | why | re-recognitions | goals from the change within 1.5 cm | their median (cm) |")
    print("|---|---|---|---|---|---|---|")
    noticed = one = runs = near = after = 0
    for f in sorted(glob.glob(f"{out}/tc-s*.json"), key=lambda f: int(f.split("-s")[-1][:-5])):
        try:
            j = json.loads(open(f).read().strip().splitlines()[-1])
        except Exception:
            continue
        runs += 1
        at = j["tool_change_at_step"]
        ev = [e for e in j["rerecognitions_at"] if e["actions"] >= at]
        first = ev[0]["actions"] - at if ev else None
        noticed += first is not None and first <= 10
        one += len(j["rerecognitions_at"]) == 1
        # the goal the change falls in: the first whose cumulated actions pass it (100 exploration actions first)
        acc, k0 = 100, len(j["steps"])
        for k, st_ in enumerate(j["steps"]):
            acc += st_
            if acc > at:
                k0 = k
                break
        rest = [e for e in j["errors_cm"][k0:] if e is not None]
        near += sum(e <= 1.5 for e in rest)
        after += len(rest)
        med = f"{st.median(rest):.2f}" if rest else "-"
        print(f"| {j['seed']} | {at} | {first if first is not None else 'never'} | {ev[0]['why'] if ev else '-'} | {len(j['rerecognitions_at'])} | {sum(e <= 1.5 for e in rest)} of {len(rest)} | {med} |")
    print(f"| all | | noticed within 10 on {noticed} of {runs} | | exactly one on {one} of {runs} | {near} of {after} | |")
PY
