#!/usr/bin/env bash
# Installs, idempotently and only what is missing, every Debian 12 package swarm_teleop needs.
# ROS 1 comes from Debian's own packages (into /usr; there is no /opt/ros). Keep this list in
# step with package.xml (rosdep keys; README.md says what make deps installs). `deps.sh --fuzz`: only the
# extra packages of make fuzz (clang-14, libFuzzer).
set -euo pipefail
PKGS=(
  # build tools
  build-essential cmake pkg-config git
  colcon python3-colcon-cmake python3-colcon-ros python3-colcon-test-result
  # ROS 1 (Debian's packages)
  ros-core-dev ros-base-dev catkin python3-catkin-pkg python3-rospy python3-roslaunch
  python3-rosbag python3-rostest python3-rostopic rosout python3-rosmaster rosbash
  python3-rosnode python3-rosservice python3-rosparam python3-rosgraph
  libtf2-ros-dev libtf2-eigen-dev python3-tf2-ros libtf2-geometry-msgs-dev
  rviz librviz-dev ros-visualization-msgs libvisualization-msgs-dev
  libgeometry-msgs-dev libstd-msgs-dev libsensor-msgs-dev libnav-msgs-dev libros-rosgraph-msgs-dev
  libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure
  libdiagnostic-updater-dev python3-diagnostic-updater
  ros-message-generation ros-message-runtime libroscpp-dev
  # hardware links, physics, rendering, maths
  liblcm-dev liblcm-bin libglib2.0-dev libbullet-dev libosmesa6-dev libpng-dev librosbag-storage-dev
  libeigen3-dev libyaml-cpp-dev
  # tests, headless display, real-time measurement, plots
  libgtest-dev libgmock-dev googletest xvfb x11-utils imagemagick rt-tests python3-matplotlib python3-numpy python3-pil
  python3-yaml iproute2 procps python3-nav-msgs
  # the Python module (pybind11) and its tests; python3-venv for the project's .venv (Gymnasium)
  pybind11-dev python3-dev python3-pytest python3-venv
  # the campaigns' engine (Dask distributed: a local cluster, or a scheduler and workers elsewhere)
  python3-dask python3-distributed
)
# make fuzz only (scripts/fuzz.sh): clang with libFuzzer and the sanitizers.
if [ "${1:-}" = "--fuzz" ]; then
  PKGS=(clang-14 libfuzzer-14-dev libclang-rt-14-dev llvm-14)
fi
missing=()
for p in "${PKGS[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "deps: all ${#PKGS[@]} packages present"
  [ "${1:-}" = "--fuzz" ] || bash "$(dirname "$0")/python_venv.sh"
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  SUDO=sudo
else
  SUDO=
fi
echo "deps: installing ${#missing[@]} missing packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
[ "${1:-}" = "--fuzz" ] || bash "$(dirname "$0")/python_venv.sh"
echo "deps: done"
