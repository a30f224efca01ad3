#!/usr/bin/env bash
# The layering of the code (docs/architecture.md, "Layers of code"): dependencies point one way,
# core <- links <- {sim, nodes}; core <- stack <- config <- {sim, nodes}; core <- {adapters, render, ros}. One JUnit testcase per
# rule; each fails naming every offending #include:
#   core_includes_only_std_and_eigen  include/swarm_teleop/core, src/core: the standard library,
#                                     Eigen and the core's own headers only (ROS-, LCM-, Bullet-free);
#   stack_includes_only_core          include/swarm_teleop/stack, src/stack: the per-UAV layers over the
#                                     core, nothing else of the project (ROS-, LCM-, Bullet-free);
#   links_includes_no_sim_ros_or_render  include/swarm_teleop/links, src/links: core, links, LCM
#                                     and its generated types only;
#   nodes_include_no_sim              nodes/, src/ros, include/swarm_teleop/ros: nothing of the
#                                     simulator (the same binaries fly real vehicles);
#   sim_includes_no_ros_render_or_nodes  sim/: core, config and sim only; no ROS, no render, no
#                                     adapters, no node;
#   render_includes_no_sim            include/swarm_teleop/render, src/render: not the simulator.
# Usage: check_layering.sh <package_dir> <junit_xml_out>
set -u
pkg=$1; out=$2
mkdir -p "$(dirname "$out")"
cd "$pkg" || exit 2
includes() { grep -nE '^\s*#\s*include\s*[<"]' "$@" 2>/dev/null || true; }
files() { find "$@" -type f \( -name '*.hpp' -o -name '*.cpp' -o -name '*.h' \) 2>/dev/null | sort; }

core_files=$(files include/swarm_teleop/core src/core)
stack_files=$(files include/swarm_teleop/stack src/stack)
links_files=$(files include/swarm_teleop/links src/links)
node_files=$(files nodes src/ros include/swarm_teleop/ros)
sim_files=$(files sim)
render_files=$(files include/swarm_teleop/render src/render)

# shellcheck disable=SC2086
core_bad=$( { includes $core_files | grep -vE '#\s*include\s*[<"](Eigen/[A-Za-z]+|swarm_teleop/core/[a-z_]+\.hpp|[a-z_]+(\.h)?)[>"]';
              includes $core_files | grep -E '#\s*include\s*[<"](ros|lcm|tf2|bullet|btBullet|Bullet|GL|yaml)'; } | sort -u)
# shellcheck disable=SC2086
stack_bad=$(includes $stack_files | grep -vE '#\s*include\s*[<"](Eigen/[A-Za-z]+|swarm_teleop/(core|stack)/[a-z_]+\.hpp|[a-z_]+(\.h)?)[>"]' | sort -u)
# shellcheck disable=SC2086
links_bad=$(includes $links_files | grep -vE '#\s*include\s*[<"](swarm_teleop/(core|links)/[a-z_]+\.hpp|swarm_teleop_lcm/[a-z_]+\.hpp|lcm/lcm-cpp\.hpp|[a-z_/]+(\.h)?)[>"]' | sort -u)
# shellcheck disable=SC2086
links_bad+=$(includes $links_files | grep -E '#\s*include\s*[<"](ros/|tf2|yaml|btBullet|bullet|GL/|swarm_teleop/(sim|render|ros|adapters|config)/)' | sort -u)
# shellcheck disable=SC2086
nodes_bad=$(includes $node_files | grep -E '#\s*include\s*[<"](swarm_teleop/sim/|btBullet|bullet|BulletDynamics|sim/)' | sort -u)
# shellcheck disable=SC2086
sim_bad=$(includes $sim_files | grep -E '#\s*include\s*[<"](ros/|rosbag/|tf2|swarm_teleop/(ros|render|adapters)/|nodes/|swarm_teleop/[A-Z][A-Za-z]*\.h)' | sort -u)
# shellcheck disable=SC2086
render_bad=$(includes $render_files | grep -E '#\s*include\s*[<"](swarm_teleop/sim/|btBullet|bullet)' | sort -u)

esc() { sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g' -e 's/"/\&quot;/g'; }
cases="" failures=0
rule() {  # name, offending lines, files checked
  local n; n=$(printf '%s\n' "$3" | sed '/^$/d' | wc -l)
  if [ "$n" -eq 0 ]; then
    cases+="<testcase classname=\"layering\" name=\"$1\"><failure message=\"no file found: the tree moved?\"/></testcase>"
    failures=$((failures + 1)); echo "layering: $1: FAILED (no file found)"; return
  fi
  if [ -n "$2" ]; then
    cases+="<testcase classname=\"layering\" name=\"$1\"><failure message=\"forbidden include\">$(printf '%s' "$2" | esc)</failure></testcase>"
    failures=$((failures + 1)); echo "layering: $1: FAILED"; echo "$2"
  else
    cases+="<testcase classname=\"layering\" name=\"$1\"/>"; echo "layering: $1: OK ($n files)"
  fi
}
rule core_includes_only_std_and_eigen "$core_bad" "$core_files"
rule stack_includes_only_core "$stack_bad" "$stack_files"
rule links_includes_no_sim_ros_or_render "$links_bad" "$links_files"
rule nodes_include_no_sim "$nodes_bad" "$node_files"
rule sim_includes_no_ros_render_or_nodes "$sim_bad" "$sim_files"
rule render_includes_no_sim "$render_bad" "$render_files"
printf '<?xml version="1.0"?>\n<testsuite name="layering" tests="6" failures="%d" errors="0">%s</testsuite>\n' "$failures" "$cases" > "$out"
[ "$failures" -eq 0 ]
