#!/usr/bin/env bash
# rostest of the ROS flight inside a private network namespace (real ROS master started by
# rostest, real LCM multicast on the namespace's loopback, nothing leaves it).
#   test_ros_flight.sh PACKAGE_SOURCE_DIR TEST_FILE XML_OUT
set -euo pipefail
src=$1 test_file=$2 xml=$3
name=$(basename "$test_file" .test)
out=/tmp/swarm_teleop_$name
rm -rf "$out"; mkdir -p "$out" "$(dirname "$xml")"
fail_xml() {
  printf '<?xml version="1.0"?>\n<testsuite name="%s" tests="1" failures="1" errors="0"><testcase classname="%s" name="%s"><failure message="%s"/></testcase></testsuite>\n' \
    "$name" "$name" "$name" "$1" > "$xml"
  echo "test_ros_flight: FAIL: $1" >&2
  exit 1
}
[ -f "$src/install/setup.sh" ] || fail_xml "install/setup.sh missing (colcon build first)"
inner=$out/inner.sh
cat > "$inner" <<INNER
#!/usr/bin/env bash
COLCON_CURRENT_PREFIX=$src/install . $src/install/setup.sh
export ROS_HOSTNAME=localhost ROS_LOG_DIR=$out/ros_logs ROS_HOME=$out/ros_home
cd $out
rostest --results-base-dir $out/results swarm_teleop $name.test out:=$out
INNER
chmod +x "$inner"
rc=0
"$src/scripts/netns_run.sh" -- "$inner" > "$out/rostest.log" 2>&1 || rc=$?
res=$(find "$out/results" -name "rosunit-*.xml" 2>/dev/null | head -1 || true)  # the test node's own results
[ -n "$res" ] || { tail -40 "$out/rostest.log" >&2; fail_xml "rostest wrote no result (exit $rc); see $out/rostest.log"; }
cp "$res" "$xml"
grep -q 'errors="0"' "$xml" || sed -i 's/<testsuite /<testsuite errors="0" /' "$xml"
[ -f "$out/report.json" ] && cat "$out/report.json"
# A recorded flight: the bag must hold every topic a replay needs (rosbag closes it at teardown).
if [ -f "$out/flight.bag" ] || [ -f "$out/flight.bag.active" ]; then
  bag_rc=0
  set +u
  COLCON_CURRENT_PREFIX=$src/install . "$src/install/setup.sh"
  set -u
  /usr/bin/python3 "$src/scripts/check_bag.py" "$out/flight.bag" > "$out/check_bag.log" 2>&1 || bag_rc=1
  cat "$out/check_bag.log"
  msg=$(sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g' "$out/check_bag.log" | tr '\n' ' ')
  if [ $bag_rc = 0 ]; then case_xml='<testcase classname="'$name'" name="bag_has_expected_topics"/>'
  else case_xml='<testcase classname="'$name'" name="bag_has_expected_topics"><failure message="'"$msg"'"/></testcase>'; rc=1; fi
  case_xml=${case_xml//&/\\&}
  sed -i "s#</testsuite>#$case_xml</testsuite>#" "$xml"
fi
grep -q '<failure' "$xml" && rc=1
exit $rc
