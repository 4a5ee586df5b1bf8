#!/usr/bin/env bash
# Makes the arm64 (aarch64) sysroot the cross build (make ARCH=arm64) links
# against and qemu-aarch64-static runs the tests in: Debian 12's arm64 -dev
# packages and everything they depend on, unpacked into a folder of its own.
# The machine's own packages are left alone: Debian refuses liblcm-dev,
# libode-dev and libopencv-dev for arm64 beside the amd64 ones, so they are
# not installed, only extracted (mmdebstrap's extract variant resolves the
# dependency closure with apt and unpacks each .deb; no maintainer script runs,
# so no emulation is needed to make it).
#
# usage: tools/make-arm64-sysroot.sh [DIR]   (default /var/cache/mavric-arm64-sysroot)
#
# Idempotent: a finished tree carries a stamp naming its package list; the
# same list is a no-op. A changed list (or an unfinished tree) is made anew
# beside the old one and swapped in only when complete.
set -euo pipefail
case ${1:-} in
    -h|--help) echo "usage: tools/make-arm64-sysroot.sh [DIR]   (default /var/cache/mavric-arm64-sysroot)"; exit 0 ;;
    -*) echo "usage: tools/make-arm64-sysroot.sh [DIR]   (default /var/cache/mavric-arm64-sysroot)" >&2; exit 2 ;;
esac

dir=${1:-${MV_ARM64_SYSROOT:-/var/cache/mavric-arm64-sysroot}}
suite=bookworm
triplet=aarch64-linux-gnu

# What the build and the tests link (the arm64 twins of tools/install-deps.sh's
# -dev packages), and the C and C++ runtimes gcc --sysroot links from here.
packages=(
    libc6-dev libstdc++-12-dev libgcc-12-dev
    liblcm-dev libglib2.0-dev libode-dev libosmesa6-dev libopencv-dev libeigen3-dev
    libserialport-dev libcmocka-dev libinih-dev libopenni2-dev
)
# The host's side: the cross compiler, the emulator, and mmdebstrap.
host_packages=(crossbuild-essential-arm64 qemu-user-static mmdebstrap)

# The recipe's version: bump it when the steps below change, so trees made
# by an older script are made anew.
recipe=2
stamp_text="recipe $recipe, $suite arm64 ${packages[*]}"
if [[ -f "$dir/.mavric-sysroot" && "$(cat "$dir/.mavric-sysroot")" == "$stamp_text" ]]; then
    exit 0
fi

missing=()
for p in "${host_packages[@]}"; do
    status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
    [[ "$status" == "install ok installed" ]] || missing+=("$p")
done
sudo=""
if [[ $(id -u) -ne 0 ]]; then
    command -v sudo >/dev/null || { echo "make-arm64-sysroot: need root or sudo (mmdebstrap, apt)" >&2; exit 2; }
    sudo="sudo"
fi
if [[ ${#missing[@]} -gt 0 ]]; then
    echo "make-arm64-sysroot: installing ${missing[*]}" >&2
    export DEBIAN_FRONTEND=noninteractive
    $sudo apt-get -o DPkg::Lock::Timeout=900 update -qq
    $sudo apt-get -o DPkg::Lock::Timeout=900 install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

start=$EPOCHREALTIME
parent=$(dirname "$dir")
$sudo mkdir -p "$parent"
new="$dir.new"
$sudo rm -rf "$new"
echo "make-arm64-sysroot: extracting ${packages[*]} and their dependencies into $dir" >&2
# Without a mirror argument mmdebstrap takes Debian's mirror with the
# -updates and -security suites, as a Debian 12 machine has them.
$sudo mmdebstrap --quiet --variant=extract --architectures=arm64 --mode=root \
    --include="$(IFS=,; echo "${packages[*]}")" "$suite" "$new"

# Absolute symlinks (libm.so -> /lib/aarch64-linux-gnu/libm.so.6, ...) would
# lead the linker and qemu out of the tree to the host's x86-64 files: make
# each one relative, inside the tree.
fixed=0
while IFS= read -r -d '' link; do
    target=$(readlink "$link")
    [[ "$target" == /* ]] || continue
    rel=$(realpath -m --relative-to="$(dirname "$link")" "$new$target")
    $sudo ln -sfn "$rel" "$link"
    fixed=$((fixed + 1))
done < <(find "$new" -type l -print0)

# BLAS and LAPACK (which OpenCV links) are chosen by update-alternatives in
# their maintainer scripts, which did not run: link the reference ones where
# the loader and ld look for them.
for alt in blas lapack; do
    for f in "$new/usr/lib/$triplet/$alt"/lib"$alt".so.3; do
        [[ -e "$f" && ! -e "$new/usr/lib/$triplet/lib$alt.so.3" ]] && $sudo ln -s "$alt/lib$alt.so.3" "$new/usr/lib/$triplet/"
    done
done

# qemu -L and ld look for the loader and the libraries under lib/ as well as
# usr/lib/: a tree that is not merged-/usr gets the links a merged one has.
for d in lib bin sbin; do
    if [[ ! -e "$new/$d" ]]; then $sudo ln -s "usr/$d" "$new/$d"; fi
done
[[ -e "$new/lib/ld-linux-aarch64.so.1" ]] || { echo "make-arm64-sysroot: no arm64 loader in $new" >&2; exit 1; }

echo "$stamp_text" | $sudo tee "$new/.mavric-sysroot" >/dev/null
$sudo rm -rf "$dir"
$sudo mv "$new" "$dir"
awk -v a="$start" -v b="$EPOCHREALTIME" -v n="$fixed" -v d="$dir" -v s="$(du -sm "$dir" | cut -f1)" \
    'BEGIN { printf "make-arm64-sysroot: %s ready, %d MB, %d absolute links made relative, %.0f s\n", d, s, n, b - a }' >&2
