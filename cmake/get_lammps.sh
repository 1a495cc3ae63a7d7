#!/usr/bin/env bash
# Print the path of a pristine LAMMPS source tree, obtaining Debian's source
# package (LAMMPS 29 Sep 2021 Update 2) when no tree is given.
#   LAMMPS_DIR=/path/to/lammps  use that tree (it is only read, never changed)
set -euo pipefail
source "$(dirname "$0")/common.sh"

if [ -n "${LAMMPS_DIR:-}" ]; then
  [ -f "$LAMMPS_DIR/src/version.h" ] && [ -f "$LAMMPS_DIR/cmake/CMakeLists.txt" ] \
    || die "LAMMPS_DIR=$LAMMPS_DIR is not a LAMMPS tree (no src/version.h or cmake/CMakeLists.txt)"
  echo "$LAMMPS_DIR"; exit 0
fi

dest=$SPH_SLIP_BUILD/lammps-debian
if [ -f "$dest/tree/src/version.h" ]; then echo "$dest/tree"; exit 0; fi

mkdir -p "$dest"
if ! apt-get source --print-uris lammps >/dev/null 2>&1 || \
   [ -z "$(apt-get source --print-uris lammps 2>/dev/null | grep orig)" ]; then
  src=/etc/apt/sources.list.d/sph-slip-deb-src.sources
  if [ "$(id -u)" -ne 0 ]; then
    die "no deb-src entry for Debian bookworm main; as root create $src with
    Types: deb-src / URIs: http://deb.debian.org/debian / Suites: bookworm /
    Components: main / Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
  then run: apt-get update   (or pass LAMMPS_DIR=/path/to/lammps)"
  fi
  say "adding a deb-src entry for Debian bookworm main: $src" >&2
  cat > "$src" <<SRC
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: bookworm
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SRC
  apt-get update -qq >&2
fi
say "downloading Debian's LAMMPS source package (about 80 MB)" >&2
(cd "$dest" && apt-get source --download-only lammps >&2)
dsc=$(ls "$dest"/lammps_*.dsc | head -n 1)
rm -rf "$dest/tree"
dpkg-source -x --no-check "$dsc" "$dest/tree" >&2
echo "$dest/tree"
