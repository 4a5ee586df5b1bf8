#!/usr/bin/env bash
# Renders the first camera frame of every shipped scenario into
# docs/scenarios/<name>.png, so a reader sees what the camera sees.
# usage: tools/render-docs.sh [BUILD_DIR]
set -euo pipefail
case ${1:-} in
    -h|--help) echo "usage: tools/render-docs.sh [BUILD_DIR]   (default build)"; exit 0 ;;
    -*) echo "usage: tools/render-docs.sh [BUILD_DIR]   (default build)" >&2; exit 2 ;;
esac
cd "$(dirname "$0")/.."
bin=${1:-build}/mavric
[[ -x $bin ]] || { echo "render-docs: $bin not built (run make first)" >&2; exit 2; }
mkdir -p docs/scenarios
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for ini in scenarios/*.ini; do
    name=$(basename "$ini" .ini)
    "$bin" render --scenario "$ini" --steps 0 --out "$tmp/$name" --no-log >/dev/null
    cp "$tmp/$name/rgb_0000.png" "docs/scenarios/$name.png"
    echo "docs/scenarios/$name.png"
done
