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
# -d DIR takes the settings from DIR (scenarios/real for the real cell,
# DIR/tool-change.ini for the tool change).
#
# usage: tools/eval-point.sh [-b BIN] [-s "1 .. 10"] [-j JOBS] [-o DIR] [-p "link:-1 link:-2"] [-t "no-tool pencil marker"]
#                            [-d SCENARIO_DIR]
set -uo pipefail
cd "$(dirname "$0")/.."
bin=build/mavric seeds="1 2 3 4 5 6 7 8 9 10" jobs=2 out= points="link:-1 link:-2" scenes="no-tool pencil marker"
dir=scenarios
usage() {
    cat <<EOF
usage: tools/eval-point.sh [-b BIN] [-s SEEDS] [-j JOBS] [-o DIR] [-p POINTS] [-t SCENES] [-d DIR]
Reaching with any point (docs/results/any-point.md) over scenes x points x seeds:
the median error and ETR over all goals per scene and point.
  -b BIN     the mavric binary (default build/mavric)
  -s SEEDS   the seeds (default "1 2 3 4 5 6 7 8 9 10", the tuning seeds; 11-20 reporting)
  -j JOBS    runs in parallel (default 2)
  -o DIR     where the runs go (default: a new directory from mktemp, named on stderr)
  -p POINTS  link:N, U,V, pose, position-only or tool-change (default "link:-1 link:-2")
  -t SCENES  scenes of the settings' folder (default "no-tool pencil marker"; tool-change: give one)
  -d DIR     the settings' folder (default scenarios; scenarios/real for the real cell)
  -h         show this help and exit
EOF
}
while getopts "hb:s:j:o:p:t:d:" opt; do
    case $opt in
        b) bin=$OPTARG ;; s) seeds=$OPTARG ;; j) jobs=$OPTARG ;; o) out=$OPTARG ;; p) points=$OPTARG ;;
        t) scenes=$OPTARG ;; d) dir=$OPTARG ;;
        h) usage; exit 0 ;;
        *) usage >&2; exit 2 ;;
    esac
done
[[ -x $bin ]] || { echo "eval-point: $bin not built" >&2; exit 2; }
[[ -d $dir ]] || { echo "eval-point: -d $dir: no such directory" >&2; exit 2; }
[[ -n $out ]] || { out=$(mktemp -d -t eval-point.XXXXXX) && echo "eval-point: the runs go to $out" >&2; }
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
        tool-change) nice -n 10 "$bin" reach --scenario "$dir/tool-change.ini" --between sequence \
            --detect-tool-change --seed "$s" --json --quiet --no-log --out "$out/run-tc-s$s" 2>"$out/tc-s$s.err" |
            tail -1 >"$out/tc-s$s.json"
            return ;;
        *) what="--point $p" ;;
    esac
    # shellcheck disable=SC2086
    nice -n 10 "$bin" reach --scenario "$dir/$sc.ini" $what --seed "$s" --json --quiet \
        --no-log --out "$out/run-$sc-$tag-s$s" 2>"$out/$sc-$tag-s$s.err" | tail -1 >"$out/$sc-$tag-s$s.json"
}
export -f run_one
export bin out dir
xargs -P "$jobs" -L 1 bash -c 'run_one "$@"' _ <"$out/jobs.txt"
echo "eval-point: runs in $out" >&2
/usr/bin/python3 tools/point_tables.py "$out" "$scenes" "$points"
