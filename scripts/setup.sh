#!/usr/bin/env bash
# Installs the Debian 12 packages P4D builds and tests with. This is the only place that knows the package
# list. Idempotent: when every package is already installed it does nothing (no apt-get update, no network).
set -euo pipefail

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build pkg-config ccache git
  # the sanitizer and fuzzing job (scripts/sanitize.sh): clang with its AddressSanitizer, UBSan and libFuzzer runtimes
  clang libclang-rt-14-dev
  # libraries of the design card
  libeigen3-dev libopencv-dev libceres-dev libpcl-dev libcgal-dev liboctomap-dev libapriltag-dev
  libhdf5-dev libjpeg-dev libmujoco-dev libtorch-dev libcli11-dev libfmt-dev libyaml-cpp-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  # H.264 overlay videos through FFmpeg's libraries (export/h264_writer.h)
  libavcodec-dev libavformat-dev libavutil-dev
  # headless rendering for MuJoCo on the CPU (Mesa llvmpipe)
  libegl-dev libegl-mesa0 libgl1-mesa-dri libosmesa6-dev libgl-dev
  # MJCF parsing (re-rooting mesh and texture paths of simulation models)
  libtinyxml2-dev
  # TAPVid-3D .npz files (zip archives of .npy arrays)
  libzip-dev
  # ROS 1 bags (p4d import rosbag): Debian's rosbag_storage and message headers, no ROS installation; the tests
  # write bags with python3-rosbag and images with python3-pil (tests/make_bag.py)
  librosbag-storage-dev libsensor-msgs-dev libtf2-msgs-dev libstd-msgs-dev libgeometry-msgs-dev
  python3-rosbag python3-sensor-msgs python3-tf2-msgs python3-pil python3-yaml
  # ROS 2 recordings (geometry/rosbag2/): MCAP chunks in zstd / lz4, CRC-32 of zlib, sqlite3 .db3 files; the tests
  # write zstd / lz4 recordings with python3-zstandard and python3-lz4 (tests/make_bag2.py)
  libzstd-dev liblz4-dev zlib1g-dev libsqlite3-dev python3-zstandard python3-lz4
  # Python readers of the project's formats and the PyTorch Dataset (python/), used by the test suite; GNU time
  # for the memory checks
  python3 python3-numpy python3-h5py python3-torch time
  # the calibration tests write lossless FFV1 videos and turn / distort rendered views with OpenCV
  # (tests/calibrate_test.sh, sections charuco_video and rotated)
  python3-opencv
  # a real single-node Slurm cluster for the tests of p4d batch --slurm (tests/slurm_cluster.sh)
  slurmctld slurmd slurm-client munge
  # the viewer page's browser test (tests/view_test.sh): headless chromium with software WebGL (SwiftShader); node
  # and npm (for three.js and esbuild, viewer/; @mcap/core and @foxglove/rosmsg2-serialization, tests/mcap_check/)
  # come with the machine
  chromium
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "setup: installing ${#missing[@]} Debian packages: ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
