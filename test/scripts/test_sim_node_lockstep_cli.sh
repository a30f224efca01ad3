#!/usr/bin/env bash
# sim_node's lockstep command line fails clearly instead of hanging (docs/realtime.md "Lockstep"):
#   * no participant ever registers: exit 4 after --lockstep-join-timeout, naming how many came;
#   * a bad --lockstep / --lockstep-grace value: exit 2 naming the option.
# On memq:// (in-process LCM): no network, no ROS master.
#   test_sim_node_lockstep_cli.sh SIM_NODE SOURCE_DIR XML_OUT
set -u
sim=$1 src=$2 xml=$3
scenario=$src/config/scenarios/square_passage.yaml
mkdir -p "$(dirname "$xml")"
tmp=$(mktemp -d /tmp/test_sim_node_lockstep.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
cases="" failures=0 n=0
esc() { sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g' -e 's/"/\&quot;/g' | tr '\n' ' '; }
# check NAME WANT_RC WANT_TEXT -- ARGS...: runs sim_node with ARGS (60 s at most).
check() {
  local name=$1 want_rc=$2 want=$3; shift 4
  local t0 rc=0 dt
  t0=$(date +%s.%N)
  timeout 60 "$sim" --scenario "$scenario" --lcm-url memq:// --no-realtime "$@" > "$tmp/$name.log" 2>&1 || rc=$?
  dt=$(awk "BEGIN { printf \"%.3f\", $(date +%s.%N) - $t0 }")
  n=$((n + 1))
  if [ "$rc" = "$want_rc" ] && grep -q -- "$want" "$tmp/$name.log"; then
    echo "test_sim_node_lockstep_cli: $name: OK (exit $rc in $dt s): $(grep -m1 -- "$want" "$tmp/$name.log")"
    cases+="<testcase classname=\"sim_node_lockstep_cli\" name=\"$name\" time=\"$dt\"/>"
  else
    failures=$((failures + 1))
    echo "test_sim_node_lockstep_cli: $name: FAILED: exit $rc (want $want_rc), output:" >&2
    tail -5 "$tmp/$name.log" >&2
    cases+="<testcase classname=\"sim_node_lockstep_cli\" name=\"$name\" time=\"$dt\"><failure message=\"exit $rc, want $want_rc and '$want': $(tail -3 "$tmp/$name.log" | esc)\"/></testcase>"
  fi
}
check nobody_registers_exit_4 4 "only 0 of 3 participants registered within 1 s" -- --lockstep 3 --lockstep-join-timeout 1 --duration 1
check zero_participants_refused 2 "\-\-lockstep 0" -- --lockstep 0
check fractional_participants_refused 2 "expected a whole number of participants" -- --lockstep 2.5
check short_grace_refused 2 "\-\-lockstep-grace 0.1" -- --lockstep 2 --lockstep-grace 0.1
printf '<?xml version="1.0"?>\n<testsuite name="sim_node_lockstep_cli" tests="%d" failures="%d" errors="0">%s</testsuite>\n' \
  "$n" "$failures" "$cases" > "$xml"
[ "$failures" = 0 ]
