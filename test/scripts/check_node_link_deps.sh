#!/usr/bin/env bash
# The flight nodes are free of the simulator in the BUILT binaries (docs/architecture.md,
# "Layers of code"; docs/flying_real_vehicles.md): for each node, `ldd` (the whole run-time
# dependency closure, not only the direct NEEDED entries) must show
#   - no libswarm_teleop_sim / libswarm_teleop_sim_lcm (the simulator's libraries),
#   - no Bullet (libBullet*, libLinearMath) and no OSMesa,
#   - the hardware links library libswarm_teleop_links (so the check looks at a real node).
# A control case checks that sim_node does show Bullet and the simulator: the same grep would see
# them if a node linked them. One JUnit testcase per binary.
# Usage: check_node_link_deps.sh <dir of the built executables> <junit_xml_out>
set -u
dir=$1; out=$2
mkdir -p "$(dirname "$out")"
nodes="attitude_node position_node safe_module_node vp_node uav_stack_node pspm_master_node viz_node
       operator_node link_emulator_node record_gate_node sim_clock_node"
forbidden='libswarm_teleop_sim(_lcm)?\.so|libBullet[A-Za-z]*\.so|libLinearMath[A-Za-z]*\.so|libOSMesa'
esc() { sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g' -e 's/"/\&quot;/g'; }
cases="" failures=0 n=0
verdict() {  # name, failure text ("" = pass)
  n=$((n + 1))
  if [ -n "$2" ]; then
    cases+="<testcase classname=\"node_link_deps\" name=\"$1\"><failure message=\"$(printf '%s' "$2" | head -1 | esc)\">$(printf '%s' "$2" | esc)</failure></testcase>"
    failures=$((failures + 1)); echo "node_link_deps: $1: FAILED"; echo "$2"
  else
    cases+="<testcase classname=\"node_link_deps\" name=\"$1\"/>"; echo "node_link_deps: $1: OK"
  fi
}
for node in $nodes; do
  bin="$dir/$node"
  if [ ! -x "$bin" ]; then verdict "$node" "$bin: not built"; continue; fi
  deps=$(ldd "$bin" 2>&1) || { verdict "$node" "ldd $bin failed: $deps"; continue; }
  bad=$(printf '%s\n' "$deps" | grep -E "$forbidden" || true)
  if [ -n "$bad" ]; then verdict "$node" "links the simulator: $bad"
  elif ! printf '%s\n' "$deps" | grep -q 'libswarm_teleop_links\.so'; then
    verdict "$node" "does not link libswarm_teleop_links (ldd: $(printf '%s' "$deps" | grep swarm_teleop | tr '\n' ' '))"
  elif printf '%s\n' "$deps" | grep -q 'not found'; then
    verdict "$node" "unresolved libraries: $(printf '%s\n' "$deps" | grep 'not found')"
  else verdict "$node" ""; fi
done
# Control: the simulator itself links Bullet and libswarm_teleop_sim, and the grep sees it.
sim_deps=$(ldd "$dir/sim_node" 2>&1 || true)
if printf '%s\n' "$sim_deps" | grep -qE 'libBullet' && printf '%s\n' "$sim_deps" | grep -qE 'libswarm_teleop_sim\.so'; then
  verdict control_sim_node_links_bullet ""
else
  verdict control_sim_node_links_bullet "sim_node shows no Bullet / libswarm_teleop_sim in ldd: the check would be blind"
fi
printf '<?xml version="1.0"?>\n<testsuite name="node_link_deps" tests="%d" failures="%d" errors="0">%s</testsuite>\n' \
  "$n" "$failures" "$cases" > "$out"
[ "$failures" -eq 0 ]
