#!/usr/bin/env bash
# The project's Python virtual environment, .venv in the source tree (make deps runs this after
# the Debian packages): Debian's /usr/bin/python3 with its site packages (numpy, rospy,
# matplotlib, pytest) plus what Debian lacks, from python/requirements-venv.txt (Gymnasium).
# Debian's system Python is left untouched. Idempotent: nothing is done when .venv already has
# every pinned package. Sourcing install/setup.sh puts .venv/bin first on PATH (docs/python.md).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv=$root/.venv req=$root/python/requirements-venv.txt
# Debian's packages that .venv must not shadow with its own copy (an older .venv installed one):
# Dask pickles tasks with cloudpickle, and a client and workers must have the same version.
shadow_debian() {
  local p
  for p in cloudpickle; do
    if "$venv/bin/python3" -c "import sys, $p; sys.exit(0 if $p.__file__.startswith('$venv/') else 1)" 2>/dev/null; then
      echo "deps: python venv $venv: removing its own $p (Debian's is used)"
      "$venv/bin/python3" -m pip uninstall --quiet --yes "$p"
    fi
  done
}
if [ -x "$venv/bin/python3" ] && "$venv/bin/python3" - "$req" <<'PY' 2>/dev/null
import sys
from importlib.metadata import version
for line in open(sys.argv[1]):
    line = line.split("#")[0].strip()
    if line:
        name, want = line.split("==")
        if version(name) != want:
            sys.exit(1)
PY
then
  shadow_debian
  echo "deps: python venv $venv: every pinned package present"
  exit 0
fi
echo "deps: python venv $venv: installing $(grep -cv '^\s*\(#\|$\)' "$req") pinned packages (python/requirements-venv.txt)"
[ -x "$venv/bin/python3" ] || /usr/bin/python3 -m venv --system-site-packages "$venv"
"$venv/bin/python3" -m pip install --quiet --disable-pip-version-check --no-input -r "$req"
shadow_debian
"$venv/bin/python3" -c "import gymnasium, numpy; print('deps: python venv: gymnasium %s over numpy %s' % (gymnasium.__version__, numpy.__version__))"
