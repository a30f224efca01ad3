#!/usr/bin/env bash
# Runs a command inside a private network namespace in which LCM's UDP multicast works
# (docs/testing.md): loopback up with multicast on and a route 224.0.0.0/4 via lo. Nothing
# sent with ttl=0 leaves the namespace, so parallel runs and the host never see each other.
#
#   netns_run.sh [--name NS] -- CMD [ARGS...]
#
#   --name NS   namespace name (default: swarm_teleop_<pid>_<random>, unique per run); an
#               existing namespace of that name is an error, never reused
#
# The namespace is always deleted on exit (normal end, error, SIGINT, SIGTERM); SIGINT/SIGTERM
# are forwarded to CMD. Exit status: CMD's exit status; 2 usage error; 125 the namespace could
# not be set up (not root, no `ip netns`, name in use).
# Needs root (CAP_SYS_ADMIN + CAP_NET_ADMIN) and iproute2.
set -u

prog=$(basename "$0")
usage() {
  sed -n '6,9p' "$0" | sed 's/^# \{0,1\}//' >&2
}
die_setup() { echo "$prog: error: $*" >&2; exit 125; }

name=""
while [ $# -gt 0 ]; do
  case "$1" in
    --name)
      [ $# -ge 2 ] || { echo "$prog: error: --name needs a value" >&2; usage; exit 2; }
      name=$2; shift 2 ;;
    --name=*) name=${1#--name=}; shift ;;
    -h|--help) usage; exit 0 ;;
    --) shift; break ;;
    *) echo "$prog: error: unexpected argument '$1' (put the command after --)" >&2; usage; exit 2 ;;
  esac
done
[ $# -ge 1 ] || { echo "$prog: error: no command given after --" >&2; usage; exit 2; }

if [ "$(id -u)" != 0 ]; then
  die_setup "must run as root: creating a network namespace needs CAP_SYS_ADMIN (try: sudo $0 ${name:+--name $name }-- $*)"
fi
command -v ip >/dev/null 2>&1 || die_setup "'ip' not found: install iproute2"
if ! ip netns list >/dev/null 2>&1; then
  die_setup "'ip netns' is unavailable here (no network-namespace support in this kernel/container?)"
fi
if [ -z "$name" ]; then
  name="swarm_teleop_$$_${RANDOM}${RANDOM}"
fi
case "$name" in
  *[!A-Za-z0-9_.-]*|"") echo "$prog: error: bad namespace name '$name' (letters, digits, _ . -)" >&2; exit 2 ;;
esac
if ip netns list | awk '{print $1}' | grep -qx -- "$name"; then
  die_setup "network namespace '$name' already exists (choose another --name, or 'ip netns delete $name')"
fi

child=""
cleanup() {
  ip netns delete "$name" 2>/dev/null || true
}
trap cleanup EXIT
forward() {
  local sig=$1
  if [ -n "$child" ] && kill -0 "$child" 2>/dev/null; then
    kill -s "$sig" "$child" 2>/dev/null || true
  else
    exit $((128 + $2))
  fi
}
trap 'forward INT 2' INT
trap 'forward TERM 15' TERM

err=$(ip netns add "$name" 2>&1) || die_setup "ip netns add $name failed: $err"
setup() {
  ip netns exec "$name" ip link set lo up &&
  ip netns exec "$name" ip link set lo multicast on &&
  ip netns exec "$name" ip route add 224.0.0.0/4 dev lo
}
err=$(setup 2>&1) || die_setup "could not configure multicast on lo in namespace $name: $err"

# In the background so that signals reach this shell (and are forwarded) while CMD runs; the
# subshell restores SIGINT/SIGQUIT, which bash would otherwise ignore in an asynchronous command.
( trap - INT QUIT; exec ip netns exec "$name" "$@" ) &
child=$!
rc=0
while :; do
  wait "$child"; rc=$?
  # wait returns > 128 when interrupted by a trapped signal: CMD may still be running.
  if [ "$rc" -gt 128 ] && kill -0 "$child" 2>/dev/null; then continue; fi
  break
done
# If the signal interrupted wait just as CMD ended, its real status is still pending.
wait "$child" 2>/dev/null; r2=$?
[ "$r2" -ne 127 ] && rc=$r2
exit "$rc"
