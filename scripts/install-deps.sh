#!/bin/sh
# Installs what camsonar needs from Debian 12's archive, and nothing that is already there.
# Runs as root, or through sudo where it is present.
set -eu

PACKAGES="g++ make cmake pkg-config \
  libeigen3-dev libceres-dev libsuitesparse-dev \
  libopencv-dev libopencv-contrib-dev \
  libgflags-dev libgoogle-glog-dev \
  libgtest-dev libgmock-dev libbenchmark-dev \
  librosbag-storage-dev libstd-msgs-dev libsensor-msgs-dev libgeometry-msgs-dev libtf2-msgs-dev \
  python3-rosbag python3-std-msgs python3-sensor-msgs python3-geometry-msgs python3-tf2-msgs \
  parallel"

# Extra packages for one job may follow on the command line (scripts/fuzz.sh: clang).
PACKAGES="$PACKAGES $*"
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
  # Without a terminal (CI, a pipe) sudo must not wait for a password nobody can type.
  if [ -t 0 ]; then SUDO="sudo"; else SUDO="sudo -n"; fi
else
  echo "install-deps: need root (or sudo) to install:$missing" >&2
  exit 1
fi
echo "install-deps: installing$missing"
# sudo resets the environment: DEBIAN_FRONTEND goes through env, after it.
if ! $SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -qq ||
  ! $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $missing; then
  echo "install-deps: could not install:$missing (run this script as root, or with sudo)" >&2
  exit 1
fi
