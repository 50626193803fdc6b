#!/usr/bin/env bash
# Installs exactly the Debian 12 packages mtqwale needs (skipping what is
# present) and builds the project into build/. Idempotent: the second run
# installs nothing and only rebuilds what changed.
#   launch/setup.sh            install + build the programs
#   launch/setup.sh --tests    install + what only some tests need + build all
#   launch/setup.sh --no-build install only
# `launch/mtq test` fails on a skip tests/allowed_skips.txt does not list, so
# the test command is `setup.sh --tests`: an sshd on each test host
# (tests/network), podman with a base made by debootstrap (tests/deploy), a
# one-host Slurm (tests/launcher/test_slurm.py), systemd-analyze
# (test_systemd.py) and headless Chromium (test_report_page.py).
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake git pkg-config          # toolchain
  default-jre-headless                          # fastddsgen runs on Java
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools  # Fast DDS 2.9
  libmujoco-dev libqhull-dev                    # MuJoCo 2.2 (its CMake config needs qhull)
  libgl-dev libglx-dev libopengl-dev            # mujocoConfig.cmake calls find_dependency(OpenGL):
                                                # GL/gl.h, libGLX.so, libOpenGL.so (not pulled in
                                                # with --no-install-recommends on a minimal system)
  libeigen3-dev libprotobuf-dev protobuf-compiler libspdlog-dev libgtest-dev
  zlib1g-dev                                    # CRC-32 of WAL, dataset and checkpoint files
  python3 python3-matplotlib python3-pytest     # launcher, report, launcher unit tests
  python3-markdown                              # the report page's Markdown (launch/mtqlib/report)
  python3-yaml                                  # the Kubernetes manifests' tests
  iproute2                                      # the multi-host tests make their hosts (ip netns)
  tmux                                          # the dashboard's test drives it in a terminal
  nlohmann-json3-dev libcli11-dev               # JSON reading and writing; command lines
  openssl libssl-dev                            # DDS Security: `mtq security` makes the CAs and
                                                # certificates; processes check them (core/dds_security.h)
  libopenblas0-pthread libblis4-pthread         # sgemm backends beside Eigen's (dlopen'ed at run
                                                # time: learner.gemm, core/nn/gemm.h)
  libdnnl-dev                                   # bf16 products on AVX512_BF16 (onednn-bf16: its C
                                                # API header at build time, libdnnl2 dlopen'ed)
)
TEST_PACKAGES=(
  openssh-server openssh-client
  podman runc uidmap containernetworking-plugins catatonit debootstrap
  slurm-wlm munge systemd chromium
  tcpdump strace                                # the DDS Security wire capture; the WAL's fdatasync
  python3-scipy python3-numpy                   # the single-life statistics checked against SciPy
)
build=1 target=programs
for arg in "$@"; do
  case "$arg" in
    --tests) PACKAGES+=("${TEST_PACKAGES[@]}"); target=all ;;
    --no-build) build=0 ;;
    *) echo "setup: error: unknown argument '$arg' (--tests, --no-build)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null; then SUDO="sudo"; else
      echo "setup: error: need root (or sudo) to install: ${missing[*]}" >&2; exit 1
    fi
  fi
  export DEBIAN_FRONTEND=noninteractive
  if ! $SUDO apt-get update -qq; then
    echo "setup: error: apt-get update failed; is Debian's package archive reachable?" >&2; exit 1
  fi
  if ! $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"; then
    echo "setup: error: apt-get install failed for: ${missing[*]}" >&2; exit 1
  fi
else
  echo "setup: all ${#PACKAGES[@]} packages present"
fi

[ "$build" -eq 1 ] || exit 0

JOBS=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DMTQ_WERROR="${MTQ_WERROR:-OFF}" >/dev/null
# Without --tests only the programs (CMakeLists.txt `programs`): the demo
# needs no test binary, and `launch/mtq test` builds what is missing.
cmake --build build -j"$JOBS" --target "$target"
echo "setup: built into build/bin ($target)"
