"""The imperfect-communication campaign's flights (scripts/campaign_network.py, docs/reliability.md),
in the package so that Dask workers import them by name: one flight of a scenario with a set of
link overrides, flown in-process with a 100 Hz log on the worker's disk, of which only the
haptic force tau is kept (as the reference's trace, or as its error against the reference's).
"""
import csv
import math
import os
import tempfile


def read_tau(path):
    """(t, tau_0, tau_1, tau_2) rows of a log.csv."""
    rows = []
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        it, ix = head.index("t"), head.index("tau_0")
        for row in r:
            rows.append((float(row[it]), float(row[ix]), float(row[ix + 1]), float(row[ix + 2])))
    return rows


def force_error(rows, ref):
    """RMS |tau - tau_ref| [N] over the common samples, and the RMS of |tau_ref| [N]."""
    n = min(len(rows), len(ref))
    if n == 0:
        return float("nan"), float("nan")
    se = sr = 0.0
    for a, b in zip(rows[:n], ref[:n]):
        if abs(a[0] - b[0]) > 1e-6:
            raise RuntimeError("log rows not on the same time grid: %g vs %g" % (a[0], b[0]))
        se += sum((a[k] - b[k]) ** 2 for k in (1, 2, 3))
        sr += sum(b[k] ** 2 for k in (1, 2, 3))
    return math.sqrt(se / n), math.sqrt(sr / n)


def fly_case(scenario, sets, reference=None, keep_trace=False):
    """One flight: {"summary": summary.json as a dict, and "force_error_rms_N", "force_ref_rms_N"
    against reference["trace"] when a reference is given, "trace" when keep_trace}. scenario: the
    scenario as a dict; sets: {dotted key: value} overrides."""
    from swarm_teleop.montecarlo import fly_in_process
    with tempfile.TemporaryDirectory(prefix="network_grid_") as d:
        log = os.path.join(d, "log.csv")
        s = fly_in_process(scenario, ["%s=%s" % kv for kv in sorted(sets.items())], log_path=log)
        trace = read_tau(log)
    out = {"summary": s}
    if reference is not None:
        out["force_error_rms_N"], out["force_ref_rms_N"] = force_error(trace, reference["trace"])
    if keep_trace:
        out["trace"] = trace
    return out
