# shellcheck shell=bash
# Sourced: ros_master_start PORT LOG -- starts roscore on PORT (output appended to LOG) and
# waits until the master answers. roscore gives its rosmaster only 10 s to come up; on a loaded
# 2-core machine rosmaster's Python start-up took longer, roscore gave up ("could not contact
# master") and a roslaunch --wait after it then waited forever. So: up to 3 attempts, each
# waiting up to 60 s for `rosparam list` while roscore lives. Sets ROS_MASTER_PID (roscore's
# pid). Returns 1, with a message on stderr naming LOG, when no attempt worked.
ros_master_start() {
  local port=$1 log=$2 attempt k
  ROS_MASTER_PID=
  for attempt in 1 2 3; do
    ROS_MASTER_URI=http://localhost:$port roscore -p "$port" >> "$log" 2>&1 &
    ROS_MASTER_PID=$!
    for k in $(seq 600); do
      ROS_MASTER_URI=http://localhost:$port rosparam list >/dev/null 2>&1 && return 0
      kill -0 "$ROS_MASTER_PID" 2>/dev/null || break  # roscore gave up: try again
      sleep 0.1
    done
    echo "ros_master: roscore on port $port did not come up (attempt $attempt of 3, $((k / 10)) s)" >&2
    kill "$ROS_MASTER_PID" 2>/dev/null; wait "$ROS_MASTER_PID" 2>/dev/null
  done
  echo "ros_master: no ROS master on port $port after 3 attempts; see $log" >&2
  return 1
}
