#!/usr/bin/env bash
# Installs the Debian 12 packages GraspFlow needs, only those that are missing. Idempotent.
# Works as root or through sudo. Prints what it does. --fuzz adds what `make fuzz` needs, --slurm what
# `make test-slurm` needs.
set -euo pipefail

PACKAGES=(
  # build tools
  cmake g++ make pkg-config
  # core: linear algebra, meshes, configs, logging
  libeigen3-dev libassimp-dev libcgal-dev libgmp-dev libmpfr-dev libboost-dev
  nlohmann-json3-dev libspdlog-dev libfmt-dev
  # HDF5 for grasp files (ACRONYM layout)
  libhdf5-dev
  # datagen: Bullet physics (float build) and its extras (HACD convex decomposition)
  libbullet-dev libbullet-extras-dev
  # observations: PCL's voxel grid (common, filters)
  libpcl-dev
  # train/refine: libtorch (CPU); its matrix products run on the reference BLAS without
  # libopenblas0-pthread (10-25x slower)
  libtorch-dev libopenblas0-pthread
  # train: gf-train --distributed (libtorch's c10d ProcessGroupGloo needs Gloo's headers)
  libgloo-dev
  # evaluate: the execution judge's robot model (URDF), IK and collisions
  liburdfdom-dev liborocos-kdl-dev libfcl-dev
  # plots, renders and depth images (OpenCV's imgproc drawing and imgcodecs PNG)
  libopencv-dev
  # tests: GoogleTest, and assimp's sample and broken meshes for the importer tests
  libgtest-dev assimp-testmodels
)
# make fuzz: clang and its runtimes (libFuzzer, ASan, UBSan); h5py writes the ACRONYM-layout seed
# as ACRONYM's own tools write their files.
if [[ ${1:-} == --fuzz ]]; then
  PACKAGES+=(clang libclang-rt-14-dev python3-h5py)
fi
# make test-slurm: a one-node Slurm cluster of its own (scripts/slurm/local-cluster.sh).
if [[ ${1:-} == --slurm ]]; then
  PACKAGES+=(slurm-wlm munge)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages are installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-deps: need root or sudo to install: ${missing[*]}" >&2
    exit 1
  fi
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "install-deps: done"
