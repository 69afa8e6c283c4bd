#!/usr/bin/env bash
# Installs relief's build and test dependencies from Debian 12's packages (run as root).
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
packages=(
  build-essential cmake ninja-build pkg-config
  libembree-dev libtbb-dev libopenimageio-dev openimageio-tools libopenexr-dev libglm-dev
  libtinygltf-dev nlohmann-json3-dev libstb-dev libcli11-dev libgtest-dev libbenchmark-dev
  python3-matplotlib python3-numpy fonts-dejavu-core
  chromium
  slurm-wlm munge
  clang libclang-rt-14-dev llvm clang-format-14 git
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
