"""swarm_teleop: the project's Python package.

- swarm_teleop.msg, swarm_teleop.srv, swarm_teleop.cfg: the ROS messages, services and
  dynamic_reconfigure configs (generated).
- swarm_teleop.Sim, swarm_teleop.load_scenario: the simulator in-process (swarm_teleop.sim, over
  the native module swarm_teleop._sim), loaded on first use so that the messages need nothing
  more.
- Gymnasium environments swarm_teleop/TeleopPassage-v0 and swarm_teleop/TeleopTetrahedron-v0
  (swarm_teleop.envs), registered on import when gymnasium is installed.
docs/python.md is the reference.
"""
import importlib.util as _util

__all__ = ["Sim", "State", "load_scenario", "without_wall_times"]


def __getattr__(name):
    if name in __all__:
        from swarm_teleop import sim
        return getattr(sim, name)
    raise AttributeError("module 'swarm_teleop' has no attribute %r" % name)


if _util.find_spec("gymnasium") is not None:
    from swarm_teleop.envs import register_envs as _register_envs
    _register_envs()
