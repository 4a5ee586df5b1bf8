#!/usr/bin/env bash
# Peak resident memory of whole runs (make bench), measured with GNU time
# (/usr/bin/time -v, "Maximum resident set size"), one JSON line each:
#   libraries_mb   `mavric version`: the program and the shared libraries
#                  it links (OpenCV core and imgproc, LCM, ODE, libpng,
#                  libjpeg), nothing run; OSMesa is not among them
#                  (src/sim_ode/sim_gl_load.c loads it when the simulator
#                  first renders)
#   sim_render_mb  `mavric render --steps 0` minus that: the simulated world
#                  and the OSMesa renderer (with the LLVM of its llvmpipe,
#                  ~58 MB), opened and one frame rendered (at the line's
#                  camera size)
#   method_mb      the command's peak minus render's: the method's share
#                  (frame store, tracks, estimator) and the run around it
# Lines: recognize and reach at 640x480 (scenarios/default.ini), recognize at
# 1280x720 (the same scenario with a larger camera, a temporary file).
# usage: tools/bench-rss.sh MAVRIC_BIN
set -euo pipefail
case ${1:-} in
    -h|--help) echo "usage: tools/bench-rss.sh MAVRIC_BIN"; exit 0 ;;
    -*) echo "usage: tools/bench-rss.sh MAVRIC_BIN" >&2; exit 2 ;;
esac
bin=$1
[[ -x /usr/bin/time ]] || { echo "bench-rss: needs GNU time (apt-get install time)" >&2; exit 2; }
out=$(mktemp -d /tmp/mavric-bench-rss-XXXXXX)
trap 'rm -rf "$out"' EXIT

peak_kb() { # peak RSS in kB of "$@"; its stdout and stderr are discarded
    /usr/bin/time -v "$@" >/dev/null 2>"$out/time.txt" || { tail -5 "$out/time.txt" >&2; exit 1; }
    awk -F: '/Maximum resident set size/ { gsub(/ /, "", $2); print $2 }' "$out/time.txt"
}
mb() { awk -v k="$1" 'BEGIN { printf "%.1f", k / 1024 }'; }

sc=scenarios/default.ini
# The same cell seen at 1280x720 (the vertical field of view kept: focal
# length and principal point scaled by 720/480, centred horizontally).
sc720="$out/default-1280x720.ini"
{ cat $sc; printf '\n[camera]\nwidth = 1280\nheight = 720\nfx = 932.1\nfy = 932.1\ncx = 614.8\ncy = 357.15\n'; } > "$sc720"
lib=$(peak_kb "$bin" version)
line() { # command width height peak_kb render_kb [extra json]
    printf '{"bench":"rss","command":"%s","scenario":"%s","width":%d,"height":%d,"rss_mb":%s,"libraries_mb":%s,' \
        "$1" "$sc" "$2" "$3" "$(mb "$4")" "$(mb "$lib")"
    printf '"sim_render_mb":%s,"method_mb":%s%s}\n' "$(mb $(($5 - lib)))" "$(mb $(($4 - $5)))" "${6:-}"
}
sim=$(peak_kb "$bin" render --scenario $sc --steps 0 --no-log --out "$out/render")
rec=$(peak_kb "$bin" recognize --scenario $sc --no-log --out "$out/recognize")
line recognize 640 480 "$rec" "$sim" ',"steps":100'
# Peak memory does not grow with the goals (every buffer is taken at start-up):
# two goals keep the benchmark short.
reach=$(peak_kb "$bin" reach --scenario $sc --no-log --goals 2 --quiet --out "$out/reach")
line reach 640 480 "$reach" "$sim" ',"goals":2'
sim720=$(peak_kb "$bin" render --scenario "$sc720" --steps 0 --no-log --out "$out/render720")
rec720=$(peak_kb "$bin" recognize --scenario "$sc720" --no-log --out "$out/recognize720")
line recognize 1280 720 "$rec720" "$sim720" ',"steps":100'
