#!/usr/bin/env bash
# Screenshot of the real rviz showing a recorded flight bag, headless (docs/pictures.md): Xvfb, a private
# ROS master, /use_sim_time, rviz with config/swarm_teleop.rviz, `rosbag play --clock` of the
# second that ends SECONDS_INTO_BAG (the markers are in the bag at 10 Hz on /viz/markers, every
# marker in every message, so one second shows the whole scene), then `import -window root`.
#   scripts/rviz_snapshot.sh BAG OUT_PNG [--at SECONDS_INTO_BAG] [--span S] [--timeout S] [--config F]
#                             [--empty F] [--no-play]
#     --at S       the moment shown, seconds after the bag's first message (default 16: the
#                  square of square_passage is in the gap then)
#     --span S     seconds of the bag played before that moment (default 1.5)
#     --timeout S  give up when rviz is not up / subscribed after S seconds (default 40)
#     --config F   rviz config (default config/swarm_teleop.rviz)
#     --empty F    also a screenshot F of the same rviz before the bag plays (the empty scene:
#                  the negative check of scripts/check_rviz_snapshot.py)
#     --no-play    rviz only, no bag played (BAG is not read): OUT_PNG is the empty scene
# As root with `ip netns`, everything (Xvfb, master, rviz, rosbag) runs inside a private network
# namespace (scripts/netns_run.sh); otherwise on the host with ROS on localhost (a free port)
# and Xvfb on a free display with -nolisten tcp. Every process started here is stopped on exit.
# rviz is CPU heavy (llvmpipe): run it under `flock /tmp/flight.lock` on a shared machine (the
# flight tests' caller already holds that lock, so this script does not take it itself).
# Exit status: 0 screenshot written; 1 failure (rviz died, never subscribed, no screenshot); 2 usage.
set -euo pipefail
prog=rviz_snapshot
here=$(cd "$(dirname "$0")/.." && pwd)
usage() { sed -n '6,15p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
bag="" png="" at=16 span=1.5 timeout=40 play=1 inside=0 empty="" config=$here/config/swarm_teleop.rviz
pos=()
while [ $# -gt 0 ]; do
  case "$1" in
    --at) at=$2; shift 2 ;;
    --span) span=$2; shift 2 ;;
    --timeout) timeout=$2; shift 2 ;;
    --config) config=$(cd "$(dirname "$2")" && pwd)/$(basename "$2"); shift 2 ;;
    --empty) empty=$(cd "$(dirname "$2")" && pwd)/$(basename "$2"); shift 2 ;;
    --no-play) play=0; shift ;;
    --inside) inside=1; shift ;;
    -h|--help) usage ;;
    -*) echo "$prog: unknown option $1" >&2; usage ;;
    *) pos+=("$1"); shift ;;
  esac
done
[ ${#pos[@]} = 2 ] || usage
bag=${pos[0]} png=${pos[1]}
[ "$play" = 0 ] || [ -f "$bag" ] || { echo "$prog: no bag $bag" >&2; exit 1; }
[ "$play" = 0 ] || bag=$(cd "$(dirname "$bag")" && pwd)/$(basename "$bag")
mkdir -p "$(dirname "$png")"
png=$(cd "$(dirname "$png")" && pwd)/$(basename "$png")
[ -f "$here/install/setup.sh" ] || { echo "$prog: $here/install missing (colcon build first)" >&2; exit 1; }
for c in Xvfb import; do command -v $c >/dev/null || { echo "$prog: $c not installed" >&2; exit 1; }; done

if [ "$inside" = 0 ] && [ "$(id -u)" = 0 ] && ip netns list >/dev/null 2>&1; then
  args=(--inside --at "$at" --span "$span" --timeout "$timeout" --config "$config")
  [ "$play" = 1 ] || args+=(--no-play)
  [ -z "$empty" ] || args+=(--empty "$empty")
  exec "$here/scripts/netns_run.sh" -- "$0" "${args[@]}" "$bag" "$png"
fi
t_start=$(date +%s.%N)
calc() { awk "BEGIN { printf \"%.3f\", $1 }"; }  # float arithmetic (awk: no bc needed)
later_than() { awk "BEGIN { exit !($(date +%s.%N) > $1) }"; }
say() { printf '%s: [%5.1f s] %s\n' "$prog" "$(calc "$(date +%s.%N) - $t_start")" "$*"; }
[ "$inside" = 1 ] && say "inside a private network namespace" || say "on the host: ROS on localhost"

work=$(mktemp -d /tmp/rviz_snapshot.XXXXXX)
pids=()
cleanup() {
  local p
  # Newest first: rosbag, rviz, the master, Xvfb; TERM, then KILL what is left after 3 s.
  for ((k = ${#pids[@]} - 1; k >= 0; k--)); do kill "${pids[k]}" 2>/dev/null || true; done
  for _ in $(seq 30); do
    local alive=0
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ $alive = 0 ] && break
    sleep 0.1
  done
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; wait "$p" 2>/dev/null || true; done
  [ -n "${keep_logs:-}${RVIZ_SNAPSHOT_KEEP:-}" ] && echo "$prog: logs in $work" >&2 || rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
fail() { echo "$prog: FAIL: $*" >&2; keep_logs=1; exit 1; }

# ---- Xvfb on a free display (the lock file and the socket are the X server's own claim).
disp=""
for n in $(seq 90 160); do
  if [ ! -e "/tmp/.X$n-lock" ] && [ ! -e "/tmp/.X11-unix/X$n" ]; then disp=$n; break; fi
done
[ -n "$disp" ] || fail "no free X display in :90..:160"
Xvfb ":$disp" -screen 0 1280x800x24 -nolisten tcp -noreset +extension GLX > "$work/xvfb.log" 2>&1 &
pids+=($!)
export DISPLAY=":$disp"
for _ in $(seq 100); do xdpyinfo >/dev/null 2>&1 && break; kill -0 "${pids[0]}" 2>/dev/null || break; sleep 0.1; done
xdpyinfo >/dev/null 2>&1 || fail "Xvfb :$disp did not start ($(tail -3 "$work/xvfb.log" | tr '\n' ' '))"
say "Xvfb on :$disp (1280x800x24)"

# ---- a private ROS master on a free loopback port (unless ROS_MASTER_URI is given; read
# before the setup script, which might set a default).
given_master=${ROS_MASTER_URI:-}
set +u
# shellcheck disable=SC1091
COLCON_CURRENT_PREFIX=$here/install . "$here/install/setup.sh"
set -u
export ROS_HOSTNAME=localhost ROS_LOG_DIR="$work/ros_logs" ROS_HOME="$work/ros_home"
export LIBGL_ALWAYS_SOFTWARE=1 XDG_RUNTIME_DIR="$work/xdg"
mkdir -p "$XDG_RUNTIME_DIR"; chmod 700 "$XDG_RUNTIME_DIR"
if [ -z "$given_master" ] || [ "$inside" = 1 ]; then
  port=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  export ROS_MASTER_URI=http://localhost:$port
  # shellcheck disable=SC1091
  . "$here/scripts/ros_master.sh"
  : > "$work/roscore.log"
  ros_master_start "$port" "$work/roscore.log" || fail "roscore on port $port did not come up (see $work/roscore.log)"
  pids+=("$ROS_MASTER_PID")
  say "ROS master $ROS_MASTER_URI"
else
  export ROS_MASTER_URI=$given_master
  say "using the ROS master $ROS_MASTER_URI"
fi
rosparam set /use_sim_time true

# ---- rviz, then wait until it subscribes to the markers (its displays are up then).
rviz -d "$config" > "$work/rviz.log" 2>&1 &
rviz_pid=$!
pids+=($rviz_pid)
deadline=$(calc "$(date +%s.%N) + $timeout")
until rostopic info /viz/markers 2>/dev/null | sed -n '/^Subscribers:/,$p' | grep -q '/rviz'; do
  kill -0 $rviz_pid 2>/dev/null || fail "rviz died ($(grep -m3 -iE 'error|fatal' "$work/rviz.log" | tr '\n' ' '))"
  later_than "$deadline" && fail "rviz did not subscribe to /viz/markers within $timeout s"
  sleep 0.2
done
say "rviz up (pid $rviz_pid), subscribed to /viz/markers"

if [ -n "$empty" ]; then
  sleep 2
  import -window root "$empty" || fail "import -window root failed"
  say "screenshot before the bag: $empty ($(stat -c %s "$empty") bytes)"
fi

# ---- play the bag up to the chosen moment; rviz shows the last markers once the clock stops.
if [ "$play" = 1 ]; then
  s0=$(calc "($at - $span < 0) ? 0 : $at - $span")
  dur=$(calc "$at - $s0")
  say "rosbag play --clock -s $s0 -u $dur $(basename "$bag") (the moment $at s into the bag)"
  rosbag play --clock -q -d 1 -s "$s0" -u "$dur" "$bag" --topics /viz/markers /tf /tf_static > "$work/play.log" 2>&1 &
  play_pid=$!
  pids+=($play_pid)
  # rosbag play waits -d 1 s after advertising, so rviz is connected before the first message.
  wait $play_pid || fail "rosbag play failed ($(tail -3 "$work/play.log" | tr '\n' ' '))"
  say "bag played: $dur s of /viz/markers (10 Hz, the whole scene in each) and /tf"
fi
# Let rviz render a few frames of the last state (30 fps nominal; llvmpipe is slower).
sleep 2
kill -0 $rviz_pid 2>/dev/null || fail "rviz died during the replay ($(tail -3 "$work/rviz.log" | tr '\n' ' '))"
import -window root "$png" || fail "import -window root failed"
say "screenshot $png ($(stat -c %s "$png") bytes)"
