"""swarm_teleop.Sim: the simulator in-process, over the units scenario_runner flies.

    sim = Sim("config/scenarios/square_passage.yaml", overrides={"seed": 3})
    state = sim.step(0.02, hand_target_m=(0.035, 0.0, 0.0))   # 20 physics steps at 1 kHz
    summary = sim.run()                                       # to the end: summary.json as a dict

A scenario is a YAML file or a dict with the file's keys (docs/scenarios.md); overrides are
scenario_runner's --set (a dict {dotted key: value} or a list of "key=value" strings); plant
files are its --plant. Bad input raises ValueError naming the key, with the runner's message.
The world frame is NED and the device frame the master's mapping (x North, y East, z Down);
every array's name carries its frame and unit (docs/python.md).
"""
import json
import os
import re
import shutil
import tempfile

import numpy as np

from swarm_teleop import _sim

DICT_SOURCE = "<dict>"  # how a scenario given as a dict is named in error messages


def _override_strings(overrides):
    """scenario_runner's --set strings from a dict {key: value} or an iterable of "k=v"."""
    if overrides is None:
        return []
    if isinstance(overrides, dict):
        out = []
        for k, v in overrides.items():
            if not isinstance(k, str) or not k:
                raise ValueError("overrides: a key must be a non-empty dotted string, not %r" % (k,))
            out.append("%s=%s" % (k, v if isinstance(v, str) else json.dumps(v, allow_nan=False)))
        return out
    out = list(overrides)
    for o in out:
        if not isinstance(o, str) or "=" not in o:
            raise ValueError("overrides: expected 'key=value', not %r" % (o,))
    return out


def _formation_file_absolute(d, base_dir):
    """A dict's uavs.formation.file relative to base_dir, as the YAML file's would be to its folder."""
    f = d.get("uavs", {}).get("formation", {}) if isinstance(d.get("uavs"), dict) else {}
    if isinstance(f, dict) and isinstance(f.get("file"), str) and not os.path.isabs(f["file"]):
        d = json.loads(json.dumps(d))
        d["uavs"]["formation"]["file"] = os.path.join(base_dir, f["file"])
    return d


def load_scenario(scenario, overrides=None, plant=None, base_dir=None):
    """The validated scenario (an opaque _sim.Scenario) from a file or a dict."""
    sets = _override_strings(overrides)
    plants = [os.fspath(p) for p in ([plant] if isinstance(plant, (str, os.PathLike)) else (plant or []))]
    if isinstance(scenario, dict):
        tmp = tempfile.mkdtemp(prefix="swarm_teleop_scenario_")
        path = os.path.join(tmp, "scenario.yaml")
        try:
            d = _formation_file_absolute(scenario, os.path.abspath(base_dir or os.getcwd()))
            with open(path, "w") as f:
                json.dump(d, f, allow_nan=False)  # JSON is YAML
            return _sim.load_scenario(path, sets, plants)
        except ValueError as e:
            raise ValueError(str(e).replace(path, DICT_SOURCE)) from None
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    if not isinstance(scenario, (str, os.PathLike)):
        raise ValueError("scenario: a YAML file's path or a dict, not %s" % type(scenario).__name__)
    return _sim.load_scenario(os.fspath(scenario), sets, plants)


State = _sim.State  # the run's state between steps; docs/python.md lists its attributes


class Sim:
    """One run of a scenario. Not for use from two threads at once; several Sims step in
    parallel threads (the GIL is released while stepping)."""

    def __init__(self, scenario, overrides=None, plant=None, log_path=None, log_rate_hz=100.0, base_dir=None):
        self.scenario = load_scenario(scenario, overrides, plant, base_dir)
        self._run = _sim.Run(self.scenario, None if log_path is None else os.fspath(log_path), float(log_rate_hz))
        self._summary = None
        self._steps_of = {}

    # --- what the scenario is
    @property
    def num_uavs(self):
        return self.scenario.num_uavs

    @property
    def duration_s(self):
        return self.scenario.duration_s

    @property
    def physics_hz(self):
        return self.scenario.physics_hz

    @property
    def t_s(self):
        """The plant's simulated time [s]."""
        return self._run.t_s

    @property
    def done(self):
        return self._run.done

    # --- stepping
    def physics_steps_of(self, dt_s):
        """dt_s as a whole number (>= 1) of physics steps; ValueError otherwise."""
        k = self._steps_of.get(dt_s)
        if k is None:
            n = float(dt_s) * self.scenario.physics_hz
            k = int(round(n)) if np.isfinite(n) else 0
            if k < 1 or abs(n - k) > 1e-6 * max(1.0, n):
                raise ValueError("dt_s = %r s is not a whole number (>= 1) of physics steps of %g s"
                                 % (dt_s, 1.0 / self.scenario.physics_hz))
            self._steps_of[dt_s] = k
        return k

    def step(self, dt_s, hand_target_m=None):
        """Advances dt_s (a whole number of physics steps; less at the end) with the hand pulling
        to hand_target_m (device frame [m], 3 values each in [-0.2, 0.2]) or, when None, to the
        scenario's operator script. Returns the State. ValueError on a bad dt_s or target (the
        run is then unchanged), RuntimeError once the run has reached its end."""
        return self._run.step_state(self.physics_steps_of(dt_s), hand_target_m)

    def set_hand_target(self, hand_target_m):
        """The hand's target from now on (None: the script's); ValueError on a bad target."""
        if hand_target_m is None:
            self._run.clear_hand_target()
            return
        q = np.asarray(hand_target_m, dtype=float).reshape(-1)
        if q.shape != (3,) or not self._run.set_hand_target(float(q[0]), float(q[1]), float(q[2])):
            raise ValueError("hand_target_m = %r: expected 3 finite values, each in [-0.2, 0.2] m (device frame)"
                             % (hand_target_m,))

    def state(self):
        """The State now (a copy; its arrays are made when read)."""
        return self._run.state()

    def run(self):
        """Flies to the end with the scripted hand and returns the summary (summary.json as a dict)."""
        self._run.clear_hand_target()
        self._run.run_to_end()
        return self.summary()

    def summary(self):
        """summary.json as a dict: the whole run once done, else the run so far. Ends the run
        (and closes its log); later calls return the same dict."""
        if self._summary is None:
            self._summary = json.loads(self._run.finish())
        return self._summary

    def close(self):
        if self._summary is None:
            self.summary()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


_WALL_KEY = re.compile(r"wall")


def without_wall_times(summary):
    """summary with every wall-clock figure removed (the keys that differ between two equal runs)."""
    if isinstance(summary, dict):
        return {k: without_wall_times(v) for k, v in summary.items()
                if not _WALL_KEY.search(k) and k != "uav_seconds_per_wall_second"}
    if isinstance(summary, list):
        return [without_wall_times(v) for v in summary]
    return summary
