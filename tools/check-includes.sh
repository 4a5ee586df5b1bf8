#!/usr/bin/env bash
# Enforces docs/DESIGN.md's module boundaries: which headers each folder of
# src/ may include. The algorithm folders see only libc and the project
# modules they build on; the controller sees the drivers' robot and camera
# interfaces, never the simulator, the evaluation, the program or LCM.
#
# usage: tools/check-includes.sh [ROOT]   (ROOT: a tree with src/, default: this repository)
# Exit status 1 and one line per forbidden include when any is found.
set -uo pipefail
case ${1:-} in
    -h|--help) echo "usage: tools/check-includes.sh [ROOT]   (ROOT: a tree with src/, default: this repository)"; exit 0 ;;
    -*) echo "usage: tools/check-includes.sh [ROOT]   (ROOT: a tree with src/, default: this repository)" >&2; exit 2 ;;
esac
root=${1:-"$(dirname "$0")/.."}
cd "$root" || { echo "check-includes: no such directory: $root" >&2; exit 2; }
[[ -d src ]] || { echo "check-includes: $root has no src/" >&2; exit 2; }
status=0
# folder, allowed project modules (regex), forbidden headers (regex), and
# optionally the only headers it may take from drivers/ (regex)
check() {
    local dir=$1 allowed=$2 forbidden=$3 drivers_only=${4:-}
    [[ -d $dir ]] || return 0
    while IFS= read -r line; do
        file=${line%%:*}; inc=$(sed -E 's/.*# *include *[<"]([^>"]*)[>"].*/\1/' <<<"$line")
        mod=${inc%%/*}
        if [[ $inc == */* && -d src/$mod && ! $mod =~ ^($allowed)$ ]]; then
            echo "check-includes: $file includes $inc, but $dir may use only: $allowed" >&2; status=1
        elif [[ -n $drivers_only && $mod == drivers && ! ${inc#drivers/} =~ ^($drivers_only)$ ]]; then
            echo "check-includes: $file includes $inc, but $dir may use only drivers/{${drivers_only//|/,}}" >&2; status=1
        fi
        if [[ $inc =~ $forbidden ]]; then
            echo "check-includes: $file includes $inc, which $dir must not use" >&2; status=1
        fi
    done < <(grep -Hn '^ *# *include' "$dir"/*.[ch] "$dir"/*.cpp "$dir"/*.hpp 2>/dev/null | sed -E 's/^([^:]*):[0-9]+:/\1:/')
}
ext='^(opencv|lcm/|ode/|GL/|libserialport|Eigen|cmocka|ini\.h|mavric/)'
check src/common 'common' "$ext"
check src/track 'common|track' "$ext"
check src/mi 'common|mi' "$ext"
check src/servo 'common|servo' '^(opencv|lcm/|ode/|GL/|libserialport|cmocka|ini\.h|mavric/)'
check src/recog 'common|track|mi|recog' "$ext"
check src/sim_ode 'common|sim_ode' '^(opencv|lcm/|libserialport|Eigen|cmocka|mavric/)'
check src/drivers 'common|sim_ode|drivers' '^(lcm/|Eigen|cmocka|mavric/)'
check src/control 'common|track|mi|servo|recog|drivers|control' "$ext" 'robot\.h|camera\.h'
check src/eval 'common|track|mi|servo|recog|sim_ode|drivers|control|eval' '^(lcm/|libserialport|Eigen|cmocka|ini\.h|mavric/)'
exit $status
