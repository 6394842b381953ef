#!/usr/bin/env bash
# Set-up and entry point for a development machine (Debian 12 with Debian's ROS 1 packages, root).
#   ./dev.sh demo [NAME:=VALUE ...]  installs whatever is missing, then runs the demo (the arguments go to
#                   sim_demo, e.g. move_base:=real controllers:="ee pecc_cal" work_dir:=/tmp/x)
#   ./dev.sh test   installs whatever is missing, then runs every check and test (vermin, ruff, mypy,
#                   pytest, pytest on the robot's Python 3.6 where one is on the machine, rostest)
#   ./dev.sh setup  only the installation
#   ./dev.sh nav    only the real navigation stack (move_base & co.); its last line is the setup.bash to source
# Idempotent: a second run installs nothing and rebuilds only what changed.
# It leaves a venv in .venv/, a catkin workspace in .ws/ and, for the tests, a Python 3.6 venv in .venv36/
# (all git-ignored), and the navigation workspace under ~/.cache/pecc_ros1/ (outside the checkout);
# `source .ws/devel/setup.bash` then makes `rosrun pecc_ros1 ...` work with the venv's packages, and
# finds move_base (.ws is built on top of the navigation workspace).
#   PECC_NAVIGATION=noetic|melodic|DIR  the navigation snapshot to build (default noetic), or a checkout
#   PECC_VENDOR_DIR=DIR                 where the snapshots are (default ../shared/vendor)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
CALLER_DIR=$PWD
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
  # sim_agr under the real move_base reads its global costmap's updates (pecc_ros1/ros/sim/real_stack.py)
  ros-map-msgs python3-map-msgs
  # the RViz screenshot rostest (test/ros/pecc_markers_rviz.test): RViz on a virtual display, ImageMagick's import
  rviz xvfb xauth imagemagick
)

log() { printf '[dev.sh] %s\n' "$*" >&2; }

# What ros-planning/navigation's sources need to build (../shared/vendor/README.md).
NAV_APT_PACKAGES=(
  pluginlib-dev libangles-dev liblaser-geometry-dev libmap-msgs-dev python3-map-msgs ros-map-msgs
  libvisualization-msgs-dev python3-visualization-msgs ros-visualization-msgs libtf2-sensor-msgs-dev
  libtf2-geometry-msgs-dev libstd-srvs-dev python3-std-srvs ros-std-srvs ros-cmake-modules
  libbullet-dev libsdl1.2-dev libsdl-image1.2-dev libyaml-cpp-dev libdiagnostic-updater-dev
  librosbag-dev libmove-base-msgs-dev
)

ensure_apt() {
  local missing=() pkg
  for pkg in "$@"; do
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

# ---- The real navigation stack (move_base, NavfnROS, GlobalPlanner, DWAPlannerROS, TrajectoryPlannerROS),
# under the real-stack rostests (test/ros/real_*.test) and `demo move_base:=real`. A robot's
# ros-*-navigation where `rospack find move_base` resolves; else one unmodified snapshot of
# ros-planning/navigation, built once into a catkin workspace cached outside the checkout, keyed by the
# archive's hash. NAV_SETUP is then its setup.bash ('' where the stack is already in the environment).
NAV_VENDOR_DIR=${PECC_VENDOR_DIR:-$ROOT/../shared/vendor}
NAV_CACHE_DIR=${XDG_CACHE_HOME:-${HOME:-/root}/.cache}/pecc_ros1
NAV_CATKIN_ARGS=(-DPYTHON_EXECUTABLE=/usr/bin/python3 -DCMAKE_BUILD_TYPE=Release -DCATKIN_ENABLE_TESTING=OFF)
NAV_SETUP=
NAV_SKIPPED=

# The first setup.bash above a package folder: /opt/ros/noetic/share/move_base -> /opt/ros/noetic/setup.bash.
setup_bash_above() {
  local dir=$1
  while [ "$dir" != / ] && [ "$dir" != . ]; do
    dir=$(dirname "$dir")
    [ -f "$dir/setup.bash" ] && { echo "$dir/setup.bash"; return 0; }
    [ -f "$dir/devel/setup.bash" ] && { echo "$dir/devel/setup.bash"; return 0; }
  done
  return 1
}

# What PECC_NAVIGATION names: melodic|noetic (the vendor's snapshot), an archive's path or a checkout's
# folder (relative to the caller's directory); '' when it is not there.
navigation_source() {
  local choice=$1 candidate found=
  case "$choice" in
    melodic|noetic)
      for candidate in "$NAV_VENDOR_DIR"/navigation-"$choice"-devel-*.tar.gz; do
        [ ! -f "$candidate" ] || found=$candidate
      done
      echo "$found" ;;
    *) (cd "$CALLER_DIR" && [ -e "$choice" ] && realpath "$choice") || true ;;
  esac
}

# Melodic's sources predate this machine's Boost and pluginlib. Instead of editing them, the compiler gets
# Boost's global bind placeholders (_1, _2) and a folder whose pluginlib/class_list_macros.h includes the
# .hpp that Debian's pluginlib ships. Noetic's sources need none of it.
navigation_compat_flags() {
  local src=$1 ws=$2
  grep -Rqs --include='*.cpp' 'pluginlib/class_list_macros.h>' "$src" || return 0
  mkdir -p "$ws/compat/pluginlib"
  echo '#include <pluginlib/class_list_macros.hpp>' > "$ws/compat/pluginlib/class_list_macros.h"
  echo "-DCMAKE_CXX_FLAGS=-DBOOST_BIND_GLOBAL_PLACEHOLDERS -include boost/bind.hpp -I$ws/compat"
}

# The package a failed build stopped in: make's first failed target, else a package.xml catkin refused,
# else the last folder CMake entered.
navigation_failed_package() {
  local ws=$1 log=$1/build.log dir
  dir=$(grep -m1 -oE '\*\*\* \[[^] :]+/CMakeFiles/' "$log" | sed -E 's/^\*\*\* \[//; s#/CMakeFiles/$##' || true)
  [ -n "$dir" ] || dir=$(grep -m1 -oE "Error\(s\) in package '[^']+/package.xml'" "$log" \
    | sed -E "s/^[^']*'//; s#/package.xml'\$##; s#^$ws/src/##" || true)
  [ -n "$dir" ] || dir=$(grep -oE '==> add_subdirectory\([^)]+\)' "$log" | tail -n 1 | sed -E 's/.*\(//; s/\)$//' || true)
  sed -n 's:.*<name>\(.*\)</name>.*:\1:p' "$ws/src/$dir/package.xml" 2>/dev/null | head -n 1 | grep . \
    || basename "${dir:-unknown}"
}

build_navigation() {
  local ws=$1 flags=() flag started=$SECONDS
  flag=$(navigation_compat_flags "$ws/src" "$ws")
  [ -z "$flag" ] || { flags+=("$flag"); log "navigation: compatibility flags for older sources: ${flag#-D}"; }
  log "building navigation in $ws (a few minutes on 2 cores; log: $ws/build.log)"
  if ! (cd "$ws" && catkin_make "${NAV_CATKIN_ARGS[@]}" ${flags[@]+"${flags[@]}"} -j"$(nproc)" \
      >"$ws/build.log" 2>&1); then
    grep -m 8 -E 'error:|Error:|CMake Error' "$ws/build.log" >&2 || tail -n 20 "$ws/build.log" >&2
    log "navigation failed to build in package $(navigation_failed_package "$ws") (log: $ws/build.log)"
    exit 1
  fi
  log "navigation built in $((SECONDS - started)) s"
}

# A snapshot (an archive, never edited: unpacked into the workspace) or a checkout (linked into it and
# rebuilt each time, since it may have changed). A snapshot's workspace is complete once .pecc_built holds
# the build's recipe; another recipe (dev.sh changed the flags) starts it again from the archive.
ensure_navigation_workspace() {
  local nav_source=$1 ws recipe key name
  if [ -d "$nav_source" ]; then
    key=$(echo "$nav_source" | sha256sum | cut -c1-12)
    ws=$NAV_CACHE_DIR/navigation-checkout-$key
  else
    name=$(basename "$nav_source" .tar.gz)
    name=${name#navigation-}
    key=$(sha256sum "$nav_source" | cut -c1-12)
    ws=$NAV_CACHE_DIR/navigation-${name%-*}-$key
  fi
  mkdir -p "$NAV_CACHE_DIR"
  # One build at a time per workspace: other worktrees share the cache.
  exec 9>"$ws.lock"
  flock 9
  recipe="${NAV_CATKIN_ARGS[*]} compat=1"
  if [ -d "$nav_source" ]; then
    mkdir -p "$ws/src"
    ln -sfn "$nav_source" "$ws/src/navigation"
    build_navigation "$ws"
  elif [ "$(cat "$ws/.pecc_built" 2>/dev/null || true)" = "$recipe" ]; then
    log "navigation: reusing $ws"
  else
    if [ "$(cat "$ws/.pecc_unpacked" 2>/dev/null || true)" != "$recipe" ]; then
      rm -rf "$ws"
      mkdir -p "$ws/src"
      tar -xzf "$nav_source" -C "$ws/src"
      echo "$recipe" > "$ws/.pecc_unpacked"
    fi
    build_navigation "$ws"
    echo "$recipe" > "$ws/.pecc_built"
  fi
  exec 9>&-
  NAV_SETUP=$ws/devel/setup.bash
}

# Sets NAV_SETUP, or NAV_SKIPPED (the reason) where there is no source outside CI. Under CI=true a missing
# source is a failure: the real-stack rostests must not vanish unnoticed.
resolve_navigation() {
  local found choice=${PECC_NAVIGATION:-noetic} nav_source
  found=$(rospack find move_base 2>/dev/null || true)
  if [ -z "${PECC_NAVIGATION:-}" ] && [ -n "$found" ] && [[ "$found" != "$NAV_CACHE_DIR"/* ]]; then
    NAV_SETUP=$(setup_bash_above "$found" || true)
    log "navigation: move_base is installed ($found); nothing to build"
    return 0
  fi
  nav_source=$(navigation_source "$choice")
  if [ -z "$nav_source" ]; then
    NAV_SKIPPED="no navigation source for PECC_NAVIGATION=$choice (in $NAV_VENDOR_DIR; PECC_VENDOR_DIR names another)"
    if [ "${CI:-}" = true ]; then
      log "$NAV_SKIPPED: under CI the real-stack rostests need it"
      exit 1
    fi
    log "$NAV_SKIPPED: the real-stack rostests (test/ros/real_*.test) are left out"
    return 0
  fi
  ensure_apt "${NAV_APT_PACKAGES[@]}"
  ensure_navigation_workspace "$nav_source"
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

# .ws is built on top of the navigation workspace (NAV_SETUP), so that its devel/setup.bash finds move_base.
# CMake caches the underlay at configure time: when it changes, .ws is configured again from scratch.
ensure_workspace() {
  link_package_into_workspace
  local underlay=${NAV_SETUP:-none}
  if [ "$(cat .ws/.underlay 2>/dev/null || echo none)" != "$underlay" ]; then
    log "the workspace's underlay is now $underlay: configuring .ws/ again"
    rm -rf .ws/build .ws/devel
  fi
  echo "$underlay" > .ws/.underlay
  log "building the catkin workspace .ws/"
  (in_underlay && cd .ws && catkin_make -DPYTHON_EXECUTABLE="$ROOT/.venv/bin/python" -DCATKIN_ENABLE_TESTING=ON \
      >"$ROOT/.ws/build.log" 2>&1) || { tail -n 40 .ws/build.log >&2; log "catkin_make failed (.ws/build.log)"; exit 1; }
}

in_underlay() {
  [ -z "$NAV_SETUP" ] || source_setup "$NAV_SETUP"
}

# A catkin setup.bash, sourced without arguments: `source` would hand it the caller's, which its
# _setup_util.py parses (./dev.sh demo --help would reach it).
source_setup() {
  local file=$1
  set --
  # setup.bash reads unset variables: not under `set -u`.
  set +u
  # shellcheck disable=SC1090
  source "$file"
  set -u
}

setup() {
  ensure_apt "${APT_PACKAGES[@]}"
  ensure_venv
  resolve_navigation
  ensure_workspace
}

in_workspace() {
  source_setup "$ROOT/.ws/devel/setup.bash"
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
  local argument
  for argument in "$@"; do
    if [ "$argument" = move_base:=real ] && ! rospack find move_base >/dev/null 2>&1; then
      log "move_base:=real needs the real navigation stack: ${NAV_SKIPPED:-move_base is not found}"
      exit 1
    fi
  done
  log "demo: the simulated AGR, move_base (its stand-in, or the real one with move_base:=real), pecc_node"
  log "beside them; by default EE, PECC-0 and PECC-cal on route RS at 1.15 x EE's energy (about a minute)"
  rosrun pecc_ros1 sim_demo "$@"
}

case "${1:-}" in
  setup) setup ;;
  test) setup; run_tests ;;
  demo) shift; setup; in_workspace run_demo "$@" ;;
  nav)
    ensure_apt "${APT_PACKAGES[@]}"
    resolve_navigation
    [ -z "$NAV_SKIPPED" ] || exit 1
    echo "$NAV_SETUP" ;;
  *) echo "usage: $0 demo [NAME:=VALUE ...]|test|setup|nav" >&2; exit 2 ;;
esac
