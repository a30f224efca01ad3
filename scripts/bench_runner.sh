#!/usr/bin/env bash
# Speed benchmark of scenario_runner (docs/benchmarks.md). Prints figures; never fails on time.
#
#   scripts/bench_runner.sh PATH_TO_scenario_runner
#   env: BENCH_DURATION (simulated seconds per run, default 10)
#        BENCH_COUNTS   (team sizes on config/scenarios/swarm.yaml, default "4 16 64 256 1024")
#
# Each run is `scenario_runner --scenario config/scenarios/swarm.yaml --set uavs.count=N
# --log-rate 0 --duration D --quiet`, pinned to CPU 1 with `taskset -c 1` when available (one
# core, no migration between cores). Figures come from the run's summary.json: sim_time_s,
# wall_time_s (the simulation loop, logging included, start-up excluded),
# uav_seconds_per_wall_second and wall_time_by_layer_s. One more row runs square_passage at its
# default log rate (100 Hz log.csv) to show the cost of logging.
# Per team size also: the run's peak memory (the runner's maximum resident set, from getrusage),
# and bench_bullet (beside the runner): raw Bullet stepping of the same N free bodies, pinned the
# same way, as the machine's own reference. At the end: a least-squares fit of the wall time per
# simulated second against N (a fixed cost plus a cost per UAV), the memory per UAV (the slope of peak memory in N), the cost at the
# largest N against N = 64, and the runner's cost per UAV and physics step against raw Bullet's.
# Each team size is flown a second time with Bullet's own step for every physics step
# (--set plant.physics.free_flight_shortcut=false), the same outputs at the cost before the
# free-flight shortcut.
# The table is printed and written to out/bench_runner.txt, the picture (speed and cost per UAV
# step against N, the runner with and without the shortcut and raw Bullet) to
# out/bench_runner.png (relative to the package root).
set -u

if [ $# -lt 1 ]; then
  echo "usage: $0 PATH_TO_scenario_runner" >&2
  exit 2
fi
RUNNER=$1
if [ ! -x "$RUNNER" ]; then
  echo "bench_runner: $RUNNER is not an executable" >&2
  exit 2
fi
PKG_DIR=$(cd "$(dirname "$0")/.." && pwd)
DURATION=${BENCH_DURATION:-10}
COUNTS=${BENCH_COUNTS:-"4 16 64 256 1024"}
BULLET=$(dirname "$RUNNER")/bench_bullet
OUT_DIR="$PKG_DIR/out"
mkdir -p "$OUT_DIR"
TABLE="$OUT_DIR/bench_runner.txt"
WORK=$(mktemp -d /tmp/bench_runner.XXXXXX)
trap 'rm -rf "$WORK"' EXIT

PIN=()
PIN_NOTE="not pinned (taskset unavailable)"
if command -v taskset >/dev/null 2>&1 && taskset -c 1 true >/dev/null 2>&1; then
  PIN=(taskset -c 1)
  PIN_NOTE="pinned to CPU 1 (taskset -c 1)"
fi

# Formats one summary.json as a table row: label, N, sim s, wall s, UAV-s/wall-s,
# us per UAV-s, then the per-layer share of wall time in %.
row() {
  python3 - "$1" "$2" <<'EOF'
import json, sys
label, path = sys.argv[1], sys.argv[2]
s = json.load(open(path))
n = s.get("num_uavs") or len(s["params"]["sets"]["control"])
wall = s["wall_time_s"]
sim = s["sim_time_s"]
layers = s.get("wall_time_by_layer_s", {})
share = lambda k: 100.0 * layers.get(k, float("nan")) / wall if wall > 0 else float("nan")
us_per_uav_s = 1e6 * wall / (n * sim) if sim > 0 else float("nan")
cells = [share(k) for k in ("master", "vp", "position", "attitude", "physics", "log", "figures")]
print("%-15s %5d %6.1f %8.3f %10.1f %9.1f " % (label, n, sim, wall, s["uav_seconds_per_wall_second"], us_per_uav_s)
      + " ".join("%6.1f" % c for c in cells))
EOF
}

HEADER=$(printf "%-15s %5s %6s %8s %10s %9s %6s %6s %6s %6s %6s %6s %6s" \
  "scenario" "N" "sim_s" "wall_s" "UAV-s/s" "us/UAV-s" "mast%" "vp%" "pos%" "att%" "phys%" "log%" "fig%")

failed=0
COST=""
{
  echo "# scenario_runner benchmark: $(date -u +%Y-%m-%dT%H:%M:%SZ), $(nproc) cores, $PIN_NOTE"
  echo "# CPU: $(grep -m1 'model name' /proc/cpuinfo 2>/dev/null | cut -d: -f2 | sed 's/^ *//')"
  echo "# swarm.yaml rows: --log-rate 0 --duration $DURATION; square_passage: default log rate (100 Hz)"
  echo "# shares: wall_time_by_layer_s / wall_time_s; us/UAV-s = 1e6 * wall_s / (N * sim_s)"
  echo "$HEADER"
} | tee "$TABLE"

# Runs a command and writes its peak resident memory (getrusage's ru_maxrss of the child, kB)
# to $1. Returns the command's exit status.
with_peak_rss() {
  python3 -c 'import resource, subprocess, sys
rc = subprocess.run(sys.argv[2:]).returncode
open(sys.argv[1], "w").write("%d\n" % resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
sys.exit(rc)' "$@"
}
: > "$WORK/points"
for N in $COUNTS; do
  d="$WORK/swarm_$N"
  if with_peak_rss "$WORK/rss_$N" "${PIN[@]}" "$RUNNER" --scenario "$PKG_DIR/config/scenarios/swarm.yaml" --out "$d" \
      --set uavs.count="$N" --log-rate 0 --duration "$DURATION" --quiet >"$WORK/stdout_$N" 2>"$WORK/stderr_$N"; then
    line=$(row swarm "$d/summary.json")
    echo "$line" | tee -a "$TABLE"
    COST="$COST  N=$N: $(echo "$line" | awk '{print $6}') us"
    bullet_ns=nan
    if [ -x "$BULLET" ] && "${PIN[@]}" "$BULLET" --uavs "$N" --seconds "$DURATION" > "$WORK/bullet_$N" 2>&1; then
      bullet_ns=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["ns_per_body_step"])' "$WORK/bullet_$N")
    fi
    physics_hz=$(python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); print(s["ticks"]["physics"] / s["sim_time_s"])' "$d/summary.json")
    us_bullet_step=nan  # the same run with Bullet's step for every physics step
    if "${PIN[@]}" "$RUNNER" --scenario "$PKG_DIR/config/scenarios/swarm.yaml" --out "$d.bullet" \
        --set uavs.count="$N" --set plant.physics.free_flight_shortcut=false --log-rate 0 \
        --duration "$DURATION" --quiet >/dev/null 2>&1; then
      us_bullet_step=$(row swarm "$d.bullet/summary.json" | awk '{print $6}')
    fi
    echo "$N $(echo "$line" | awk '{print $6}') $(cat "$WORK/rss_$N") $bullet_ns $physics_hz $us_bullet_step" >> "$WORK/points"
  else
    echo "bench_runner: swarm N=$N failed:" >&2
    cat "$WORK/stderr_$N" >&2
    failed=1
  fi
done

echo "# cost per UAV-second (constant = linear growth of wall time in N):$COST" | tee -a "$TABLE"
python3 - "$WORK/points" <<'EOF' | tee -a "$TABLE"
import math, sys
pts = [l.split() for l in open(sys.argv[1]) if l.strip()]
n = [float(p[0]) for p in pts]; us = [float(p[1]) for p in pts]; rss = [float(p[2]) for p in pts]
bullet_ns = [float(p[3]) for p in pts]; hz = [float(p[4]) for p in pts]
us_bullet_step = [float(p[5]) for p in pts]
print("# %6s %10s %9s %15s %15s %6s %22s" % ("N", "us/UAV-s", "peak MB", "ns/UAV-step", "Bullet ns/step", "ratio",
                                            "us/UAV-s, Bullet step"))
for i in range(len(n)):
    per_step_ns = 1e3 * us[i] / hz[i]  # the whole stack's cost per UAV and physics step
    ratio = per_step_ns / bullet_ns[i] if bullet_ns[i] > 0 else float("nan")
    print("# %6d %10.1f %9.1f %15.1f %15.1f %6.1f %22.1f" % (n[i], us[i], rss[i] / 1024.0, per_step_ns, bullet_ns[i],
                                                           ratio, us_bullet_step[i]))
if len(n) >= 2:
    mn, mr = sum(n) / len(n), sum(rss) / len(rss)
    sxx = sum((x - mn) ** 2 for x in n)
    # The whole run's cost per simulated second, C(N) = N x us/UAV-s = a + b N + c N^2 (least
    # squares): a is what does not grow with the team (the master at 2.5 kHz, the operator), b the
    # cost of one more UAV, c what grows faster than the team (0 for a flat cost per UAV).
    tot = [x * y for x, y in zip(n, us)]
    if len(n) >= 3:
        S = lambda k: sum(x ** k for x in n)
        T = lambda k: sum(y * x ** k for x, y in zip(n, tot))
        m = [[S(0), S(1), S(2)], [S(1), S(2), S(3)], [S(2), S(3), S(4)]]
        r = [T(0), T(1), T(2)]
        det = lambda q: (q[0][0] * (q[1][1] * q[2][2] - q[1][2] * q[2][1]) - q[0][1] * (q[1][0] * q[2][2] - q[1][2] * q[2][0])
                         + q[0][2] * (q[1][0] * q[2][1] - q[1][1] * q[2][0]))
        d = det(m)
        coef = [det([[r[i] if j == k else m[i][j] for j in range(3)] for i in range(3)]) / d for k in range(3)]
        a, b, c = coef
        print("# fit: wall time per simulated second = %.0f us + %.1f us x N + %.5f us x N^2 (least squares over N = %s);"
              " at N = %d the N^2 term is %.0f %% of the cost" % (a, b, c, ", ".join("%d" % x for x in n), n[-1],
                                                                 100 * c * n[-1] ** 2 / tot[-1]))
    print("# memory: %.1f kB per UAV (slope of the runner's peak resident memory in N)" %
          (sum((x - mn) * (y - mr) for x, y in zip(n, rss)) / sxx))
    if 64.0 in n:
        print("# cost at N = %d against N = 64: %.2f x (aim: at most 1.5)" % (n[-1], us[-1] / us[n.index(64.0)]))
    print("# speed at N = %d: %.0f UAV-s per wall-s (aim: at least 1024 at N = 1024)" % (n[-1], 1e6 / us[-1]))
EOF

PLOT_PY=/usr/bin/python3; [ -x "$PLOT_PY" ] || PLOT_PY=python3  # matplotlib: Debian's python3-matplotlib (make deps)
if "$PLOT_PY" "$PKG_DIR/scripts/plot_bench_runner.py" "$WORK/points" "$OUT_DIR/bench_runner.png" >/dev/null 2>"$WORK/plot_err"; then
  echo "# picture: $OUT_DIR/bench_runner.png" | tee -a "$TABLE"
else
  echo "bench_runner: no picture ($(tail -n 1 "$WORK/plot_err"))" >&2
fi

d="$WORK/square_passage"
if "${PIN[@]}" "$RUNNER" --scenario "$PKG_DIR/config/scenarios/square_passage.yaml" --out "$d" \
    --duration "$DURATION" --quiet >"$WORK/stdout_sq" 2>"$WORK/stderr_sq"; then
  row "square+log" "$d/summary.json" | tee -a "$TABLE"
  echo "# square_passage log.csv: $(wc -l <"$d/log.csv") lines, $(du -k "$d/log.csv" | cut -f1) KiB" | tee -a "$TABLE"
else
  echo "bench_runner: square_passage failed:" >&2
  cat "$WORK/stderr_sq" >&2
  failed=1
fi
echo "# written to $TABLE"
exit $failed
