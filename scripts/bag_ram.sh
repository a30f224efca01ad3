# Sourced by scripts/flight.sh and test/scripts/test_ros_flight.sh (bash).
#
# rosbag record writes about 1 MB/s during a flight. On this VM (ext4 on a virtio disk)
# those writes stalled the WHOLE machine, sim_node at SCHED_FIFO 90 included, for 10-100 ms
# at a time. Recorded flights failed (Safe Module takeovers, rotor watchdog trips) in about
# half the runs, and flights without recording never did. With the bag in RAM, 3 of 3
# recorded flights passed, with sim_node at most 2.9 ms late (docs/realtime.md). So the bag
# is written to a private directory in /dev/shm during the flight and moved to its place
# afterwards.
#
# bag_ram_dir: prints a new private directory in /dev/shm (fails when there is none or it has
#   less than 512 MiB free; the caller then records in place).
# bag_ram_move DIR DEST: moves DIR's flight.bag* files to DEST and removes DIR (a no-op when
#   DIR is empty, equal to DEST or not under /dev/shm).
# bag_finish BAG: after the flight, makes sure BAG is a closed, readable bag, and says what it
#   found. The flight's monitor stops the recorder and waits for it to close the bag before the
#   flight is torn down; when that did not happen (the teardown killed the recorder on a busy
#   machine, or no monitor ran), the recorder leaves BAG.active without its index: that file is
#   recovered with `rosbag reindex` and renamed to BAG, which is said on stderr. Returns 0 when
#   BAG is readable (rosbag info), 1 when there is no bag or it cannot be read: a flight whose
#   bag is not readable is never reported as recorded. Needs the ROS environment.
bag_ram_dir() {
  [ -d /dev/shm ] && [ -w /dev/shm ] || return 1
  local free_kb
  free_kb=$(df -Pk /dev/shm 2>/dev/null | awk 'NR == 2 { print $4 }')
  [ -n "$free_kb" ] && [ "$free_kb" -ge 524288 ] || return 1
  mktemp -d /dev/shm/swarm_teleop_bag.XXXXXX
}
bag_ram_move() {
  local dir=$1 dest=$2
  case "$dir" in /dev/shm/swarm_teleop_bag.*) ;; *) return 0 ;; esac
  [ -d "$dir" ] || return 0
  mkdir -p "$dest"
  local f
  for f in "$dir"/flight.bag*; do [ -e "$f" ] && mv -f "$f" "$dest/"; done
  rmdir "$dir" 2>/dev/null || rm -rf "$dir"
}
bag_finish() {
  local bag=$1
  if [ -f "$bag.active" ]; then
    if [ -f "$bag" ]; then
      echo "bag_finish: both $bag and $bag.active exist: keeping $bag, the .active one left as it is" >&2
    else
      echo "bag_finish: the recorder did not close $bag (only $bag.active is there): recovering it with rosbag reindex" >&2
      if rosbag reindex "$bag.active" > "$bag.reindex.log" 2>&1; then
        mv -f "$bag.active" "$bag"
        rm -f "${bag%.bag}.bag.orig.active"
        echo "bag_finish: recovered $bag (rosbag reindex; log $bag.reindex.log)" >&2
      else
        echo "bag_finish: rosbag reindex of $bag.active failed (log $bag.reindex.log): no usable recording" >&2
        return 1
      fi
    fi
  fi
  [ -f "$bag" ] || { echo "bag_finish: no bag at $bag: the flight was not recorded" >&2; return 1; }
  if ! rosbag info "$bag" > "$bag.info" 2>&1; then
    echo "bag_finish: $bag is not readable (rosbag info: $(tail -1 "$bag.info")): no usable recording" >&2
    return 1
  fi
  rm -f "$bag.info"
}
