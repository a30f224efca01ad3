#!/usr/bin/env bash
# make demo: the main job. Today: the closed-loop flight of the core library on its own
# models (core_demo, see README.md); the Bullet + ROS flight replaces it with issues 3-4.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p out
bin=install/swarm_teleop/lib/swarm_teleop/core_demo
[ -x "$bin" ] || { echo "demo: $bin missing -- run 'make build' first" >&2; exit 1; }
echo "demo: experiment 1 (4 UAVs, 2 m square, 2.5 m gap) on the core's own models"
"$bin" --duration 30 --delay-ms 20 | tee out/core_demo_summary.txt
