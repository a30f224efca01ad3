"""The derived series and the key numbers of figures.json, computed from a Run's plotted series.

distances(run)    {(i, j): ||x_i - x_j|| over run.t} for every pair (0-based ids) [m];
instants(run)     Fig. 9's three instants {"before", "in", "after"} [s];
key_numbers(run)  the dict written to figures.json: min / max inter-UAV distance [m], VP-UAV
                  tracking error per UAV [m], min E(k) and int f^T qdot dt [J], filter RMS / max
                  error [deg] (runner only, else null), start / final centroid (NED) [m], the
                  resolution of each number against the run's own reference (summary.json /
                  flight_report.json, copied under "reference"). Ids in the output are 1-based.
"""
import numpy as np


def distances(run):
    return {(i, j): np.linalg.norm(run.x[i] - run.x[j], axis=1) for i, j in run.scenario.pairs()}


def instants(run):
    """Fig. 9's three instants: before, in and after the passage (centroid North 1.5 edges before
    the obstacle, at it, 1.5 edges past it); without an obstacle the start, middle and end."""
    c = run.x.mean(axis=0)[:, 0]
    t = run.t
    on = run.scenario.obstacle_north_m()
    if on is None or not np.any(c >= on):
        return {"before": float(t[0]), "in": float(t[len(t) // 2]), "after": float(t[-1])}
    L = 1.5 * run.scenario.edge_m

    def first(cond, fallback):
        k = np.flatnonzero(cond)
        return float(t[k[0]]) if len(k) else fallback
    t_in = first(c >= on, float(t[len(t) // 2]))
    t_before = first(c >= on - L, float(t[0]))
    if t_before >= t_in:
        t_before = float(t[0])
    t_after = first((c >= on + L) & (t > t_in), float(t[-1]))
    return {"before": t_before, "in": t_in, "after": t_after}


def key_numbers(run):
    sc = run.scenario
    dist = distances(run)
    (pi, pj), dmin = min(((p, float(d.min())) for p, d in dist.items()), key=lambda z: z[1])
    kmin = int(np.argmin(dist[(pi, pj)]))
    out = {
        "source": run.source, "input": run.path, "frame": "NED (x North, y East, z Down); altitude = -z",
        "scenario": sc.name, "scenario_source": sc.source, "num_uavs": sc.n,
        "formation": sc.formation, "edge_m": sc.edge_m, "collision_distance_m": sc.d_c,
        "separation_distance_m": sc.d_s,
        "samples": {"uav_series": int(len(run.t)), "master_series": int(len(run.tm)),
                    "tracking_pairs_per_uav": [int(len(e)) for _, e in run.track]},
        "duration_s": float(run.t[-1] - run.t[0]),
        "min_interdistance_m": dmin,
        "min_interdistance_pair": [pi + 1, pj + 1],
        "min_interdistance_t_s": float(run.t[kmin]),
        "max_interdistance_m": max(float(d.max()) for d in dist.values()),
        "max_tracking_error_per_uav_m": {str(i + 1): float(e.max()) if len(e) else None
                                         for i, (_, e) in enumerate(run.track)},
        "min_energy_reservoir_J": float(run.E.min()),
        "master_energy_in_J": float(run.Ein[-1]),
        "min_energy_in_J": float(run.Ein.min()),
        "instants_s": instants(run),
        "start_centroid_ned_m": [float(v) for v in run.x[:, 0, :].mean(axis=0)],
        "final_centroid_ned_m": [float(v) for v in run.x[:, -1, :].mean(axis=0)],
    }
    out["max_tracking_error_m"] = max(v for v in out["max_tracking_error_per_uav_m"].values() if v is not None)
    if run.att is not None:
        _, truth, est = run.att
        err = np.degrees(est - truth)
        out["cf_rms_error_deg"] = float(np.sqrt(np.mean(err ** 2)))
        out["cf_max_error_deg"] = float(np.abs(err).max())
        out["cf_rms_error_per_uav_deg"] = {str(i + 1): float(np.sqrt(np.mean(err[i] ** 2))) for i in range(sc.n)}
    else:
        out["cf_rms_error_deg"] = None
    log_dt = float(np.median(np.diff(run.t)))
    exact100 = abs(log_dt - 0.01) < 1e-6
    out["resolution"] = (
        {"log_row_period_s": log_dt,
         "min_interdistance_m": ("exact: the runner samples its figures at 100 Hz, on the log ticks" if exact100 else
                                 "log rows every %.4g s; the runner's figures are at 100 Hz" % log_dt),
         "max_tracking_error_m": ("exact up to the log's 9 significant digits" if exact100 else
                                  "log rows every %.4g s; the runner's figures are at 100 Hz" % log_dt),
         "min_energy_reservoir_J": "log rows; the runner's minimum is over its master steps (2.5 kHz): >= it",
         "master_energy_in_J": "trapezoid of f.qdot over the log rows (runner: sum at the master rate), ~1-2 %",
         "cf_rms_error_deg": "over the log rows (runner: every attitude step, 500 Hz)"}
        if run.source == "runner" else
        {"min_interdistance_m": "odometry (tracker estimate) interpolated to 100 Hz; the truth file is the "
                                "simulator's truth at 100 Hz",
         "max_tracking_error_m": "odometry paired with the nearest VP stamp (< 10 ms) like flight_monitor, "
                                 "which pairs only with VPs already delivered",
         "min_energy_reservoir_J": "/master/state at 150 Hz, as flight_monitor",
         "master_energy_in_J": "/master/state energy_in_J, last message"})
    out["reference"] = run.reference
    out["notes"] = run.notes
    return out

