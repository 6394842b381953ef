#!/usr/bin/env bash
# Set-up and entry point for a development machine (Debian 12 with Debian's ROS 1 packages, root).
#   ./dev.sh demo   installs whatever is missing, then runs the demo
#   ./dev.sh test   installs whatever is missing, then runs every check and test (vermin, ruff, mypy,
#                   pytest, pytest on the robot's Python 3.6 where one is on the machine, rostest)
#   ./dev.sh setup  only the installation
# Idempotent: a second run installs nothing and rebuilds only what changed.
# It leaves a venv in .venv/, a catkin workspace in .ws/ and, for the tests, a Python 3.6 venv in .venv36/
# (all git-ignored);
# `source .ws/devel/setup.bash` then makes `rosrun pecc_ros1 ...` work with the venv's packages.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
cd "$ROOT"
# pyenv's python3 lacks catkin_pkg and breaks catkin's configure step: Debian's tools come first.
export PATH="/usr/bin:/bin:$PATH"

APT_PACKAGES=(
  catkin python3-rospy python3-roslaunch python3-rosmaster rosbash python3-rostest librostest-dev
  python3-rosunit python3-nose python3-rosbag python3-dynamic-reconfigure
  libdynamic-reconfigure-config-init-mutex-dev ros-message-generation ros-message-runtime python3-genpy
  python3-gencpp ros-std-msgs libstd-msgs-dev python3-std-msgs python3-std-srvs ros-geometry-msgs
  libgeometry-msgs-dev python3-geometry-msgs ros-nav-msgs python3-nav-msgs ros-sensor-msgs
  python3-sensor-msgs ros-move-base-msgs python3-move-base-msgs python3-actionlib python3-tf2-ros
  python3-diagnostic-updater ros-visualization-msgs python3-visualization-msgs python3-venv cmake g++ make
  # the RViz screenshot rostest (test/ros/pecc_markers_rviz.test): RViz on a virtual display, ImageMagick's import
  rviz xvfb xauth imagemagick
)

log() { printf '[dev.sh] %s\n' "$*" >&2; }

ensure_apt() {
  local missing=() pkg
  for pkg in "${APT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed' || missing+=("$pkg")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    log "installing Debian packages: ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
}

ensure_venv() {
  if [ ! -x .venv/bin/python ]; then
    log "creating .venv from /usr/bin/python3 (with system site packages: Debian's rospy)"
    /usr/bin/python3 -m venv --system-site-packages .venv
  fi
  local want have
  want=$(sha256sum requirements.txt | cut -d' ' -f1)
  have=$(cat .venv/.requirements.sha256 2>/dev/null || true)
  if [ "$want" != "$have" ]; then
    log "installing pinned Python packages (requirements.txt)"
    .venv/bin/pip install -q --disable-pip-version-check -r requirements.txt
    echo "$want" > .venv/.requirements.sha256
  fi
}

# The robot's Python: pyenv's 3.6 (or a python3.6 on PATH), checked to be 3.6 indeed.
find_python36() {
  local candidate
  for candidate in "${PYTHON36:-}" "$(command -v python3.6 || true)" \
      "${PYENV_ROOT:-${HOME:-/root}/.pyenv}"/versions/3.6*/bin/python3.6; do
    [ -n "$candidate" ] && [ -x "$candidate" ] || continue
    if "$candidate" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 6))' 2>/dev/null; then
      echo "$candidate"
      return 0
    fi
  done
  return 1
}

ensure_venv36() {
  local python36=$1 want have
  if [ ! -x .venv36/bin/python ]; then
    log "creating .venv36 from $python36 (the robot's Python 3.6, its pins in requirements-robot.txt)"
    "$python36" -m venv .venv36 || return 1
  fi
  want=$(sha256sum requirements-robot.txt | cut -d' ' -f1)
  have=$(cat .venv36/.requirements.sha256 2>/dev/null || true)
  if [ "$want" != "$have" ]; then
    log "installing the robot's pinned packages into .venv36 (requirements-robot.txt, wheels only)"
    # Called where errexit does not act (run_pytest36 || ...): each step checks its own status.
    .venv36/bin/pip install -q --disable-pip-version-check pip==21.3 || return 1
    .venv36/bin/pip install -q --disable-pip-version-check --only-binary :all: -r requirements-robot.txt || return 1
    echo "$want" > .venv36/.requirements.sha256
  fi
}

link_package_into_workspace() {
  # The package is the repository root, which holds .ws/ and .venv/ itself. A symlink to the root
  # would put the workspace inside its own source space, and rosrun (find -L) would then see every
  # executable several times. So .ws/src/pecc_ros1 is a folder of links to the root's entries.
  local src=.ws/src/pecc_ros1 entry name
  [ -L "$src" ] && rm "$src"
  mkdir -p "$src"
  for entry in "$src"/*; do
    [ -L "$entry" ] && [ ! -e "$entry" ] && rm "$entry"
  done
  for entry in "$ROOT"/*; do
    name=$(basename "$entry")
    [ -e "$src/$name" ] || ln -s "$entry" "$src/$name"
  done
}

ensure_workspace() {
  link_package_into_workspace
  log "building the catkin workspace .ws/"
  (cd .ws && catkin_make -DPYTHON_EXECUTABLE="$ROOT/.venv/bin/python" -DCATKIN_ENABLE_TESTING=ON \
      >"$ROOT/.ws/build.log" 2>&1) || { tail -n 40 .ws/build.log >&2; log "catkin_make failed (.ws/build.log)"; exit 1; }
}

setup() {
  ensure_apt
  ensure_venv
  ensure_workspace
}

in_workspace() {
  # setup.bash reads unset variables: not under `set -u`.
  set +u
  # shellcheck disable=SC1091
  source "$ROOT/.ws/devel/setup.bash"
  set -u
  export PATH="$ROOT/.venv/bin:$PATH"
  "$@"
}

CHECKED=(pecc_ros1 nodes scripts test bench setup.py)

run_vermin() {
  log "vermin: the code must run on Python 3.6 (robot side)"
  .venv/bin/vermin -t=3.6- --violations --backport typing --no-parse-comments --eval-annotations \
    --no-tips -q "${CHECKED[@]}"
}

run_ruff() {
  log "ruff: pyflakes and pycodestyle (ruff.toml)"
  .venv/bin/ruff check --quiet --output-format concise "${CHECKED[@]}"
}

run_mypy() {
  log "mypy: the # type: comments (mypy.ini)"
  .venv/bin/mypy
}

run_pytest() {
  log "pytest: the ROS-free core"
  .venv/bin/python -m pytest test/unit
}

run_pytest36() {
  local python36
  if ! python36=$(find_python36); then
    log "no Python 3.6 on this machine: the unit tests on the robot's Python are not run (vermin checks the syntax)"
    return 0
  fi
  ensure_venv36 "$python36" || return 1
  log "pytest on the robot's Python 3.6 (.venv36: numpy 1.19, pulp 2.7, no ROS, torch or matplotlib)"
  .venv36/bin/python -m pytest -p no:cacheprovider test/unit
}

# The rostests' display: a virtual one (Xvfb) where xvfb-run is installed, so the RViz screenshot test runs
# on a machine without a screen (CI) and opens no window on a desktop; without it that test skips.
rostest_display() {
  if command -v xvfb-run >/dev/null 2>&1; then
    ROSTEST_DISPLAY=(xvfb-run -a -s "-screen 0 1280x900x24")
  else
    ROSTEST_DISPLAY=()
    log "no xvfb-run (apt install xvfb xauth): the RViz rostest runs only if DISPLAY is set, else it skips"
  fi
}

run_rostest() {
  log "rostest: the ROS face, through catkin run_tests"
  # Results of an earlier run must not stand in for this one's.
  rm -rf .ws/build/test_results
  rostest_display
  (cd .ws && ${ROSTEST_DISPLAY[@]+"${ROSTEST_DISPLAY[@]}"} catkin_make run_tests \
      -DPYTHON_EXECUTABLE="$ROOT/.venv/bin/python" >"$ROOT/.ws/run_tests.log" 2>&1) \
    || { tail -n 60 .ws/run_tests.log >&2; }
  local summary
  summary=$(catkin_test_results --verbose .ws/build/test_results) || { echo "$summary"; return 1; }
  echo "$summary" | tail -n 1
  # catkin_test_results is content with no results at all (a build that never ran the tests).
  if ! echo "$summary" | tail -n 1 | grep -Eq 'Summary: [1-9][0-9]* tests'; then
    log "no rostest result was produced (see .ws/run_tests.log)"
    return 1
  fi
}

run_tests() {
  local failed=0
  run_vermin || failed=1
  run_ruff || failed=1
  run_mypy || failed=1
  run_pytest || failed=1
  run_pytest36 || failed=1
  in_workspace run_rostest || failed=1
  if [ "$failed" -ne 0 ]; then log "FAILED"; exit 1; fi
  log "all tests passed"
}

run_demo() {
  log "demo: the simulated AGR behind move_base's interfaces, pecc_node beside it; EE, PECC-0 and PECC-cal"
  log "on route RS with a budget of 1.15 x EE's energy, side by side (about a minute)"
  rosrun pecc_ros1 sim_demo
}

case "${1:-}" in
  setup) setup ;;
  test) setup; run_tests ;;
  demo) setup; in_workspace run_demo ;;
  *) echo "usage: $0 demo|test|setup" >&2; exit 2 ;;
esac
