"""Shared styling and output of the figures: matplotlib (Agg backend, imported only once the inputs
are read, so input errors exit fast), the resolution, the colours and the PNG writer.

Colours: AXIS_COLORS / AXIS_NAMES for the N, E, D components (the paper's red / green / blue),
UAV_COLORS per UAV (cycled). save() writes a 256-colour palette PNG at DPI.
"""
import io

plt = None  # matplotlib.pyplot, imported by load_matplotlib() once the inputs are read (fast errors)


def load_matplotlib():
    global plt
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot
    plt = matplotlib.pyplot


def pyplot():
    """matplotlib.pyplot, loading it (Agg) if load_matplotlib() was not called yet."""
    if plt is None:
        load_matplotlib()
    return plt


DPI = 150
AXIS_COLORS = ("tab:red", "tab:green", "tab:blue")  # the paper's red/green/blue components
AXIS_NAMES = ("N", "E", "D")
UAV_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink",
              "tab:gray", "tab:olive", "tab:cyan", "tab:red")


def save(fig, path):
    """PNG at DPI, reduced to a 256-colour palette (no dithering: the plots have few colours), which
    keeps the noisy series' figures well under 200 kB without lowering the resolution."""
    buf = io.BytesIO()
    fig.savefig(buf, dpi=DPI, format="png")
    plt.close(fig)
    try:
        from PIL import Image
    except ImportError:  # matplotlib's own PNG then
        with open(path, "wb") as f:
            f.write(buf.getvalue())
        return
    buf.seek(0)
    im = Image.open(buf).convert("RGB").quantize(colors=256, method=Image.Quantize.FASTOCTREE,
                                                 dither=Image.Dither.NONE)
    im.save(path, optimize=True, dpi=(DPI, DPI))


def fig_title(fig, text, run):
    """The figure's two-line title: what it shows, then the source (runner / bag) and scenario."""
    src = "scenario_runner" if run.source == "runner" else "ROS flight bag"
    fig.suptitle("%s\n%s: %s" % (text, src, run.scenario.name), fontsize=12)


def legend(ax, **kw):
    """ax.legend(**kw) if anything on ax has a label (no empty-legend warning)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kw)


def mark_instants(ax, inst):
    """Dotted grey vertical lines at Fig. 9's instants (numbers.instants()) on a time axis."""
    for v in inst.values():
        ax.axvline(v, color="0.6", lw=0.8, ls=":", zorder=0)

