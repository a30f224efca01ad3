#!/usr/bin/env bash
# make demo: the main job. The 4-UAV ROS flight through the passage (every layer a separate
# node, real ROS master, real LCM, the Bullet simulator; in a private network namespace when
# root), recorded to out/flight/flight.bag and judged by flight_monitor; before it, the same
# experiment in the deterministic scenario runner and on the core's own models.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p out
bin=install/swarm_teleop/lib/swarm_teleop
for b in scenario_runner core_demo snapshot_renderer; do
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

echo
echo "demo: the ROS flight: sim_node + pspm_master_node + 4 x (vp, position, safe_module, attitude)"
scripts/flight.sh --record --out out/flight
echo "demo: bag out/flight/flight.bag, summary out/flight/summary.txt"

echo
echo "demo: the bag replayed into rviz (Xvfb), screenshot out/flight/rviz_replay.png"
scripts/rviz_snapshot.sh out/flight/flight.bag out/flight/rviz_replay.png --at 16 \
  && /usr/bin/python3 scripts/check_rviz_snapshot.py out/flight/rviz_replay.png

echo
echo "demo: the paper's figures (Figs. 4, 7, 8, 9, energy) from the runner and from the ROS flight"
/usr/bin/python3 scripts/paper_figures.py --runner out/square_passage --out out/figures --prefix square_passage_
/usr/bin/python3 scripts/paper_figures.py --bag out/flight/flight.bag --out out/figures --prefix flight_
echo "demo: figures in out/figures/"

echo
echo "demo: OSMesa snapshots (no X server): experiment 1 before, in and after the gap, and the ROS flight"
"$bin/snapshot_renderer" --runner out/square_passage --out out/snapshots/square_passage --times 6,12.5,22 \
  --camera -9,-5.5,-12,-0.5,0.5,-1.0 --fov 40 --width 1024 --height 576
"$bin/snapshot_renderer" --bag out/flight/flight.bag --scenario config/scenarios/square_passage.yaml \
  --out out/snapshots/flight --every 5
echo "demo: snapshots in out/snapshots/"
