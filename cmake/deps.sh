#!/usr/bin/env bash
# Install the Debian 12 packages SPH_SLIP needs, if any are missing.
set -euo pipefail
source "$(dirname "$0")/common.sh"

pkgs=(g++ cmake make ccache rsync xz-utils dpkg-dev git libopenmpi-dev openmpi-bin
      libgtest-dev python3 python3-numpy python3-scipy python3-matplotlib
      python3-mdanalysis python3-pytest python3-tqdm python3-mpi4py)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  say "all required Debian packages are installed"
  exit 0
fi
say "missing Debian packages: ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  SUDO=$(command -v sudo || true)
  [ -n "$SUDO" ] || die "not root and no sudo: run as root: apt-get install -y ${missing[*]}"
else
  SUDO=
fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
say "installed: ${missing[*]}"
