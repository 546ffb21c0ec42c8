#!/usr/bin/env bash
# Installs the Debian packages HRC Twin needs (by name) and builds it into build/.
set -euo pipefail
cd "$(dirname "$0")/.."

# renderer: OSMesa (headless GL), ffmpeg (H.264 MP4), gnuplot-nox + a font (PNG plots);
# distributed training: libgloo-dev (the headers c10d's ProcessGroupGloo includes) and
# python3-torch (the torchrun launcher), libgoogle-glog-dev (libtorch's log, silenced while a rank
# joins); hrc_serve: libboost-dev (Boost.Beast's HTTP/1.1 parser, the server), libcpp-httplib-dev
# (the HTTP clients) and pkg-config, python3-jsonschema (the OpenAPI document's test); the Python
# module hrc_twin: pybind11-dev, python3-dev (its headers, for Debian's /usr/bin/python3),
# python3-numpy, python3-pytest (its tests), python3-yaml (the Masked PPO example reads the config)
packages=(cmake g++ make pkg-config libmujoco-dev libmujoco-samples libqhull-dev libyaml-cpp-dev
          libcli11-dev nlohmann-json3-dev libeigen3-dev libgtest-dev libtorch-dev libosmesa6-dev
          ffmpeg gnuplot-nox fonts-dejavu-core libgloo-dev python3-torch libcpp-httplib-dev
          libgoogle-glog-dev libboost-dev python3-jsonschema pybind11-dev python3-dev
          python3-numpy python3-pytest python3-yaml)
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
$sudo apt-get update
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y --no-install-recommends "${packages[@]}"

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
