#!/usr/bin/env bash
# The ROS flight over the multi-host bed on the wall clock (docs/benchmarks.md, "Over several
# hosts"): the CPU of every process per host and the latency of the messages that cross hosts.
# Prints figures; never fails on time or on the flight's verdict (which it reports).
#
#   scripts/bench_multihost.sh [NUM_UAVS]      (root: network namespaces; default 4 UAVs)
#
# It flies test/scripts/test_ros_multihost.sh with MULTIHOST_LOCKSTEP=false: the ground station
# (ROS master, sim_node, PSPM master, viewers, monitor) and one host per UAV in network
# namespaces joined by a bridge with no route out (scripts/multihost_bed.sh), the bed torn down
# at the end. On the wall clock the hop latencies are real: every host reads the same machine
# clock, so a header stamp set on one host and a receipt time read on another are comparable.
# From the flight:
#   * CPU per process and per host [% of one core over the flight's wall time], sampled from
#     /proc by the test script (cpu_per_process.txt);
#   * the message hops the loops measure (LoopDiagnostics, flight_monitor's report.json):
#     q(k) from the master (ground station) to each UAV's VP loop, and y_i from each VP loop
#     back to the master, at receipt and when the loop uses it: p50 / p99 / max;
#   * each loop's worst wake latency, the achieved rate and the verdict.
# Table: stdout and out/bench_multihost.txt (relative to the package root).
set -u
cd "$(dirname "$0")/.."
root=$PWD
n=${1:-4}
out_txt=$root/out/bench_multihost.txt
mkdir -p "$root/out"
if [ "$(id -u)" != 0 ]; then
  echo "bench_multihost: skipped: the bed needs root (network namespaces)" | tee "$out_txt"
  exit 0
fi
flight=/tmp/swarm_teleop_flight_multihost
echo "bench_multihost: the $n-UAV passage over the bed, on the wall clock (about 1 min) ..."
t0=$(date +%s)
MULTIHOST_LOCKSTEP=false bash test/scripts/test_ros_multihost.sh "$root" "$flight.bench.xml" "$n" > "$flight.bench.log" 2>&1
rc=$?
echo "bench_multihost: flight done in $(( $(date +%s) - t0 )) s (exit $rc; log $flight.bench.log)"
/usr/bin/python3 - "$flight" "$rc" "$out_txt" <<'EOF'
import json, os, sys
flight, rc, out_txt = sys.argv[1], int(sys.argv[2]), sys.argv[3]
lines = []
def say(s=""):
    lines.append(s)
rep_path = os.path.join(flight, "report.json")
rep = json.load(open(rep_path)) if os.path.isfile(rep_path) else None
cpu_path = os.path.join(flight, "cpu_per_process.txt")
rows = []
if os.path.isfile(cpu_path):
    for line in open(cpu_path):
        f = line.split()
        if len(f) >= 5:
            rows.append((f[0], f[1], float(f[2]), float(f[4])))
truth = (rep or {}).get("truth", {})
say("Multi-host bed, wall clock: %s UAVs, %.1f s simulated in %.1f s of wall time (rtf %.3f)" % (
    truth.get("num_uavs", "?"), truth.get("sim_time_s", float("nan")), truth.get("wall_time_s", float("nan")),
    truth.get("achieved_rtf", float("nan"))))
verdict = "OK" if rc == 0 else "FAILED (exit %d: the flight's verdict, see the log)" % rc
if rep:
    verdict += "; %s of %s through, %s UAV-UAV contacts, %d takeovers" % (
        truth.get("uavs_past_line"), truth.get("num_uavs"), truth.get("uav_uav_contacts"), len(rep.get("takeovers", {})))
say("verdict: " + verdict)
say()
say("CPU per process [% of one core over the flight's wall time]")
say("| host | process | CPU s | % |")
say("|---|---|---|---|")
per_host = {}
for host, name, s, pct in sorted(rows, key=lambda r: (r[0], -r[3])):
    say("| %s | %s | %.2f | %.1f |" % (host, name, s, pct))
    per_host[host] = per_host.get(host, 0.0) + pct
say()
say("per host: " + ", ".join("%s %.1f %%" % (h, p) for h, p in sorted(per_host.items())) +
    "; all %.1f %% (of the 200 %% of 2 cores)" % sum(per_host.values()))
if rep:
    say()
    say("Message hops across hosts [us] (header stamp on the sender's host -> receipt / use on the receiver's)")
    say("| loop: hop | p50 | p99 | max | samples |")
    say("|---|---|---|---|---|")
    for k, h in sorted(rep.get("hop_latency_us", {}).items()):
        say("| %s | %.0f | %.0f | %.0f | %d |" % (k, h["p50_us"], h["p99_us"], h["max_us"], h["samples"]))
    say()
    say("Loops: worst wake latency [us], overruns, missed deadlines, mean achieved / nominal rate [Hz]")
    say("| loop | wake max | overruns | missed | rate |")
    say("|---|---|---|---|---|")
    rates = rep.get("loop_rates_hz", {})
    for k, o in sorted(rep.get("loop_overruns", {}).items()):
        r = rates.get(k, {})
        say("| %s | %.0f | %d | %d | %.1f / %.0f |" % (k, o["wake_latency_max_us"], o["overruns"], o["missed_deadlines"],
                                                     r.get("mean", float("nan")), r.get("nominal", float("nan"))))
else:
    say("no report.json: the flight did not finish (see the log)")
open(out_txt, "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
EOF
exit 0
