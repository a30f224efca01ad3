"""Fig. 9: the UAV trajectories on the XY (top view) and XZ (side view) planes, the formation at the
three instants of numbers.instants(), and the scenario's obstacles.

Axes are NED [m]: North x horizontal; East y downwards in the top view (seen from above, NED being
right-handed with z down); altitude -z up in the side view. Equal aspect; the figure's height
follows the trajectories' extent (width 10 in at style.DPI).
"""
import math

import numpy as np

from .style import UAV_COLORS, fig_title, legend, pyplot, save


def _box_xy(c, he, yaw_deg):
    """Corners (5, 2) of a yawed box's footprint in (North, East)."""
    cy, sy = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    pts = [(-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1)]
    return np.array([[c[0] + cy * a * he[0] - sy * b * he[1], c[1] + sy * a * he[0] + cy * b * he[1]]
                     for a, b in pts])


def draw_obstacles(ax_xy, ax_xz, sc, north_range):
    plt = pyplot()
    labels = set()

    def lab(s, ax=None):  # one legend entry per label and axis
        if (s, id(ax)) in labels:
            return None
        labels.add((s, id(ax)))
        return s
    for o in sc.obstacles:
        ty = o["type"]
        if ty == "wall_with_gap":
            n0, th = float(o["north_m"]), float(o["thickness_m"])
            ce, hl, gc, gw = (float(o[k]) for k in ("center_east_m", "half_length_m", "gap_center_east_m",
                                                     "gap_width_m"))
            for e0, e1 in ((ce - hl, gc - gw / 2), (gc + gw / 2, ce + hl)):
                ax_xy.fill([n0 - th / 2, n0 + th / 2, n0 + th / 2, n0 - th / 2], [e0, e0, e1, e1], color="k",
                           label=lab("wall (gap %.2f m)" % gw), zorder=3)
            ax_xz.fill([n0 - th / 2, n0 + th / 2, n0 + th / 2, n0 - th / 2], [0, 0, o["height_m"], o["height_m"]],
                       color="0.55", label=lab("wall (the gap is across East)", ax_xz), zorder=3)
        elif ty == "box":
            c, he = [float(v) for v in o["center_ned_m"]], [float(v) for v in o["half_extents_m"]]
            xy = _box_xy(c, he, float(o["yaw_deg"]))
            ax_xy.fill(xy[:, 0], xy[:, 1], color="0.45", label=lab("box obstacle"), zorder=3)
            n_lo, n_hi = xy[:, 0].min(), xy[:, 0].max()
            a_lo, a_hi = -(c[2] + he[2]), -(c[2] - he[2])
            ax_xz.fill([n_lo, n_hi, n_hi, n_lo], [a_lo, a_lo, a_hi, a_hi], color="0.45",
                       label=lab("box obstacle", ax_xz), zorder=3)
        elif ty in ("sphere", "cylinder"):
            c, r = [float(v) for v in o["center_ned_m"]], float(o["radius_m"])
            ax_xy.add_patch(plt.Circle((c[0], c[1]), r, color="0.45", zorder=3, label=lab(ty)))
            if ty == "sphere":
                ax_xz.add_patch(plt.Circle((c[0], -c[2]), r, color="0.45", zorder=3, label=lab(ty, ax_xz)))
            else:
                z0, z1 = -float(o["z_max_ned_m"]), -float(o["z_min_ned_m"])
                ax_xz.fill([c[0] - r, c[0] + r, c[0] + r, c[0] - r], [z0, z0, z1, z1], color="0.45", zorder=3,
                           label=lab(ty, ax_xz))
        elif ty == "plane":
            nrm = np.array(o["normal_ned"], dtype=float)
            if abs(abs(nrm[2]) - np.linalg.norm(nrm)) < 1e-9:  # horizontal: the floor (or a ceiling)
                alt = -float(o["point_ned_m"][2])
                ax_xz.axhline(alt, color="saddlebrown", lw=2.5, label=lab("floor"), zorder=2)
                sign = -1 if nrm[2] < 0 else 1  # normal up (NED -z): solid below
                ax_xz.axhspan(alt + sign * 0.3, alt, color="saddlebrown", alpha=0.15, zorder=1)


def fig9(run, path, nums):
    plt = pyplot()
    sc = run.scenario
    inst = nums["instants_s"]
    x = run.x
    pairs = sc.graph_pairs(x[:, 0, :])
    north = x[:, :, 0]
    alt = -x[:, :, 2]
    n_lo, n_hi = north.min() - 1.0, north.max() + 1.0
    e_lo, e_hi = x[:, :, 1].min() - 1.0, x[:, :, 1].max() + 1.0
    a_hi = max(alt.max() + 1.0, 0.5)
    span = (n_hi - n_lo)
    h_xy, h_xz = (e_hi - e_lo), (a_hi + 0.4)
    fig_w = 10.0
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(fig_w, 2.2 + fig_w * 0.8 * (h_xy + h_xz) / span), sharex=True,
                                   gridspec_kw={"height_ratios": [h_xy, h_xz]})
    draw_obstacles(ax1, ax2, sc, (n_lo, n_hi))
    for i in range(sc.n):
        ax1.plot(north[i], x[i, :, 1], color=UAV_COLORS[i % 10], lw=1.2, label="UAV %d" % (i + 1))
        ax2.plot(north[i], alt[i], color=UAV_COLORS[i % 10], lw=1.2)
    markers = {"before": "o", "in": "s", "after": "D"}
    for name, tv in inst.items():
        k = int(np.argmin(np.abs(run.t - tv)))
        for ax, yy in ((ax1, x[:, k, 1]), (ax2, alt[:, k])):
            for i, j in pairs:
                ax.plot([north[i, k], north[j, k]], [yy[i], yy[j]], "k--", lw=0.8, zorder=4)
            ax.scatter(north[:, k], yy, s=60, c=[UAV_COLORS[i % 10] for i in range(sc.n)], marker=markers[name],
                       edgecolors="k", zorder=5)
        ax2.annotate("%s, t = %.1f s\n(%s)" % (name, tv, {"o": "circles", "s": "squares", "D": "diamonds"}[
                     markers[name]]), (north[:, k].mean(), alt[:, k].max()), xytext=(0, 12),
                     textcoords="offset points", ha="center", va="bottom", fontsize=8,
                     bbox=dict(boxstyle="round", fc="w", alpha=0.85), zorder=6)
    ax1.set_xlim(n_lo, n_hi)
    ax1.set_ylim(e_hi, e_lo)  # East down: the XY plane seen from above (NED is right-handed, z down)
    ax2.set_ylim(-0.4, a_hi)
    for ax in (ax1, ax2):
        ax.set_aspect("equal", adjustable="box")
        ax.grid(alpha=0.3)
    ax1.set_ylabel("East y [m] (NED; seen from above)")
    ax2.set_ylabel("altitude −z [m] (NED)")
    ax2.set_xlabel("North x [m] (NED)")
    ax1.set_title("XY (top view); dashed lines and big dots: the formation at the three instants", fontsize=9)
    ax2.set_title("XZ (side view)", fontsize=9)
    legend(ax1, loc="upper left", fontsize=7, ncol=3, framealpha=0.9)
    legend(ax2, loc="upper left", fontsize=7, framealpha=0.9)
    fig_title(fig, "Fig. 9 — UAV trajectories (%s) on the XY and XZ planes" % run.pos_label.split(" (")[0], run)
    fig.tight_layout()
    save(fig, path)
