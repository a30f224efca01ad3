#!/usr/bin/env bash
# Integration test of the whole core composition: core_demo flies experiment 1 on the
# core's own models and exits 0 only when all UAVs passed the gap with no collision or
# separation, tracking error < 0.1 m, E(k) >= 0 and the square restored.
# Usage: run_core_demo.sh <core_demo binary> <junit_xml_out>
set -u
bin=$1; out=$2
mkdir -p "$(dirname "$out")"
log=$("$bin" --quiet --duration 30 2>&1); rc=$?
echo "$log"
esc() { sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g' -e 's/"/\&quot;/g'; }
if [ $rc -eq 0 ]; then
  printf '<?xml version="1.0"?>\n<testsuite name="core_demo" tests="1" failures="0" errors="0"><testcase classname="core_demo" name="experiment1_closed_loop"><system-out>%s</system-out></testcase></testsuite>\n' "$(printf '%s' "$log" | esc)" > "$out"
else
  printf '<?xml version="1.0"?>\n<testsuite name="core_demo" tests="1" failures="1" errors="0"><testcase classname="core_demo" name="experiment1_closed_loop"><failure message="core_demo exited %s">%s</failure></testcase></testsuite>\n' "$rc" "$(printf '%s' "$log" | esc)" > "$out"
fi
exit $rc
