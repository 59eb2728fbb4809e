#!/usr/bin/env bash
# Installs qtune's build dependencies from Debian 12 packages (and python3-matplotlib for scripts/figures.sh),
# only those that are missing (idempotent).
# Needs root (apt-get) when something is missing; does nothing otherwise.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libfmt-dev nlohmann-json3-dev libcli11-dev
  liblapacke-dev libnlopt-dev libceres-dev coinor-libipopt-dev
  libgtest-dev libbenchmark-dev
  libboost-math-dev libsqlite3-dev libssl-dev libopenmpi-dev openmpi-bin
  python3-matplotlib
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present" >&2
  exit 0
fi
echo "install-deps: installing ${missing[*]}" >&2
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
