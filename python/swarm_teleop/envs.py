"""Gymnasium environments in which the agent is the human operator at the haptic device.

    import gymnasium as gym, swarm_teleop
    env = gym.make("swarm_teleop/TeleopPassage-v0")
    obs, info = env.reset(seed=1)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

swarm_teleop/TeleopPassage-v0: experiment 1 (config/scenarios/square_passage.yaml), a 2 m square
of 4 UAVs to be flown through the 2.5 m gap of a wall. swarm_teleop/TeleopTetrahedron-v0:
experiment 2 (tetrahedron_ground_obstacle.yaml), a tetrahedron over a 1.3 m box on the ground.
The whole stack flies as in scenario_runner (sensors, filters, the three control layers, the
Safe Module, PSPM, the network); the agent only moves the hand's target.

Action: the hand's target, device frame [m] (x North, y East, z Down, as the master maps it),
inside the device's cube (each component in [-half_edge, half_edge], 0.06 m). The simulated
hand pulls the device towards it (HumanHand: 150 N/m, 4 N s/m), as a person's hand would.
Control period: 0.02 s (50 Hz, 20 physics steps).

Observation (float32, 17): device q [m] (3), q_dot [m/s] (3), and the force the operator feels,
the master's tau of eq. (16) [N] (3); the team's centroid relative to the goal [m] (3, NED) and
its velocity [m/s] (3, NED); the nearest obstacle to any UAV centre (walls, boxes; not the floor)
[m], at most 10; the formation error, max over G of | |x_i - x_j| - d_des | [m].

Reward per step: 1 per metre of progress of the centroid towards the goal, minus 10 per new
contact event (UAV-UAV or UAV-obstacle, the floor included) and 10 per new separation episode,
minus 0.001 per N^2 of the hand's force (effort); plus 10 once the team is through.
Terminated: through (every UAV past the scenario's pass line), or a contact, or a separation.
Truncated: at the scenario's duration (30 s).

reset(seed=s) is deterministic: s modulo (2e9 + 1) is the scenario's seed (every sensor-noise
and network stream; without s, one is drawn from the environment's generator), and with randomize=True (gym.make(..., randomize=True)) it also draws the start
(+-1 m North, +-1.5 m East) and, in the passage, the gap's position (+-1 m East), from s.
info holds the state's figures (t_s, contacts, separations, takeovers, through).
"""
import copy
import math
import os

import numpy as np

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as e:  # the environments need gymnasium; the simulator does not
    raise ImportError("swarm_teleop.envs needs gymnasium (make deps installs it in the project's "
                      "virtual environment; docs/python.md)") from e

import yaml

_sim = None  # swarm_teleop._sim, imported by the first environment

CONTROL_PERIOD_S = 0.02
OBSTACLE_DISTANCE_CAP_M = 10.0
GOAL_BEYOND_LINE_M = 1.5
CONTACT_PENALTY = 10.0
SEPARATION_PENALTY = 10.0
EFFORT_WEIGHT = 0.001
THROUGH_BONUS = 10.0
MAX_SCENARIO_SEED = 2000000000  # a scenario's seed is in [0, 2e9]


def scenario_dir():
    """config/scenarios of the installed package (or of the source tree when run from it)."""
    here = os.path.dirname(os.path.abspath(__file__))
    candidates = [os.environ.get("SWARM_TELEOP_SCENARIOS", ""),
                  os.path.join(here, "..", "..", "..", "..", "share", "swarm_teleop", "config", "scenarios"),
                  os.path.join(here, "..", "..", "config", "scenarios")]
    for c in candidates:
        if c and os.path.isfile(os.path.join(c, "square_passage.yaml")):
            return os.path.abspath(c)
    try:
        import rospkg
        return os.path.join(rospkg.RosPack().get_path("swarm_teleop"), "config", "scenarios")
    except Exception:
        raise FileNotFoundError("config/scenarios of swarm_teleop not found: source install/setup.sh, "
                                "or set SWARM_TELEOP_SCENARIOS")


class TeleopEnv(gym.Env):
    """The operator's task of one scenario file; see the module's doc for the spaces and reward."""

    metadata = {"render_modes": []}

    def __init__(self, scenario_file, randomize=False, overrides=None, gap=False):
        from swarm_teleop.sim import Sim  # the native module, loaded here and not at registration
        self._Sim = Sim
        global _sim
        from swarm_teleop import _sim
        path = scenario_file if os.path.isabs(scenario_file) else os.path.join(scenario_dir(), scenario_file)
        with open(path) as f:
            self._base = yaml.safe_load(f)
        self._base_dir = os.path.dirname(path)
        self._overrides = dict(overrides or {})
        self._randomize = bool(randomize)
        self._gap = gap
        probe = Sim(self._base, overrides=self._overrides, base_dir=self._base_dir, log_rate_hz=0)
        probe.close()
        h = probe.scenario.device_half_edge_m
        self._line = probe.scenario.pass_line_north_m
        if not math.isfinite(self._line):
            raise ValueError("%s: the environment needs report.pass_line_north_m (where 'through' is)" % path)
        probe.physics_steps_of(CONTROL_PERIOD_S)  # the scenario's physics rate divides the control period
        self.action_space = spaces.Box(-h, h, shape=(3,), dtype=np.float32)
        self._low, self._high = self.action_space.low.astype(np.float64), self.action_space.high.astype(np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(17,), dtype=np.float32)
        self.sim = None

    # --- the episode's scenario
    def _scenario(self, seed):
        d = copy.deepcopy(self._base)
        d["seed"] = int(seed)
        start = list(d["uavs"]["start_ned_m"])
        gap_e = 0.0
        if self._randomize:
            rng = np.random.default_rng(seed)
            start[0] += float(rng.uniform(-1.0, 1.0))
            start[1] += float(rng.uniform(-1.5, 1.5))
            if self._gap:
                gap_e = float(rng.uniform(-1.0, 1.0))
                for o in d["obstacles"]:
                    if o.get("type") == "wall_with_gap":
                        o["gap_center_east_m"] = round(o.get("gap_center_east_m", 0.0) + gap_e, 4)
                        gap_e = o["gap_center_east_m"]
            d["uavs"]["start_ned_m"] = [round(v, 4) for v in start]
        elif self._gap:
            gap_e = next((o.get("gap_center_east_m", 0.0) for o in d["obstacles"] if o.get("type") == "wall_with_gap"), 0.0)
        self._goal = np.array([self._line + GOAL_BEYOND_LINE_M, gap_e, start[2]])
        return d

    def _observe(self, s):
        """The observation (see the module's doc) and the centroid's distance to the goal [m]."""
        return _sim.operator_observation(s, self._goal, OBSTACLE_DISTANCE_CAP_M)

    @staticmethod
    def _info(s, through):
        return {"t_s": s.t_s, "contacts": s.contacts_uav_uav + s.contacts_uav_obstacle,
                "separations": s.separations, "takeovers": s.takeovers, "through": through}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(0, MAX_SCENARIO_SEED + 1))
        seed = int(seed) % (MAX_SCENARIO_SEED + 1)  # the scenario's seed range
        if self.sim is not None:
            self.sim.close()
        self.sim = self._Sim(self._scenario(seed), overrides=self._overrides, base_dir=self._base_dir, log_rate_hz=0)
        s = self.sim.state()
        obs, self._dist = self._observe(s)
        self._contacts, self._separations, self._through = 0, 0, False
        return obs, self._info(s, False)

    def step(self, action):
        if self.sim is None:
            raise RuntimeError("step() before reset()")
        a = np.minimum(np.maximum(np.asarray(action, dtype=np.float64).reshape(3), self._low), self._high)
        s = self.sim.step(CONTROL_PERIOD_S, hand_target_m=a)
        obs, dist = self._observe(s)
        contacts = s.contacts_uav_uav + s.contacts_uav_obstacle
        seps = s.separations
        through = s.min_north_m > self._line
        f = s.hand_force_N
        reward = (self._dist - dist) - CONTACT_PENALTY * (contacts - self._contacts) \
            - SEPARATION_PENALTY * (seps - self._separations) - EFFORT_WEIGHT * float(f @ f)
        if through and not self._through:
            reward += THROUGH_BONUS
        self._dist, self._contacts, self._separations, self._through = dist, contacts, seps, through
        terminated = through or contacts > 0 or seps > 0
        truncated = s.done and not terminated
        return obs, float(reward), terminated, truncated, self._info(s, through)

    def close(self):
        if self.sim is not None:
            self.sim.close()
            self.sim = None


def register_envs():
    """Registers the environments with gymnasium (idempotent)."""
    for env_id, kwargs in (("swarm_teleop/TeleopPassage-v0", {"scenario_file": "square_passage.yaml", "gap": True}),
                           ("swarm_teleop/TeleopTetrahedron-v0", {"scenario_file": "tetrahedron_ground_obstacle.yaml"})):
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="swarm_teleop.envs:TeleopEnv", kwargs=kwargs,
                         max_episode_steps=None, disable_env_checker=False)


register_envs()
