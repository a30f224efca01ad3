"""The paper's figures except Fig. 9 (fig9.py), one function each, and FIGURES, the output table.

Each figure function is fn(run, path, nums): run a flight_data.Run (NED, SI), path the PNG to
write, nums the figures.json numbers (numbers.key_numbers) that its titles quote.
  fig4        Fig. 4: complementary-filter roll / pitch estimate vs truth, UAV 1 [deg] (needs
              run.att: runner only);
  fig7        Fig. 7: u^t, mean u^o_i, mean UAV velocity [m/s] and tau [N] per NED component,
              inter-UAV distances [m] with d_c, d_s and the nominal distances;
  fig8        Fig. 8: VP-UAV tracking error ||p_i - x_i|| per UAV [m], 5 % of the edge;
  fig_energy  PSPM reservoir E(k) and int f^T qdot dt [J] (Theorem 1, eqs. (16)-(17)).
"""
import numpy as np

from .fig9 import fig9
from .numbers import distances
from .style import AXIS_COLORS, AXIS_NAMES, UAV_COLORS, fig_title, legend, mark_instants, pyplot, save


def fig4(run, path, nums):
    plt = pyplot()
    t, truth, est = run.att
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True, gridspec_kw={"height_ratios": [1, 1, 0.8]})
    for k, (ax, name) in enumerate(zip(axes[:2], ("roll", "pitch"))):
        ax.plot(t, np.degrees(truth[0, :, k]), color="tab:blue", lw=1.2, label="ground truth (simulator)")
        ax.plot(t, np.degrees(est[0, :, k]), color="tab:red", lw=0.9, label="complementary filter estimate")
        ax.set_ylabel("UAV 1 %s [deg]" % name)
        legend(ax, loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    for k, c in ((0, "tab:orange"), (1, "tab:purple")):
        axes[2].plot(t, np.degrees(est[0, :, k] - truth[0, :, k]), color=c, lw=0.7,
                     label="UAV 1 %s error" % ("roll", "pitch")[k])
    axes[2].axhline(0.0, color="k", lw=0.6)
    axes[2].set_ylabel("estimate − truth [deg]")
    axes[2].set_xlabel("time t [s]")
    legend(axes[2], loc="lower right", fontsize=8, ncol=2)
    axes[2].grid(alpha=0.3)
    per = ", ".join("%s: %.2f°" % (i, v) for i, v in sorted(nums["cf_rms_error_per_uav_deg"].items(), key=lambda z: int(z[0])))
    axes[2].set_title("error; all UAVs, roll and pitch: RMS %.2f°, max %.2f° (RMS per UAV %s)" % (
        nums["cf_rms_error_deg"], nums["cf_max_error_deg"], per), fontsize=9)
    fig_title(fig, "Fig. 4 — roll and pitch: complementary filter (Section III-B) vs truth", run)
    fig.tight_layout()
    save(fig, path)


def fig7(run, path, nums):
    plt = pyplot()
    sc = run.scenario
    inst = nums["instants_s"]
    fig, axes = plt.subplots(5, 1, figsize=(9, 13), sharex=True)
    vm = run.v.mean(axis=0)
    panels = [
        (run.ut, "u^t [m/s]", "human velocity command u^t = λH[q(k)] (14), mean over $N_t$ = %s" % sc.control),
        (run.uo, "mean u^o_i [m/s]", "mean obstacle action (1/N) Σ u^o_i (12)"),
        (vm, r"mean $\dot{x}_i$ [m/s]", r"mean UAV velocity (1/N) Σ $\dot{x}_i$ (%s)" % run.vel_label),
        (run.tau, "τ [N]", "master control force τ (16)"),
    ]
    for ax, (y, ylab, title) in zip(axes, panels):
        tt = run.tm if y is run.tau else run.t
        for k in range(3):
            ax.plot(tt, y[:, k], color=AXIS_COLORS[k], lw=1.0, label=AXIS_NAMES[k])
        ax.set_ylabel(ylab.replace("u^t", "$u^t$").replace("u^o_i", "$u^o_i$"))
        ax.set_title(title.replace("u^t", "$u^t$").replace("u^o_i", "$u^o_i$"), fontsize=9)
        legend(ax, loc="upper right", fontsize=8, ncol=3, title="NED", title_fontsize=7)
        ax.grid(alpha=0.3)
        mark_instants(ax, inst)
    ax = axes[4]
    dist = distances(run)
    if len(dist) <= 10:
        for n, ((i, j), d) in enumerate(dist.items()):
            ax.plot(run.t, d, lw=1.0, color=plt.cm.tab10(n % 10), label=r"$\|x_{%d} - x_{%d}\|$" % (i + 1, j + 1))
    else:  # a swarm: the envelope instead of N(N-1)/2 lines
        nb = sc.graph_pairs(run.x[:, 0, :])
        ax.plot(run.t, np.min(list(dist.values()), axis=0), color="tab:red", lw=1.0, label="min over all pairs")
        ax.plot(run.t, np.max([dist[p] for p in nb], axis=0), color="tab:blue", lw=1.0,
                label="max over the %d neighbour pairs" % len(nb))
    for lab, v in sc.nominal_distances(run.x[:, 0, :]):
        ax.axhline(v, color="k", ls="--", lw=0.9)
        ax.text(run.t[0], v, " " + lab, va="bottom", fontsize=7)
    ax.axhline(sc.d_c, color="tab:red", ls=":", lw=1.2)
    ax.text(run.t[0], sc.d_c, " collision distance $d_c$ = %.2f m" % sc.d_c, va="bottom", fontsize=7,
            color="tab:red")
    ax.axhline(sc.d_s, color="tab:purple", ls=":", lw=1.2)
    ax.text(run.t[0], sc.d_s, " separation distance $d_s$ = %.2f m" % sc.d_s, va="bottom", fontsize=7,
            color="tab:purple")
    ax.set_ylim(0, max(sc.d_s, nums["max_interdistance_m"]) * 1.1)
    ax.set_ylabel("inter-UAV distance [m]")
    ax.set_title(r"inter-UAV distances $\|x_i - x_j\|$ (%s); min %.3f m (UAVs %d–%d at %.2f s)" % (
        run.pos_label, nums["min_interdistance_m"], *nums["min_interdistance_pair"], nums["min_interdistance_t_s"]),
        fontsize=9)
    legend(ax, loc="upper right", fontsize=7, ncol=3)
    ax.grid(alpha=0.3)
    mark_instants(ax, inst)
    ax.set_xlabel("time t [s]   (dotted grey: the instants drawn in Fig. 9)")
    fig_title(fig, "Fig. 7 — teleoperation: command, obstacle action, velocity, force feedback, inter-distances", run)
    fig.tight_layout()
    save(fig, path)


def fig8(run, path, nums):
    plt = pyplot()
    sc = run.scenario
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for i, (t, e) in enumerate(run.track):
        ax.plot(t, e, lw=0.9, color=UAV_COLORS[i % 10],
                label="UAV %d (max %.3f m)" % (i + 1, float(e.max()) if len(e) else float("nan")))
    bound = 0.05 * sc.edge_m
    ax.axhline(bound, color="k", ls="--", lw=0.9)
    ax.text(run.t[0], bound, " 5 %% of the %.1f m edge (paper: below this)" % sc.edge_m, va="bottom", fontsize=8)
    ax.set_ylim(0, max(bound, nums["max_tracking_error_m"]) * 1.15)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(r"$\|p_i - x_i\|$ [m]")
    legend(ax, loc="upper right", fontsize=8, ncol=2)
    ax.grid(alpha=0.3)
    ax.set_title("VP position $p_i$ vs %s" % run.pos_label, fontsize=9)
    fig_title(fig, "Fig. 8 — VP–UAV position tracking error per UAV", run)
    fig.tight_layout()
    save(fig, path)

def fig_energy(run, path, nums):
    plt = pyplot()
    sc = run.scenario
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    a1.plot(run.tm, run.E, color="tab:blue", lw=1.1, label="E(k)")
    a1.axhline(sc.E_max, color="k", ls="--", lw=0.9, label="ceiling Ē = %.2f J" % sc.E_max)
    a1.axhline(0.0, color="tab:red", ls=":", lw=1.2, label="passivity bound E ≥ 0")
    a1.set_ylabel("energy reservoir E [J]")
    a1.set_ylim(min(-0.05, run.E.min() - 0.05), max(sc.E_max, run.E.max()) * 1.1)
    a1.set_title("PSPM reservoir E(k); min %.4f J" % nums["min_energy_reservoir_J"], fontsize=9)
    legend(a1, loc="lower right", fontsize=8)
    a1.grid(alpha=0.3)
    a2.plot(run.tm, run.Ein, color="tab:green", lw=1.1, label="∫ fᵀq̇ dt")
    a2.axhline(0.0, color="k", lw=0.6)
    a2.set_ylabel("∫ fᵀq̇ dt [J]")
    a2.set_xlabel("time t [s]")
    a2.set_title("energy put in by the human (17): final %+.4f J, min %+.4f J" % (
        nums["master_energy_in_J"], nums["min_energy_in_J"]), fontsize=9)
    legend(a2, loc="lower right", fontsize=8)
    a2.grid(alpha=0.3)
    fig_title(fig, "PSPM energy (Theorem 1, eqs. (16)–(17))", run)
    fig.tight_layout()
    save(fig, path)


# The outputs in order: (file name, function, what it shows). paper_figures.py skips fig4 for a run
# without attitude truth (a bag).
FIGURES = [
    ("fig4_filter.png", fig4, "Fig. 4: complementary-filter roll/pitch estimate vs truth"),
    ("fig7_teleop.png", fig7, "Fig. 7: u^t, mean u^o, mean UAV velocity, tau, inter-UAV distances"),
    ("fig8_tracking.png", fig8, "Fig. 8: VP-UAV tracking error per UAV"),
    ("fig9_trajectories.png", fig9, "Fig. 9: XY/XZ trajectories, formation at three instants, obstacles"),
    ("energy.png", fig_energy, "PSPM energy reservoir E(k) and int f^T qdot dt"),
]
