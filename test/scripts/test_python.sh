#!/usr/bin/env bash
# The Python module's and the Gymnasium environments' tests (test/python, pytest), against the
# install space as a user meets it: install/setup.sh sourced, then `python3` must be the
# project's .venv (make deps) with gymnasium, and `import gymnasium, swarm_teleop` plus
# gym.make('swarm_teleop/TeleopPassage-v0') must work; then pytest.
#   test_python.sh PACKAGE_SOURCE_DIR JUNIT_XML_OUT
set -uo pipefail
src=$1 xml=$2
mkdir -p "$(dirname "$xml")"
# shellcheck disable=SC1091
. "$(dirname "$0")/junit.sh"
[ -f "$src/install/setup.sh" ] || junit_fail "$xml" python install_setup "install/setup.sh missing (colcon build first)"
set +u
# shellcheck disable=SC1091
COLCON_CURRENT_PREFIX=$src/install . "$src/install/setup.sh"
set -u
export SWARM_TELEOP_INSTALL=$src/install/swarm_teleop
py=$(command -v python3)
if [ "$py" != "$src/.venv/bin/python3" ]; then
  junit_fail "$xml" python venv_first_on_path "after install/setup.sh, python3 is $py, not $src/.venv/bin/python3 (make deps makes it)"
fi
if ! out=$(cd /tmp && python3 -c "import gymnasium as gym, swarm_teleop; gym.make('swarm_teleop/TeleopPassage-v0'); print(swarm_teleop.__file__)" 2>&1); then
  junit_fail "$xml" python import_and_make "$out"
fi
echo "test_python: $py, swarm_teleop from $out"
cd "$src/test/python" && exec python3 -m pytest -p no:cacheprovider -q -rA --junitxml="$xml" -o junit_suite_name=python .
