#!/bin/sh
# Builds the Debian packages (cpack -G DEB) in build-deb/, installs camsonar with apt (which
# resolves the Debian dependencies dpkg-shlibdeps wrote into it), and runs `camsonar demo` from
# /usr/bin in an empty folder outside the source tree, with no CAMSONAR_* variables: the
# installed data and Color Names table must be found on their own. Needs root or sudo; it
# installs the package on this machine (apt-get remove camsonar takes it away).
#
# scripts/check-deb.sh --fresh [ROOT]: the same on a fresh Debian 12 instead: debootstrap
# (minbase, bookworm, from deb.debian.org) into ROOT (default: a new folder under /var/tmp),
# install the .deb there with apt and nothing else, and run the demo inside the chroot. ROOT is
# removed afterwards unless it was given. Needs root and Debian's archive.
set -eu
cd "$(dirname "$0")/.."
FRESH=""
ROOT=""
if [ "${1:-}" = "--fresh" ]; then
  FRESH=1
  ROOT="${2:-}"
fi
BUILD=build-deb
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DCAMSONAR_BUILD_TESTS=OFF >/dev/null
cmake --build "$BUILD" -j"${CAMSONAR_JOBS:-$(nproc)}"
(cd "$BUILD" && cpack -G DEB >/dev/null)
DEB=$(ls "$BUILD"/camsonar_*.deb)
echo "check-deb: $DEB"
dpkg-deb -f "$DEB" Package Version Depends
if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo -n"; fi
if [ -n "$FRESH" ]; then
  sh scripts/install-deps.sh debootstrap
  KEEP=1
  if [ -z "$ROOT" ]; then
    ROOT=$(mktemp -d /var/tmp/camsonar-fresh-debian.XXXXXX)
    KEEP=""
  fi
  cleanup() {
    $SUDO umount "$ROOT/proc" 2>/dev/null || true
    if [ -z "$KEEP" ]; then $SUDO rm -rf --one-file-system "$ROOT"; fi
  }
  trap cleanup EXIT
  if [ ! -x "$ROOT/usr/bin/apt-get" ]; then
    echo "check-deb: debootstrap bookworm into $ROOT"
    $SUDO debootstrap --variant=minbase bookworm "$ROOT" http://deb.debian.org/debian >/dev/null
  fi
  $SUDO sh -c "printf 'deb http://deb.debian.org/debian bookworm main\ndeb http://deb.debian.org/debian bookworm-updates main\ndeb http://deb.debian.org/debian-security bookworm-security main\n' >'$ROOT/etc/apt/sources.list'"
  $SUDO cp "$DEB" "$ROOT/tmp/camsonar.deb"
  $SUDO mount -t proc proc "$ROOT/proc"
  $SUDO chroot "$ROOT" sh -c 'apt-get update -qq && env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --reinstall --no-install-recommends /tmp/camsonar.deb >/dev/null'
  $SUDO chroot "$ROOT" sh -c 'rm -rf /tmp/w && mkdir /tmp/w && cd /tmp/w && camsonar demo --duration_s=10 --out=/tmp/w/track && test -f /tmp/w/track/metrics.json'
  echo "check-deb: camsonar from the .deb ran the demo on a fresh Debian 12 ($ROOT)"
  exit 0
fi
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$PWD/$DEB"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"
env -u CAMSONAR_DATA -u CAMSONAR_COLOR_NAMES /usr/bin/camsonar demo --duration_s=10 --out="$WORK/track"
test -f "$WORK/track/metrics.json"
echo "check-deb: the installed camsonar ran the demo"
