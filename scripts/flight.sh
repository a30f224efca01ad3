#!/usr/bin/env bash
# The ROS flight, headless: a private ROS master, roslaunch of launch/sim_flight.launch, and
# (as root) everything inside a private network namespace so that no LCM or ROS traffic can
# leave it; otherwise on the host with LCM ttl=0 and ROS on localhost.
#   scripts/flight.sh [--scenario NAME] [--duration S] [--out DIR] [--record] [--rtf X] [-- roslaunch args]
# Lockstep simulated time by default (--rtf is then the cap); the wall-clock flight is
# `-- lockstep:=false` (docs/realtime.md).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
scenario=square_passage duration=32 out=out/flight record=false rtf=1.0 inside=0
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --scenario) scenario=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --record) record=true; shift ;;
    --rtf) rtf=$2; shift 2 ;;
    --inside) inside=1; shift ;;
    --) shift; extra=("$@"); break ;;
    *) echo "flight.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -f install/setup.sh ] || { echo "flight.sh: install/ missing -- run 'make build' first" >&2; exit 1; }
mkdir -p "$out"
out=$(cd "$out" && pwd)

if [ "$inside" = 0 ] && [ "$(id -u)" = 0 ] && ip netns list >/dev/null 2>&1; then
  args=(--inside --scenario "$scenario" --duration "$duration" --out "$out" --rtf "$rtf")
  [ "$record" = true ] && args+=(--record)
  exec "$root/scripts/netns_run.sh" -- "$root/scripts/flight.sh" "${args[@]}" -- "${extra[@]}"
fi
[ "$inside" = 1 ] && echo "flight.sh: inside a private network namespace" || \
  echo "flight.sh: on the host (not root or no ip netns): LCM ttl=0, ROS on localhost"

set +u
# shellcheck disable=SC1091
COLCON_CURRENT_PREFIX=$root/install . install/setup.sh
set -u
export ROS_HOSTNAME=localhost ROS_MASTER_URI=http://localhost:11311 ROS_LOG_DIR="$out/ros_logs"
# shellcheck disable=SC1091
. "$root/scripts/softirq_boost.sh"   # ksoftirqd at SCHED_FIFO for the flight (see the file)
# shellcheck disable=SC1091
. "$root/scripts/bag_ram.sh"         # the bag in RAM during the flight (see the file)
softirq_boost
# shellcheck disable=SC1091
. "$root/scripts/ros_master.sh"      # roscore, retried when it gives up on a loaded machine
: > "$out/roscore.log"
core=
trap 'kill $core 2>/dev/null; wait $core 2>/dev/null || true; softirq_restore; bag_ram_move "${bag_dir:-}" "$out"' EXIT
ros_master_start 11311 "$out/roscore.log" || exit 1
core=$ROS_MASTER_PID
rm -f "$out/flight_truth.json" "$out/flight_report.json"
# The bag is written to RAM during the flight and moved to $out afterwards: writing it to the
# disk (ext4 on the VM's virtio disk) stalled the whole machine for 10-100 ms at a time, and
# such a stall reaches the Safe Modules' timeouts (docs/realtime.md).
bag_dir=$(bag_ram_dir) || bag_dir=$out
rc=0
roslaunch --wait swarm_teleop sim_flight.launch scenario:="$scenario" duration:="$duration" rtf:="$rtf" \
  record:="$record" bag:="$bag_dir/flight.bag" truth_out:="$out/flight_truth.json" \
  monitor:=true required:=false report:="$out/flight_report.json" "${extra[@]}" > "$out/roslaunch.log" 2>&1 || rc=$?
bag_ram_move "$bag_dir" "$out"
echo "flight.sh: roslaunch exited $rc; logs in $out"
recorded=0
if [ "$record" = true ]; then
  # Closed and readable, recovered when the recorder was killed before it closed the bag.
  if bag_finish "$out/flight.bag"; then
    echo "flight.sh: recorded $out/flight.bag"
  else
    echo "flight.sh: the flight's recording is not usable (see above)" >&2; recorded=1
  fi
fi
[ -f "$out/flight_truth.json" ] || { echo "flight.sh: no ground truth written (sim_node failed?)" >&2; tail -30 "$out/roslaunch.log" >&2; exit 1; }
# The monitor's verdict and summary (printed into the roslaunch log).
sed -n '/^flight_monitor: /,$p' "$out/roslaunch.log" | grep -E '^(flight_monitor|  )' | sed 's/\x1b\[[0-9;]*m//g' | tee "$out/summary.txt"
grep -q '^flight_monitor: OK' "$out/summary.txt" && [ "$recorded" = 0 ]
