#!/usr/bin/env bash
# Integration test of the LCM hardware links (docs/testing.md, tier 3 without ROS): sim_node
# runs a scenario in real time over real LCM UDP multicast inside a private network namespace
# (scripts/netns_run.sh), and lcm_test_client flies UAV 1 open loop and pushes the haptic device,
# checking IMU rate and quantisation, mocap, the climb after a thrust increase and the device's
# response (see test/lcm/lcm_test_client.cpp). It also checks sim_node's clock (SIM_CLOCK at
# --clock-hz, monotonic, exact steps) and the live operator's hand (HAND_TARGET: the device follows
# a 30 mm target and returns, a NaN target is rejected). Then sim_node is stopped with SIGINT and
# must exit 0; its summary line must count the NaN HAND_TARGET as rejected (hand_target_nan_rejected).
#
# Usage: test_sim_node_netns.sh BIN_DIR XML_OUT
#   BIN_DIR  directory holding sim_node and lcm_test_client
#   XML_OUT  JUnit XML result file (the client's, or a failure written here)
# Environment: SIM_NODE_TEST_SCENARIO (default config/scenarios/free_flight.yaml),
#              SIM_NODE_TEST_RTF (default 1), SIM_NODE_TEST_CLOCK_HZ (default 500).
# Needs root (network namespace). Takes ~25 s (~10 s without the ROS phase).
set -u
if [ $# -ne 2 ]; then
  echo "usage: $0 BIN_DIR XML_OUT" >&2
  exit 2
fi
bin_dir=$1
out=$2
root=$(cd "$(dirname "$0")/../.." && pwd)
scenario=${SIM_NODE_TEST_SCENARIO:-$root/config/scenarios/free_flight.yaml}
rtf=${SIM_NODE_TEST_RTF:-1}
clock_hz=${SIM_NODE_TEST_CLOCK_HZ:-500}
mkdir -p "$(dirname "$out")"
tmp=$(mktemp -d /tmp/test_sim_node_netns.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

# shellcheck disable=SC1091
. "$(dirname "$0")/junit.sh"
esc() { junit_esc; }
fail_xml() { junit_fail "$out" sim_node_netns "$1" "$2" "$3"; }  # case message log

for exe in sim_node lcm_test_client; do
  [ -x "$bin_dir/$exe" ] || fail_xml setup "$bin_dir/$exe not found or not executable" ""
done
[ -f "$scenario" ] || fail_xml setup "scenario $scenario not found" ""

# The flight inside the namespace. The operator's scripted hand is held at the origin so that
# the only force moving the device is the client's command.
cat > "$tmp/inner.sh" <<EOF
#!/usr/bin/env bash
set -u
url='udpm://239.255.76.67:7667?ttl=0'
"$bin_dir/sim_node" --scenario "$scenario" --set 'operator.script=[{t_s: 0.0, target_m: [0.0, 0.0, 0.0]}]' \\
    --rtf $rtf --duration 120 --lcm-url "\$url" --stats-period 2 --clock-hz $clock_hz > "$tmp/sim.log" 2>&1 &
sim=\$!
"$bin_dir/lcm_test_client" --xml "$tmp/client.xml" --lcm-url "\$url" --rtf $rtf --uav 1 \\
    --hover-s 3 --climb-s 3 --force-at-s 1.0 --force-s 1.5 --wait-s 15 \\
    --clock-hz $clock_hz --hand-target-m 0.03 --hand-at-s 3.0 --hand-s 1.5 > "$tmp/client.log" 2>&1
crc=\$?
if kill -0 \$sim 2>/dev/null; then
  kill -INT \$sim
  for _ in \$(seq 50); do kill -0 \$sim 2>/dev/null || break; sleep 0.1; done
  kill -0 \$sim 2>/dev/null && { echo "sim_node ignored SIGINT for 5 s: killing" >> "$tmp/sim.log"; kill -KILL \$sim; }
fi
wait \$sim
src=\$?
echo "\$crc \$src" > "$tmp/rc"
EOF
chmod +x "$tmp/inner.sh"

start=$(date +%s.%N)
timeout -s TERM 100 "$root/scripts/netns_run.sh" -- "$tmp/inner.sh" > "$tmp/netns.log" 2>&1
nrc=$?
wall=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')

log() {
  echo "---- netns_run.sh (exit $nrc)"; cat "$tmp/netns.log"
  echo "---- lcm_test_client"; cat "$tmp/client.log" 2>/dev/null
  echo "---- sim_node"; cat "$tmp/sim.log" 2>/dev/null
}
log
[ -f "$tmp/rc" ] || fail_xml netns "netns_run.sh exited $nrc before the flight finished (root and 'ip netns' needed)" "$(log)"
read -r crc src < "$tmp/rc"
[ "$src" = 0 ] || fail_xml sim_node_clean_exit "sim_node exited $src (expected 0 after SIGINT)" "$(log)"
[ -f "$tmp/client.xml" ] || fail_xml lcm_test_client "lcm_test_client exited $crc without writing its XML" "$(log)"
cp "$tmp/client.xml" "$out"

# ---- ROS phase (when ROS and the two nodes are there): sim_node + sim_clock_node +
# operator_node (~input script) under a real master with /use_sim_time TRUE, in a second
# namespace. sim_clock_node must publish /clock at --clock-hz without ever waiting for /clock
# itself; operator_node's target (30 mm along x from 1 s to 2.5 s of its wall time) must move
# the device tip there and back (sim_node's stats lines print q every 0.25 s), and its
# `release` must hand the hand back to the script.
ros_cases=""
add_case() {  # name ok detail
  local d; d=$(printf '%s' "$3" | esc)
  if [ "$2" = 1 ]; then ros_cases="$ros_cases<testcase classname=\"sim_node_netns\" name=\"$1\"><system-out>$d</system-out></testcase>"
  else ros_cases="$ros_cases<testcase classname=\"sim_node_netns\" name=\"$1\"><failure message=\"$d\"/></testcase>"; crc=1; fi
  echo "test_sim_node_netns: [$([ "$2" = 1 ] && echo ' OK ' || echo FAIL)] $1: $3"
}
if command -v roscore >/dev/null && command -v rostopic >/dev/null && [ -x "$bin_dir/sim_clock_node" ] && [ -x "$bin_dir/operator_node" ]; then
  cat > "$tmp/ros.sh" <<'ROSEOF'
#!/usr/bin/env bash
set -u
if [ -f "$ROOT/install/setup.sh" ]; then set +u; COLCON_CURRENT_PREFIX=$ROOT/install . "$ROOT/install/setup.sh"; set -u; fi
export ROS_MASTER_URI=http://localhost:11311 ROS_HOSTNAME=localhost ROS_LOG_DIR=$TMPD/roslog ROS_HOME=$TMPD/roshome
url='udpm://239.255.76.67:7667?ttl=0'
roscore -p 11311 > "$TMPD/roscore.log" 2>&1 &
core=$!
for _ in $(seq 100); do rosparam list > /dev/null 2>&1 && break; sleep 0.1; done
rosparam set /use_sim_time true
"$BIN/sim_node" --scenario "$SCEN" --set 'operator.script=[{t_s: 0.0, target_m: [0.0, 0.0, 0.0]}]' --duration 60 \
    --lcm-url "$url" --stats-period 0.25 --clock-hz "$CLOCK_HZ" > "$TMPD/sim2.log" 2>&1 &
sim=$!
"$BIN/sim_clock_node" _lcm_url:="$url" __name:=sim_clock > "$TMPD/clock.log" 2>&1 &
clk=$!
# Ready when sim_clock_node advertises /clock (not after a fixed sleep).
for _ in $(seq 150); do rostopic list 2>/dev/null | grep -qx /clock && break; sleep 0.1; done
timeout 10 rostopic echo -n 3 /clock > "$TMPD/clock_echo.log" 2>&1
"$BIN/operator_node" _input:=script _script:='0:0,0,0;1:0.03,0,0;2.5:0,0,0;3.5:release;4.5:quit' _lcm_url:="$url" \
    __name:=operator > "$TMPD/op.log" 2>&1
echo "operator_node exit $?" >> "$TMPD/op.log"
sleep 1
kill -INT $clk; wait $clk; echo "sim_clock_node exit $?" >> "$TMPD/clock.log"
kill -INT $sim; wait $sim; echo "sim_node exit $?" >> "$TMPD/sim2.log"
kill -INT $core; wait $core
ROSEOF
  chmod +x "$tmp/ros.sh"
  ROOT=$root BIN=$bin_dir SCEN=$scenario TMPD=$tmp CLOCK_HZ=1000 timeout -s TERM 60 "$root/scripts/netns_run.sh" -- "$tmp/ros.sh" > "$tmp/netns2.log" 2>&1
  echo "---- ROS phase: sim_clock_node"; cat "$tmp/clock.log" 2>/dev/null
  echo "---- ROS phase: rostopic echo -n 3 /clock"; cat "$tmp/clock_echo.log" 2>/dev/null
  echo "---- ROS phase: operator_node"; cat "$tmp/op.log" 2>/dev/null
  echo "---- ROS phase: sim_node"; grep -v ' stats ' "$tmp/sim2.log" 2>/dev/null
  # sim_clock_node: "... N SIM_CLOCK received, P published on /clock (last t = X s), R rejected ... H Hz wall"
  read -r c_pub c_rej c_hz <<< "$(sed -n 's/^sim_clock: summary: .* received, \([0-9]*\) published .*), \([0-9]*\) rejected .*; \([0-9.]*\) Hz wall.*/\1 \2 \3/p' "$tmp/clock.log")"
  c_echo=$(grep -c 'secs:' "$tmp/clock_echo.log" 2>/dev/null)
  ok=0
  [ -n "${c_pub:-}" ] && [ "$c_pub" -gt 3000 ] && [ "$c_rej" = 0 ] && awk -v h="$c_hz" 'BEGIN { exit !(h >= 900 && h <= 1100) }' \
    && [ "${c_echo:-0}" -ge 6 ] && grep -q 'sim_clock_node exit 0' "$tmp/clock.log" && ok=1
  add_case sim_clock_node_publishes_clock $ok "/use_sim_time true: sim_clock_node published ${c_pub:-?} /clock msgs at ${c_hz:-?} Hz wall (need > 3000, 900..1100 Hz), ${c_rej:-?} rejected (need 0); rostopic echo got $((${c_echo:-0} / 2)) /clock msgs (need 3); exit 0"
  # operator_node -> sim_node: max q_x over the stats lines, the q at the end, overrides / releases.
  qmax=$(sed -n 's/.* stats .*; q=(\([-0-9.]*\), .*/\1/p' "$tmp/sim2.log" | sort -g | tail -1)
  read -r s_ovr s_rel <<< "$(sed -n 's/^sim_node: summary.* overrides=\([0-9]*\) timeouts=[0-9]* releases=\([0-9]*\) .*/\1 \2/p' "$tmp/sim2.log")"
  qend=$(sed -n 's/^sim_node: summary.*; q=(\([-0-9.]*\), .*/\1/p' "$tmp/sim2.log")
  o_sent=$(sed -n 's/^operator: stopped (end of ~script): \([0-9]*\) HAND_TARGET sent.*/\1/p' "$tmp/op.log")
  ok=0
  [ -n "${qmax:-}" ] && [ -n "${qend:-}" ] && awk -v m="$qmax" -v e="$qend" 'BEGIN { exit !(m > 15 && m < 45 && e > -7.5 && e < 7.5) }' \
    && [ "${s_ovr:-0}" = 1 ] && [ "${s_rel:-0}" = 1 ] && [ "${o_sent:-0}" -ge 200 ] && grep -q 'operator_node exit 0' "$tmp/op.log" && ok=1
  add_case operator_node_script_moves_device $ok "operator_node (script, 30 mm x for 1.5 s) sent ${o_sent:-?} HAND_TARGET (need >= 200): device q_x max ${qmax:-?} mm in sim_node's 4 Hz stats (need 15..45), ${qend:-?} mm at the end after release (need |.| < 7.5); overrides ${s_ovr:-?}, releases ${s_rel:-?} (need 1, 1)"
else
  echo "test_sim_node_netns: ROS phase skipped (roscore / rostopic / sim_clock_node / operator_node not found)"
fi

# The NaN HAND_TARGET the client sent last must be counted in sim_node's summary line
# ("| hand MODE: target N ok, R rejected (nonfinite F, ..."), and the hand must then hold the
# centre (the client fell silent).
hand=$(sed -n 's/^sim_node: summary.*| hand \([a-z]*\): target \([0-9]*\) ok, \([0-9]*\) rejected (nonfinite \([0-9]*\),.*/\1 \2 \3 \4/p' "$tmp/sim.log")
read -r hand_mode hand_ok hand_rej hand_nan <<< "${hand:-none 0 0 0}"
detail="sim_node summary: hand mode $hand_mode, $hand_ok HAND_TARGET accepted, $hand_rej rejected ($hand_nan non-finite); need >= 100 accepted, exactly 1 rejected and non-finite, mode hold"
echo "test_sim_node_netns: $detail"
if [ "$hand_ok" -ge 100 ] && [ "$hand_rej" = 1 ] && [ "$hand_nan" = 1 ] && [ "$hand_mode" = hold ]; then
  case_xml='<testcase classname="sim_node_netns" name="hand_target_nan_rejected"><system-out>'"$detail"'</system-out></testcase>'
else
  case_xml='<testcase classname="sim_node_netns" name="hand_target_nan_rejected"><failure message="'"$detail"'"/></testcase>'
  crc=1
fi
case_xml="$case_xml$ros_cases"
sed -i "s#</testsuite>#${case_xml//&/\\&}</testsuite>#" "$out"
tests=$(grep -o '<testcase ' "$out" | wc -l); failures=$(grep -o '<failure' "$out" | wc -l)
sed -i -e "s/<testsuite name=\"sim_node_netns\" tests=\"[0-9]*\" failures=\"[0-9]*\"/<testsuite name=\"sim_node_netns\" tests=\"$tests\" failures=\"$failures\"/" "$out"
echo "test_sim_node_netns: client exit $crc, sim_node exit $src, ${wall} s wall"
exit "$crc"
