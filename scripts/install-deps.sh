#!/bin/sh
# Installs what camsonar needs from Debian 12's archive, and nothing that is already there.
# Runs as root, or through sudo where it is present.
set -eu

PACKAGES="g++ make cmake pkg-config \
  libeigen3-dev libceres-dev libsuitesparse-dev \
  libopencv-dev libopencv-contrib-dev \
  libgflags-dev libgoogle-glog-dev \
  libgtest-dev libgmock-dev libbenchmark-dev"

missing=""
for p in $PACKAGES; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done
[ -z "$missing" ] && exit 0

if [ "$(id -u)" -eq 0 ]; then
  SUDO=""
elif command -v sudo >/dev/null 2>&1; then
  SUDO="sudo"
else
  echo "install-deps: need root (or sudo) to install:$missing" >&2
  exit 1
fi
echo "install-deps: installing$missing"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing
