#!/bin/sh
# Builds the Debian packages (cpack -G DEB) in build-deb/, installs camsonar with apt (which
# resolves the Debian dependencies dpkg-shlibdeps wrote into it), and runs `camsonar demo` from
# /usr/bin in an empty folder outside the source tree, with no CAMSONAR_* variables: the
# installed data and Color Names table must be found on their own. Needs root or sudo; it
# installs the package on this machine (apt-get remove camsonar takes it away).
set -eu
cd "$(dirname "$0")/.."
BUILD=build-deb
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DCAMSONAR_BUILD_TESTS=OFF >/dev/null
cmake --build "$BUILD" -j"${CAMSONAR_JOBS:-$(nproc)}"
(cd "$BUILD" && cpack -G DEB >/dev/null)
DEB=$(ls "$BUILD"/camsonar_*.deb)
echo "check-deb: $DEB"
dpkg-deb -f "$DEB" Package Version Depends
if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo -n"; fi
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$PWD/$DEB"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"
env -u CAMSONAR_DATA -u CAMSONAR_COLOR_NAMES /usr/bin/camsonar demo --duration_s=10 --out="$WORK/track"
test -f "$WORK/track/metrics.json"
echo "check-deb: the installed camsonar ran the demo"
