#!/usr/bin/env bash
# rostest of the ROS flight inside a private network namespace (real ROS master started by
# rostest, real LCM multicast on the namespace's loopback, nothing leaves it).
#   test_ros_flight.sh PACKAGE_SOURCE_DIR TEST_FILE XML_OUT
# After the flight, a recorded bag gets the testcase bag_has_expected_topics (scripts/check_bag.py)
# and, for flight_clean, rviz_replay_shows_markers: the bag replayed into the real rviz under Xvfb
# (scripts/rviz_snapshot.sh, 16 s into the bag: the square in the gap), the screenshot's content
# checked by scripts/check_rviz_snapshot.py, and the same check run on the screenshot of the same
# rviz before the bag played, which must fail (the negative self-check: the assertion can fail).
# The screenshots are $out/rviz_replay.png and $out/rviz_empty.png (out=/tmp/swarm_teleop_<test>).
set -euo pipefail
src=$1 test_file=$2 xml=$3
name=$(basename "$test_file" .test)
out=/tmp/swarm_teleop_$name
rm -rf "$out"; mkdir -p "$out" "$(dirname "$xml")"
# shellcheck disable=SC1091
. "$(dirname "$0")/junit.sh"
fail_xml() { junit_fail "$xml" "$name" "$name" "$1"; }
[ -f "$src/install/setup.sh" ] || fail_xml "install/setup.sh missing (colcon build first)"
# shellcheck disable=SC1091
. "$src/scripts/bag_ram.sh"   # a recorded bag is written to RAM, then moved to $out (see the file)
bag_arg="" bag_dir=""
if grep -q 'name="bag_dir"' "$src/test/ros/$test_file" && bag_dir=$(bag_ram_dir); then bag_arg="bag_dir:=$bag_dir"; fi
inner=$out/inner.sh
cat > "$inner" <<INNER
#!/usr/bin/env bash
COLCON_CURRENT_PREFIX=$src/install . $src/install/setup.sh
export ROS_HOSTNAME=localhost ROS_LOG_DIR=$out/ros_logs ROS_HOME=$out/ros_home
cd $out
rostest --results-base-dir $out/results swarm_teleop $name.test out:=$out $bag_arg
INNER
chmod +x "$inner"
rc=0
# shellcheck disable=SC1091
. "$src/scripts/softirq_boost.sh"   # ksoftirqd at SCHED_FIFO for the flight (see the file)
softirq_boost > "$out/softirq_boost.log"
trap 'softirq_restore; bag_ram_move "$bag_dir" "$out"' EXIT
"$src/scripts/netns_run.sh" -- "$inner" > "$out/rostest.log" 2>&1 || rc=$?
softirq_restore
trap - EXIT
bag_ram_move "$bag_dir" "$out"
res=$(find "$out/results" -name "rosunit-*.xml" 2>/dev/null | head -1 || true)  # the test node's own results
[ -n "$res" ] || { tail -40 "$out/rostest.log" >&2; fail_xml "rostest wrote no result (exit $rc); see $out/rostest.log"; }
cp "$res" "$xml"
grep -q 'errors="0"' "$xml" || sed -i 's/<testsuite /<testsuite errors="0" /' "$xml"
[ -f "$out/report.json" ] && cat "$out/report.json"
# Appends a testcase to the JUnit XML: add_case NAME PASSED(0|1) LOG SECONDS; a failure carries
# the log's last lines as its message (XML-escaped; '#' and '\' dropped for the sed below).
add_case() {
  local case_xml msg
  if [ "$2" = 0 ]; then
    case_xml='<testcase classname="'$name'" name="'$1'" time="'$4'"/>'
  else
    msg=$(tail -40 "$3" | sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g' -e 's/"/\&quot;/g' | tr -d '#\\' | tr '\n' ' ')
    case_xml='<testcase classname="'$name'" name="'$1'" time="'$4'"><failure message="'"$msg"'"/></testcase>'
    rc=1
  fi
  case_xml=${case_xml//&/\\&}
  sed -i "s#</testsuite>#$case_xml</testsuite>#" "$xml"
}
# A recorded flight: the bag must be closed (the monitor waits for the recorder to close it
# before the flight ends; ~recorder, ~bag) and hold every topic a replay needs.
if [ -f "$out/flight.bag" ] || [ -f "$out/flight.bag.active" ]; then
  bag_rc=0
  t0=$(date +%s.%N)
  set +u
  COLCON_CURRENT_PREFIX=$src/install . "$src/install/setup.sh"
  set -u
  # Closed and readable (a bag the recorder left open is recovered, and that is said in the
  # log), then every stream checked (the flight tests record all of them: record_all).
  { bag_finish "$out/flight.bag" &&
    /usr/bin/python3 "$src/scripts/check_bag.py" --all "$out/flight.bag"; } > "$out/check_bag.log" 2>&1 || bag_rc=1
  cat "$out/check_bag.log"
  add_case bag_has_expected_topics $bag_rc "$out/check_bag.log" "$(awk "BEGIN { printf \"%.3f\", $(date +%s.%N) - $t0 }")"
fi
# The recorder of a lockstep flight runs round-robin, SCHED_RR 50, when this host permits
# real-time classes (at SCHED_FIFO it livelocked on one core; docs/realtime.md), else as it is:
# every thread of the real rosbag record, as the monitor read them before stopping it.
if [ -f "$out/report.json" ] && { [ -f "$out/flight.bag" ] || [ -f "$out/flight.bag.active" ]; }; then
  pol_rc=0 log=$out/recorder_round_robin.log
  t0=$(date +%s.%N)
  expect=SCHED_OTHER
  chrt -r 50 true 2>/dev/null && expect=SCHED_RR
  /usr/bin/python3 - "$out/report.json" "$expect" > "$log" 2>&1 <<'PY' || pol_rc=1
import json, sys
rec = json.load(open(sys.argv[1]))["recording"]
print("recorder_round_robin: pid %s, threads by class %s, expected all %s" % (rec["pid"], rec["policies"], sys.argv[2]))
ok = rec["pid"] is not None and list(rec["policies"]) == [sys.argv[2]] and rec["policies"][sys.argv[2]] >= 2
print("recorder_round_robin: %s" % ("OK" if ok else "FAILED"))
sys.exit(0 if ok else 1)
PY
  cat "$log"
  add_case recorder_round_robin $pol_rc "$log" "$(awk "BEGIN { printf \"%.3f\", $(date +%s.%N) - $t0 }")"
fi
# The stall-and-load flight: the disturbance must really have happened (the flight's own
# assertions are the monitor's, above): every planned SIGSTOP of the whole flight done, each
# for at least the planned time and over the flight's processes, and the CPU hogs running.
if [ -f "$out/disturber.json" ] || [ "$name" = flight_stalls ]; then
  dis_rc=0 log=$out/stalls_injected.log
  t0=$(date +%s.%N)
  /usr/bin/python3 - "$out/disturber.json" "$out/truth.json" > "$log" 2>&1 <<'PY' || dis_rc=1
import json, sys
d = json.load(open(sys.argv[1]))
wall = json.load(open(sys.argv[2]))["wall_time_s"]
stops = d["stops"]
print("stalls_injected: %d of %d planned stops (seed %d) of %.0f ms, hogs %d with %.1f CPU s in a %.1f s (wall) flight"
      % (len(stops), len(d["planned_s"]), d["seed"], 1e3 * d["stop_s"], d["hogs"], d["hog_cpu_s"], wall))
for s in stops:
    print("  at simulated %.3f s (planned %.3f): %d processes stopped for %.1f ms"
          % (s["sim_s"], s["planned_sim_s"], s["processes"], 1e3 * s["stopped_wall_s"]))
ok = len(stops) == len(d["planned_s"]) == 5
ok = ok and all(s["stopped_wall_s"] >= d["stop_s"] and s["processes"] >= 20 for s in stops)
# The hogs were runnable from start to end; they get what the flight (SCHED_FIFO when root)
# leaves, which is reported, and must be more than nothing.
ok = ok and d["hogs"] == 2 and d["hogs_alive_at_end"] == 2 and d["hog_cpu_s"] >= 1.0
print("stalls_injected: the hogs had %.0f %% of the 2 cores" % (100.0 * d["hog_cpu_s"] / (2 * wall)))
print("stalls_injected: %s" % ("OK" if ok else "FAILED"))
sys.exit(0 if ok else 1)
PY
  cat "$log"
  add_case stalls_injected $dis_rc "$log" "$(awk "BEGIN { printf \"%.3f\", $(date +%s.%N) - $t0 }")"
fi
# The clean flight's bag replayed into rviz: the screenshot must show the markers, and the
# empty scene of the same rviz must fail the same check.
if [ "$name" = flight_clean ]; then
  viz_rc=0 log=$out/rviz_replay.log
  t0=$(date +%s.%N)
  {
    if [ ! -f "$out/flight.bag" ]; then
      echo "rviz_replay: no closed bag $out/flight.bag"; false
    else
      # A private master always (never a caller's ROS_MASTER_URI): /use_sim_time is set on it.
      env -u ROS_MASTER_URI "$src/scripts/rviz_snapshot.sh" "$out/flight.bag" "$out/rviz_replay.png" --at 16 \
        --empty "$out/rviz_empty.png" &&
        /usr/bin/python3 "$src/scripts/check_rviz_snapshot.py" "$out/rviz_replay.png" --json "$out/rviz_replay.json" &&
        {
          echo "rviz_replay: negative self-check: the same check on the empty scene (rviz before the bag)"
          if /usr/bin/python3 "$src/scripts/check_rviz_snapshot.py" "$out/rviz_empty.png" --json "$out/rviz_empty.json"; then
            echo "rviz_replay: FAILED: the empty scene passed the check, so the check cannot fail"; false
          else
            echo "rviz_replay: OK: the empty scene fails the check, as it must"
          fi
        }
    fi
  } > "$log" 2>&1 || viz_rc=1
  cat "$log"
  add_case rviz_replay_shows_markers $viz_rc "$log" "$(awk "BEGIN { printf \"%.3f\", $(date +%s.%N) - $t0 }")"
fi
# The paper's figures from the same bag (scripts/paper_figures.py --bag): PNGs valid and not
# blank, the plotted numbers equal the monitor's report (test_paper_figures.py, bag cases only).
if [ "$name" = flight_clean ]; then
  fig_rc=0 log=$out/paper_figures.log
  t0=$(date +%s.%N)
  cp -f "$out/report.json" "$out/flight_report.json" 2>/dev/null || true  # the names paper_figures.py
  cp -f "$out/truth.json" "$out/flight_truth.json" 2>/dev/null || true    # looks for beside a bag
  PAPER_FIGURES_BAG=$out/flight.bag PAPER_FIGURES_BAG_ONLY=1 /usr/bin/python3 "$src/test/scripts/test_paper_figures.py" \
    "$src/install/swarm_teleop/lib/swarm_teleop/scenario_runner" "$src" "$out/paper_figures.xml" > "$log" 2>&1 || fig_rc=1
  grep -q 'skipped="0"' "$out/paper_figures.xml" 2>/dev/null || { echo "paper_figures: cases skipped or no result" >> "$log"; fig_rc=1; }
  cat "$log"
  add_case paper_figures_from_bag $fig_rc "$log" "$(awk "BEGIN { printf \"%.3f\", $(date +%s.%N) - $t0 }")"
fi
grep -q '<failure' "$xml" && rc=1
exit $rc
