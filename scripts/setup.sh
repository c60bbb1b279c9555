#!/usr/bin/env bash
# Idempotent setup for a fresh Debian machine (bookworm or newer) with Python 3.11:
# Debian packages, a virtual environment in .venv, and HPT4M installed into it.
# Usage: scripts/setup.sh [--dev]   (--dev adds the test, browser and training tools)
set -euo pipefail
cd "$(dirname "$0")/.."

dev=0
[ "${1:-}" = "--dev" ] && dev=1

SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"

# libusb and libgomp: open3d; libopenni2-0: live OpenNI2 devices and .oni files;
# chromium: the browser tests drive Debian's build (never a downloaded one).
pkgs=(libusb-1.0-0 libgomp1 libopenni2-0)
[ "$dev" = 1 ] && pkgs+=(chromium fonts-dejavu-core)
missing=()
for p in "${pkgs[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ! python3 -c 'import venv, ensurepip' 2>/dev/null; then missing+=(python3-venv); fi
if [ "${#missing[@]}" -gt 0 ]; then
    echo "setup: installing Debian packages: ${missing[*]}"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if [ ! -x .venv/bin/python ]; then
    echo "setup: creating .venv"
    python3 -m venv .venv
fi
extras="."
[ "$dev" = 1 ] && extras=".[dev,train]"
stamp=".venv/.hpt4m-installed-$dev"
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
    echo "setup: installing python packages ($extras)"
    .venv/bin/python -m pip install -q --upgrade pip
    .venv/bin/python -m pip install -q -e "$extras"
    touch "$stamp"
fi
