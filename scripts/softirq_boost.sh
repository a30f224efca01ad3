# Sourced by scripts/flight.sh and test/scripts/test_ros_flight.sh (bash).
#
# Packet delivery on loopback / veth (every LCM datagram and TCPROS segment of the flight) runs
# in the NET_RX softirq. When there is a lot of it, the kernel defers it to the per-CPU
# ksoftirqd threads, which are SCHED_OTHER. During a flight the SCHED_FIFO loops keep both
# cores about 85 % busy and rosbag record and the monitor compete for the rest, so ksoftirqd
# waited up to 121 ms to run (measured: its schedstat run_delay, sampled every 20 ms). Every
# message in flight then arrives late at once: rotor commands at sim_node (its watchdog
# trips), setpoints at the Safe Modules (takeovers), y_i at the master. The usual real-time
# tuning is to run ksoftirqd as SCHED_FIFO. Here it runs at 51: above roscpp's threads (50) and
# every SCHED_OTHER process, below every loop (60-85) and sim_node (90). Measured: at 51 its
# longest wait fell from 121 ms to 3-8 ms. At 89 the softirq work preempted the loops instead
# (8 watchdog trips, sim_node 31 ms late).
#
# softirq_boost: as root, saves each ksoftirqd's policy and sets SCHED_FIFO 51; prints one
#   line; does nothing (and says so) when not root or when SWARM_TELEOP_NO_SOFTIRQ_BOOST=1.
# softirq_restore: puts the saved policies back (call it from an EXIT trap).
# This changes kernel threads of the whole machine for the duration of the flight only.
_softirq_saved=()
softirq_boost() {
  if [ "${SWARM_TELEOP_NO_SOFTIRQ_BOOST:-0}" = 1 ]; then
    echo "softirq_boost: off (SWARM_TELEOP_NO_SOFTIRQ_BOOST=1)"; return 0
  fi
  if [ "$(id -u)" != 0 ] || ! command -v chrt >/dev/null; then
    echo "softirq_boost: not root (or no chrt): ksoftirqd stays SCHED_OTHER; message delivery may stall under load"
    return 0
  fi
  local pid pol prio n=0
  for pid in $(pgrep -x 'ksoftirqd/[0-9]+'); do
    pol=$(chrt -p "$pid" 2>/dev/null | sed -n 's/.*scheduling policy: SCHED_\([A-Z]*\).*/\1/p')
    prio=$(chrt -p "$pid" 2>/dev/null | sed -n 's/.*scheduling priority: \([0-9]*\).*/\1/p')
    [ -n "$pol" ] || continue
    _softirq_saved+=("$pid:$pol:${prio:-0}")
    chrt -f -p 51 "$pid" 2>/dev/null && n=$((n + 1))
  done
  echo "softirq_boost: $n ksoftirqd thread(s) at SCHED_FIFO 51 for the flight (restored at exit)"
}
softirq_restore() {
  local e pid pol prio
  for e in "${_softirq_saved[@]}"; do
    IFS=: read -r pid pol prio <<< "$e"
    case "$pol" in
      OTHER) chrt -o -p 0 "$pid" 2>/dev/null ;;
      FIFO) chrt -f -p "$prio" "$pid" 2>/dev/null ;;
      RR) chrt -r -p "$prio" "$pid" 2>/dev/null ;;
      BATCH) chrt -b -p 0 "$pid" 2>/dev/null ;;
      IDLE) chrt -i -p 0 "$pid" 2>/dev/null ;;
    esac
  done
  _softirq_saved=()
}
