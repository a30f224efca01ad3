# A test bed of several hosts on one machine (docs/deployment.md), to be sourced:
#   . scripts/multihost_bed.sh
#   bed_up PREFIX N        creates the hosts PREFIX_gs (ground station: ROS master, simulator,
#                          PSPM master) and PREFIX_uav1 .. PREFIX_uavN (one per UAV), each a
#                          network namespace with one interface eth0 and its own address, joined
#                          by veth pairs to the bridge br0 of a namespace of its own, PREFIX_net;
#   bed_exec PREFIX HOST CMD...   runs CMD on HOST (gs, uav1, ...) with that host's ROS_IP,
#                          ROS_MASTER_URI (the ground station's master) and LCM_DEFAULT_URL;
#   bed_down PREFIX N      deletes every namespace of the bed (and with them the veths and the
#                          bridge); safe to call twice, and from an EXIT trap.
# Addresses: 10.231.0.1 the ground station, 10.231.0.(10 + i) UAV i, /24 on the bridge. No host
# has a default route or any other interface than eth0 and lo, and the bridge's namespace has no
# uplink: nothing of the bed can reach the machine's real interfaces, nor they it.
# LCM: multicast 239.255.76.67 (one port per link direction, lcm_link.hpp) with ttl=1, which
# crosses the bridge and stops there; every host routes 224.0.0.0/4 via its eth0. The bridge
# floods multicast to every port (IGMP snooping off: no querier in the bed).
# Needs root and iproute2. bed_up returns non-zero (with a message) when any step fails.

BED_NET=10.231.0
BED_LCM_URL="udpm://239.255.76.67:7667?ttl=1"

bed_addr() {  # bed_addr HOST -> its address
  case "$1" in
    gs) echo "$BED_NET.1" ;;
    uav*) echo "$BED_NET.$((10 + ${1#uav}))" ;;
    *) echo "bed_addr: unknown host $1" >&2; return 1 ;;
  esac
}

bed_hosts() {  # bed_hosts N -> gs uav1 ... uavN
  local i
  echo -n gs
  for ((i = 1; i <= $1; ++i)); do echo -n " uav$i"; done
  echo
}

bed_up() {
  local prefix=$1 n=$2 h k=0 ns
  [ "$(id -u)" = 0 ] || { echo "multihost_bed: must run as root (network namespaces)" >&2; return 1; }
  ip netns add "${prefix}_net" || return 1
  ip -n "${prefix}_net" link set lo up || return 1
  ip -n "${prefix}_net" link add br0 type bridge mcast_snooping 0 || return 1
  ip -n "${prefix}_net" link set br0 up || return 1
  for h in $(bed_hosts "$n"); do
    ns=${prefix}_$h
    k=$((k + 1))
    ip netns add "$ns" || return 1
    # The pair is made in the bridge's namespace, then one end moves to the host as eth0.
    ip -n "${prefix}_net" link add "p$k" type veth peer name "h$k" || return 1
    ip -n "${prefix}_net" link set "h$k" netns "$ns" || return 1
    ip -n "${prefix}_net" link set "p$k" master br0 up || return 1
    ip -n "$ns" link set "h$k" name eth0 || return 1
    ip -n "$ns" addr add "$(bed_addr "$h")/24" dev eth0 || return 1
    ip -n "$ns" link set eth0 multicast on up || return 1
    ip -n "$ns" link set lo up || return 1
    ip -n "$ns" route add 224.0.0.0/4 dev eth0 || return 1
  done
}

bed_exec() {
  local prefix=$1 host=$2
  shift 2
  ip netns exec "${prefix}_$host" env -u ROS_HOSTNAME ROS_IP="$(bed_addr "$host")" \
    ROS_MASTER_URI="http://$(bed_addr gs):11311" LCM_DEFAULT_URL="$BED_LCM_URL" "$@"
}

bed_down() {
  local prefix=$1 n=$2 h
  for h in $(bed_hosts "$n") net; do
    ip netns pids "${prefix}_$h" 2>/dev/null | xargs -r kill -9 2>/dev/null || true
    ip netns delete "${prefix}_$h" 2>/dev/null || true
  done
}
