"""ensure(): `import swarm_teleop` works for the campaign scripts, from the environment
(install/setup.sh sourced) or else from this tree's install space, for this process and for the
worker processes it starts (PYTHONPATH)."""
import os
import sys


def ensure():
    try:
        import swarm_teleop.campaign  # noqa: F401
        return
    except ImportError:
        pass
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    site = os.path.join(here, "install", "swarm_teleop", "lib", "python3", "dist-packages")
    sys.path.insert(0, site)
    os.environ["PYTHONPATH"] = site + (":" + os.environ["PYTHONPATH"] if os.environ.get("PYTHONPATH") else "")
