#!/bin/sh
# Prints the path of PETS 2009 S2L1's vtest.avi (768x576, 795 frames), the real footage the
# test suite's real-footage tests use, fetching it once when it is nowhere here:
#   1. $CAMSONAR_VTEST, when it names a file;
#   2. the installed opencv-doc package's copy;
#   3. DIR/vtest.avi (DIR: the first argument, default build/test-data), extracted from
#      Debian's opencv-doc package (apt-get download: no root, nothing installed; 96 MB fetched,
#      the 8 MB video kept, checked by SHA-256).
# Prints nothing and exits 0 when it cannot be had (no archive reachable): the tests that need it
# then skip with a message.
set -eu
cd "$(dirname "$0")/.."
SHA=45cddc9490be69345cbdab64ca583be65987e864ca408038e648db99e10516cf
if [ -n "${CAMSONAR_VTEST:-}" ] && [ -f "$CAMSONAR_VTEST" ]; then
  echo "$CAMSONAR_VTEST"
  exit 0
fi
DOC=/usr/share/doc/opencv-doc/examples/data/vtest.avi
if [ -f "$DOC" ]; then
  echo "$DOC"
  exit 0
fi
DIR="${1:-build/test-data}"
mkdir -p "$DIR"
DIR="$(cd "$DIR" && pwd)"
if [ -f "$DIR/vtest.avi" ] && echo "$SHA  $DIR/vtest.avi" | sha256sum -c - >/dev/null 2>&1; then
  echo "$DIR/vtest.avi"
  exit 0
fi
TMP="$(mktemp -d "$DIR/fetch.XXXXXX")"
trap 'rm -rf "$TMP"' EXIT
if (cd "$TMP" && apt-get download opencv-doc >/dev/null 2>&1) &&
  dpkg-deb --fsys-tarfile "$TMP"/opencv-doc_*.deb |
  tar -xO ./usr/share/doc/opencv-doc/examples/data/vtest.avi >"$TMP/vtest.avi" 2>/dev/null &&
  echo "$SHA  $TMP/vtest.avi" | sha256sum -c - >/dev/null 2>&1; then
  mv "$TMP/vtest.avi" "$DIR/vtest.avi"
  echo "$DIR/vtest.avi"
else
  echo "fetch-vtest: could not get vtest.avi from Debian's opencv-doc package; the real-footage tests will skip" >&2
fi
