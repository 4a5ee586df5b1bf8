#!/usr/bin/env bash
# Acceptance figures for drawing: `mavric follow --shape C` on the default
# scene and `mavric imitate` (default -> imitate-target) over seeds, in
# parallel; prints per task the median, smallest and largest rms_px of the
# true end-effector from the commanded path, and the median rms of the MRCP
# itself (rms_mrcp_px).
#
# -d DIR takes the scenes from DIR (scenarios/real for the real cell).
#
# usage: tools/eval-draw.sh [-b BIN] [-s "1 .. 10"] [-j JOBS] [-o DIR] [-d SCENARIO_DIR]
set -uo pipefail
cd "$(dirname "$0")/.."
bin=build/mavric seeds="1 2 3 4 5 6 7 8 9 10" jobs=$(nproc) out= dir=scenarios
usage() {
    cat <<EOF
usage: tools/eval-draw.sh [-b BIN] [-s SEEDS] [-j JOBS] [-o DIR] [-d SCENARIO_DIR]
C following (default scene) and imitation (default -> imitate-target) over seeds:
the median, smallest and largest rms_px of the true end-effector, and the MRCP's own.
  -b BIN    the mavric binary (default build/mavric)
  -s SEEDS  the seeds, e.g. "11 12 13" (default "1 2 3 4 5 6 7 8 9 10", the tuning seeds)
  -j JOBS   runs in parallel (default: the processors online)
  -o DIR    where the runs go (default: a new directory from mktemp, named on stderr)
  -d DIR    the scenes' folder (default scenarios; scenarios/real for the real cell)
  -h        show this help and exit
EOF
}
while getopts "hb:s:j:o:d:" opt; do
    case $opt in
        b) bin=$OPTARG ;; s) seeds=$OPTARG ;; j) jobs=$OPTARG ;; o) out=$OPTARG ;; d) dir=$OPTARG ;;
        h) usage; exit 0 ;;
        *) usage >&2; exit 2 ;;
    esac
done
[[ -x $bin ]] || { echo "eval-draw: $bin not built" >&2; exit 2; }
[[ -n $out ]] || { out=$(mktemp -d -t eval-draw.XXXXXX) && echo "eval-draw: the runs go to $out" >&2; }
mkdir -p "$out"
: >"$out/jobs.txt"
for s in $seeds; do
    echo "follow $s" >>"$out/jobs.txt"
    echo "imitate $s" >>"$out/jobs.txt"
done
run_one() {
    local task=$1 s=$2
    [[ -s $out/$task-s$s.json ]] && return 0 # done by an earlier, cut-short call
    if [[ $task == follow ]]; then
        nice -n 10 "$bin" follow --scenario "$dir/default.ini" --shape C --seed "$s" --json --quiet --no-log \
            --out "$out/run-follow-s$s" 2>"$out/follow-s$s.err" | tail -1 >"$out/follow-s$s.json"
    else
        nice -n 10 "$bin" imitate --source "$dir/default.ini" --target "$dir/imitate-target.ini" --seed "$s" --json \
            --quiet --no-log --out "$out/run-imitate-s$s" 2>"$out/imitate-s$s.err" | tail -1 >"$out/imitate-s$s.json"
    fi
}
export -f run_one
export bin out dir
xargs -P "$jobs" -L 1 bash -c 'run_one "$@"' _ <"$out/jobs.txt"
/usr/bin/python3 - "$out" $seeds <<'PY'
import json, sys, statistics as st
out, seeds = sys.argv[1], sys.argv[2:]
print("| task | runs | median rms_px | min | max | median rms_mrcp_px |")
print("|---|---|---|---|---|---|")
for task in ("follow", "imitate"):
    rms, mrcp = [], []
    for s in seeds:
        try:
            j = json.load(open(f"{out}/{task}-s{s}.json"))
        except (OSError, ValueError):
            continue  # no JSON: the run failed (see its .err)
        if "rms_px" in j:
            rms.append(j["rms_px"])
            mrcp.append(j.get("rms_mrcp_px", float("nan")))
    if rms:
        print(f"| {task} | {len(rms)}/{len(seeds)} | {st.median(rms):.2f} | {min(rms):.2f} | {max(rms):.2f} | {st.median(mrcp):.2f} |")
    else:
        print(f"| {task} | 0/{len(seeds)} | - | - | - | - |")
PY
