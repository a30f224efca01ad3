"""swarm_figures: the code behind scripts/paper_figures.py (the paper's Figs. 4, 7, 8, 9 and the
PSPM energy, from a scenario_runner run directory or a ROS flight bag).

What is where:
  scenario.py     Scenario: formation, d_c / d_s, E_max, N_t / N_s and obstacles, from a runner
                  summary's "params" or a scenario YAML (load_yaml), with the runner's defaults.
  flight_data.py  Run, the in-memory flight every figure reads (NED, SI); read_runner() (log.csv +
                  summary.json), read_bag() (ROS topics in ENU); enu_to_ned(), the only frame
                  conversion.
  numbers.py      key_numbers(): the numbers of figures.json, computed from the plotted series;
                  distances(), instants() (Fig. 9's three instants).
  style.py        matplotlib (Agg, imported late), DPI, colours, save() (palette PNG), titles,
                  legends.
  plots.py        fig4(), fig7(), fig8(), fig_energy() and FIGURES, the table of outputs.
  fig9.py         fig9(): XY / XZ trajectories, the formation at three instants, obstacles.
Frames and units: NED world (x North, y East, z Down), SI (m, m/s, N, J, s; attitude in rad in a
Run, in deg in figures.json and on the plots); altitude is plotted as -z_NED.
scripts/paper_figures.py is the command line (arguments, orchestration, exit status).
"""


class InputError(Exception):
    """Bad command line or input: exit status 2 with the message."""
