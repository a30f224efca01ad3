#!/usr/bin/python3
"""paper_figures.py: the paper's Figs. 4, 7, 8, 9 and the PSPM energy, from a run.

    paper_figures.py --runner DIR | --bag FILE  --out DIR [--scenario-file YAML] [--prefix P]

Input (one of):
  --runner DIR  a scenario_runner output directory: DIR/log.csv (100 Hz rows, NED) and
                DIR/summary.json (its figures and the resolved scenario in "params").
  --bag FILE    a ROS flight bag (scripts/flight.sh --record): /master/state, /master/q,
                /uav<i>/vp and /uav<i>/odom (ENU, docs/ros.md). The scenario (formation,
                obstacles, d_c, ...) comes from --scenario-file, or else from the scenario name in
                flight_truth.json / flight_report.json next to the bag (config/scenarios/NAME.yaml).
  --scenario-file YAML  the scenario to draw (obstacles, formation, d_c, d_s, E_max). For
                --runner it replaces summary.json's params; keys not given take the runner's
                defaults (docs/scenarios.md).
  --prefix P    prepended to every output file name (e.g. "flight_": flight_fig7_teleop.png).
Output, in --out DIR (created):
  fig4_filter.png        Fig. 4: complementary-filter roll/pitch estimate vs truth (runner only:
                         a bag has no attitude truth);
  fig7_teleop.png        Fig. 7: u^t, mean u^o_i, mean UAV velocity, tau, inter-UAV distances;
  fig8_tracking.png      Fig. 8: VP-UAV tracking error ||p_i - x_i|| per UAV;
  fig9_trajectories.png  Fig. 9: XY and XZ trajectories, formation at three instants, obstacles;
  energy.png             PSPM reservoir E(k) and int f^T qdot dt (Theorem 1, eq. (17));
  figures.json           the key numbers computed from the plotted series, and the run's own
                         reference numbers (summary.json / flight_report.json) beside them.
Every figure is in the paper's NED world frame (x North, y East, z Down); a bag's ENU is
converted by enu_to_ned() only. Altitude is plotted as -z_NED.
Exit status: 0 done, 2 bad command line or input (missing file, column or topic), 1 other error.
Code: scripts/swarm_figures/ (its __init__.py says what is where): flight_data.py reads the
flight, numbers.py computes figures.json, plots.py / fig9.py / style.py draw; this file is the
command line (arguments, orchestration, exit status).
"""
import argparse
import json
import os
import sys

# The package beside this file, whatever the working directory (also when loaded by file path).
_HERE = os.path.dirname(os.path.realpath(__file__))
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)

from swarm_figures import InputError  # noqa: E402
from swarm_figures.flight_data import enu_to_ned, read_bag, read_runner  # noqa: E402,F401 (enu_to_ned: tests)
from swarm_figures.numbers import key_numbers  # noqa: E402
from swarm_figures.plots import FIGURES, fig4  # noqa: E402
from swarm_figures.scenario import Scenario, load_yaml  # noqa: E402
from swarm_figures.style import load_matplotlib  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0], usage=__doc__.split("\n\n")[1].strip())
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--runner", metavar="DIR")
    g.add_argument("--bag", metavar="FILE")
    ap.add_argument("--out", metavar="DIR", required=True)
    ap.add_argument("--scenario-file", metavar="YAML")
    ap.add_argument("--prefix", metavar="P", default="")
    args = ap.parse_args(argv)  # exits 2 on a bad command line
    try:
        if args.runner:
            if not os.path.isdir(args.runner):
                raise InputError("runner directory not found: %s" % args.runner)
            run = read_runner(args.runner)
            if args.scenario_file:
                run.scenario = Scenario(load_yaml(args.scenario_file), run.scenario.n, args.scenario_file)
        else:
            run = read_bag(args.bag, args.scenario_file)
    except InputError as e:
        print("paper_figures: error: %s" % e, file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)
    load_matplotlib()
    nums = key_numbers(run)
    produced = {}
    print("paper_figures: %s %s (%s, %d UAVs, %.1f s) -> %s" % (run.source, run.path, run.scenario.name,
                                                              run.scenario.n, nums["duration_s"], args.out))
    for name, fn, what in FIGURES:
        path = os.path.join(args.out, args.prefix + name)
        if fn is fig4 and run.att is None:
            produced[name] = None
            print("  %-22s not produced: the bag has no attitude truth" % (args.prefix + name))
            continue
        fn(run, path, nums)
        produced[name] = what
        print("  %-22s %s (%.0f kB)" % (args.prefix + name, what, os.path.getsize(path) / 1e3))
    nums["figures"] = produced
    with open(os.path.join(args.out, args.prefix + "figures.json"), "w") as f:
        json.dump(nums, f, indent=1, sort_keys=True)
    print("  %-22s min inter-UAV %.4f m, max tracking %.4f m, min E %.4f J, int f^T qdot %+.4f J%s" % (
        args.prefix + "figures.json", nums["min_interdistance_m"], nums["max_tracking_error_m"], nums["min_energy_reservoir_J"],
        nums["master_energy_in_J"],
        "" if nums["cf_rms_error_deg"] is None else ", filter RMS %.3f deg" % nums["cf_rms_error_deg"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
