"""ensure(): the campaign scripts import swarm_teleop from this tree's install space when it has
one (else from the environment: install/setup.sh sourced), for this process and for the Dask
worker processes it starts (sys.path, which they inherit, and PYTHONPATH). The install space
first: the devel space's package is a shim that puts the source folder python/ at the front of
sys.path, where a worker would find a package without its native module."""
import os
import sys


def ensure():
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    site = os.path.join(here, "install", "swarm_teleop", "lib", "python3", "dist-packages")
    if os.path.isfile(os.path.join(site, "swarm_teleop", "__init__.py")):
        if site not in sys.path:
            sys.path.insert(0, site)
        os.environ["PYTHONPATH"] = site + (":" + os.environ["PYTHONPATH"] if os.environ.get("PYTHONPATH") else "")
