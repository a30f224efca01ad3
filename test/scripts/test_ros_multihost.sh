#!/usr/bin/env bash
# The ROS flight on several hosts (docs/deployment.md): a bed of network namespaces on one
# machine (scripts/multihost_bed.sh): the ground station (ROS master, sim_node, PSPM master,
# viewers, monitor) and one host per UAV running that UAV's nodes, joined by a bridge with no
# route out. ROS across hosts (ROS_MASTER_URI, ROS_IP per host) and LCM multicast over the
# bridge (ttl=1) carry the flight, in lockstep. The monitor (test/ros/flight_multihost.test)
# asserts the single-host flight's outcomes. The bed is torn down at the end, also on failure.
#   test_ros_multihost.sh PACKAGE_SOURCE_DIR XML_OUT [NUM_UAVS]
#   env: MULTIHOST_LOCKSTEP (default true; false: the wall-clock flight, as make bench flies it)
set -euo pipefail
src=$1 xml=$2 n=${3:-4}
lockstep=${MULTIHOST_LOCKSTEP:-true}
case "$lockstep" in true|false) ;; *) echo "test_ros_multihost: MULTIHOST_LOCKSTEP must be true or false, got '$lockstep'" >&2; exit 2 ;; esac
name=flight_multihost
out=/tmp/swarm_teleop_$name
rm -rf "$out"; mkdir -p "$out" "$(dirname "$xml")"
# shellcheck disable=SC1091
. "$(dirname "$0")/junit.sh"
fail_xml() { junit_fail "$xml" "$name" "$name" "$1"; }
[ -f "$src/install/setup.sh" ] || fail_xml "install/setup.sh missing (colcon build first)"
# shellcheck disable=SC1091
. "$src/scripts/multihost_bed.sh"
prefix=stmh$$
pids=()
teardown() {
  local p
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  # Up to 10 s for them to end on SIGINT (roslaunch closes its nodes), then SIGKILL.
  for _ in $(seq 100); do
    local alive=0
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ "$alive" = 0 ] && break
    sleep 0.1
  done
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  bed_down "$prefix" "$n"
}
trap teardown EXIT
trap 'exit 130' INT TERM
bed_up "$prefix" "$n" > "$out/bed.log" 2>&1 || { cat "$out/bed.log" >&2; fail_xml "the bed could not be set up (root? iproute2?): see $out/bed.log"; }
echo "test_ros_multihost: bed $prefix: $(bed_hosts "$n") on $BED_NET.0/24, LCM $BED_LCM_URL"
share=$src/install/swarm_teleop/share/swarm_teleop
for h in $(bed_hosts "$n"); do mkdir -p "$out/$h"; done
# Runs a command on a host of the bed with the install's environment and a log directory of its own.
on() {
  local host=$1
  shift
  bed_exec "$prefix" "$host" bash -c 'set +u; COLCON_CURRENT_PREFIX=$0/install . $0/install/setup.sh; export ROS_LOG_DIR=$1/ros_logs ROS_HOME=$1/ros_home; cd $1; shift; exec "$@"' \
    "$src" "$out/$host" "$@"
}
on gs roscore -p 11311 > "$out/gs/roscore.log" 2>&1 &
pids+=($!)
disown $!  # killed by teardown: no job report
for _ in $(seq 1 60); do
  on gs rosparam list > /dev/null 2>&1 && break
  sleep 0.5
done
on gs rosparam list > /dev/null 2>&1 || fail_xml "no ROS master on the ground station ($(bed_addr gs)) within 30 s"
for ((i = 1; i <= n; ++i)); do
  on "uav$i" roslaunch --wait swarm_teleop uav.launch id:=$i scenario_file:="$share/config/scenarios/square_passage.yaml" \
    lockstep:=$lockstep required:=false > "$out/uav$i/roslaunch.log" 2>&1 &
  pids+=($!)
  disown $!
done
# CPU of every process of the bed, per host (the namespaces share the machine's /proc): sampled
# every 2 s while the flight runs (the ground station's processes end with it); the last sample of
# each process is its utime + stime.
sample_cpu() {
  local h p name
  set +eu +o pipefail  # a process may end between listing and reading it
  while true; do
    for h in $(bed_hosts "$n"); do
      for p in $(ip netns pids "${prefix}_$h" 2>/dev/null); do
        name=$(tr '\0' '\n' < "/proc/$p/cmdline" 2>/dev/null | sed -n 's/^__name:=//p' | head -1)
        # Otherwise the script a Python interpreter runs (roslaunch, rosmaster, ...), or the program.
        [ -n "$name" ] || name=$(tr '\0' '\n' < "/proc/$p/cmdline" 2>/dev/null |
          awk 'NR == 1 {n = $0; py = ($0 ~ /python[0-9.]*$/); next} py && NR == 2 {n = $0} /\.py$/ {n = $0} END {print n}')
        [ -n "$name" ] || name=$(cat "/proc/$p/comm" 2>/dev/null)
        [ -n "$name" ] || name=pid$p
        echo "$p $h ${name##*/} $(sed 's/^.*) //' "/proc/$p/stat" 2>/dev/null | awk '{print $12 + $13}')"
      done
    done >> "$out/cpu_samples.txt"
    sleep 2
  done
}
sample_cpu &
pids+=($!)
disown $!
rc=0
on gs rostest --reuse-master --results-base-dir "$out/results" swarm_teleop $name.test out:="$out" lockstep:=$lockstep \
  > "$out/rostest.log" 2>&1 || rc=$?
wall=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["wall_time_s"])' "$out/truth.json" 2>/dev/null || echo 0)
awk -v t="$(getconf CLK_TCK)" -v w="$wall" 'NF == 4 && $4 != "" { last[$1] = $4; who[$1] = $2 " " $3 }
  END { for (p in last) { s = last[p] / t; printf "%-5s %-24s %8.2f s %6.1f %%\n", substr(who[p], 1, index(who[p], " ") - 1),
        substr(who[p], index(who[p], " ") + 1), s, (w > 0 ? 100 * s / w : 0) } }' "$out/cpu_samples.txt" 2>/dev/null |
  sort -k1,1 -k3,3nr > "$out/cpu_per_process.txt" || true
echo "test_ros_multihost: CPU per process over the flight's $wall s of wall time (% of one core):"
cat "$out/cpu_per_process.txt"
# Which host each node ran on, from the ROS master: the UAVs' nodes must be on their own hosts.
on gs rosnode list > "$out/nodes.txt" 2>/dev/null || true
hosts_rc=0
for ((i = 1; i <= n; ++i)); do
  for node in vp_node position_node safe_module_node attitude_node; do
    uri=$(on gs rosnode info "/uav$i/$node" 2>/dev/null | sed -n 's/^contacting node \(http[^ ]*\).*/\1/p' | head -1 || true)
    case "$uri" in
      "http://$(bed_addr "uav$i"):"*) echo "test_ros_multihost: /uav$i/$node on uav$i's host: $uri" ;;
      *) echo "test_ros_multihost: /uav$i/$node is not on uav$i's host ($(bed_addr "uav$i")): '$uri'" ;;
    esac
  done
done | tee "$out/hosts.log"
grep -q "is not on" "$out/hosts.log" && hosts_rc=1
res=$(find "$out/results" -name "rosunit-*.xml" 2>/dev/null | head -1 || true)
[ -n "$res" ] || { tail -40 "$out/rostest.log" >&2; fail_xml "rostest wrote no result (exit $rc); see $out/rostest.log"; }
cp "$res" "$xml"
grep -q 'errors="0"' "$xml" || sed -i 's/<testsuite /<testsuite errors="0" /' "$xml"
[ -f "$out/report.json" ] && cat "$out/report.json"
if [ "$hosts_rc" = 0 ]; then
  case_xml='<testcase classname="'$name'" name="nodes_on_their_hosts"/>'
else
  case_xml='<testcase classname="'$name'" name="nodes_on_their_hosts"><failure message="a UAV node ran on the wrong host: see '$out'/hosts.log"/></testcase>'
fi
sed -i "s#</testsuite>#$case_xml</testsuite>#" "$xml"
grep -q '<failure' "$xml" && exit 1
exit 0
