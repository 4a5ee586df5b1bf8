#!/usr/bin/env bash
# Acceptance table for 3-D point reaching (paper, Table I): `mavric reach
# --json` for MAVRIC and Oracle VS on every tool setting x seeds, in
# parallel; prints per setting the median (over seeds) of each run's median
# error, the median over all goals, and the ETR over all goals.
#
# -d DIR takes the settings from DIR (scenarios/real for the real cell); -B
# gives reach --between (reset, return or sequence; default: reach's own,
# reset in the ideal cell and return under position servos); -t the tools;
# -x more arguments for every reach (e.g. "--reacquire 0").
#
# usage: tools/eval-reach.sh [-b BIN] [-s "1 .. 10"] [-j JOBS] [-o DIR] [-g GOALS] [-m "mavric oracle"]
#                            [-d SCENARIO_DIR] [-B BETWEEN] [-t "no-tool wrench ..."] [-x "ARGS"]
set -uo pipefail
cd "$(dirname "$0")/.."
bin=build/mavric seeds="1 2 3 4 5 6 7 8 9 10" jobs=$(nproc) out= goals=9 methods="mavric oracle"
dir=scenarios between="" tools="no-tool wrench pliers pencil marker" extra=""
usage() {
    cat <<EOF
usage: tools/eval-reach.sh [-b BIN] [-s SEEDS] [-j JOBS] [-o DIR] [-g GOALS] [-m METHODS]
                           [-d SCENARIO_DIR] [-B BETWEEN] [-t TOOLS] [-x ARGS]
3-D point reaching over settings x seeds: per setting the median of each run's median
error, the median over all goals and the ETR over all goals.
  -b BIN      the mavric binary (default build/mavric)
  -s SEEDS    the seeds (default "1 2 3 4 5 6 7 8 9 10", the tuning seeds; 11-20 reporting)
  -j JOBS     runs in parallel (default: the processors online)
  -o DIR      where the runs go (default: a new directory from mktemp, named on stderr)
  -g GOALS    goals per run (default 9)
  -m METHODS  "mavric oracle" (default), or one of them
  -d DIR      the settings' folder (default scenarios; scenarios/real for the real cell)
  -B BETWEEN  reach --between: reset, return or sequence (default: reach's own)
  -t TOOLS    the settings (default "no-tool wrench pliers pencil marker")
  -x ARGS     more arguments for every reach, e.g. "--reacquire 0"
  -h          show this help and exit
EOF
}
while getopts "hb:s:j:o:g:m:d:B:t:x:" opt; do
    case $opt in
        b) bin=$OPTARG ;; s) seeds=$OPTARG ;; j) jobs=$OPTARG ;; o) out=$OPTARG ;; g) goals=$OPTARG ;;
        m) methods=$OPTARG ;; d) dir=$OPTARG ;; B) between=$OPTARG ;; t) tools=$OPTARG ;; x) extra=$OPTARG ;;
        h) usage; exit 0 ;;
        *) usage >&2; exit 2 ;;
    esac
done
[[ -x $bin ]] || { echo "eval-reach: $bin not built" >&2; exit 2; }
[[ -n $out ]] || { out=$(mktemp -d -t eval-reach.XXXXXX) && echo "eval-reach: the runs go to $out" >&2; }
mkdir -p "$out"
: >"$out/jobs.txt"
for m in $methods; do
    for tool in $tools; do
        for s in $seeds; do echo "$m $tool $s" >>"$out/jobs.txt"; done
    done
done
run_one() {
    local m=$1 tool=$2 s=$3
    [[ -s $out/$m-$tool-s$s.json ]] && return 0 # done by an earlier, cut-short call
    nice -n 10 "$bin" reach --scenario "$dir/$tool.ini" --method "$m" --seed "$s" --goals "$goals" --json --quiet \
        ${between:+--between "$between"} $extra --no-log --out "$out/run-$m-$tool-s$s" 2>"$out/$m-$tool-s$s.err" |
        tail -1 >"$out/$m-$tool-s$s.json.tmp" && mv "$out/$m-$tool-s$s.json.tmp" "$out/$m-$tool-s$s.json"
}
export -f run_one
export bin out goals dir between extra
xargs -P "$jobs" -L 1 bash -c 'run_one "$@"' _ <"$out/jobs.txt"
/usr/bin/python3 - "$out" "$tools" $methods <<'PY'
import json, sys, glob, statistics as st
out, tools, methods = sys.argv[1], sys.argv[2].split(), sys.argv[3:]
print("| method | " + " | ".join(f"{t} err (cm) | {t} ETR" for t in tools) + " | runs |")
print("|---" * (2 * len(tools) + 2) + "|")
for m in methods:
    cells, runs = [], 0
    for t in tools:
        errs, early, n = [], 0, 0
        for f in sorted(glob.glob(f"{out}/{m}-{t}-s*.json")):
            try:
                j = json.loads(open(f).read())
            except Exception:
                continue
            runs += 1
            for e, end in zip(j["errors_cm"], j["ends"]):
                n += 1
                early += end == "converged"
                if e is not None:
                    errs.append(e)
        med = st.median(errs) if errs else float("nan")
        cells += [f"{med:.2f}", f"{early / n:.2f}" if n else "nan"]
    print(f"| {m} | " + " | ".join(cells) + f" | {runs} |")
PY
