#!/usr/bin/env bash
# Reaching with the control points of discovered links (README "Control of
# any point"): `mavric reach --point P --json` on the given scenes x points x
# seeds, in parallel; prints per scene and point the median error over all
# goals and the ETR over all goals. Tuning seeds 1-10, reporting seeds 11-20.
# The point "pose" runs `reach --pose` (tip and direction) and
# "position-only" `reach --pose --position-only` (the tip alone, same goals);
# their rows add the median direction error over all goals.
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
        pose) what="--pose" ;; position-only) what="--pose --position-only" ;; *) what="--point $p" ;;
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
    for p in points:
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
PY
