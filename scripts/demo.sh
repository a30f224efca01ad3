#!/usr/bin/env bash
# make demo: the main job. Today: experiment 1 in the Bullet simulator through the
# deterministic scenario runner (sensors, network, the three control layers, PSPM), then the
# same flight on the core's own models (core_demo). The ROS flight replaces it with issue 4.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p out
bin=install/swarm_teleop/lib/swarm_teleop
for b in scenario_runner core_demo; do
  [ -x "$bin/$b" ] || { echo "demo: $bin/$b missing -- run 'make build' first" >&2; exit 1; }
done
echo "demo: experiment 1 (4 UAVs, 2 m square, 2.5 m gap) in the Bullet simulator"
"$bin/scenario_runner" --scenario config/scenarios/square_passage.yaml --out out/square_passage \
  | tee out/square_passage_summary.txt
/usr/bin/python3 - out/square_passage/summary.json <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
ok = (s["uavs_past_line"] == s["num_uavs"] and s["collisions"] == 0 and s["separations"] == 0
      and s["max_tracking_error_m"] < 0.1 and s["min_energy_reservoir_J"] >= 0)
print("demo: experiment 1 %s (log: out/square_passage/log.csv, summary: out/square_passage/summary.json)"
      % ("OK" if ok else "FAILED"))
sys.exit(0 if ok else 1)
PY
echo
echo "demo: the same flight on the core's own models (no Bullet, ideal sensors)"
"$bin/core_demo" --duration 30 --delay-ms 20 | tee out/core_demo_summary.txt
