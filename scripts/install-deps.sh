#!/usr/bin/env bash
# Installs every build/run dependency of pfem from Debian 12's package archive.
# Safe to re-run: apt-get skips what is already installed.
set -euo pipefail
PKGS=(
  build-essential cmake ninja-build pkg-config
  libcgal-dev libgmp-dev libmpfr-dev libboost-dev
  libeigen3-dev
  libsuitesparse-dev libopenblas0-pthread libopenblas-pthread-dev libmetis-dev
  nlohmann-json3-dev libcli11-dev libfmt-dev
  libcairo2-dev libplplot-dev plplot-driver-cairo
  libgtest-dev googletest libbenchmark-dev
)
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PKGS[@]} packages already installed"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
