"""swarm_teleop: the project's Python package.

- swarm_teleop.msg, swarm_teleop.srv, swarm_teleop.cfg: the ROS messages, services and
  dynamic_reconfigure configs (generated).
- swarm_teleop.Sim, swarm_teleop.load_scenario: the simulator in-process (swarm_teleop.sim, over
  the native module swarm_teleop._sim), loaded on first use so that the messages need nothing
  more.
- Gymnasium environments swarm_teleop/TeleopPassage-v0 and swarm_teleop/TeleopTetrahedron-v0
  (swarm_teleop.envs): registered when gymnasium is imported, before or after this package;
  importing this package never imports gymnasium or NumPy itself.
docs/python.md is the reference.
"""
import importlib.abc as _abc
import importlib.util as _util
import sys as _sys

__all__ = ["Sim", "State", "load_scenario", "without_wall_times"]


def __getattr__(name):
    if name in __all__:
        from swarm_teleop import sim
        return getattr(sim, name)
    raise AttributeError("module 'swarm_teleop' has no attribute %r" % name)


def _register_envs():
    """swarm_teleop.envs registers the environments at the end of its import (idempotent)."""
    envs = _sys.modules.get("swarm_teleop.envs")
    if envs is None:
        import swarm_teleop.envs  # noqa: F401
    elif hasattr(envs, "register_envs"):
        envs.register_envs()
    # else: envs is being imported (it imported gymnasium) and registers once it is done


class _RegisterWhenGymnasiumLoads(_abc.MetaPathFinder):
    """Registers the environments right after gymnasium's own module has run (a one-shot hook)."""

    def find_spec(self, name, path=None, target=None):
        if name != "gymnasium":
            return None
        _sys.meta_path.remove(self)
        spec = _util.find_spec(name)
        if spec is not None and spec.loader is not None and hasattr(spec.loader, "exec_module"):
            run = spec.loader.exec_module

            def exec_module(module):
                run(module)
                _register_envs()
            spec.loader.exec_module = exec_module
        return spec


if "gymnasium" in _sys.modules:
    _register_envs()
elif _util.find_spec("gymnasium") is not None:
    _sys.meta_path.insert(0, _RegisterWhenGymnasiumLoads())
