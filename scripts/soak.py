#!/usr/bin/env python3
"""The soak (make soak, docs/reliability.md "Soak"): the ROS flight of the team pushed around the
soak course for a long time, with every process's memory sampled.

    soak.py [--mode lockstep|wall|both] [--duration 1800] [--prefix install] [--out out/soak]
            [--sample-s 10] [--asan]

For each mode it:
  * writes the course for --duration simulated seconds (scripts/soak_course.py);
  * runs test/ros/soak.test under rostest, inside a private network namespace
    (scripts/netns_run.sh), from the install tree --prefix. The flight monitor asserts: no
    takeover, no collision, E(k) >= 0, every loop at >= 95 % of its rate, tracking < 0.15 m;
  * samples the resident memory (VmRSS) of every process of the flight every --sample-s wall
    seconds and prints a progress line every minute;
  * reports per process the memory after the warm-up (the first 10 % of the flight, at least
    60 s) and at the end, the growth, and the slope of a least-squares line through the samples
    after the warm-up.

A C++ process of the project whose memory grows by more than LEAK_KB after the warm-up is a leak
and fails the soak, as does a failed flight check. Python processes (the monitor, rosmaster,
roslaunch) are reported only: their interpreters' heaps are not the project's code.
--asan: the install tree is an AddressSanitizer build (make soak-asan); every sanitizer report
(ASAN_OPTIONS log_path, LeakSanitizer's at each process's exit included) fails the soak and is
listed. The memory growth is then reported, not judged: ASan's quarantine holds freed memory.
Writes OUT/<mode>/{report.json, memory.csv} and OUT/report.md, OUT/memory.png.
"""
import argparse
import json
import os
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import soak_course  # noqa: E402
import yaml  # noqa: E402

LEAK_KB = 2048
SRC = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def children(root):
    """Every descendant pid of root (from /proc)."""
    kids = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % d) as f:
                st = f.read()
            ppid = int(st[st.rindex(")") + 2:].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        kids.setdefault(ppid, []).append(int(d))
    out, todo = [], [root]
    while todo:
        p = todo.pop()
        for c in kids.get(p, []):
            out.append(c)
            todo.append(c)
    return out


def describe(pid):
    """(name, rss_kB, is_project_cpp) of a process, or None when it is gone."""
    try:
        with open("/proc/%d/cmdline" % pid, "rb") as f:
            argv = [a.decode(errors="replace") for a in f.read().split(b"\0") if a]
        with open("/proc/%d/status" % pid) as f:
            rss = next((int(l.split()[1]) for l in f if l.startswith("VmRSS:")), None)
        with open("/proc/%d/environ" % pid, "rb") as f:
            env = dict(e.split(b"=", 1) for e in f.read().split(b"\0") if b"=" in e)
    except (OSError, ValueError):
        return None
    if not argv or rss is None:
        return None
    exe = argv[0]
    name = next((a.split(":=", 1)[1] for a in argv if a.startswith("__name:=")), None)
    ns = env.get(b"ROS_NAMESPACE", b"").decode().strip("/")
    if name is None:
        script = next((os.path.basename(a) for a in argv[1:3] if a.endswith(".py") or "/bin/ros" in a), None)
        name = script or os.path.basename(exe)
    key = "%s/%s" % (ns, name) if ns else name
    cpp = "/lib/swarm_teleop/" in exe and not exe.endswith(".py")
    return key, rss, cpp


def fit_slope(ts, vs):
    n = len(ts)
    if n < 2:
        return 0.0
    mt, mv = sum(ts) / n, sum(vs) / n
    den = sum((t - mt) ** 2 for t in ts)
    return sum((t - mt) * (v - mv) for t, v in zip(ts, vs)) / den if den > 0 else 0.0


def run_mode(mode, a, course):
    out = os.path.abspath(os.path.join(a.out, mode))
    subprocess.run(["rm", "-rf", out], check=True)
    os.makedirs(out)
    with open(os.path.join(out, "course.yaml"), "w") as f:
        yaml.safe_dump(course, f, sort_keys=False, default_flow_style=None, width=120)
    prefix = os.path.abspath(a.prefix)
    asan_dir = os.path.join(out, "asan")
    env_lines = ""
    if a.asan:
        os.makedirs(asan_dir)
        env_lines = "export ASAN_OPTIONS=log_path=%s/asan:detect_leaks=1:abort_on_error=0\n" % asan_dir
    inner = os.path.join(out, "inner.sh")
    with open(inner, "w") as f:
        f.write("#!/usr/bin/env bash\nCOLCON_CURRENT_PREFIX=%s . %s/setup.sh\n%s"
                "export ROS_HOSTNAME=localhost ROS_LOG_DIR=%s/ros_logs ROS_HOME=%s/ros_home\ncd %s\n"
                "exec rostest --results-base-dir %s/results swarm_teleop soak.test out:=%s scenario_file:=%s/course.yaml "
                "duration:=%g lockstep:=%s realtime:=%s\n" % (
                    prefix, prefix, env_lines, out, out, out, out, out, out, a.duration,
                    "true" if mode == "lockstep" else "false",
                    "false" if a.asan else "true"))  # ASan's shadow memory cannot be mlockall()ed
    os.chmod(inner, 0o755)
    log = open(os.path.join(out, "rostest.log"), "w")
    p = subprocess.Popen([os.path.join(SRC, "scripts/netns_run.sh"), "--", inner], stdout=log, stderr=subprocess.STDOUT,
                         start_new_session=True)
    t0 = time.time()
    samples = []  # (wall s, {name: rss kB})
    cpp = set()
    last_print = 0.0
    try:
        while p.poll() is None:
            now = time.time() - t0
            row = {}
            for pid in children(p.pid):
                d = describe(pid)
                if d:
                    row[d[0]] = row.get(d[0], 0) + d[1]
                    if d[2]:
                        cpp.add(d[0])
            samples.append((now, row))
            if now - last_print >= 60.0:
                last_print = now
                print("[soak %s] %5.1f min of wall time (flight %.0f s simulated, ~%.0f min at rtf 1), %d processes, "
                      "%.0f MB resident" % (mode, now / 60.0, a.duration, a.duration / 60.0, len(row),
                                            sum(row.values()) / 1024.0), flush=True)
            time.sleep(a.sample_s)
    except KeyboardInterrupt:
        os.killpg(p.pid, signal.SIGINT)
        p.wait()
        raise
    wall = time.time() - t0
    rc = p.returncode
    # Memory per process after the warm-up.
    warm = max(60.0, 0.1 * wall)
    names = sorted({k for _, r in samples for k in r})
    mem = {}
    for k in names:
        pts = [(t, r[k]) for t, r in samples if k in r and t >= warm]
        if len(pts) < 3:
            continue
        ts, vs = [t for t, _ in pts], [v for _, v in pts]
        mem[k] = {"cpp": k in cpp, "rss_after_warmup_kB": vs[0], "rss_end_kB": vs[-1], "rss_max_kB": max(vs),
                  "growth_kB": vs[-1] - vs[0], "slope_kB_per_h": 3600.0 * fit_slope(ts, vs), "samples": len(pts)}
    with open(os.path.join(out, "memory.csv"), "w") as f:
        f.write("wall_s," + ",".join(names) + "\n")
        for t, r in samples:
            f.write("%.1f," % t + ",".join(str(r.get(k, "")) for k in names) + "\n")
    report = {"mode": mode, "duration_s": a.duration, "wall_s": wall, "rostest_exit": rc, "memory": mem,
              "warmup_s": warm}
    mon = os.path.join(out, "report.json")  # the flight monitor's
    monitor = {}
    if os.path.exists(mon):
        with open(mon) as f:
            monitor = json.load(f)
    report["monitor"] = monitor
    res = []
    for root, _, files in os.walk(os.path.join(out, "results")):
        res += [os.path.join(root, x) for x in files if x.startswith("rosunit-") and x.endswith(".xml")]
    passed = False
    if res:
        with open(res[0]) as f:
            txt = f.read()
        passed = 'failures="0"' in txt and 'errors="0"' in txt
        report["monitor_failure"] = None if passed else txt[:2000]
    else:
        report["monitor_failure"] = "rostest wrote no result (exit %s), see %s/rostest.log" % (rc, out)
    # Under AddressSanitizer the resident memory is no measure of leaks: its quarantine keeps
    # freed memory (up to 256 MB per process) before reuse, so RSS grows without one. There
    # LeakSanitizer judges, at each process's exit, and its reports are the asan_reports below.
    leaks = {} if a.asan else {k: v for k, v in mem.items() if v["cpp"] and v["growth_kB"] > LEAK_KB}
    report["leaks"] = sorted(leaks)
    asan = sorted(os.listdir(asan_dir)) if a.asan and os.path.isdir(asan_dir) else []
    report["asan_reports"] = asan
    report["passed"] = passed and not leaks and not asan
    with open(os.path.join(out, "soak.json"), "w") as f:
        json.dump(report, f, indent=1, sort_keys=True)
    return report, samples


def markdown(reports):
    lines = ["# Soak", ""]
    for r in reports:
        m = r["monitor"]
        t = m.get("truth", {})
        lines += ["## %s, %.0f s simulated in %.0f s of wall time: %s" % (r["mode"], r["duration_s"], r["wall_s"],
                                                                         "passed" if r["passed"] else "FAILED"), ""]
        if r["monitor_failure"]:
            lines += ["Flight check failed: `%s`" % r["monitor_failure"].splitlines()[0][:300], ""]
        if t:
            lines += ["| figure | value |", "|---|---:|",
                      "| takeovers | %d |" % len(m.get("takeovers", {})),
                      "| collisions / UAV-UAV contacts / separations | %s / %s / %s |" % (
                          t.get("collisions"), t.get("uav_uav_contacts"), t.get("separations")),
                      "| min E(k) [J] | %.4f |" % m.get("master", {}).get("min_energy_J", float("nan")),
                      "| max VP-UAV tracking [m] | %.3f |" % max(m.get("tracking_error_m", {"-": float("nan")}).values()),
                      "| achieved rtf | %s |" % t.get("achieved_rtf"),
                      "| lockstep longest wait [ms] | %s |" % t.get("lockstep_longest_wait_ms"), ""]
            rates = m.get("loop_rates_hz", {})
            if rates:
                lines += ["| loop | mean [Hz] | min window [Hz] | nominal |", "|---|---:|---:|---:|"]
                for k, v in sorted(rates.items()):
                    lines.append("| %s | %.1f | %.1f | %.0f |" % (k, v["mean"], v["min"], v["nominal"]))
                lines.append("")
        lines += ["| process | RSS after warm-up [MB] | at the end [MB] | growth [kB] | slope [kB/h] |",
                  "|---|---:|---:|---:|---:|"]
        for k, v in sorted(r["memory"].items(), key=lambda kv: -kv[1]["rss_end_kB"]):
            lines.append("| %s%s | %.1f | %.1f | %+d | %+.0f |" % (k, "" if v["cpp"] else " (Python/ROS tool)",
                                                                 v["rss_after_warmup_kB"] / 1024.0, v["rss_end_kB"] / 1024.0,
                                                                 v["growth_kB"], v["slope_kB_per_h"]))
        lines += ["", "Leaks (C++ growth > %d kB): %s. Sanitizer reports: %s." % (
            LEAK_KB, ", ".join(r["leaks"]) or "none", ", ".join(r["asan_reports"]) or "none"), ""]
    return "\n".join(lines)


def plot(all_samples, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("soak: matplotlib missing, no plot")
        return
    fig, axes = plt.subplots(1, len(all_samples), figsize=(7 * len(all_samples), 4.5), squeeze=False)
    for ax, (mode, samples) in zip(axes[0], all_samples):
        names = sorted({k for _, r in samples for k in r})
        for k in names:
            pts = [(t / 60.0, r[k] / 1024.0) for t, r in samples if k in r]
            if pts and max(v for _, v in pts) > 5.0:
                ax.plot([t for t, _ in pts], [v for _, v in pts], label=k, lw=1)
        ax.set_title("soak, %s: resident memory per process" % mode)
        ax.set_xlabel("wall time [min]")
        ax.set_ylabel("RSS [MB]")
        ax.legend(fontsize=6, ncol=2)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print("soak: wrote %s" % path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mode", choices=["lockstep", "wall", "both"], default="both")
    ap.add_argument("--duration", type=float, default=1800.0, help="simulated seconds per flight")
    ap.add_argument("--prefix", default=os.path.join(SRC, "install"), help="colcon install tree")
    ap.add_argument("--out", default=os.path.join(SRC, "out/soak"))
    ap.add_argument("--sample-s", type=float, default=10.0)
    ap.add_argument("--asan", action="store_true")
    a = ap.parse_args()
    if not os.path.exists(os.path.join(a.prefix, "setup.sh")):
        sys.exit("soak: %s/setup.sh missing (make build, or make soak-asan for the ASan tree)" % a.prefix)
    os.makedirs(a.out, exist_ok=True)
    course = soak_course.build(os.path.join(SRC, "config/scenarios/soak_course.yaml"), a.duration)
    modes = ["lockstep", "wall"] if a.mode == "both" else [a.mode]
    reports, all_samples = [], []
    for mode in modes:
        print("[soak %s] %.0f s of the soak course (%d keyframes); output %s/%s" % (
            mode, a.duration, len(course["operator"]["script"]), a.out, mode), flush=True)
        r, samples = run_mode(mode, a, course)
        reports.append(r)
        all_samples.append((mode, samples))
        print("[soak %s] %s: %s" % (mode, "passed" if r["passed"] else "FAILED",
                                     r["monitor_failure"].splitlines()[0][:200] if r["monitor_failure"] else
                                     "leaks %s, sanitizer reports %s" % (r["leaks"] or "none", r["asan_reports"] or "none")),
              flush=True)
    md = markdown(reports)
    with open(os.path.join(a.out, "report.md"), "w") as f:
        f.write(md + "\n")
    print(md)
    plot(all_samples, os.path.join(a.out, "memory.png"))
    return 0 if all(r["passed"] for r in reports) else 1


if __name__ == "__main__":
    sys.exit(main())
