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

# the Debian source package the package is built and tested against
# (bookworm's lammps: LAMMPS 29 Sep 2021 Update 2); SPH_SLIP_LAMMPS_DEB=any
# takes whatever version apt offers
deb_version=${SPH_SLIP_LAMMPS_DEB:-20220106.git7586adbb6a+ds1-2}
lammps_version="29 Sep 2021"
dest=$SPH_SLIP_BUILD/lammps-debian
if [ -f "$dest/tree/src/version.h" ]; then echo "$dest/tree"; exit 0; fi
if [ "$(id -u)" -ne 0 ]; then SUDO=$(command -v sudo || true); else SUDO=; fi

mkdir -p "$dest"
if ! apt-get source --print-uris lammps >/dev/null 2>&1 || \
   [ -z "$(apt-get source --print-uris lammps 2>/dev/null | grep orig)" ]; then
  src=/etc/apt/sources.list.d/sph-slip-deb-src.sources
  if [ "$(id -u)" -ne 0 ] && [ -z "$SUDO" ]; then
    die "no deb-src entry for Debian bookworm main, and neither root nor sudo; as root create $src with
    Types: deb-src / URIs: http://deb.debian.org/debian / Suites: bookworm /
    Components: main / Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
  then run: apt-get update   (or pass LAMMPS_DIR=/path/to/lammps)"
  fi
  say "adding a deb-src entry for Debian bookworm main: $src" >&2
  printf '%s\n' "Types: deb-src" "URIs: http://deb.debian.org/debian" "Suites: bookworm" \
    "Components: main" "Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg" \
    | $SUDO tee "$src" >/dev/null
  $SUDO apt-get update -qq >&2
fi
pkg=lammps
[ "$deb_version" = any ] || pkg="lammps=$deb_version"
say "downloading Debian's LAMMPS source package $pkg (about 80 MB)" >&2
(cd "$dest" && apt-get source --download-only "$pkg" >&2) \
  || die "apt-get source $pkg failed (SPH_SLIP_LAMMPS_DEB=any takes the version apt offers; LAMMPS_DIR=/path/to/lammps a tree of your own)"
dsc=$(ls "$dest"/lammps_*.dsc | head -n 1)
rm -rf "$dest/tree"
dpkg-source -x --no-check "$dsc" "$dest/tree" >&2
got=$(sed -n 's/^#define LAMMPS_VERSION "\(.*\)"/\1/p' "$dest/tree/src/version.h")
if [ "$got" != "$lammps_version" ]; then
  [ "$deb_version" = any ] || die "Debian's $pkg unpacked LAMMPS '$got', expected '$lammps_version'"
  say "WARNING: Debian's lammps source is LAMMPS '$got', not the tested '$lammps_version'" >&2
fi
echo "$dest/tree"
