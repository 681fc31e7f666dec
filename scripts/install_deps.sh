#!/usr/bin/env bash
# Installs every Debian package the build, the tests, the demo and the training
# tools need. Idempotent: packages already present are skipped, so a second run
# costs only a dpkg query. Run as root (or with sudo available).
set -euo pipefail

PKGS=(
  # build tools and core libraries
  build-essential cmake libopencv-dev libeigen3-dev libyaml-cpp-dev nlohmann-json3-dev
  libgtest-dev libbenchmark-dev catkin-lint libboost-program-options-dev
  # real footage: ViSP's model-based tracker and its real sequences (GPL data)
  libvisp-dev visp-images-data
  # ROS 1 from Debian
  catkin ros-cmake-modules ros-message-generation ros-message-runtime
  libroscpp-dev ros-std-msgs libstd-msgs-dev ros-geometry-msgs
  libgeometry-msgs-dev ros-sensor-msgs libsensor-msgs-dev
  ros-visualization-msgs libvisualization-msgs-dev libnodeletlib-dev
  libnodelet-dev libnodeletlib-tools pluginlib-dev libtf2-ros-dev
  libtf2-geometry-msgs-dev libtf2-eigen-dev libcv-bridge-dev libimage-transport-dev
  libimage-geometry-dev libdiagnostic-updater-dev
  libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure
  librostest-dev python3-rostest librosbag-dev python3-rosbag
  ros-core rosbash rospack-tools python3-rospkg python3-catkin-pkg
  python3-geometry-msgs python3-sensor-msgs python3-visualization-msgs
  python3-std-msgs python3-rospy python3-tf2-ros python3-diagnostic-msgs
  ros-diagnostic-msgs libdiagnostic-msgs-dev
  # python tools (plots, training, export)
  python3-numpy python3-opencv python3-matplotlib python3-yaml
)
if [ "${CPT_WITH_TRAINING:-0}" = 1 ]; then
  PKGS+=(python3-torch python3-onnx python3-tqdm)
fi
if [ "${CPT_WITH_RVIZ:-0}" = 1 ]; then
  PKGS+=(rviz xvfb imagemagick)
fi

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "[install_deps] all ${#PKGS[@]} packages present"
  exit 0
fi
echo "[install_deps] installing ${#missing[@]} packages: ${missing[*]}"
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
