#!/usr/bin/python3
"""bench_flight_report.py --dir OUT [--bag BAG]: the report of scripts/bench_flight.sh.

Reads what bench_flight.sh left in OUT:
  meta.txt           machine, window (wall time of sim_node's start + the flight's duration),
                     cyclictest's command, the master's thread priorities, flight.sh's status
  cyclictest.txt     cyclictest -q -m -p P -i 400 -D S -h 10000 (histogram + summary)
  proc_samples.txt   P (process: pid ppid exe cmdline), S (t pid utime stime VmRSS VmHWM
                     threads) and C (t + /proc/stat cpu line) records
  flight/flight.bag  /diagnostics of every loop (LoopDiagnostics), including the master's
                     "wake latency in flight" and the hop latencies "hop ... receipt / loop"
prints the tables and writes OUT/bench.json and OUT/bench.md. Figures only: never fails on
time (exit 1 only when an input is missing or unreadable).

Conventions: percentiles are nearest-rank and reported as the upper edge of their 1 us bin
(capped at the exact max), for cyclictest and for the nodes' LatencyHistogram alike. CPU is %
of ONE core over the window (delta utime+stime / CLK_TCK / delta t); VmRSS is the largest
sample in the window, VmHWM the peak of the process's life (last sample).
"""
import argparse
import json
import math
import os
import re
import sys


def read_meta(path):
    meta = {}
    with open(path) as f:
        for line in f:
            k, _, v = line.rstrip("\n").partition(" ")
            meta[k] = v
    return meta


def hist_percentile(hist, overflow, q, vmax):
    """hist: {bin_us: count} (bin k = [k, k+1) us). Nearest rank; upper bin edge capped at vmax."""
    n = sum(hist.values()) + overflow
    if n == 0:
        return float("nan")
    rank = max(1, int(math.ceil(q * n)))
    cum = 0
    for k in sorted(hist):
        cum += hist[k]
        if cum >= rank:
            return min(k + 1.0, vmax)
    return vmax  # in the overflow bins: above the histogram, the max is the only bound


def parse_cyclictest(path):
    res = {"ok": False}
    if not os.path.exists(path):
        res["error"] = "no cyclictest output"
        return res
    hist, summ = {}, {}
    text = open(path).read()
    for line in text.splitlines():
        m = re.match(r"^(\d+)\s+(\d+)\s*$", line)
        if m:
            hist[int(m.group(1))] = int(m.group(2))
            continue
        m = re.match(r"^# (Total|Min Latencies|Avg Latencies|Max Latencies|Histogram Overflows):\s+(\d+)", line)
        if m:
            summ[m.group(1)] = int(m.group(2))
    if "Max Latencies" not in summ:
        res["error"] = "no summary in cyclictest output: " + text.strip()[-300:]
        return res
    overflow = summ.get("Histogram Overflows", 0)
    vmax = float(summ["Max Latencies"])
    res.update(ok=True, samples=sum(hist.values()) + overflow, overflows=overflow,
               min_us=float(summ.get("Min Latencies", float("nan"))),
               avg_us=float(summ.get("Avg Latencies", float("nan"))), max_us=vmax,
               p50_us=hist_percentile(hist, overflow, 0.50, vmax),
               p99_us=hist_percentile(hist, overflow, 0.99, vmax),
               p999_us=hist_percentile(hist, overflow, 0.999, vmax),
               over_400us=sum(c for k, c in hist.items() if k >= 400) + overflow)
    return res


def fnum(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def read_diagnostics(bag_path, t0, t1):
    """Per status name: 'final' (last report), 'final_in_window' (last report <= t1 + 0.5 s),
    'at_start' (last report <= t0), 'series' [(t, values)] within the window."""
    import rosbag  # Debian's python3-rosbag (under /usr/bin/python3)
    out = {}
    with rosbag.Bag(bag_path) as bag:
        for _, msg, t in bag.read_messages(topics=["/diagnostics"]):
            ts = t.to_sec()
            for s in msg.status:
                d = out.setdefault(s.name, {"hardware_id": s.hardware_id, "series": []})
                vals = {kv.key: kv.value for kv in s.values}
                vals["_level"] = int(ord(s.level) if isinstance(s.level, (bytes, str)) else s.level)
                vals["_message"] = s.message
                d["final"] = vals
                if ts <= t1 + 0.5:
                    d["final_in_window"] = vals
                if ts <= t0:
                    d["at_start"] = vals
                if t0 <= ts <= t1 + 0.5:
                    d["series"].append((ts, vals))
    return out


def latency_keys(vals, label):
    return {"p50_us": fnum(vals.get(label + " p50 [us]")), "p99_us": fnum(vals.get(label + " p99 [us]")),
            "max_us": fnum(vals.get(label + " max [us]")), "samples": int(fnum(vals.get(label + " samples", 0)) or 0)}


def proc_name(exe, cmd):
    args = cmd.split()
    b = os.path.basename(exe)
    if b.startswith("python") and len(args) > 1 and os.path.basename(args[1]) in (
            "rosmaster", "roscore", "roslaunch", "rosout"):
        return os.path.basename(args[1])
    for a in args:
        if a.startswith("__log:="):
            base = os.path.basename(a[len("__log:="):])
            base = re.sub(r"-\d+\.log$", "", base)
            return "/" + base.replace("-", "/")
    for a in args:
        if a.startswith("__name:="):
            return "/" + a[len("__name:="):]
    if b.startswith("python") and len(args) > 1:
        return os.path.basename(args[1])
    if b == "bash" and len(args) > 1:
        return "bash " + os.path.basename(args[1] if not args[1].startswith("-") else args[-1])[:40]
    return b


def read_proc(path, t0, t1, clk_tck, period):
    procs, samples, cpu = {}, {}, []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "P" and len(parts) >= 4:
                procs[parts[1]] = {"pid": int(parts[1]), "ppid": int(parts[2]), "exe": parts[3],
                                   "cmd": " ".join(parts[4:])}
            elif parts[0] == "S" and len(parts) >= 8:
                samples.setdefault(parts[2], []).append(
                    (float(parts[1]), int(parts[3]) + int(parts[4]), int(parts[5]), int(parts[6]), int(parts[7])))
            elif parts[0] == "C" and len(parts) >= 6:
                cpu.append((float(parts[1]), [int(x) for x in parts[3:]]))
    lo, hi = t0 - period, t1 + period
    rows = []
    for pid, ss in samples.items():
        p = procs.get(pid, {"pid": int(pid), "exe": "?", "cmd": ""})
        win = [s for s in ss if lo <= s[0] <= hi]
        row = {"name": proc_name(p["exe"], p["cmd"]), "pid": int(pid), "exe": p["exe"], "cmd": p["cmd"][:200],
               "cpu_pct_one_core": float("nan"), "vmrss_max_kib": 0, "vmhwm_kib": max(x[3] for x in ss), "threads": max(x[4] for x in ss),
               "window_samples": len(win)}
        if len(win) >= 2 and win[-1][0] > win[0][0]:
            row["cpu_pct_one_core"] = 100.0 * (win[-1][1] - win[0][1]) / clk_tck / (win[-1][0] - win[0][0])
            row["cpu_s"] = (win[-1][1] - win[0][1]) / clk_tck
        if win:
            row["vmrss_max_kib"] = max(s[2] for s in win)
        rows.append(row)
    rows.sort(key=lambda r: -(r["cpu_pct_one_core"] if not math.isnan(r["cpu_pct_one_core"]) else -1))
    machine = {}
    cw = [c for c in cpu if lo <= c[0] <= hi]
    if len(cw) >= 2:
        a, b = cw[0][1], cw[-1][1]
        d = [y - x for x, y in zip(a, b)]
        total = sum(d[:8])  # user nice system idle iowait irq softirq steal (guest is in user)
        if total > 0:
            machine = {"busy_pct_all_cores": 100.0 * (total - d[3] - d[4]) / total,
                       "steal_pct_all_cores": 100.0 * d[7] / total if len(d) > 7 else float("nan"),
                       "span_s": cw[-1][0] - cw[0][0]}
    return rows, machine


def clean(o):
    """NaN / Inf -> None, so that bench.json is strict JSON."""
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [clean(v) for v in o]
    return o


def fmt(v, nd=1):
    if isinstance(v, str):
        return v
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, int):
        return str(v)
    return ("%." + str(nd) + "f") % v


def md_table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" if i == 0 else "---:" for i in range(len(header))) + "|"]
    for r in rows:
        out.append("| " + " | ".join(fmt(c) for c in r) + " |")
    return out


def load_window(d, bag_arg):
    """meta.txt's window and the bag; (meta, t0, t1, bag) or an error message."""
    meta_path = os.path.join(d, "meta.txt")
    if not os.path.exists(meta_path):
        return "%s missing (run scripts/bench_flight.sh)" % meta_path
    meta = read_meta(meta_path)
    if "window_start" not in meta or "window_end" not in meta:
        return "no measurement window in %s (the flight did not start?)" % meta_path
    bag = bag_arg or os.path.join(d, "flight", "flight.bag")
    if not os.path.exists(bag) and os.path.exists(bag + ".active"):
        return "only %s.active (rosbag killed?): run 'rosbag reindex' on it" % bag
    if not os.path.exists(bag):
        return "bag %s missing" % bag
    return meta, float(meta["window_start"]), float(meta["window_end"]), bag


def flight_verdict(d):
    verdict = "?"
    sp = os.path.join(d, "flight", "summary.txt")
    if os.path.exists(sp):
        for line in open(sp):
            if line.startswith("flight_monitor: ") and ("OK" in line or "FAIL" in line):
                verdict = line.strip()
    return verdict


def master_figures(diag):
    """The PSPM master loop's wake latency and hops (LoopDiagnostics in the bag)."""
    mname = next((n for n in diag if n.endswith("loop pspm_master")), None)
    if not mname:
        return {}
    m = diag[mname]
    fin = m.get("final", {})
    fiw = m.get("final_in_window", fin)
    st = m.get("at_start", {})
    p99s = [fnum(v.get("wake latency p99 [us]")) for _, v in m["series"]]
    return {
        "in_flight": latency_keys(fin, "wake latency in flight"),
        "loopstats_final": {"p50_us": fnum(fiw.get("wake latency p50 [us]")),
                            "p99_us": fnum(fiw.get("wake latency p99 [us]")),
                            "max_us": fnum(fiw.get("wake latency max [us]")),
                            "exec_max_us": fnum(fiw.get("exec max [us]")),
                            "iterations": int(fnum(fiw.get("iterations", 0))),
                            "overruns": int(fnum(fiw.get("overruns", 0))),
                            "missed_deadlines": int(fnum(fiw.get("missed deadlines", 0))),
                            "achieved_rate_hz": fnum(fiw.get("achieved rate [Hz]")),
                            "sched": fiw.get("SCHED_FIFO", "?"), "memory_locked": fiw.get("memory locked", "?")},
        "overruns_in_window": int(fnum(fiw.get("overruns", 0))) - int(fnum(st.get("overruns", 0))),
        "missed_in_window": int(fnum(fiw.get("missed deadlines", 0))) - int(fnum(st.get("missed deadlines", 0))),
        "iterations_in_window": int(fnum(fiw.get("iterations", 0))) - int(fnum(st.get("iterations", 0))),
        "worst_report_p99_us": max(p99s or [float("nan")]),
        "median_report_p99_us": sorted(p99s or [float("nan")])[len(m["series"]) // 2] if m["series"] else float("nan"),
        "reports_in_window": len(m["series"]),
        "feedback_hop_receipt": latency_keys(fin, "hop feedback->master receipt"),
        "feedback_hop_loop": latency_keys(fin, "hop feedback->master loop"),
    }


def vp_hops(diag):
    vps = {}
    for n in sorted(diag):
        mm = re.match(r"^/?(uav\d+)/vp_node: loop vp$", n)
        if mm:
            fin = diag[n].get("final", {})
            vps[mm.group(1)] = {"receipt": latency_keys(fin, "hop /master/q->vp receipt"),
                                "loop": latency_keys(fin, "hop /master/q->vp loop")}
    return vps


def loop_figures(diag):
    loops = []
    for n in sorted(diag):
        v = diag[n].get("final_in_window") or diag[n].get("final", {})
        if "wake latency p99 [us]" not in v:
            continue
        s0 = diag[n].get("at_start", {})
        loops.append({"name": n, "nominal_hz": fnum(v.get("nominal rate [Hz]")),
                      "achieved_hz": fnum(v.get("achieved rate [Hz]")),
                      "p99_us": fnum(v.get("wake latency p99 [us]")), "max_us": fnum(v.get("wake latency max [us]")),
                      "exec_max_us": fnum(v.get("exec max [us]")),
                      "overruns": int(fnum(v.get("overruns", 0))),
                      "overruns_in_window": int(fnum(v.get("overruns", 0))) - int(fnum(s0.get("overruns", 0))),
                      "missed": int(fnum(v.get("missed deadlines", 0))),
                      "missed_in_window": int(fnum(v.get("missed deadlines", 0))) - int(fnum(s0.get("missed deadlines", 0))),
                      "sched": v.get("SCHED_FIFO", "?")})
    return loops


def md_header(r):
    meta, machine, sampler = r["meta"], r["machine"], r["sampler"]
    return [
        "# ROS flight benchmark: %s, %s s flight, %s (%s cores), kernel %s, %s" % (
            meta.get("scenario"), meta.get("duration_s"), meta.get("date_utc"), meta.get("nproc"), meta.get("kernel"),
            "root" if meta.get("root") == "1" else "NOT root (no SCHED_FIFO: not real-time figures)"),
        "",
        "Window: %.1f s from sim_node's start (wall time). Flight: %s. Machine load in the window: %s %% of "
        "all cores busy, steal %s %%." % (r["window_s"], r["flight_verdict"], fmt(machine.get("busy_pct_all_cores")),
                                          fmt(machine.get("steal_pct_all_cores"))),
        "The sampler (bench_flight.sh's shell reading /proc; its 5-s process scans excluded) used %s %% of "
        "one core." % fmt(sampler.get("cpu_pct_one_core")),
        "Machine speed: %s %s; CPU %s." % (meta.get("machine_speed_uav_s_per_s", "?"),
                                          "UAV-s per wall-s (scenario_runner, swarm.yaml, N = 256, one core, before the flight)",
                                          meta.get("cpu", "?")),
        "cyclictest: `%s`; master threads: %s (loop thread = the highest); build lock %s." % (
            meta.get("cyclictest_cmd", "?"), meta.get("master_threads", "?").strip(), meta.get("build_lock", "?")),
        ""]


def md_wake_latency(r):
    ct, master = r["cyclictest"], r["master"]
    rows = []
    if ct.get("ok"):
        rows.append(["cyclictest (same priority, interval, window)", ct["p50_us"], ct["p99_us"], ct.get("p999_us"),
                     ct["max_us"], ct["samples"], "%d wakes >= 400 us late" % ct["over_400us"], "–"])
    else:
        rows.append(["cyclictest: " + ct.get("error", "failed")[:80], None, None, None, None, None, None, None])
    if master:
        f = master["in_flight"]
        ls = master["loopstats_final"]
        rows.append(["pspm_master, whole flight (wake latency in flight)", f["p50_us"], f["p99_us"], None, f["max_us"],
                     f["samples"], "%d (window)" % master["overruns_in_window"],
                     "%d (window)" % master["missed_in_window"]])
        rows.append(["pspm_master, LoopDiagnostics final (newest 4096 wakes; max since start)", ls["p50_us"],
                     ls["p99_us"], None, ls["max_us"], ls["iterations"], "%d (total)" % ls["overruns"],
                     "%d (total)" % ls["missed_deadlines"]])
        rows.append(["pspm_master, LoopDiagnostics p99 per report: median / worst", None,
                     "%s / %s" % (fmt(master["median_report_p99_us"]), fmt(master["worst_report_p99_us"])), None, None,
                     master["reports_in_window"], None, None])
    return (["## Wake latency at 2.5 kHz (400 us), beside cyclictest", ""] +
            md_table(["", "p50 [us]", "p99 [us]", "p99.9 [us]", "max [us]", "samples", "overruns", "missed"], rows) + [""])


def md_hops(r):
    rows = []
    if r["master"]:
        h, l = r["master"]["feedback_hop_receipt"], r["master"]["feedback_hop_loop"]
        rows.append(["uav*/feedback -> pspm_master (all UAVs)", h["p50_us"], h["p99_us"], h["max_us"], l["p50_us"],
                     l["p99_us"], l["max_us"], h["samples"]])
    for u, v in r["vp_hops"].items():
        h, l = v["receipt"], v["loop"]
        rows.append(["/master/q -> %s/vp_node" % u, h["p50_us"], h["p99_us"], h["max_us"], l["p50_us"], l["p99_us"],
                     l["max_us"], h["samples"]])
    return (["## Message hops (header stamp -> roscpp receipt / -> handled in the receiving loop)", ""] +
            md_table(["hop", "receipt p50 [us]", "p99", "max", "in loop p50 [us]", "p99", "max", "samples"], rows) + [""])


def md_processes(r):
    procs = r["processes"]
    rows = []
    tot_cpu = 0.0
    for p in procs:
        c = p["cpu_pct_one_core"]
        if not math.isnan(c):
            tot_cpu += c
        if p["name"].startswith("bash") or p["name"] in ("ip", "sleep", "tr", "flock"):
            if math.isnan(c) or c < 0.5:
                continue  # the shells of flight.sh / netns_run.sh: nothing to report
        rows.append([p["name"], p["pid"], c, p["vmrss_max_kib"] / 1024.0, p["vmhwm_kib"] / 1024.0, p["threads"]])
    rows.append(["total (all sampled processes)", "", tot_cpu, sum(p["vmrss_max_kib"] for p in procs) / 1024.0,
                 sum(p["vmhwm_kib"] for p in procs) / 1024.0, sum(p["threads"] for p in procs)])
    return (["## CPU and memory per process (CPU: % of one core over the window)", ""] +
            md_table(["process", "pid", "CPU %", "VmRSS max [MiB]", "VmHWM [MiB]", "threads"], rows) + [""])


def md_loops(r):
    rows = [[lp["name"], lp["nominal_hz"], lp["achieved_hz"], lp["p99_us"], lp["max_us"], lp["exec_max_us"],
             "%d / %d" % (lp["overruns_in_window"], lp["overruns"]), "%d / %d" % (lp["missed_in_window"], lp["missed"]),
             lp["sched"]] for lp in r["loops"]]
    return (["## Every loop (LoopDiagnostics, last report in the window)", ""] +
            md_table(["loop", "nominal Hz", "achieved Hz", "p99 [us]", "max [us]", "exec max [us]",
                      "overruns window / total", "missed window / total", "SCHED_FIFO"], rows))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dir", required=True)
    ap.add_argument("--bag", default=None)
    a = ap.parse_args()
    d = a.dir
    w = load_window(d, a.bag)
    if isinstance(w, str):
        print("bench_flight_report: " + w, file=sys.stderr)
        return 1
    meta, t0, t1, bag = w
    clk = int(meta.get("clk_tck", "100"))
    period = float(meta.get("sample_period_s", "1"))
    diag = read_diagnostics(bag, t0, t1)
    procs, machine = read_proc(os.path.join(d, "proc_samples.txt"), t0, t1, clk, period)
    sampler = {}
    sv = meta.get("sampler_cpu_ticks", "").split()
    if len(sv) >= 5 and float(sv[4]) > 0:
        sampler = {"cpu_pct_one_core": 100.0 * int(sv[0]) / clk / float(sv[4])}
    result = {"sampler": sampler, "meta": meta, "window_s": t1 - t0, "flight_verdict": flight_verdict(d),
              "cyclictest": parse_cyclictest(os.path.join(d, "cyclictest.txt")), "master": master_figures(diag),
              "vp_hops": vp_hops(diag), "loops": loop_figures(diag), "processes": procs, "machine": machine}
    text = "\n".join(md_header(result) + md_wake_latency(result) + md_hops(result) + md_processes(result) +
                     md_loops(result)) + "\n"
    print(text)
    with open(os.path.join(d, "bench.md"), "w") as f:
        f.write(text)
    with open(os.path.join(d, "bench.json"), "w") as f:
        json.dump(clean(result), f, indent=1, default=str)
    print("bench_flight_report: wrote %s and %s" % (os.path.join(d, "bench.json"), os.path.join(d, "bench.md")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
