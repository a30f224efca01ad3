"""What the figures need from a scenario (formation, bounds, obstacles), in NED and SI units.

Scenario(params, n_uavs, source) reads a scenario mapping: the "params" of a runner's
summary.json or a scenario YAML (load_yaml). Keys it does not find take the runner's defaults
(DEFAULTS, WALL_DEFAULTS; docs/scenarios.md). Obstacle positions are NED [m] as in the scenario
files (center_ned_m, point_ned_m, normal_ned, z_min_ned_m / z_max_ned_m; north_m / *_east_m for a
wall); UAV ids in control / sensing (N_t, N_s) are 1-based.
"""
import math
import os

import numpy as np

from . import InputError

# The runner's defaults for the keys this tool reads (docs/scenarios.md), for a scenario YAML.
DEFAULTS = {"edge_m": 2.0, "spacing_m": 2.0, "collision_distance_m": 0.7, "separation_distance_m": 4.0,
            "E_max": 1.0, "E0": 0.5, "lambda": 20.0}
WALL_DEFAULTS = {"thickness_m": 0.2, "center_east_m": 0.0, "half_length_m": 8.0, "height_m": 4.0,
                 "gap_center_east_m": 0.0}


def dotted_get(d, path, default=None):
    """d["a"]["b"]... for path "a.b..."; default where a key is missing or null."""
    for k in path.split("."):
        if not isinstance(d, dict) or k not in d or d[k] is None:
            return default
        d = d[k]
    return d


def _ids(v, n):
    if v is None or v == "all":
        return list(range(1, n + 1))
    return [int(i) for i in v]


def load_yaml(path):
    try:
        import yaml
    except ImportError:
        raise InputError("--scenario-file needs python3-yaml (PyYAML)")
    if not os.path.isfile(path):
        raise InputError("scenario file not found: %s" % path)
    with open(path) as f:
        try:
            d = yaml.safe_load(f)
        except yaml.YAMLError as e:
            raise InputError("%s: not valid YAML: %s" % (path, e))
    if not isinstance(d, dict):
        raise InputError("%s: not a scenario (a mapping expected)" % path)
    return d


class Scenario:
    """What the figures need from a scenario: formation, bounds and obstacles (NED, SI)."""

    def __init__(self, params, n_uavs, source):
        self.source = source
        self.name = params.get("name", "?")
        self.n = n_uavs
        self.formation = dotted_get(params, "uavs.formation.type", "square")
        # The formation's scale: square/tetrahedron edge, ring/grid spacing (Fig. 8's 5 % line, Fig. 9's instants).
        self.edge_m = float(dotted_get(params, "uavs.formation.edge_m", DEFAULTS["edge_m"]) if self.formation in (
            "square", "tetrahedron") else dotted_get(params, "uavs.formation.spacing_m", DEFAULTS["spacing_m"]))
        self.d_c = float(dotted_get(params, "vp.collision_distance_m", DEFAULTS["collision_distance_m"]))
        self.d_s = float(dotted_get(params, "vp.separation_distance_m", DEFAULTS["separation_distance_m"]))
        e_max = dotted_get(params, "pspm.E_max", DEFAULTS["E_max"])
        self.E_max = float(e_max[0] if isinstance(e_max, list) else e_max)
        self.lam = float(dotted_get(params, "teleop.lambda", DEFAULTS["lambda"]))
        self.control = _ids(dotted_get(params, "sets.control"), n_uavs)
        self.sensing = _ids(dotted_get(params, "sets.sensing"), n_uavs)
        self.obstacles = []
        for k, o in enumerate(params.get("obstacles") or []):
            if not isinstance(o, dict) or "type" not in o:
                raise InputError("%s: obstacles[%d] has no type" % (source, k))
            o = dict(o)
            if o["type"] == "wall_with_gap":
                for key in ("north_m", "gap_width_m"):
                    if key not in o:
                        raise InputError("%s: obstacles[%d].%s is required" % (source, k, key))
                for key, v in WALL_DEFAULTS.items():
                    o.setdefault(key, v)
            elif o["type"] == "box":
                o.setdefault("center_ned_m", [0, 0, 0])
                o.setdefault("half_extents_m", [0.5, 0.5, 0.5])
                o.setdefault("yaw_deg", 0.0)
                if not isinstance(o["half_extents_m"], list):
                    o["half_extents_m"] = [o["half_extents_m"]] * 3
            elif o["type"] in ("sphere", "cylinder"):
                o.setdefault("center_ned_m", [0, 0, 0])
                o.setdefault("z_min_ned_m", -4.0)
                o.setdefault("z_max_ned_m", 0.0)
            elif o["type"] == "plane":
                o.setdefault("point_ned_m", [0, 0, 0])
                o.setdefault("normal_ned", [0, 0, -1])
            self.obstacles.append(o)

    def pairs(self):
        return [(i, j) for i in range(self.n) for j in range(i + 1, self.n)]

    def nominal_distances(self, x0):
        """Nominal inter-UAV distances [(label, value)]: square edge and diagonal, tetrahedron edge;
        other formations: the distinct distances of the start positions x0 (N, 3)."""
        if self.formation == "square":
            return [("nominal edge %.2f m" % self.edge_m, self.edge_m),
                    ("nominal diagonal %.2f m" % (self.edge_m * math.sqrt(2)), self.edge_m * math.sqrt(2))]
        if self.formation == "tetrahedron":
            return [("nominal edge %.2f m" % self.edge_m, self.edge_m)]
        d = sorted({round(float(np.linalg.norm(x0[i] - x0[j])), 2) for i, j in self.pairs()})
        return [("start distance %.2f m" % v, v) for v in d[:2]]

    def graph_pairs(self, x0):
        """Pairs drawn as the formation's lines in Fig. 9: all pairs up to 4 UAVs (K4), else the
        pairs at the smallest start distance (the neighbours of ring/grid)."""
        if self.n <= 4:
            return self.pairs()
        d = {(i, j): float(np.linalg.norm(x0[i] - x0[j])) for i, j in self.pairs()}
        m = min(d.values())
        return [p for p, v in d.items() if v <= 1.05 * m]

    def obstacle_north_m(self):
        """North of the first obstacle that is not a plane (where "in the passage" is)."""
        for o in self.obstacles:
            if o["type"] == "wall_with_gap":
                return float(o["north_m"])
            if o["type"] in ("box", "sphere", "cylinder"):
                return float(o["center_ned_m"][0])
        return None

