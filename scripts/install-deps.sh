#!/usr/bin/env bash
# Installs every Debian package gpf needs (engine, statistics, HDF5, renderer, tests; the
# one-node Slurm cluster of scripts/local-slurm.sh that the cluster tests run on; the readers the
# export test checks GSD and extended XYZ files with).
# Idempotent: asks apt only for what is missing, and prints nothing when all is present.
set -euo pipefail

packages=(
  g++ cmake pkg-config
  libeigen3-dev libfftw3-dev libtomlplusplus-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  libhdf5-dev hdf5-tools python3-h5py
  libosmesa6-dev libegl-dev libpng-dev libfreetype-dev fonts-dejavu-core libcairo2-dev
  libavcodec-dev libavformat-dev libswscale-dev libavutil-dev ffmpeg
  libgtest-dev
  slurmctld slurmd slurm-client munge
  python3-gsd python3-ase
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "install-deps: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
