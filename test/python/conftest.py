"""Shared fixtures of the Python module's tests (test/scripts/test_python.sh runs them with the
install space's swarm_teleop, after sourcing install/setup.sh)."""
import os

import pytest

import swarm_teleop.envs


@pytest.fixture(scope="session")
def scenarios():
    """The installed config/scenarios."""
    return swarm_teleop.envs.scenario_dir()


@pytest.fixture(scope="session")
def runner():
    """The installed scenario_runner executable."""
    here = os.path.dirname(os.path.abspath(swarm_teleop.__file__))
    for c in (os.path.join(here, "..", "..", "..", "swarm_teleop", "scenario_runner"),
              os.path.join(os.environ.get("SWARM_TELEOP_INSTALL", ""), "lib", "swarm_teleop", "scenario_runner")):
        if os.path.isfile(c) and os.access(c, os.X_OK):
            return os.path.abspath(c)
    pytest.fail("scenario_runner not found beside %s" % here)
