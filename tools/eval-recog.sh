#!/usr/bin/env bash
# Acceptance table for self-recognition: runs `mavric recognize --json` over
# scenarios x seeds (x methods) in parallel and prints, per row, region hits,
# the median and worst ee_error_cm, median body precision/recall and compute.
#
# usage: tools/eval-recog.sh [-b BIN] [-s "1 2 .. 10"] [-j JOBS] [-o DIR] ROW...
#   ROW = "label|scenario.ini|extra flags"   e.g. "no-tool|scenarios/no-tool.ini|--method mavric"
# With no ROW, the acceptance rows (every shipped scenario, MAVRIC and Max-motion
# on handheld and distractor, --control distractor, 30 steps).
set -uo pipefail
cd "$(dirname "$0")/.."
bin=build/mavric seeds="1 2 3 4 5 6 7 8 9 10" jobs=$(nproc) out=
usage() {
    cat <<EOF
usage: tools/eval-recog.sh [-b BIN] [-s SEEDS] [-j JOBS] [-o DIR] [ROW...]
  ROW = "label|scenario.ini|extra flags", e.g. "no-tool|scenarios/no-tool.ini|--method mavric";
  with no ROW, the acceptance rows (every shipped scenario, MAVRIC and Max-motion on
  handheld and distractor, --control distractor, 30 steps).
Self-recognition over rows x seeds: region hits, median and worst ee_error_cm, median
body precision and recall, compute.
  -b BIN    the mavric binary (default build/mavric)
  -s SEEDS  the seeds (default "1 2 3 4 5 6 7 8 9 10", the tuning seeds; 11-20 reporting)
  -j JOBS   runs in parallel (default: the processors online)
  -o DIR    where the runs go (default: a new directory from mktemp, named on stderr)
  -h        show this help and exit
EOF
}
while getopts "hb:s:j:o:" opt; do
    case $opt in
        b) bin=$OPTARG ;; s) seeds=$OPTARG ;; j) jobs=$OPTARG ;; o) out=$OPTARG ;;
        h) usage; exit 0 ;;
        *) usage >&2; exit 2 ;;
    esac
done
shift $((OPTIND - 1))
rows=("$@")
if [[ ${#rows[@]} -eq 0 ]]; then
    for s in no-tool pencil marker wrench pliers amputated handheld; do
        rows+=("$s|scenarios/$s.ini|")
    done
    rows+=("distractor|scenarios/distractor.ini|"
           "distractor --control distractor|scenarios/distractor.ini|--control distractor"
           "handheld maxmotion|scenarios/handheld.ini|--method maxmotion"
           "distractor maxmotion|scenarios/distractor.ini|--method maxmotion"
           "distractor maxmotion --control distractor|scenarios/distractor.ini|--method maxmotion --control distractor"
           "no-tool 30 steps|scenarios/no-tool.ini|--steps 30"
           "marker 30 steps|scenarios/marker.ini|--steps 30")
fi
[[ -x $bin ]] || { echo "eval-recog: $bin not built" >&2; exit 2; }
[[ -n $out ]] || { out=$(mktemp -d -t eval-recog.XXXXXX) && echo "eval-recog: the runs go to $out" >&2; }
mkdir -p "$out"
jobs_file=$out/jobs.txt
: >"$jobs_file"
for i in "${!rows[@]}"; do
    IFS='|' read -r label ini flags <<<"${rows[$i]}"
    for seed in $seeds; do
        echo "$i|$seed|$ini|$flags" >>"$jobs_file"
    done
done
run_one() {
    IFS='|' read -r i seed ini flags <<<"$1"
    dir=$2/r$i-s$seed
    # shellcheck disable=SC2086
    "$3" recognize --scenario "$ini" --seed "$seed" $flags --out "$dir" --no-log --no-pictures --json \
        2>"$dir.err" | tail -n 1 >"$dir.json"
}
export -f run_one
xargs -P "$jobs" -I{} bash -c 'run_one "$1" "$2" "$3"' _ {} "$out" "$bin" <"$jobs_file"
labels=$(printf '%s\n' "${rows[@]}" | cut -d'|' -f1)
python3 - "$out" "$seeds" <<PY
import json, sys, statistics as st
out, seeds = sys.argv[1], sys.argv[2].split()
labels = """$labels""".splitlines()
def med(v): return st.median(v) if v else float('nan')
print("| row | region_hit | median ee_error_cm | max ee_error_cm | median body precision | median body recall | median compute_ms |")
print("|---|---|---|---|---|---|---|")
for i, label in enumerate(labels):
    hit = n = 0; err = []; prec = []; rec = []; ms = []
    for s in seeds:
        try:
            j = json.loads(open(f"{out}/r{i}-s{s}.json").read())
        except Exception:
            continue
        n += 1
        hit += bool(j.get("region_hit"))
        if j.get("ee_error_cm") is not None: err.append(j["ee_error_cm"])
        if j.get("body_precision") is not None: prec.append(j["body_precision"])
        if j.get("body_recall") is not None: rec.append(j["body_recall"])
        ms.append(j.get("compute_ms", 0))
    print(f"| {label} | {hit}/{n} | {med(err):.2f} | {max(err) if err else float('nan'):.2f} | {med(prec):.2f} | {med(rec):.2f} | {med(ms):.0f} |")
PY
