#!/usr/bin/env bash
# Integration test of the LCM hardware links (DESIGN.md section 5, tier 3 without ROS): sim_node
# runs a scenario in real time over real LCM UDP multicast inside a private network namespace
# (scripts/netns_run.sh), and lcm_test_client flies UAV 1 open loop and pushes the haptic device,
# checking IMU rate and quantisation, mocap, the climb after a thrust increase and the device's
# response (see test/lcm/lcm_test_client.cpp). Then sim_node is stopped with SIGINT and must exit 0.
#
# Usage: test_sim_node_netns.sh BIN_DIR XML_OUT
#   BIN_DIR  directory holding sim_node and lcm_test_client
#   XML_OUT  JUnit XML result file (the client's, or a failure written here)
# Environment: SIM_NODE_TEST_SCENARIO (default config/scenarios/free_flight.yaml),
#              SIM_NODE_TEST_RTF (default 1).
# Needs root (network namespace). Takes ~10 s.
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
mkdir -p "$(dirname "$out")"
tmp=$(mktemp -d /tmp/test_sim_node_netns.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

esc() { sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g' -e 's/"/\&quot;/g'; }
fail_xml() {  # name message log
  printf '<?xml version="1.0"?>\n<testsuite name="sim_node_netns" tests="1" failures="1" errors="0"><testcase classname="sim_node_netns" name="%s"><failure message="%s">%s</failure></testcase></testsuite>\n' \
    "$1" "$(printf '%s' "$2" | esc)" "$(printf '%s' "$3" | esc)" > "$out"
  echo "test_sim_node_netns: FAIL: $2" >&2
  exit 1
}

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
    --rtf $rtf --duration 120 --lcm-url "\$url" --stats-period 2 > "$tmp/sim.log" 2>&1 &
sim=\$!
"$bin_dir/lcm_test_client" --xml "$tmp/client.xml" --lcm-url "\$url" --rtf $rtf --uav 1 \\
    --hover-s 3 --climb-s 3 --force-at-s 1.0 --force-s 1.5 --wait-s 15 > "$tmp/client.log" 2>&1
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
echo "test_sim_node_netns: client exit $crc, sim_node exit $src, ${wall} s wall"
exit "$crc"
