#!/bin/sh
# Install everything thaw needs to build, run and test on Debian 12 (as root).
# clang and libclang-rt-14-dev (libFuzzer, clang's sanitizer runtimes): the
# fuzz suite's fuzzers (tests/fuzz/); gcc's ASan and UBSan come with gcc.
set -eu
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends \
	gcc libc6-dev meson ninja-build pkg-config python3 git clang-format-14 \
	clang libclang-rt-14-dev \
	libassimp-dev libpng-dev libjson-c-dev \
	ocl-icd-opencl-dev opencl-headers pocl-opencl-icd \
	libegl-dev libepoxy-dev libegl-mesa0 libgl1-mesa-dri libglx-mesa0 libopengl0 >/dev/null
