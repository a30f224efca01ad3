#!/usr/bin/env bash
# Fails when a core-library header or source includes anything but the standard library,
# Eigen or the core's own headers (docs/architecture.md: the core is ROS-free and LCM-free).
# Usage: check_core_is_ros_free.sh <package_dir> <junit_xml_out>
set -u
pkg=$1; out=$2
mkdir -p "$(dirname "$out")"
bad=$(grep -nE '^\s*#\s*include\s*[<"]' "$pkg"/include/swarm_teleop/core/*.hpp "$pkg"/src/core/*.cpp \
      | grep -vE '#\s*include\s*[<"](Eigen/[A-Za-z]+|swarm_teleop/core/[a-z_]+\.hpp|[a-z_]+(\.h)?)[>"]' || true)
bad2=$(grep -nE '#\s*include\s*[<"](ros|lcm|tf2|bullet|btBullet|Bullet|GL|yaml)' \
      "$pkg"/include/swarm_teleop/core/*.hpp "$pkg"/src/core/*.cpp || true)
all=$(printf '%s\n%s\n' "$bad" "$bad2" | sed '/^$/d' | sort -u)
n=$(ls "$pkg"/include/swarm_teleop/core/*.hpp "$pkg"/src/core/*.cpp | wc -l)
esc() { sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g' -e 's/"/\&quot;/g'; }
if [ -n "$all" ]; then
  msg=$(printf '%s' "$all" | esc)
  printf '<?xml version="1.0"?>\n<testsuite name="core_is_ros_free" tests="1" failures="1" errors="0"><testcase classname="core_is_ros_free" name="includes_only_std_and_eigen"><failure message="forbidden include in core">%s</failure></testcase></testsuite>\n' "$msg" > "$out"
  echo "core includes a forbidden header:"; echo "$all"; exit 1
fi
printf '<?xml version="1.0"?>\n<testsuite name="core_is_ros_free" tests="1" failures="0" errors="0"><testcase classname="core_is_ros_free" name="includes_only_std_and_eigen"/></testsuite>\n' > "$out"
echo "core is ROS-free and LCM-free ($n files checked)"
