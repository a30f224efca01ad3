#!/usr/bin/env bash
# Benchmark of the ROS flight on the wall clock (docs/benchmarks.md, "ROS flight").
# Prints figures; never fails on time. Runs the 4-UAV wall-clock flight (lockstep:=false: the
# real-time behaviour is what is measured) with scripts/flight.sh --record and, while it flies:
#   * cyclictest at the master loop's SCHED_FIFO priority (read from the running master's
#     threads; 85 = PeriodicLoop's fifo_priority in nodes/pspm_master_node.cpp) with its
#     interval (400 us = 1 / 2.5 kHz), for the flight's duration, started when sim_node starts:
#       cyclictest -q -m -p P -i 400 -D <duration> -h 10000
#   * samples /proc every BENCH_SAMPLE_PERIOD s: utime+stime, VmRSS, VmHWM of every process of
#     the flight (descendants of flight.sh: roscore/rosmaster/rosout, roslaunch, the nodes,
#     rosbag record, the Python nodes) and of cyclictest, plus /proc/stat (whole-machine load).
# Then scripts/bench_flight_report.py reads the bag's /diagnostics (the loops' statistics and
# the hop latencies), cyclictest's histogram and the samples, prints the table and writes
# OUT/bench.json and OUT/bench.md.
#
#   scripts/bench_flight.sh [--scenario NAME] [--duration S] [--out DIR]
#   env: BENCH_SAMPLE_PERIOD  /proc sampling period [s] (default 1)
#        BENCH_LAUNCH_ARGS  extra roslaunch arguments of every flight, e.g. "uav_stack:=true"
#                       (one process per UAV; default: none, one process per layer)
#        BENCH_FLIGHTS  wall-clock flights to fly in all for the pass count (default 1: the
#                       measured one; the others are flown after it, verdict only)
#        BENCH_CYCLICTEST_PRIO  force cyclictest's priority (default: the master loop's)
#        BENCH_BUILD_LOCK=0   do not take /tmp/build.lock
#
# Holds /tmp/flight.lock for the whole run (flights are timing-sensitive on 2 cores), and
# /tmp/build.lock too (waits at most 5 min for it), so that no build or test of the shared
# tree loads the CPUs meanwhile. As root
# flight.sh runs the flight in a private network namespace; cyclictest and the sampler run
# beside it on the same CPUs (a network namespace does not separate CPUs or /proc).
# Without root, cyclictest runs without -p (SCHED_OTHER) and the nodes cannot get SCHED_FIFO
# either: the figures are then not real-time figures (the report says so).
# Exit status: 0 when the figures were produced (whatever the flight's verdict, which is
# reported), 1 when the flight produced no data, 2 usage / missing tool.
set -uo pipefail
cd "$(dirname "$0")/.."
root=$PWD
prog=bench_flight

scenario=square_passage duration=32 out=out/bench_flight
while [ $# -gt 0 ]; do
  case "$1" in
    --scenario) scenario=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n '2,30p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "$prog: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
case "$duration" in ''|*[!0-9]*) echo "$prog: --duration must be whole seconds, got '$duration'" >&2; exit 2 ;; esac
[ "$duration" -ge 1 ] || { echo "$prog: --duration must be >= 1" >&2; exit 2; }

# The flight lock for the whole run (re-exec under flock).
if [ -z "${BENCH_FLIGHT_LOCKED:-}" ]; then
  command -v flock >/dev/null 2>&1 || { echo "$prog: flock not found (util-linux)" >&2; exit 2; }
  exec 9>>/tmp/flight.lock
  if ! flock -n 9; then
    echo "$prog: waiting for /tmp/flight.lock (another flight or benchmark is running)"
    flock 9
  fi
  # A build or test on the other core would load the machine during the measurement: also take
  # the build lock, but never wait for it for more than 5 min (a test that holds it may itself
  # wait for the flight lock) -- then measure anyway and say so.
  build_lock=held
  if [ "${BENCH_BUILD_LOCK:-1}" = 1 ]; then
    exec 8>>/tmp/build.lock
    if ! flock -n 8; then
      echo "$prog: waiting (at most 300 s) for /tmp/build.lock (a build or test is running)"
      flock -w 300 8 || { build_lock=busy; echo "$prog: WARNING: /tmp/build.lock still busy: measuring anyway"; }
    fi
  else
    build_lock=not-taken
  fi
  export BENCH_FLIGHT_LOCKED=1 BENCH_BUILD_LOCK_STATE=$build_lock
  exec "$0" --scenario "$scenario" --duration "$duration" --out "$out"
fi

[ -f install/setup.sh ] || { echo "$prog: install/ missing -- run 'make build' first" >&2; exit 2; }
if ! command -v cyclictest >/dev/null 2>&1; then
  echo "$prog: error: cyclictest not found. It is in the Debian package rt-tests:" >&2
  echo "  apt-get install rt-tests   (or: make deps)" >&2
  exit 2
fi
is_root=0
[ "$(id -u)" = 0 ] && is_root=1
if [ "$is_root" = 0 ]; then
  echo "$prog: WARNING: not root: cyclictest runs WITHOUT -p (SCHED_OTHER), and the nodes' SCHED_FIFO is"
  echo "$prog:          probably refused as well: the latencies below are not real-time figures."
fi

period=${BENCH_SAMPLE_PERIOD:-1}
mkdir -p "$out"
out=$(cd "$out" && pwd)
fdir=$out/flight
rm -rf "$fdir"
mkdir -p "$fdir"
samples=$out/proc_samples.txt
ctout=$out/cyclictest.txt
meta=$out/meta.txt
: > "$samples"
rm -f "$ctout" "$out/bench.json" "$out/bench.md"
now() { local t; t=$EPOCHREALTIME; echo "${t/,/.}"; }

{
  echo "date_utc $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "scenario $scenario"
  echo "duration_s $duration"
  echo "nproc $(nproc)"
  echo "cpu $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')"
  echo "kernel $(uname -r)"
  echo "root $is_root"
  echo "clk_tck $(getconf CLK_TCK)"
  echo "sample_period_s $period"
  echo "build_lock ${BENCH_BUILD_LOCK_STATE:-?}"
} > "$meta"

# The machine's speed, so that CPU figures of different hosts (or of one VM on different days)
# can be compared: scenario_runner on swarm.yaml, N = 256, 3 s simulated, pinned to CPU 1.
runner=$root/install/swarm_teleop/lib/swarm_teleop/scenario_runner
speed="?"
if [ -x "$runner" ]; then
  pin=(); taskset -c 1 true >/dev/null 2>&1 && pin=(taskset -c 1)
  rm -rf "$out/machine_speed"
  if "${pin[@]}" "$runner" --scenario "$root/config/scenarios/swarm.yaml" --set uavs.count=256 --log-rate 0 \
      --duration 3 --quiet --out "$out/machine_speed" > "$out/machine_speed.log" 2>&1; then
    speed=$(/usr/bin/python3 -c 'import json,sys; print("%.0f" % json.load(open(sys.argv[1]))["uav_seconds_per_wall_second"])' \
      "$out/machine_speed/summary.json" 2>/dev/null || echo "?")
  fi
fi
echo "machine_speed_uav_s_per_s $speed" >> "$meta"
echo "$prog: machine speed $speed UAV-s per wall-s (scenario_runner, N = 256, one core)"

echo "$prog: flight $scenario, ${duration} s, recording${BENCH_LAUNCH_ARGS:+, $BENCH_LAUNCH_ARGS}; output in $out"
"$root/scripts/flight.sh" --record --scenario "$scenario" --duration "$duration" --out "$fdir" \
  -- lockstep:=false ${BENCH_LAUNCH_ARGS:-} > "$out/flight_stdout.txt" 2>&1 8>&- 9>&- &
flight=$!
ct_pid=""
cleanup() {
  [ -n "$ct_pid" ] && kill "$ct_pid" 2>/dev/null
  kill -0 "$flight" 2>/dev/null && kill -INT "$flight" 2>/dev/null
}
trap 'cleanup; exit 130' INT TERM

# ---- process table helpers (no forks per sample: bash builtins on /proc).
declare -A parent_of known
# field k (1-based, as in proc(5)) of a stat line: strip "pid (comm) " first (comm may hold spaces).
stat_rest() { local line; read -r line 2>/dev/null < "/proc/$1/stat" || return 1; echo "${line##*) }"; }
# Descendants of $flight: scan /proc once (parent map), walk down from $flight.
descendants() {
  parent_of=()
  local -A children=()
  local d p rest f
  for d in /proc/[0-9]*; do
    p=${d#/proc/}
    read -r rest 2>/dev/null < "$d/stat" || continue
    rest=${rest##*) }
    f=($rest)
    parent_of[$p]=${f[1]}
    children[${f[1]}]+=" $p"
  done
  local -a queue=("$flight") res=()
  local cur
  while [ ${#queue[@]} -gt 0 ]; do
    cur=${queue[0]}
    queue=("${queue[@]:1}")
    res+=("$cur")
    for p in ${children[$cur]:-}; do queue+=("$p"); done
  done
  echo "${res[@]}"
}
describe() {  # P pid ppid exe cmdline (once per pid)
  local p=$1 cmd exe
  cmd=$(tr '\0' ' ' < "/proc/$p/cmdline" 2>/dev/null) || return
  exe=$(readlink "/proc/$p/exe" 2>/dev/null || echo "?")
  echo "P $p ${parent_of[$p]:-0} $exe $cmd" >> "$samples"
}
sample() {  # S t pid utime stime vmrss_kB vmhwm_kB threads ; C t <cpu line of /proc/stat>
  local t p line f k v u rss hwm thr
  t=${EPOCHREALTIME/,/.}
  read -r u < /proc/stat
  echo "C $t $u" >> "$samples"
  for p in "$@"; do
    read -r line 2>/dev/null < "/proc/$p/stat" || continue
    f=(${line##*) })
    rss=0 hwm=0 thr=0
    while read -r k v u; do
      case "$k" in VmRSS:) rss=$v ;; VmHWM:) hwm=$v ;; Threads:) thr=$v ;; esac
    done 2>/dev/null < "/proc/$p/status"
    # f[0] = field 3 (state): utime = field 14 -> 11, stime = field 15 -> 12
    echo "S $t $p ${f[11]} ${f[12]} $rss $hwm $thr" >> "$samples"
  done
}
# SCHED_FIFO priorities of a process's threads (proc(5) fields 40 rt_priority, 41 policy).
# fifo_prio PID: the highest (0: none); thread_prios PID: "FIFO85x1 FIFO50x6 OTHERx2".
fifo_prio() {
  local best=0 task rest f
  for task in /proc/"$1"/task/*; do
    read -r rest 2>/dev/null < "$task/stat" || continue
    rest=${rest##*) }
    f=($rest)
    [ "${f[38]}" = 1 ] && [ "${f[37]}" -gt "$best" ] && best=${f[37]}
  done
  echo "$best"
}
thread_prios() {
  local -A n=()
  local task rest f k
  for task in /proc/"$1"/task/*; do
    read -r rest 2>/dev/null < "$task/stat" || continue
    rest=${rest##*) }
    f=($rest)
    if [ "${f[38]}" = 1 ]; then k=FIFO${f[37]}; else k=OTHER; fi
    n[$k]=$(( ${n[$k]:-0} + 1 ))
  done
  for k in "${!n[@]}"; do printf '%sx%s ' "$k" "${n[$k]}"; done
}
pid_by_exe() {  # first descendant whose exe ends in /$1
  local p e
  for p in $pids; do
    e=$(readlink "/proc/$p/exe" 2>/dev/null) || continue
    [ "${e##*/}" = "$1" ] && { echo "$p"; return; }
  done
}

# ---- wait for sim_node (the flight's time 0; every loop is up by then, sim_delay = 5 s).
sim_pid=""
t_wait0=$SECONDS
while kill -0 "$flight" 2>/dev/null; do
  pids=$(descendants)
  sim_pid=$(pid_by_exe sim_node)
  [ -n "$sim_pid" ] && break
  if [ $((SECONDS - t_wait0)) -gt 90 ]; then
    echo "$prog: sim_node did not start within 90 s" >&2
    break
  fi
  sleep 0.2
done
if [ -z "$sim_pid" ]; then
  cleanup
  wait "$flight"
  echo "$prog: the flight did not start; flight.sh output:" >&2
  tail -20 "$out/flight_stdout.txt" >&2
  exit 1
fi
master_pid=$(pid_by_exe pspm_master_node)
prio=0
[ -n "$master_pid" ] && prio=$(fifo_prio "$master_pid")
[ -n "${BENCH_CYCLICTEST_PRIO:-}" ] && prio=$BENCH_CYCLICTEST_PRIO
ct=(cyclictest -q -m -i 400 -D "$duration" -h 10000)
if [ "$is_root" = 1 ]; then
  if [ "$prio" -lt 1 ]; then
    echo "$prog: WARNING: the master loop is not SCHED_FIFO (realtime refused?); cyclictest at priority 85 (the configured one)"
    prio=85
  fi
  ct+=(-p "$prio")
  ct_note="SCHED_FIFO $prio (the master loop's)"
else
  ct_note="SCHED_OTHER (not root: no -p)"
fi
t_start=$(now)
"${ct[@]}" > "$ctout" 2>&1 8>&- 9>&- &
ct_pid=$!
{
  echo "window_start $t_start"
  echo "sim_pid $sim_pid"
  echo "master_pid ${master_pid:-0}"
  echo "master_fifo_priority $(fifo_prio "${master_pid:-0}" 2>/dev/null || echo 0)"
  echo "master_threads $(thread_prios "${master_pid:-0}" 2>/dev/null)"
  echo "sim_threads $(thread_prios "$sim_pid" 2>/dev/null)"
  echo "cyclictest_cmd ${ct[*]}"
  echo "cyclictest_pid $ct_pid"
} >> "$meta"
echo "$prog: sim_node started (pid $sim_pid); cyclictest ${ct[*]} -- $ct_note"

# ---- sample until the flight ends; progress every 5 s.
t_end=""
last_progress=-5
iter=0
while kill -0 "$flight" 2>/dev/null; do
  # The process set is complete once sim_node runs (it starts last): rescan every 5th sample.
  [ $((iter % 5)) = 0 ] && pids=$(descendants)
  iter=$((iter + 1))
  for p in $pids $ct_pid; do
    [ -n "${known[$p]:-}" ] && continue
    [ -r "/proc/$p/cmdline" ] || continue
    known[$p]=1
    describe "$p"
  done
  if [ -n "$ct_pid" ] && kill -0 "$ct_pid" 2>/dev/null; then
    sample $pids "$ct_pid"
  else
    sample $pids
    if [ -z "$t_end" ]; then
      t_end=$(now)
      echo "window_end $t_end" >> "$meta"
      wait "$ct_pid"; echo "cyclictest_rc $?" >> "$meta"
    fi
  fi
  el=$((EPOCHSECONDS - ${t_start%.*}))
  if [ "$el" -ge $((last_progress + 5)) ]; then
    last_progress=$el
    n=$(echo $pids | wc -w)
    if [ -z "$t_end" ]; then
      echo "$prog: flying: ${el}/${duration} s, $n processes sampled, cyclictest running"
    else
      echo "$prog: ${el} s: cyclictest done, waiting for the flight to end ($n processes)"
    fi
  fi
  sleep "$period"
done
# The sampler's own cost (this shell + its finished helper processes), for the report.
read -r line < /proc/$$/stat
f=(${line##*) })
echo "sampler_cpu_ticks $((f[11] + f[12])) children_ticks $((f[13] + f[14])) span_s $((EPOCHSECONDS - ${t_start%.*}))" >> "$meta"
wait "$flight"; frc=$?
if [ -z "$t_end" ]; then  # the flight ended before cyclictest's duration
  t_end=$(now)
  echo "window_end $t_end" >> "$meta"
  wait "$ct_pid"; echo "cyclictest_rc $?" >> "$meta"
fi
echo "flight_rc $frc" >> "$meta"
echo "$prog: flight.sh exited $frc ($( [ "$frc" = 0 ] && echo 'flight_monitor: OK' || echo 'see flight/summary.txt'))"

/usr/bin/python3 "$root/scripts/bench_flight_report.py" --dir "$out" 8>&- 9>&- || exit 1
# Keep every run's figures (the bag and logs of the last run only).
stamp=$(date -u +%Y%m%dT%H%M%SZ)
mkdir -p "$out/history"
cp "$out/bench.json" "$out/history/bench_$stamp.json"
cp "$out/bench.md" "$out/history/bench_$stamp.md"
echo "$prog: figures also kept in $out/history/bench_$stamp.{json,md}"

# The pass count: BENCH_FLIGHTS wall-clock flights in all (default 1: the measured one above);
# the others are flown the same way, recorded, without the sampler, and only their verdict is
# counted. Timing on the wall clock is what can fail them (docs/realtime.md).
total=${BENCH_FLIGHTS:-1}
passed=$([ "$frc" = 0 ] && echo 1 || echo 0)
for k in $(seq 2 "$total"); do
  "$root/scripts/flight.sh" --record --scenario "$scenario" --duration "$duration" --out "$out/pass_$k" \
    -- lockstep:=false ${BENCH_LAUNCH_ARGS:-} > "$out/pass_$k.log" 2>&1 8>&- 9>&- && passed=$((passed + 1))
  echo "$prog: wall-clock flight $k of $total: $(grep -h '^flight_monitor: \(OK\|FAILED\)$' "$out/pass_$k/summary.txt" 2>/dev/null | tail -1)" \
       "($(grep -h 'host: sim_node worst' "$out/pass_$k/summary.txt" 2>/dev/null | sed 's/^ *host: //'))"
done
echo "$prog: wall-clock flights passed: $passed of $total" | tee "$out/pass_count.txt"
