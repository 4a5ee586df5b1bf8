#!/usr/bin/env bash
# Installs the Debian 12 packages that MAVRIC's build, tests and tools need,
# when they are missing. Idempotent, and silent when everything is present.
set -euo pipefail

packages=(
    build-essential pkg-config make gcc g++ python3
    liblcm-dev liblcm-bin liblcm-java libglib2.0-dev default-jdk-headless
    libode-dev libosmesa6-dev libopencv-dev libeigen3-dev libpng-dev libjpeg-dev
    libserialport-dev libcmocka-dev libinih-dev libopenni2-dev
    python3-numpy python3-scipy python3-matplotlib
    python3-venv xvfb xauth libjchart2d-java
    # lcm-spy opens a window: the headless JDK above has no AWT
    # (libawt_xawt.so), which openjdk-17-jre, through default-jre, brings.
    default-jre
    time
    # /bin/kill (the tests stop a process group with it); a minimal Debian lacks it
    procps
)

missing=()
for p in "${packages[@]}"; do
    status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
    [[ "$status" == "install ok installed" ]] || missing+=("$p")
done

# The log tools (tools/plot-run, tools/log-summary) run in a venv over Debian's
# python3 (which has numpy and matplotlib; system pip is blocked by PEP 668)
# with LCM's Python package from PyPI. Made after the Debian packages.
venv_ok() { [[ -x .venv/bin/python ]] && .venv/bin/python -c 'import lcm, numpy, matplotlib' 2>/dev/null; }
make_venv() {
    venv_ok && return 0
    echo "install-deps: making .venv with lcm for tools/" >&2
    /usr/bin/python3 -m venv --system-site-packages .venv
    .venv/bin/python -m pip install -q --disable-pip-version-check 'lcm>=1.5,<1.6'
}
cd "$(dirname "$0")/.."
# A venv that cannot be made (no PyPI) only disables the log tools: say so, go on.
venv_or_warn() { make_venv || echo "install-deps: could not make .venv (tools/plot-run, tools/log-summary need it)" >&2; }
if [[ ${#missing[@]} -eq 0 ]]; then venv_or_warn; exit 0; fi

echo "install-deps: installing ${missing[*]}" >&2
sudo=""
if [[ $(id -u) -ne 0 ]]; then
    command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install ${missing[*]}" >&2; exit 2; }
    sudo="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
venv_or_warn
echo "install-deps: done" >&2
